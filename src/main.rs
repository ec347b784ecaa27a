//! The `mocap-annotator` command: no subcommand opens the window; `solve` runs the whole
//! reconstruction headless; `detect-cuts` and `import-detections` prepare a project. (The
//! accuracy experiments are the `mocap-eval` command of the eval package.)

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};

use mocap_annotator::app::WindowOptions;
use mocap_annotator::export::bvh::{BvhSettings, BvhUnit, RestPose};
use mocap_annotator::export::outputs::{OutputRequest, OutputSource, write_outputs};
use mocap_annotator::motion::network::NetworkSettings;
use mocap_annotator::motion::shots::Shots;
use mocap_annotator::motion::view_tracking::{ViewTrackCaches, ViewVideo, track_views};
use mocap_annotator::motion::{
    InbetweenSettings, Solution, refine_with_network, solve_project, solve_project_tracked,
};
use mocap_annotator::pose::LandmarkModel;
use mocap_annotator::pose::cache::{CacheKey, PoseCache};
use mocap_annotator::project::load_project;
use mocap_annotator::project::save_project;
use mocap_annotator::project::{ClipInfo, Project};
use mocap_annotator::video::cut_detection::detect_cuts;
use mocap_annotator::video::probe::{clip_of_project, source_options, with_view_clips};
use mocap_annotator::video::{FrameSource, GrayReadAhead, SourceOptions};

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
    /// Open the window with the pose network off (Video > Pose network turns it on).
    #[arg(long)]
    no_network: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Solve a project headless and write the outputs asked for.
    Solve(SolveArgs),
    /// Find the hard shot cuts of a video, or of a project's video, and print them (JSON).
    DetectCuts(DetectCutsArgs),
    /// Add 2D detections from another program (OpenPose JSON folder, COCO keypoint results)
    /// to a project, as its `detections` of one actor; the file is rewritten atomically.
    ImportDetections(ImportDetectionsArgs),
}

