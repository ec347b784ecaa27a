//! `mocap-eval`: the accuracy experiments' tables (Markdown on stdout): the synthetic
//! calibration experiment, and motion capture takes filmed by a synthetic camera and
//! reconstructed (the key-frame fit, or every frame with `--inbetweens`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Parser, ValueEnum};

use mocap_annotator::body::Pose;
use mocap_annotator::body::pose_prior::PosePriorChoice;
use mocap_annotator_eval::body::BodyEvalSettings;
use mocap_annotator_eval::calibration::calibration_report;
use mocap_annotator_eval::prior::{held_out_priors, subject_of, take_poses, train_on};

#[derive(Parser, Debug)]
#[command(
    name = "mocap-eval",
    version,
    about = "The accuracy experiments of mocap-annotator"
)]
struct EvalArgs {
    /// The synthetic camera-calibration experiment.
    #[arg(long)]
    calibration: bool,
    /// Motion capture takes (BVH) to film with a synthetic camera and reconstruct.
    #[arg(long, value_name = "FILE.bvh", num_args = 1..)]
    bvh: Vec<PathBuf>,
    /// The synthetic camera of the BVH experiment.
    #[arg(long, value_enum, default_value_t = EvalCamera::Static)]
    camera: EvalCamera,
    /// Give no depth hints.
    #[arg(long)]
    no_hints: bool,
    /// Give the performer's true stature (`height_m`).
    #[arg(long)]
    stature: bool,
    /// Solve without hints, give the hints the fit asks for (its uncertain sides), solve again.
    #[arg(long, conflicts_with = "no_hints")]
    hints_where_uncertain: bool,
    /// Frames between key-frames (at 30 fps).
    #[arg(long, default_value_t = 10)]
    keyframe_step: usize,
    /// Pixel noise of the clicked joints.
    #[arg(long, default_value_t = 2.0)]
    joint_noise: f64,
    /// Measure the in-betweens too: errors over every frame, key-frames and in-betweens apart.
    #[arg(long)]
    inbetweens: bool,
    /// Trials per set-up.
    #[arg(long, default_value_t = 200)]
    trials: usize,
    /// Seed of the random scenes.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Also run this command, which speaks the `solve` contract (e.g. "python3
    /// ../shared/baselines/opencv_baseline.py"), on the same draws, and print both and their
    /// ratio.
    #[arg(long, value_name = "COMMAND")]
    solver_command: Option<String>,
    /// The pose prior of the fit: trained without the scored take's subject (on the other
    /// takes given), the shipped one, or none.
    #[arg(long, value_enum, default_value_t = EvalPrior::HeldOut)]
    pose_prior: EvalPrior,
    /// Train the pose prior on the takes given (--bvh) and write it here, instead of an
    /// experiment (`assets/pose/pose_prior.json` is made so).
    #[arg(long, value_name = "FILE.json", requires = "bvh")]
    train_prior: Option<PathBuf>,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum EvalPrior {
    HeldOut,
    Shipped,
    None,
}

/// A take to score: its name, its motion and the pose prior it is scored with.
struct Take {
    name: String,
    motion: mocap_annotator::bvh::BvhMotion,
    pose_prior: PosePriorChoice,
}

impl Take {
    /// The experiment's settings for this take (its pose prior).
    fn settings(&self, settings: &BodyEvalSettings) -> BodyEvalSettings {
        BodyEvalSettings {
            pose_prior: self.pose_prior,
            ..*settings
        }
    }
}

/// Reads the takes; with `--pose-prior held-out`, trains a prior per subject without it.
fn read_takes(args: &EvalArgs) -> Result<Vec<Take>> {
    let mut takes = Vec::new();
    for path in &args.bvh {
        let (name, motion) = read_bvh_take(path)?;
        takes.push(Take {
            name,
            motion,
            pose_prior: match args.pose_prior {
                EvalPrior::Shipped | EvalPrior::HeldOut => PosePriorChoice::Shipped,
                EvalPrior::None => PosePriorChoice::Without,
            },
        });
    }
    if args.pose_prior == EvalPrior::HeldOut {
        let poses: Vec<(String, Vec<Pose>)> = takes
            .iter()
            .map(|t| (t.name.clone(), take_poses(&t.motion)))
            .collect();
        let priors = held_out_priors(&poses).context(
            "training the held-out pose priors (give takes of two subjects at least, or --pose-prior shipped)",
        )?;
        for take in &mut takes {
            if let Some(prior) = priors.get(&subject_of(&take.name)) {
                take.pose_prior = PosePriorChoice::Given(prior);
            }
        }
    }
    Ok(takes)
}

/// `--train-prior OUT`: the prior of every take given, written atomically.
fn train_prior(args: &EvalArgs, out: &Path) -> Result<()> {
    let mut poses = Vec::new();
    for path in &args.bvh {
        let (name, motion) = read_bvh_take(path)?;
        let file = path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or(name);
        poses.push((file, take_poses(&motion)));
    }
    let prior = train_on(&poses).context("training the pose prior")?;
    let mut text = prior.to_json().context("the trained pose prior")?;
    text.push('\n');
    let folder = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let mut temporary = tempfile::NamedTempFile::new_in(folder)
        .with_context(|| format!("{}: cannot write there", folder.display()))?;
    std::io::Write::write_all(&mut temporary, text.as_bytes())
        .and_then(|()| temporary.as_file().sync_all())
        .with_context(|| format!("{}: cannot write", out.display()))?;
    // Readable by all, as the repository's other files (a temporary file is private).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        temporary
            .as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .with_context(|| format!("{}: cannot write", out.display()))?;
    }
    temporary
        .persist(out)
        .with_context(|| format!("{}: cannot write", out.display()))?;
    let frames: usize = poses.iter().map(|(_, p)| p.len()).sum();
    println!(
        "{}: {} parts trained on {frames} poses of {} takes",
        out.display(),
        prior.parts.len(),
        poses.len()
    );
    Ok(())
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum EvalCamera {
    Static,
    Panzoom,
}

fn main() -> ExitCode {
    let args = EvalArgs::parse();
    match eval(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            let message = format!("{error:#}").replace('\n', " ");
            eprintln!("mocap-eval: {message}");
            ExitCode::FAILURE
        }
    }
}

