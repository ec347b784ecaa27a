//! The in-betweens seen by several views (spec "several views"): every other view's video is
//! tracked as the first view's is ([`super::inbetween::track_inbetweens`] on the view as a
//! project of its own, from its own key-frames' clicks, its prediction the first view's
//! solution at the view's instants, through the view's cameras); then every actor is fitted
//! again with the joints tracked in every view as frames of their own
//! ([`super::evidence::actor_evidence_of_view`], each tracked joint as uncertain as an
//! imported detection), so that one set of bone lengths and every view's 2D of the same
//! instant constrain each in-between: the depth that the first view's tracks leave to the
//! ray–sphere choice of the single-view in-betweens is measured by the others. A view's
//! frame whose tracks lost a hip or a shoulder still counts where the other views' frames of
//! the instant complete the trunk ([`super::evidence::is_placeable`], applied once the views
//! are merged; applied to each view alone it left the lab's 4-camera in-betweens to one
//! camera on most frames, 74 mm over all frames against 35 mm).
//!
//! With one view nothing here runs: the in-betweens are the first view's tracks alone.

use std::collections::BTreeMap;

use nalgebra::Point2;

use crate::body::Joint;
use crate::body::fit::{ActorFit, Evidence, KeyframeFit};
use crate::project::types::MAIN_VIEW;
use crate::project::{ClipInfo, Project};

use super::actors::{interpolate_pose, solve_actors};
use super::inbetween::{
    InbetweenSettings, JointOrigin, JointTrace, TrackCache, TrackingStats, track_inbetweens,
};
use super::tracking::GrayFrames;
use super::{ExtraEvidence, Solution, SolveError, ViewCameras};

/// One frame's tracked joints: each joint's target in the image and its confidence (0–1).
pub type TrackedFrame = [Option<(Point2<f64>, f64)>; Joint::COUNT];

/// The joints tracked in one view's video: by actor id, by frame of that view.
pub type ViewTracks = BTreeMap<String, BTreeMap<u64, TrackedFrame>>;

/// The joints tracked in every view's video (the first view's as [`MAIN_VIEW`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrackedJoints {
    pub by_view: BTreeMap<String, ViewTracks>,
}

impl TrackedJoints {
    /// The tracks of one view, if it was tracked.
    pub fn view(&self, id: &str) -> Option<&ViewTracks> {
        self.by_view.get(id)
    }
}

/// Another view's video, to track its in-betweens in.
pub struct ViewVideo<'a> {
    pub view: String,
    pub frames: &'a mut dyn GrayFrames,
}

impl std::fmt::Debug for ViewVideo<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ViewVideo")
            .field("view", &self.view)
            .finish_non_exhaustive()
    }
}

/// The views' span tracks kept from one solve to the next (the window's solver thread keeps
/// one), by view id.
#[derive(Debug, Default)]
pub struct ViewTrackCaches {
    by_view: BTreeMap<String, TrackCache>,
}

impl ViewTrackCaches {
    /// Forgets a view's tracks (its video was opened again, or another file).
    pub fn forget(&mut self, view: &str) {
        self.by_view.remove(view);
    }
}