#[derive(clap::Args, Debug)]
struct ImportDetectionsArgs {
    /// The project file.
    project: PathBuf,
    /// A folder of OpenPose JSON files (one per frame).
    #[arg(long, value_name = "DIR", conflicts_with = "coco")]
    openpose: Option<PathBuf>,
    /// COCO-style keypoint results (a JSON list of {image_id, keypoints, score}).
    #[arg(long, value_name = "FILE.json")]
    coco: Option<PathBuf>,
    /// The OpenPose layout (found from the files when not given).
    #[arg(long, value_enum)]
    layout: Option<OpenPoseLayout>,
    /// The actor the detections are of (the project's first actor when not given).
    #[arg(long)]
    actor: Option<String>,
    /// The view the detections are of (the first view when not given).
    #[arg(long)]
    view: Option<String>,
    /// Added to each file's frame number.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
    frame_offset: i64,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum OpenPoseLayout {
    Body25,
    Body25b,
}

#[derive(clap::Args, Debug)]
struct DetectCutsArgs {
    /// A video (or a folder of images), or a project (*.json) whose video to read.
    input: PathBuf,
    /// Store the cuts found in the project's `video.shot_cuts` (replacing those there; the
    /// file is rewritten atomically).
    #[arg(long)]
    write: bool,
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
    /// Rest pose of the BVH skeleton.
    #[arg(long, value_enum, default_value_t = BvhRest::TPose)]
    bvh_rest: BvhRest,
    /// Segment and joint angles, RULA and REBA scores of every frame (CSV).
    #[arg(long, value_name = "FILE.csv")]
    angles: Option<PathBuf>,
    /// The video with the skeletons drawn over it (H.264 mp4), progress on stderr.
    #[arg(long, value_name = "FILE.mp4")]
    overlay: Option<PathBuf>,
    /// Share of the clip in each RULA action level and REBA risk level, per actor (JSON).
    #[arg(long, value_name = "FILE.json")]
    ergonomics_summary: Option<PathBuf>,
    /// Solve without the video: the in-betweens interpolated only, no pose network.
    #[arg(long)]
    no_tracking: bool,
    /// Do not run the pose network on the video (its 2D proposals and 3D prior).
    #[arg(long)]
    no_network: bool,
    /// Another file of the pose landmark model than the bundled one.
    #[arg(long, value_name = "FILE.tflite")]
    pose_model: Option<PathBuf>,
    /// The pose network looks at every Nth frame between key-frames (key-frames always).
    #[arg(long, value_name = "N", default_value_t = 1)]
    network_step: u64,
    /// Add `origin` (clicked, estimated, tracked, interpolated) and `confidence` columns to
    /// the joints CSV, after the spec's columns.
    #[arg(long)]
    joint_origins: bool,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum BvhUnits {
    M,
    Cm,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum BvhRest {
    TPose,
    APose,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Solve(args)) => solve(&args),
        Some(Command::DetectCuts(args)) => detect_cuts_command(&args),
        Some(Command::ImportDetections(args)) => import_detections_command(&args),
        None => open_window(
            cli.file.as_deref(),
            WindowOptions {
                use_network: !cli.no_network,
            },
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("mocap-annotator: {}", one_line_message(&error));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes on one line, each cause once: many of the library's errors
/// already quote their cause (`cannot read the project file: No such file…`), which the
/// chain would then repeat.
fn one_line_message(error: &anyhow::Error) -> String {
    let mut message = String::new();
    for cause in error.chain() {
        let text = cause.to_string();
        if message.contains(&text) {
            continue;
        }
        if !message.is_empty() {
            message.push_str(": ");
        }
        message.push_str(&text);
    }
    message.replace('\n', " ")
}

fn open_window(file: Option<&Path>, options: WindowOptions) -> Result<()> {
    if let Some(file) = file
        && !file.exists()
    {
        bail!("{}: no such file", file.display());
    }
    mocap_annotator::app::run_window(file, options)
        .map_err(|e| anyhow::anyhow!("cannot open the window: {e}"))
}

fn solve(args: &SolveArgs) -> Result<()> {
    let project = load_project(&args.project)?;
    let probed = clip_of_project(&project, &args.project)
        .with_context(|| format!("{}", args.project.display()))?;
    let (project, view_warnings) = with_view_clips(&project, &args.project)
        .with_context(|| format!("{}", args.project.display()))?;
    if let Some((video, reason)) = &probed.unreadable_video
        && !args.no_tracking
    {
        bail!(
            "{}: cannot read its video {}: {reason}; `--no-tracking` solves without the video \
             (the in-betweens interpolated)",
            args.project.display(),
            video.display()
        );
    }
    for warning in probed.warnings.iter().chain(&view_warnings) {
        eprintln!("mocap-annotator: warning: {warning}");
    }
    let clip = probed.clip;
    let keyed: Vec<u64> = project.keyframes.iter().map(|k| k.frame).collect();
    for shot in Shots::of_project(&project, clip.frame_count).shots_without(&keyed) {
        eprintln!(
            "mocap-annotator: warning: {}: the shot of frames {}–{} has no key-frame: its \
             frames hold the nearest key-frame's camera and poses",
            args.project.display(),
            shot.start,
            shot.end - 1
        );
    }
    let network = if args.no_tracking || args.no_network || project.video_path().is_none() {
        None
    } else {
        let model = match &args.pose_model {
            Some(path) => LandmarkModel::from_file(path)?,
            None => LandmarkModel::bundled()?,
        };
        Some(NetworkSettings {
            model,
            step: args.network_step.max(1),
        })
    };
    let solution = solve_with_video(
        &project,
        &args.project,
        &clip,
        args.no_tracking,
        network.as_ref(),
    )
    .with_context(|| format!("{}", args.project.display()))?;
    report_time_offsets(&project, &args.project, &solution, &clip);
    for actor in &solution.actors {
        for unreached in actor.unreached_placements(&project) {
            eprintln!(
                "mocap-annotator: warning: {}: key-frame {}: actor {:?}: {}.position_m {:?} \
                 cannot be reached with the actor's bone lengths: the fit holds the joint \
                 {:.3} m from it",
                args.project.display(),
                unreached.frame,
                actor.actor_id,
                unreached.joint.name(),
                unreached.position_m,
                unreached.distance_m
            );
        }
    }
    let request = OutputRequest {
        cameras: args.cameras.clone(),
        joints: args.joints.clone(),
        joint_origins: args.joint_origins,
        bvh: args.bvh.clone(),
        bvh_settings: BvhSettings {
            unit: match args.bvh_units {
                BvhUnits::M => BvhUnit::Metres,
                BvhUnits::Cm => BvhUnit::Centimetres,
            },
            rest: match args.bvh_rest {
                BvhRest::TPose => RestPose::TPose,
                BvhRest::APose => RestPose::APose,
            },
        },
        angles: args.angles.clone(),
        ergonomics_summary: args.ergonomics_summary.clone(),
        overlay: args.overlay.clone(),
    };
    if !request.needs_actors() {
        // Outputs that do not need the actors still succeed; say which actors were skipped.
        for failure in &solution.actor_failures {
            let message = format!("{:#}", anyhow::Error::new(failure.clone())).replace('\n', " ");
            eprintln!(
                "mocap-annotator: warning: {}: {message}",
                args.project.display()
            );
        }
    }
    let mut last_percent = u64::MAX;
    let mut progress = |done: u64, total: u64| {
        let percent = 100 * done / total.max(1);
        if percent != last_percent && (percent.is_multiple_of(10) || done == total) {
            eprintln!("mocap-annotator: overlay video: {done}/{total} frames");
            last_percent = percent;
        }
    };
    let source = OutputSource {
        project: &project,
        project_path: &args.project,
        solution: &solution,
        clip: &clip,
    };
    write_outputs(&request, &source, &mut progress)
        .with_context(|| format!("{}", args.project.display()))?;
    Ok(())
}

/// For each other view, its offset checked against the first view
/// ([`mocap_annotator::motion::views::check_time_offsets`]): one line on stderr, a warning
/// where another offset within ±1 s fits its clicks clearly better.
fn report_time_offsets(
    project: &Project,
    project_path: &Path,
    solution: &Solution,
    clip: &ClipInfo,
) {
    for check in mocap_annotator::motion::views::check_time_offsets(project, solution, clip) {
        let Some(view) = solution.views.iter().find(|v| v.id == check.view) else {
            continue;
        };
        let ((offset, distance), (best_offset, best_distance)) = (check.current, check.best);
        let frames_apart = check.frames_apart(view.clip.fps);
        if check.is_doubtful(view.clip.fps) {
            eprintln!(
                "mocap-annotator: warning: {}: view {:?}: its clicks of {:?} lie {distance:.1} px \
                 from the first view's epipolar lines at time_offset_s {offset:.4}, \
                 {best_distance:.1} px at {best_offset:.4} ({frames_apart:+} of its frames): is \
                 its offset right?",
                project_path.display(),
                check.view,
                check.actor,
            );
        } else {
            eprintln!(
                "mocap-annotator: view {:?}: its clicks of {:?} lie {distance:.1} px from the \
                 first view's epipolar lines at time_offset_s {offset:.4}; no offset within ±1 s \
                 fits clearly better (the least: {best_distance:.1} px at {best_offset:.4})",
                check.view, check.actor,
            );
        }
    }
}

/// Solves the project; with its video (unless `no_tracking`), the in-betweens are fitted to
/// the joints tracked in it, and then, with `network`, every actor fitted again with what the
/// pose network sees in the video; progress on stderr. A video that cannot be read stops
/// the solve (a batch user would not notice in-betweens quietly left interpolated).
fn solve_with_video(
    project: &Project,
    project_path: &Path,
    clip: &ClipInfo,
    no_tracking: bool,
    network: Option<&NetworkSettings>,
) -> Result<Solution> {
    let video = project.video_file(project_path).filter(|_| !no_tracking);
    let Some(video) = video else {
        return Ok(solve_project(project, clip)?);
    };
    let unreadable = |error: &dyn std::fmt::Display| {
        anyhow::anyhow!(
            "cannot read its video: {error}; `--no-tracking` solves without the video (the \
             in-betweens interpolated)"
        )
    };
    let options = source_options(project, clip.fps);
    let mut frames = GrayReadAhead::open(&video, options).map_err(|e| unreadable(&e))?;
    let (mut solution, stats) = solve_project_tracked(
        project,
        clip,
        &mut frames,
        &InbetweenSettings::default(),
        &mut progress_on_stderr("tracking"),
    )?;
    for (first, last, why) in &stats.untracked_spans {
        eprintln!(
            "mocap-annotator: warning: {}: frames {first}–{last} are interpolated, not tracked: {why}",
            video.display()
        );
    }
    track_other_views(project, project_path, clip, &mut solution)?;
    let Some(network) = network else {
        return Ok(solution);
    };
    let mut rgba = FrameSource::open(&video, options).map_err(|e| unreadable(&e))?;
    let cache_file = PoseCache::file_beside(project_path);
    let key = CacheKey::new(network.model.name(), &video, options.field_rate);
    let mut cache = PoseCache::load_or_new(&cache_file, key);
    let stats = refine_with_network(
        project,
        clip,
        &mut solution,
        &mut rgba,
        network,
        &mut cache,
        &mut progress_on_stderr("pose network"),
    )?;
    if let Err(error) = cache.save(&cache_file) {
        eprintln!(
            "mocap-annotator: warning: {}: cannot keep the pose network's results: {error}",
            cache_file.display()
        );
    }
    if stats.swaps > 0 {
        eprintln!(
            "mocap-annotator: {} frame(s) where the pose network swapped left and right were not used",
            stats.swaps
        );
    }
    for (frame, why) in stats.skipped.iter().take(3) {
        eprintln!("mocap-annotator: warning: pose network, frame {frame}: {why}");
    }
    Ok(solution)
}

/// The other views' in-betweens tracked in their videos, and every actor fitted again with
/// the joints tracked in all views ([`track_views`]). A view without a video is left out; one
/// whose video cannot be read stops the solve, as the first view's does.
fn track_other_views(
    project: &Project,
    project_path: &Path,
    clip: &ClipInfo,
    solution: &mut Solution,
) -> Result<()> {
    let mut opened = Vec::new();
    for view in &solution.views {
        let Some(view_project) = project.view_project(&view.id) else {
            continue;
        };
        let Some(video) = view_project.video_file(project_path) else {
            continue;
        };
        let options = source_options(&view_project, view.clip.fps);
        let frames = GrayReadAhead::open(&video, options).map_err(|error| {
            anyhow::anyhow!(
                "view {:?}: cannot read its video {}: {error}; `--no-tracking` solves without \
                 the videos (the in-betweens interpolated)",
                view.id,
                video.display()
            )
        })?;
        opened.push((view.id.clone(), frames));
    }
    if opened.is_empty() {
        return Ok(());
    }
    let mut videos: Vec<ViewVideo<'_>> = opened
        .iter_mut()
        .map(|(view, frames)| ViewVideo {
            view: view.clone(),
            frames,
        })
        .collect();
    let stats = track_views(
        project,
        clip,
        solution,
        &mut videos,
        &InbetweenSettings::default(),
        &mut ViewTrackCaches::default(),
        &mut progress_on_stderr("tracking the other views"),
    )?;
    for (first, last, why) in &stats.untracked_spans {
        eprintln!(
            "mocap-annotator: warning: frames {first}–{last} are interpolated, not tracked: {why}"
        );
    }
    Ok(())
}

/// A progress callback that prints `what: N %` on stderr every tenth, once it has taken a
/// second.
fn progress_on_stderr(what: &'static str) -> impl FnMut(u64, u64) -> bool {
    let started = std::time::Instant::now();
    let mut last_tenth = u64::MAX;
    move |done: u64, total: u64| {
        let tenth = 10 * done / total.max(1);
        if tenth != last_tenth && started.elapsed().as_secs_f64() > 1.0 {
            eprintln!("mocap-annotator: {what}: {} %", 100 * done / total.max(1));
            last_tenth = tenth;
        }
        true
    }
}

fn import_detections_command(args: &ImportDetectionsArgs) -> Result<()> {
    use mocap_annotator::pose::import::{
        KeypointLayout, add_detections, detections_for_actor, read_coco_results,
        read_openpose_folder,
    };
    let mut project = load_project(&args.project)?;
    let detected = match (&args.openpose, &args.coco) {
        (Some(folder), _) => read_openpose_folder(
            folder,
            args.layout.map(|l| match l {
                OpenPoseLayout::Body25 => KeypointLayout::Body25,
                OpenPoseLayout::Body25b => KeypointLayout::Body25B,
            }),
            args.frame_offset,
        )?,
        (None, Some(file)) => read_coco_results(file, args.frame_offset)?,
        (None, None) => bail!("say what to import: --openpose DIR or --coco FILE.json"),
    };
    let actor = match &args.actor {
        Some(actor) => actor.clone(),
        None => project
            .actors
            .first()
            .map(|a| a.id.clone())
            .with_context(|| {
                format!(
                    "{}: the project has no actor to give the detections to (add one, or say \
                     --actor)",
                    args.project.display()
                )
            })?,
    };
    let detections = detections_for_actor(&project, &actor, args.view.as_deref(), &detected)
        .with_context(|| format!("{}", args.project.display()))?;
    let count = detections.frames.len();
    add_detections(&mut project, detections);
    // Saving validates: a frame past the clip or a point far outside the image is refused
    // and the file is left as it was.
    save_project(&project, &args.project)?;
    eprintln!(
        "mocap-annotator: {}: {count} frames of detections of {actor:?} ({})",
        args.project.display(),
        detected.layout.map_or("?", |l| l.source_name())
    );
    Ok(())
}

fn detect_cuts_command(args: &DetectCutsArgs) -> Result<()> {
    let is_project = args
        .input
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let project = if is_project {
        Some(load_project(&args.input)?)
    } else {
        None
    };
    if args.write && project.is_none() {
        bail!(
            "{}: --write stores the cuts in a project: give the project (*.json), not its video",
            args.input.display()
        );
    }
    let (video, options) = match &project {
        Some(project) => {
            let video = project.video_file(&args.input).with_context(|| {
                format!(
                    "{}: the project has no video (video.path)",
                    args.input.display()
                )
            })?;
            (video, source_options(project, project.written_fps()))
        }
        None => (args.input.clone(), SourceOptions::frame_rate(25.0)),
    };
    let mut frames = GrayReadAhead::open(&video, options)?;
    let frame_count = frames.info().frame_count;
    let started = std::time::Instant::now();
    let mut last_tenth = u64::MAX;
    let mut progress = |done: u64, total: u64| {
        let tenth = 10 * done / total.max(1);
        if tenth != last_tenth && started.elapsed().as_secs_f64() > 1.0 {
            eprintln!("mocap-annotator: detecting cuts: {done}/{total} frames");
            last_tenth = tenth;
        }
        true
    };
    let cuts = detect_cuts(&mut frames, frame_count, &mut progress).unwrap_or_default();
    println!(
        "{}",
        serde_json::json!({
            "video": video.display().to_string(),
            "frame_count": frame_count,
            "shot_cuts": cuts,
        })
    );
    if args.write
        && let Some(mut project) = project
    {
        if let Some(v) = project.video.as_mut() {
            v.shot_cuts = cuts;
        }
        save_project(&project, &args.input)?;
    }
    Ok(())
}