fn eval(args: &EvalArgs) -> Result<()> {
    if let Some(out) = &args.train_prior {
        return train_prior(args, out);
    }
    if !args.bvh.is_empty() {
        return eval_bvh(args);
    }
    if !args.calibration {
        bail!("say which experiment to run: --calibration or --bvh FILE");
    }
    println!(
        "| set-up | estimates | failures | focal median | focal max | rotation median | rotation max | focal > 4 % | focal median at the Cramér–Rao bound |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for row in calibration_report(args.trials, args.seed) {
        println!(
            "| {} | {} | {} | {:.3} % | {:.2} % | {:.3}° | {:.3}° | {:.1} % | {} |",
            row.label,
            row.estimates,
            row.failures,
            row.focal_median_pct,
            row.focal_max_pct,
            row.rotation_median_deg,
            row.rotation_max_deg,
            100.0 * row.share_above_4_pct,
            row.focal_bound_median_pct
                .map_or("–".to_string(), |b| format!("{b:.3} %"))
        );
    }
    Ok(())
}

fn eval_settings(args: &EvalArgs) -> mocap_annotator_eval::body::BodyEvalSettings {
    use mocap_annotator_eval::body::{BodyEvalSettings, CameraMode};
    BodyEvalSettings {
        camera: match args.camera {
            EvalCamera::Static => CameraMode::Static,
            EvalCamera::Panzoom => CameraMode::PanZoom,
        },
        depth_hints: !args.no_hints && !args.hints_where_uncertain,
        hints_where_uncertain: args.hints_where_uncertain,
        keyframe_step: args.keyframe_step,
        joint_noise_px: args.joint_noise,
        seed: args.seed,
        stature_given: args.stature,
        ..BodyEvalSettings::default()
    }
}

