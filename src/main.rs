//! The `mocap-annotator` command: no subcommand opens the window; `solve` runs the whole
//! reconstruction headless; `eval` runs the accuracy experiments.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};

use mocap_annotator::eval::calibration::calibration_report;
use mocap_annotator::export::{
    cameras_json::cameras_json, joints_csv::joints_csv, write_file_atomic,
};
use mocap_annotator::motion::solve_project;
use mocap_annotator::project::load_project;

#[derive(Parser, Debug)]
#[command(
    name = "mocap-annotator",
    version,
    about = "Turn monocular video into 3D human motion"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// A project (*.mocap.json) or a video to open in the window.
    file: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Solve a project headless and write the outputs asked for.
    Solve(SolveArgs),
    /// Run an accuracy experiment and print its table.
    Eval(EvalArgs),
}

#[derive(clap::Args, Debug)]
struct SolveArgs {
    /// The project file.
    project: PathBuf,
    /// Joint positions of every frame (CSV).
    #[arg(long, value_name = "FILE.csv")]
    joints: Option<PathBuf>,
    /// The camera of every frame (JSON).
    #[arg(long, value_name = "FILE.json")]
    cameras: Option<PathBuf>,
    /// BVH per actor: a file (one actor) or a directory (`<actor id>.bvh`).
    #[arg(long, value_name = "FILE_OR_DIR")]
    bvh: Option<PathBuf>,
    /// Units of the BVH.
    #[arg(long, value_enum, default_value_t = BvhUnits::Cm)]
    bvh_units: BvhUnits,
    /// Segment and joint angles of every frame (CSV).
    #[arg(long, value_name = "FILE.csv")]
    angles: Option<PathBuf>,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum EvalCamera {
    Static,
    Panzoom,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum BvhUnits {
    M,
    Cm,
}

#[derive(clap::Args, Debug)]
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
    /// Frames between key-frames (at 30 fps).
    #[arg(long, default_value_t = 10)]
    keyframe_step: usize,
    /// Pixel noise of the clicked joints.
    #[arg(long, default_value_t = 2.0)]
    joint_noise: f64,
    /// Trials per set-up.
    #[arg(long, default_value_t = 200)]
    trials: usize,
    /// Seed of the random scenes.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Solve(args)) => solve(&args),
        Some(Command::Eval(args)) => eval(&args),
        None => open_window(cli.file.as_deref()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            let message = format!("{error:#}").replace('\n', " ");
            eprintln!("mocap-annotator: {message}");
            ExitCode::FAILURE
        }
    }
}

fn open_window(_file: Option<&Path>) -> Result<()> {
    bail!("the annotator window is not yet available in this build; use `mocap-annotator solve`")
}

fn not_yet(what: &str) -> anyhow::Error {
    anyhow::anyhow!("{what} is not yet available in this version (--cameras and --joints are)")
}

fn solve(args: &SolveArgs) -> Result<()> {
    // Refuse unavailable outputs before any work, so a script learns at once.
    if args.bvh.is_some() {
        return Err(not_yet("--bvh"));
    }
    if args.angles.is_some() {
        return Err(not_yet("--angles"));
    }
    let _ = args.bvh_units;
    let project = load_project(&args.project)?;
    let clip = project.clip()?;
    let solution =
        solve_project(&project, &clip).with_context(|| format!("{}", args.project.display()))?;
    if args.joints.is_none() {
        // Outputs that do not need the actors still succeed; say which actors were skipped.
        for failure in &solution.actor_failures {
            let message = format!("{:#}", anyhow::Error::new(failure.clone())).replace('\n', " ");
            eprintln!(
                "mocap-annotator: warning: {}: {message}",
                args.project.display()
            );
        }
    }
    if let Some(path) = &args.joints {
        let actors = solution
            .all_actors()
            .with_context(|| format!("{}", args.project.display()))?;
        let text = joints_csv(actors, clip.frame_count);
        write_file_atomic(path, text.as_bytes())
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    if let Some(path) = &args.cameras {
        let text = cameras_json(&solution.cameras)
            .with_context(|| format!("{}: cannot serialize the cameras", path.display()))?;
        write_file_atomic(path, text.as_bytes())
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    Ok(())
}

fn eval(args: &EvalArgs) -> Result<()> {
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

fn eval_bvh(args: &EvalArgs) -> Result<()> {
    use mocap_annotator::eval::body::{BodyEvalSettings, CameraMode, evaluate_bvh};
    let settings = BodyEvalSettings {
        camera: match args.camera {
            EvalCamera::Static => CameraMode::Static,
            EvalCamera::Panzoom => CameraMode::PanZoom,
        },
        depth_hints: !args.no_hints,
        keyframe_step: args.keyframe_step,
        joint_noise_px: args.joint_noise,
        seed: args.seed,
        ..BodyEvalSettings::default()
    };
    println!(
        "| take | key-frames | MPJPE mm | PA-MPJPE mm | root-relative mm | segment direction ° | Table-1 mean ° | stature true / fitted m | fit s |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut rows = Vec::new();
    for path in &args.bvh {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        let motion = mocap_annotator::bvh::parse_bvh(&text)
            .with_context(|| format!("{}", path.display()))?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        match evaluate_bvh(&motion, &settings) {
            Ok(r) => {
                println!(
                    "| {name} | {} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} / {:.2} | {:.2} |",
                    r.keyframes,
                    r.mpjpe_mm,
                    r.pa_mpjpe_mm,
                    r.root_relative_mpjpe_mm,
                    r.segment_direction_deg,
                    r.table1_mean_deg,
                    r.stature_true_m,
                    r.stature_fitted_m,
                    r.fit_seconds
                );
                rows.push(r);
            }
            Err(error) => println!("| {name} | failed: {error} | | | | | | | |"),
        }
    }
    if rows.len() > 1 {
        let mean = |f: &dyn Fn(&mocap_annotator::eval::body::BodyEvalReport) -> f64| {
            rows.iter().map(f).sum::<f64>() / rows.len() as f64
        };
        println!(
            "| **mean** | | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} | | |",
            mean(&|r| r.mpjpe_mm),
            mean(&|r| r.pa_mpjpe_mm),
            mean(&|r| r.root_relative_mpjpe_mm),
            mean(&|r| r.segment_direction_deg),
            mean(&|r| r.table1_mean_deg)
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