/// Tracks the in-betweens of every other view in its video (`videos`; views without one are
/// left out) and fits every actor again with the joints tracked in all views, the first
/// view's from `solution`'s traces ([`super::track_solution`] has run on it). A solution
/// without other views, or none of whose views has a video, is left as it was.
/// `progress(done, total)` returns false to cancel ([`SolveError::Cancelled`]).
pub fn track_views(
    project: &Project,
    clip: &ClipInfo,
    solution: &mut Solution,
    videos: &mut [ViewVideo<'_>],
    settings: &InbetweenSettings,
    caches: &mut ViewTrackCaches,
    progress: &mut dyn FnMut(u64, u64) -> bool,
) -> Result<TrackingStats, SolveError> {
    let mut stats = TrackingStats::default();
    if solution.views.is_empty() || videos.is_empty() {
        return Ok(stats);
    }
    let mut tracked = TrackedJoints::default();
    tracked
        .by_view
        .insert(MAIN_VIEW.to_owned(), first_view_tracks(solution));
    let total = videos.len() as u64 * solution.actors.len().max(1) as u64;
    let mut step = 0u64;
    for video in videos.iter_mut() {
        let Some(view) = solution.views.iter().find(|v| v.id == video.view) else {
            continue;
        };
        let Some(view_project) = project.view_project(&view.id) else {
            continue;
        };
        let cache = caches.by_view.entry(view.id.clone()).or_default();
        cache.start();
        let mut view_tracks = ViewTracks::new();
        for actor in &solution.actors {
            let Some(fit) = view_fit(&view_project, &actor.actor_id, actor, view, clip) else {
                step += 1;
                continue;
            };
            let mut poses = poses_at_view_frames(actor, view, clip);
            let mut actor_progress = |done: u64, of: u64| {
                let of = of.max(1);
                progress(step * of + done, total * of)
            };
            let (traces, actor_stats) = track_inbetweens(
                &fit,
                &view_project,
                &actor.actor_id,
                &view.cameras,
                (view.clip.width, view.clip.height),
                &mut poses,
                video.frames,
                settings,
                cache,
                &mut actor_progress,
            )
            .map_err(|_| SolveError::Cancelled)?;
            step += 1;
            stats.frames_decoded += actor_stats.frames_decoded;
            stats.tracked_joint_frames += actor_stats.tracked_joint_frames;
            stats.inbetween_joint_frames += actor_stats.inbetween_joint_frames;
            stats.spans_from_cache += actor_stats.spans_from_cache;
            stats.untracked_spans.extend(
                actor_stats
                    .untracked_spans
                    .into_iter()
                    .map(|(a, b, why)| (a, b, format!("view {:?}: {why}", view.id))),
            );
            view_tracks.insert(actor.actor_id.clone(), tracked_frames(&traces));
        }
        cache.keep_only_used();
        tracked.by_view.insert(view.id.clone(), view_tracks);
    }
    if tracked.by_view.len() < 2 {
        return Ok(stats);
    }
    let extra = ExtraEvidence {
        tracks: Some(&tracked),
        ..ExtraEvidence::default()
    };
    let (actors, failures) = solve_actors(project, &solution.cameras, &solution.views, clip, extra);
    solution.actors = actors;
    solution.actor_failures = failures
        .into_iter()
        .map(|(actor, source)| SolveError::Fit { actor, source })
        .collect();
    stats.frames_fitted = solution
        .actors
        .iter()
        .map(|a| a.fit.keyframes.len() as u64)
        .sum();
    solution.tracks = Some(std::sync::Arc::new(tracked));
    Ok(stats)
}

/// The joints the first view's tracking followed, from the solution's traces.
fn first_view_tracks(solution: &Solution) -> ViewTracks {
    solution
        .actors
        .iter()
        .map(|actor| (actor.actor_id.clone(), tracked_frames(&actor.traces)))
        .collect()
}

/// The frames with tracked joints of one actor's traces.
fn tracked_frames(traces: &[[JointTrace; Joint::COUNT]]) -> BTreeMap<u64, TrackedFrame> {
    traces
        .iter()
        .enumerate()
        .filter_map(|(frame, trace)| {
            let joints: TrackedFrame = std::array::from_fn(|i| {
                let t = &trace[i];
                let px = t.target_px.filter(|_| t.origin == JointOrigin::Tracked)?;
                Some((Point2::new(px[0], px[1]), t.confidence))
            });
            joints
                .iter()
                .any(Option::is_some)
                .then_some((frame as u64, joints))
        })
        .collect()
}

/// The actor's key-frames in the view, each posed as the first view's solution has the actor
/// at that instant: what the view's tracks start from (`None` where the view has no clicks
/// of the actor).
fn view_fit(
    view_project: &Project,
    actor_id: &str,
    actor: &super::ActorSolution,
    view: &ViewCameras,
    clip: &ClipInfo,
) -> Option<ActorFit> {
    let keyframes: Vec<KeyframeFit> = view_project
        .keyframes
        .iter()
        .filter(|k| k.actors.contains_key(actor_id) && (k.frame as usize) < view.cameras.len())
        .map(|k| KeyframeFit {
            frame: k.frame,
            evidence: Evidence::Keyframe,
            pose: pose_at_instant(actor, view, k.frame, clip),
            guessed: Vec::new(),
            reprojection_px: [None; Joint::COUNT],
        })
        .collect();
    (!keyframes.is_empty()).then_some(ActorFit {
        lengths: actor.fit.lengths,
        stature_m: actor.fit.stature_m,
        keyframes,
    })
}

/// The actor's pose when the view's frame `frame` was taken: the first view's poses
/// interpolated at that instant (held at the clip's ends).
fn pose_at_instant(
    actor: &super::ActorSolution,
    view: &ViewCameras,
    frame: u64,
    clip: &ClipInfo,
) -> crate::body::Pose {
    let at = (frame as f64 / view.clip.fps + view.time_offset_s) * clip.fps;
    let last = actor.poses.len().saturating_sub(1);
    let at = at.clamp(0.0, last as f64);
    let (a, s) = (at.floor() as usize, at.fract());
    let b = (a + 1).min(last);
    interpolate_pose(&actor.poses[a].0, &actor.poses[b].0, s)
}

fn poses_at_view_frames(
    actor: &super::ActorSolution,
    view: &ViewCameras,
    clip: &ClipInfo,
) -> Vec<crate::body::Pose> {
    (0..view.cameras.len() as u64)
        .map(|frame| pose_at_instant(actor, view, frame, clip))
        .collect()
}
