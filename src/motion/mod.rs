//! The whole clip: cameras and every actor's pose for every frame, from a project.
//! [`solve_project`] (without video: in-betweens interpolated) and [`solve_project_tracked`]
//! (with the video's frames: in-betweens fused with 2D tracks) are the solving functions that
//! both the headless `solve` command and the window run.

pub mod actors;
pub mod cameras;
pub mod evidence;
pub mod floor_tracking;
pub mod inbetween;
pub mod incremental;
pub mod network;
pub mod shots;
pub mod tracking;
pub mod view_tracking;
pub mod views;

use thiserror::Error;

use crate::body::fit::FitError;
use crate::geometry::calibration::CalibrationError;
use crate::project::{ClipInfo, Project};

pub use actors::{ActorSolution, PoseSource};
pub use cameras::{CameraSource, FrameCamera};
pub use evidence::ExtraEvidence;
pub use inbetween::{InbetweenSettings, JointOrigin, JointTrace, TrackCache, TrackingStats};
pub use tracking::{GrayFrames, GrayImage};
pub use views::ViewCameras;

/// Why a project could not be solved. Each names the key-frame at fault.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SolveError {
    #[error("camera calibration failed")]
    Calibration {
        #[source]
        source: CalibrationError,
    },
    #[error(
        "key-frame {frame}: a moving camera needs the floor rectangle's corners in every key-frame"
    )]
    MissingFloor { frame: u64 },
    #[error("actor {actor}: the body fit failed")]
    Fit {
        actor: String,
        #[source]
        source: FitError,
    },
    #[error("the solve was cancelled")]
    Cancelled,
    #[error("view {view:?}{}: {reason}", frame.map(|f| format!(", key-frame {f}")).unwrap_or_default())]
    View {
        view: String,
        frame: Option<u64>,
        reason: String,
    },
}

impl SolveError {
    /// The key-frame at fault, when there is one (for the window to show it there).
    pub fn frame(&self) -> Option<u64> {
        match self {
            SolveError::MissingFloor { frame } => Some(*frame),
            SolveError::Calibration { source } => source.frame(),
            SolveError::Fit { source, .. } => match source {
                FitError::TooFewTrunkJoints { frame, .. } | FitError::NotFinite { frame } => {
                    Some(*frame)
                }
                FitError::NoKeyframes => None,
            },
            SolveError::Cancelled => None,
            SolveError::View { frame, .. } => *frame,
        }
    }
}

/// Everything solved for a clip.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// One camera per frame, in frame order.
    pub cameras: Vec<FrameCamera>,
    /// The cameras of the other views (spec "several views"), in the project's order.
    pub views: Vec<ViewCameras>,
    /// Every actor with marks that could be fitted, in the project's order.
    pub actors: Vec<ActorSolution>,
    /// The actors with marks that could not be fitted yet, and why.
    pub actor_failures: Vec<SolveError>,
    /// The joints tracked in every view's video, once [`view_tracking::track_views`] has
    /// run (several views with their videos); what a later fit of the same clip reuses.
    pub tracks: Option<std::sync::Arc<view_tracking::TrackedJoints>>,
}

impl Solution {
    /// The first actor that could not be fitted, as an error (for outputs that need them all).
    pub fn all_actors(&self) -> Result<&[ActorSolution], SolveError> {
        match self.actor_failures.first() {
            Some(error) => Err(error.clone()),
            None => Ok(&self.actors),
        }
    }
}

/// Solves a validated project over its whole clip.
pub fn solve_project(project: &Project, clip: &ClipInfo) -> Result<Solution, SolveError> {
    solve_project_with(project, clip, ExtraEvidence::default())
}

/// [`solve_project`] with other evidence than the clicks' (another pose prior).
pub fn solve_project_with(
    project: &Project,
    clip: &ClipInfo,
    extra: ExtraEvidence<'_>,
) -> Result<Solution, SolveError> {
    let main = project.main_view_only();
    let cameras = cameras::solve_cameras(&main, clip)?;
    let views = views::solve_view_cameras(project, clip)?;
    let (actors, failures) = actors::solve_actors(project, &cameras, &views, clip, extra);
    let actor_failures = failures
        .into_iter()
        .map(|(actor, source)| SolveError::Fit { actor, source })
        .collect();
    Ok(Solution {
        cameras,
        views,
        actors,
        actor_failures,
        tracks: None,
    })
}

/// Solves a validated project and then fits its in-betweens to 2D tracks in `frames` (the
/// clip's video): see [`track_solution`].
pub fn solve_project_tracked(
    project: &Project,
    clip: &ClipInfo,
    frames: &mut dyn GrayFrames,
    settings: &InbetweenSettings,
    progress: &mut dyn FnMut(u64, u64) -> bool,
) -> Result<(Solution, TrackingStats), SolveError> {
    let mut solution = solve_project(project, clip)?;
    let mut cache = TrackCache::default();
    let stats = track_solution(
        project,
        clip,
        &mut solution,
        frames,
        settings,
        &mut cache,
        progress,
    )?;
    Ok((solution, stats))
}