fn read_bvh_take(path: &Path) -> Result<(String, mocap_annotator::bvh::BvhMotion)> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    let motion =
        mocap_annotator::bvh::parse_bvh(&text).with_context(|| format!("{}", path.display()))?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok((name, motion))
}

/// `eval --bvh ... --inbetweens`: direction and Table-1 errors over every frame.
fn eval_inbetweens(
    args: &EvalArgs,
    settings: &mocap_annotator_eval::body::BodyEvalSettings,
) -> Result<()> {
    use mocap_annotator_eval::inbetween::evaluate_inbetweens;
    println!(
        "| take | key-frames | direction ° key-frames / in-betweens / all frames | Table-1 mean ° key-frames / in-betweens / all frames | in-betweens MPJPE / root-relative mm | linear interpolation: direction ° / Table-1 ° / MPJPE mm |"
    );
    println!("|---|---:|---:|---:|---:|---:|");
    let mut rows = Vec::new();
    for take in read_takes(args)? {
        let (name, settings) = (&take.name, take.settings(settings));
        match evaluate_inbetweens(&take.motion, &settings) {
            Ok(r) => {
                println!(
                    "| {name} | {} | {:.2} / {:.2} / {:.2} | {:.2} / {:.2} / {:.2} | {:.1} / {:.1} | {:.2} / {:.2} / {:.1} |",
                    r.keyframes.keyframes,
                    r.keyframes.segment_direction_deg,
                    r.inbetweens.segment_direction_deg,
                    r.all_frames.segment_direction_deg,
                    r.keyframes.table1_mean_deg,
                    r.inbetweens.table1_mean_deg,
                    r.all_frames.table1_mean_deg,
                    r.inbetweens.mpjpe_mm,
                    r.inbetweens.root_relative_mpjpe_mm,
                    r.linear_inbetweens.segment_direction_deg,
                    r.linear_inbetweens.table1_mean_deg,
                    r.linear_inbetweens.mpjpe_mm,
                );
                rows.push(r);
            }
            Err(error) => println!("| {name} | failed: {error} | | | | |"),
        }
    }
    if !rows.is_empty() {
        let n = rows.len() as f64;
        let mean = |f: &dyn Fn(&mocap_annotator_eval::inbetween::InbetweenEvalReport) -> f64| {
            rows.iter().map(f).sum::<f64>() / n
        };
        println!(
            "| **mean** | | {:.2} / {:.2} / {:.2} | {:.2} / {:.2} / {:.2} | {:.1} / {:.1} | {:.2} / {:.2} / {:.1} |",
            mean(&|r| r.keyframes.segment_direction_deg),
            mean(&|r| r.inbetweens.segment_direction_deg),
            mean(&|r| r.all_frames.segment_direction_deg),
            mean(&|r| r.keyframes.table1_mean_deg),
            mean(&|r| r.inbetweens.table1_mean_deg),
            mean(&|r| r.all_frames.table1_mean_deg),
            mean(&|r| r.inbetweens.mpjpe_mm),
            mean(&|r| r.inbetweens.root_relative_mpjpe_mm),
            mean(&|r| r.linear_inbetweens.segment_direction_deg),
            mean(&|r| r.linear_inbetweens.table1_mean_deg),
            mean(&|r| r.linear_inbetweens.mpjpe_mm),
        );
    }
    Ok(())
}

fn eval_bvh(args: &EvalArgs) -> Result<()> {
    use mocap_annotator_eval::body::evaluate_bvh;
    let settings = eval_settings(args);
    if let Some(command) = &args.solver_command {
        if args.inbetweens {
            bail!("--solver-command scores the key-frames: leave out --inbetweens");
        }
        return eval_against(args, &settings, command);
    }
    if args.inbetweens {
        return eval_inbetweens(args, &settings);
    }
    println!(
        "| take | key-frames | MPJPE mm | PA-MPJPE mm | root-relative mm | segment direction ° | Table-1 mean ° | exported angles ° (within 3°) | stature true / fitted m | bone lengths ± % | fit s |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut rows = Vec::new();
    for take in read_takes(args)? {
        let (name, settings) = (&take.name, take.settings(&settings));
        match evaluate_bvh(&take.motion, &settings) {
            Ok(r) => {
                println!(
                    "| {name} | {} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} ({:.0} %) | {:.2} / {:.2} | {:.1} | {:.2} |",
                    r.keyframes,
                    r.mpjpe_mm,
                    r.pa_mpjpe_mm,
                    r.root_relative_mpjpe_mm,
                    r.segment_direction_deg,
                    r.table1_mean_deg,
                    r.exported_angles_mean_deg,
                    100.0 * r.exported_angles_within_3deg,
                    r.stature_true_m,
                    r.stature_fitted_m,
                    r.bone_length_error_pct,
                    r.fit_seconds
                );
                rows.push(r);
            }
            Err(error) => println!("| {name} | failed: {error} | | | | | | | | | |"),
        }
    }
    if rows.len() > 1 {
        let mean = |f: &dyn Fn(&mocap_annotator_eval::body::BodyEvalReport) -> f64| {
            rows.iter().map(f).sum::<f64>() / rows.len() as f64
        };
        println!(
            "| **mean** | | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} ({:.0} %) | | {:.1} | |",
            mean(&|r| r.mpjpe_mm),
            mean(&|r| r.pa_mpjpe_mm),
            mean(&|r| r.root_relative_mpjpe_mm),
            mean(&|r| r.segment_direction_deg),
            mean(&|r| r.table1_mean_deg),
            mean(&|r| r.exported_angles_mean_deg),
            100.0 * mean(&|r| r.exported_angles_within_3deg),
            mean(&|r| r.bone_length_error_pct)
        );
    }
    let hints: usize = rows.iter().map(|r| r.hints_given).sum();
    println!();
    println!("Depth hints in the projects: {hints} over the takes.");
    let marked: usize = rows.iter().map(|r| r.uncertain_sides.marked).sum();
    let bones: usize = rows.iter().map(|r| r.uncertain_sides.bones).sum();
    if bones > 0 {
        let share = |f: &dyn Fn(&mocap_annotator_eval::body::UncertainSides) -> f64| {
            rows.iter().map(|r| f(&r.uncertain_sides)).sum::<f64>() / rows.len() as f64
        };
        println!();
        println!(
            "Sides marked uncertain: {marked} of {bones} bones ({:.1} %); more than 45° off: {:.1} % of those marked, {:.1} % of the others (mean over the takes).",
            100.0 * marked as f64 / bones as f64,
            100.0 * share(&|u| u.wrong_when_marked),
            100.0 * share(&|u| u.wrong_when_unmarked)
        );
    }
    if let Some(first) = rows.first() {
        println!();
        println!("Per segment (mean over the takes), vertical / horizontal angle error °:");
        for name in first.segment_angles.keys() {
            let v = rows.iter().map(|r| r.segment_angles[name].0).sum::<f64>() / rows.len() as f64;
            let h = rows
                .iter()
                .map(|r| r.segment_angles[name].1)
                .filter(|x| x.is_finite())
                .sum::<f64>()
                / rows.len() as f64;
            println!("- {name}: {v:.2} / {h:.2}");
        }
    }
    Ok(())
}

/// `eval --bvh ... --solver-command COMMAND`: the fit and another solver on the same draws,
/// each scored over the joints the other solver wrote.
fn eval_against(
    args: &EvalArgs,
    settings: &mocap_annotator_eval::body::BodyEvalSettings,
    command: &str,
) -> Result<()> {
    use mocap_annotator_eval::body::{BodyEvalReport, Comparison, compare_with_external};
    use mocap_annotator_eval::external::ExternalSolver;
    let solver = ExternalSolver::parse(command)?;
    let other = solver.label();
    println!(
        "| take | fit: direction ° / PA-MPJPE / root-relative mm | {other}: direction ° / PA-MPJPE / root-relative mm | fit ÷ {other}: direction / PA-MPJPE / root-relative | fit s / {other} s |"
    );
    println!("|---|---:|---:|---:|---:|");
    let figures = |r: &BodyEvalReport| {
        format!(
            "{:.2} / {:.1} / {:.1}",
            r.segment_direction_deg, r.pa_mpjpe_mm, r.root_relative_mpjpe_mm
        )
    };
    let ratios = |c: &Comparison| {
        format!(
            "{:.2} / {:.2} / {:.2}",
            c.fit.segment_direction_deg / c.external.segment_direction_deg,
            c.fit.pa_mpjpe_mm / c.external.pa_mpjpe_mm,
            c.fit.root_relative_mpjpe_mm / c.external.root_relative_mpjpe_mm
        )
    };
    let mut rows = Vec::new();
    for take in read_takes(args)? {
        let (name, settings) = (&take.name, take.settings(settings));
        match compare_with_external(&take.motion, &settings, &solver) {
            Ok(c) => {
                println!(
                    "| {name} | {} | {} | {} | {:.2} / {:.2} |",
                    figures(&c.fit),
                    figures(&c.external),
                    ratios(&c),
                    c.fit.fit_seconds,
                    c.external.fit_seconds
                );
                rows.push(c);
            }
            Err(error) => println!("| {name} | failed: {error} | | | |"),
        }
    }
    if rows.len() > 1 {
        let summary = |f: &dyn Fn(&Comparison) -> f64| {
            let values: Vec<f64> = rows.iter().map(f).collect();
            let mean = values.iter().sum::<f64>() / values.len() as f64;
            let low = values.iter().copied().fold(f64::INFINITY, f64::min);
            let high = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (mean, low, high)
        };
        let cell = |f: &dyn Fn(&Comparison) -> f64, decimals: usize| {
            let (mean, low, high) = summary(f);
            format!("{mean:.decimals$} ({low:.decimals$}–{high:.decimals$})")
        };
        let mean_of = |f: &dyn Fn(&Comparison) -> f64| summary(f).0;
        let worse = rows
            .iter()
            .filter(|c| c.fit.segment_direction_deg > c.external.segment_direction_deg)
            .count();
        println!(
            "| **mean (range)** | {} / {} / {} | {} / {} / {} | {:.2} / {:.2} / {:.2} | {:.2} / {:.2} |",
            cell(&|c| c.fit.segment_direction_deg, 2),
            cell(&|c| c.fit.pa_mpjpe_mm, 0),
            cell(&|c| c.fit.root_relative_mpjpe_mm, 0),
            cell(&|c| c.external.segment_direction_deg, 2),
            cell(&|c| c.external.pa_mpjpe_mm, 0),
            cell(&|c| c.external.root_relative_mpjpe_mm, 0),
            mean_of(&|c| c.fit.segment_direction_deg)
                / mean_of(&|c| c.external.segment_direction_deg),
            mean_of(&|c| c.fit.pa_mpjpe_mm) / mean_of(&|c| c.external.pa_mpjpe_mm),
            mean_of(&|c| c.fit.root_relative_mpjpe_mm)
                / mean_of(&|c| c.external.root_relative_mpjpe_mm),
            mean_of(&|c| c.fit.fit_seconds),
            mean_of(&|c| c.external.fit_seconds),
        );
        println!();
        println!(
            "Takes where the fit's segment direction is worse than {other}'s: {worse} of {}.",
            rows.len()
        );
    }
    Ok(())
}