/// Fits the in-betweens of a solution (from [`solve_project`] on the same project) to 2D
/// tracks in `frames`, the clip's video: see [`inbetween`]. `progress(done, total)` is called
/// as frames are tracked and returns false to cancel ([`SolveError::Cancelled`]; the solution
/// is then partly tracked). A span whose frames cannot be had keeps the interpolation (listed
/// in the stats); the rest is still tracked. Spans found in `cache` (same end clicks) keep
/// their 2D tracks, and the new ones are added to it.
pub fn track_solution(
    project: &Project,
    clip: &ClipInfo,
    solution: &mut Solution,
    frames: &mut dyn GrayFrames,
    settings: &InbetweenSettings,
    cache: &mut TrackCache,
    progress: &mut dyn FnMut(u64, u64) -> bool,
) -> Result<TrackingStats, SolveError> {
    let project = &*project.main_view_only();
    let mut stats = TrackingStats::default();
    cache.start();
    // A moving camera first: its in-between cameras from the floor corners tracked in the
    // video, which the joints' predictions are then projected with. One progress from 0 to
    // the end: the corners take its first fifth (they are cheaper than the joints).
    const FLOOR_SHARE: u64 = 5;
    let moving = project.camera.motion == crate::project::CameraMotion::Moving;
    let mut floor_progress = |done: u64, total: u64| progress(done, FLOOR_SHARE * total.max(1));
    let floor = floor_tracking::track_floor_cameras(
        project,
        clip,
        &mut solution.cameras,
        frames,
        &mut cache.floor,
        &mut floor_progress,
    )
    .map_err(|_| SolveError::Cancelled)?;
    let mut progress = |done: u64, total: u64| {
        if moving {
            // The joints take the other four fifths.
            let total = total.max(1);
            progress(total + (FLOOR_SHARE - 1) * done, FLOOR_SHARE * total)
        } else {
            progress(done, total)
        }
    };
    stats.camera_frames_tracked = floor.frames_tracked;
    stats.camera_frames_interpolated = floor.frames_interpolated;
    stats.frames_decoded += floor.frames_decoded;
    stats.untracked_spans.extend(floor.untracked_spans);
    let actor_count = solution.actors.len() as u64;
    for (index, actor) in solution.actors.iter_mut().enumerate() {
        let mut poses: Vec<_> = actor.poses.iter().map(|(pose, _)| *pose).collect();
        let mut actor_progress = |done: u64, total: u64| {
            let total = total.max(1);
            progress(index as u64 * total + done, actor_count * total)
        };
        let (traces, actor_stats) = inbetween::track_inbetweens(
            &actor.fit,
            project,
            &actor.actor_id,
            &solution.cameras,
            (clip.width, clip.height),
            &mut poses,
            frames,
            settings,
            cache,
            &mut actor_progress,
        )
        .map_err(|_| SolveError::Cancelled)?;
        for ((pose, _), tracked) in actor.poses.iter_mut().zip(poses) {
            *pose = tracked;
        }
        actor.traces = traces;
        stats.frames_decoded += actor_stats.frames_decoded;
        stats.frames_fitted += actor_stats.frames_fitted;
        stats.tracked_joint_frames += actor_stats.tracked_joint_frames;
        stats.spans_from_cache += actor_stats.spans_from_cache;
        stats.inbetween_joint_frames += actor_stats.inbetween_joint_frames;
        stats.untracked_spans.extend(actor_stats.untracked_spans);
    }
    cache.keep_only_used();
    Ok(stats)
}

/// Runs the pose network on every actor of `solution` (see [`network`]: where, with the
/// cache) and fits them again with what it found: its 2D joints and its prior on the bones'
/// directions, on the key-frames and on the frames between. The cameras are kept. A
/// solution whose actors the network cannot see is left as it was. `progress(done, total)`
/// returns false to cancel ([`SolveError::Cancelled`]).
pub fn refine_with_network(
    project: &Project,
    clip: &ClipInfo,
    solution: &mut Solution,
    frames: &mut dyn crate::image::RgbaFrames,
    settings: &network::NetworkSettings,
    cache: &mut crate::pose::cache::PoseCache,
    progress: &mut dyn FnMut(u64, u64) -> bool,
) -> Result<network::NetworkStats, SolveError> {
    let (evidence, stats) = network::run_network(
        &project.main_view_only(),
        solution,
        frames,
        settings,
        cache,
        progress,
    )
    .map_err(|_| SolveError::Cancelled)?;
    let tracks = solution.tracks.clone();
    let extra = ExtraEvidence {
        network: Some(&evidence),
        tracks: tracks.as_deref(),
        ..ExtraEvidence::default()
    };
    let (actors, failures) =
        actors::solve_actors(project, &solution.cameras, &solution.views, clip, extra);
    solution.actors = actors;
    solution.actor_failures = failures
        .into_iter()
        .map(|(actor, source)| SolveError::Fit { actor, source })
        .collect();
    Ok(stats)
}
