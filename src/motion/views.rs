//! Several views of the same motion (spec "several views"): each view is calibrated from the
//! floor rectangle it sees ([`super::cameras`] on the view as a project of its own,
//! [`Project::view_project`]), which the first view sees too, so every camera lands in the
//! one world frame; each view's key-frames are put on the first view's clock (`t = f / fps +
//! time_offset_s`, the nearest frame of the first view), and what every view saw of the
//! same instant constrains the same pose ([`crate::body::fit::ViewObservations`]).
//!
//! [`check_time_offsets`] checks a view's offset against the first view alone, over ±1 s.

use std::collections::{BTreeMap, BTreeSet};

use crate::body::fit::ViewObservations;
use crate::project::types::MAIN_VIEW;
use crate::project::{ClipInfo, Project};

use super::cameras::{FrameCamera, solve_cameras};
use super::evidence::FrameEvidence;
use super::inbetween::JointTrace;
use super::{ActorSolution, SolveError};

/// The cameras of a view other than the first.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewCameras {
    pub id: String,
    pub clip: ClipInfo,
    /// When its frame 0 was taken on the first view's clock, in seconds.
    pub time_offset_s: f64,
    /// One camera per frame of the view.
    pub cameras: Vec<FrameCamera>,
}

impl ViewCameras {
    /// The first view's frame nearest to when this view's frame `frame` was taken (it may lie
    /// outside the first view's clip).
    pub fn main_frame(&self, frame: u64, main_fps: f64) -> i64 {
        ((frame as f64 / self.clip.fps + self.time_offset_s) * main_fps).round() as i64
    }

    /// The camera of this view's frame nearest to the first view's frame `main_frame`
    /// (clamped to the view's clip).
    pub fn camera_at(
        &self,
        main_frame: u64,
        main_fps: f64,
    ) -> Option<crate::geometry::PinholeCamera> {
        let t = main_frame as f64 / main_fps - self.time_offset_s;
        let frame = (t * self.clip.fps).round().max(0.0) as usize;
        let last = self.cameras.len().checked_sub(1)?;
        Some(self.cameras[frame.min(last)].camera)
    }
}

/// Calibrates every view but the first: each from its own floor marks, in the world the
/// first view's rectangle defines. Each view must mark, on at least one of its key-frames,
/// a reference rectangle that the first view marks too, and overlap the first view in time.
pub fn solve_view_cameras(
    project: &Project,
    main_clip: &ClipInfo,
) -> Result<Vec<ViewCameras>, SolveError> {
    let main_references: BTreeSet<&str> = project
        .keyframes
        .iter()
        .filter(|k| k.is_main_view())
        .flat_map(|k| k.floor.iter().map(|m| m.reference.as_str()))
        .collect();
    let mut out = Vec::with_capacity(project.views.len());
    for view in &project.views {
        let fail = |frame: Option<u64>, reason: String| SolveError::View {
            view: view.id.clone(),
            frame,
            reason,
        };
        let Some(view_project) = project.view_project(&view.id) else {
            continue;
        };
        // A view just added, nothing marked on it yet: nothing to calibrate or fit.
        if view_project.keyframes.is_empty() {
            continue;
        }
        let clip = view_project.clip().map_err(|e| fail(None, e.to_string()))?;
        let shared = view_project.keyframes.iter().find(|k| {
            k.floor
                .iter()
                .any(|m| main_references.contains(m.reference.as_str()))
        });
        if shared.is_none() {
            let first = view_project.keyframes.first().map(|k| k.frame);
            return Err(fail(
                first,
                format!(
                    "no key-frame of this view marks a floor rectangle that the first view ({MAIN_VIEW:?}) marks too ({}): its camera cannot be put in the first view's world",
                    if main_references.is_empty() {
                        "the first view marks none".to_owned()
                    } else {
                        main_references
                            .iter()
                            .copied()
                            .collect::<Vec<_>>()
                            .join(", ")
                    }
                ),
            ));
        }
        let time_offset_s = view.time_offset_s.unwrap_or(0.0);
        let (start, end) = (
            time_offset_s,
            time_offset_s + clip.frame_count as f64 / clip.fps,
        );
        let main_end = main_clip.frame_count as f64 / main_clip.fps;
        if end <= 0.0 || start >= main_end {
            return Err(fail(
                None,
                format!(
                    "the view's frames ({start:.3} s to {end:.3} s on the first view's clock, \
                     time_offset_s {time_offset_s}) never overlap the first view's (0 to \
                     {main_end:.3} s)"
                ),
            ));
        }
        let cameras = solve_cameras(&view_project, &clip).map_err(|e| {
            let frame = e.frame();
            fail(frame, format!("{:#}", anyhow_like(&e)))
        })?;
        out.push(ViewCameras {
            id: view.id.clone(),
            clip,
            time_offset_s,
            cameras,
        });
    }
    Ok(out)
}

/// An error and its sources on one line.
fn anyhow_like(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(cause) = source {
        text.push_str(": ");
        text.push_str(&cause.to_string());
        source = cause.source();
    }
    text
}

/// The first view's frames of evidence with every other view's added: a view's frame goes
/// to the nearest frame of the first view (its observations beside the first view's, or a
/// frame of its own where the first view has none). Frames outside the first view's clip
/// are left out.
pub fn merge_view_evidence(
    mut main: Vec<FrameEvidence>,
    views: &[(&ViewCameras, Vec<FrameEvidence>)],
    main_cameras: &[FrameCamera],
    main_clip: &ClipInfo,
) -> Vec<FrameEvidence> {
    let mut by_frame: BTreeMap<u64, usize> = main
        .iter()
        .enumerate()
        .map(|(i, e)| (e.observations.frame, i))
        .collect();
    for (view, evidence) in views {
        for frame_evidence in evidence {
            let at = view.main_frame(frame_evidence.observations.frame, main_clip.fps);
            let Some(camera) = u64::try_from(at)
                .ok()
                .and_then(|f| main_cameras.get(f as usize))
            else {
                continue;
            };
            let seen = ViewObservations {
                camera: frame_evidence.observations.camera,
                joints: frame_evidence.observations.joints,
            };
            match by_frame.get(&camera.frame) {
                Some(&i) => {
                    let target = &mut main[i].observations;
                    target.others.push(seen);
                    // A user's key-frame in any view makes the instant a key-frame.
                    if frame_evidence.observations.evidence == crate::body::fit::Evidence::Keyframe
                    {
                        target.evidence = crate::body::fit::Evidence::Keyframe;
                    }
                }
                None => {
                    let mut observations = frame_evidence.observations.clone();
                    observations.frame = camera.frame;
                    observations.camera = camera.camera;
                    observations.joints = [None; crate::body::Joint::COUNT];
                    observations.prior = None;
                    observations.others = vec![seen];
                    by_frame.insert(camera.frame, main.len());
                    main.push(FrameEvidence {
                        observations,
                        traces: [JointTrace::ESTIMATED; crate::body::Joint::COUNT],
                    });
                }
            }
        }
    }
    main.sort_by_key(|e| e.observations.frame);
    main
}

/// A view's time offset checked against the first view ([`check_time_offsets`]).
#[derive(Debug, Clone, PartialEq)]
pub struct OffsetCheck {
    pub view: String,
    /// The actor whose clicks were compared.
    pub actor: String,
    /// The view's offset (s) and the mean distance (px) of its clicks from the epipolar lines
    /// of the first view's joints at that offset.
    pub current: (f64, f64),
    /// The offset within ±1 s (on the view's frame steps) with the least distance, and it.
    pub best: (f64, f64),
}

impl OffsetCheck {
    /// Whether another offset fits clearly better: its distance under two-thirds of the
    /// current one's. (Noisy clicks make a flat minimum: the lab's OpenPose clicks, views
    /// in sync, find their least 2 frames away at 0.77 of the distance.)
    pub fn is_doubtful(&self, view_fps: f64) -> bool {
        self.frames_apart(view_fps) != 0.0 && self.best.1 < self.current.1 / 1.5
    }

    /// How many of the view's frames the best offset is from the one it has.
    pub fn frames_apart(&self, view_fps: f64) -> f64 {
        ((self.best.0 - self.current.0) * view_fps).round()
    }
}

/// Each other view's time offset checked against the first view alone: every actor is
/// fitted again from the first view's key-frames only (so that the offset under test does
/// not shape the poses it is tested on), and the view's clicks are compared, at each offset
/// within ±1 s, with the epipolar lines of that fit's joints as the first camera sees them
/// (a distance blind to the depth the first view alone leaves uncertain). Only instants
/// between the actor's first and last key-frame of the first view count. One check per view
/// with clicks at such instants (the first actor that has them).
pub fn check_time_offsets(
    project: &Project,
    solution: &super::Solution,
    clip: &ClipInfo,
) -> Vec<OffsetCheck> {
    if solution.views.is_empty() {
        return Vec::new();
    }
    let (main_only, _) = super::actors::solve_actors(
        project,
        &solution.cameras,
        &[],
        clip,
        super::ExtraEvidence::default(),
    );
    solution
        .views
        .iter()
        .filter_map(|view| {
            main_only
                .iter()
                .find_map(|actor| offset_check(project, view, actor, solution, clip))
        })
        .collect()
}

/// A joint and where it was clicked.
type ClickedJoint = (crate::body::Joint, [f64; 2]);

fn offset_check(
    project: &Project,
    view: &ViewCameras,
    actor: &ActorSolution,
    solution: &super::Solution,
    main_clip: &ClipInfo,
) -> Option<OffsetCheck> {
    let view_project = project.view_project(&view.id)?;
    let clicks: Vec<(u64, Vec<ClickedJoint>)> = view_project
        .keyframes
        .iter()
        .filter_map(|k| {
            let marks = k.actors.get(&actor.actor_id)?;
            let joints: Vec<_> = marks.clicked_joints().map(|(j, _, px)| (j, px)).collect();
            (!joints.is_empty()).then_some((k.frame, joints))
        })
        .collect();
    let keyed = (
        actor.fit.keyframes.first()?.frame as f64,
        actor.fit.keyframes.last()?.frame as f64,
    );
    let distance_at = |offset: f64| -> Option<f64> {
        let (mut sum, mut count) = (0.0, 0usize);
        for (frame, joints) in &clicks {
            let main_frame = (*frame as f64 / view.clip.fps + offset) * main_clip.fps;
            if main_frame < keyed.0 || main_frame > keyed.1 {
                continue;
            }
            let (a, s) = (main_frame.floor() as usize, main_frame.fract());
            let b = (a + 1).min(actor.poses.len().saturating_sub(1));
            let pose =
                super::actors::interpolate_pose(&actor.poses.get(a)?.0, &actor.poses.get(b)?.0, s);
            let positions = pose.joint_positions(&actor.fit.lengths);
            let main_camera = solution.cameras.get(a)?.camera;
            let camera = view.cameras.get(*frame as usize)?.camera;
            for (joint, px) in joints {
                let point = positions[joint.index()];
                if let Some(d) = epipolar_distance(&main_camera, &point, &camera, px) {
                    sum += d;
                    count += 1;
                }
            }
        }
        (count > 0).then(|| sum / count as f64)
    };
    let current = (view.time_offset_s, distance_at(view.time_offset_s)?);
    let step = 1.0 / view.clip.fps;
    let steps = (1.0 / step).round() as i64;
    let best = (-steps..=steps)
        .filter_map(|k| {
            let offset = view.time_offset_s + k as f64 * step;
            Some((offset, distance_at(offset)?))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    Some(OffsetCheck {
        view: view.id.clone(),
        actor: actor.actor_id.clone(),
        current,
        best,
    })
}

/// The distance (px) of `click` in `camera` from the line that `main`'s ray through `point`
/// makes in it (the part from 1.5 m nearer than `point` to 1.5 m farther).
fn epipolar_distance(
    main: &crate::geometry::PinholeCamera,
    point: &nalgebra::Point3<f64>,
    camera: &crate::geometry::PinholeCamera,
    click: &[f64; 2],
) -> Option<f64> {
    let centre = main.centre_in_world();
    let ray = (point - centre).try_normalize(1e-12)?;
    let depth = (point - centre).norm();
    let near = camera.project(&(centre + ray * (depth - 1.5).max(0.1)))?;
    let far = camera.project(&(centre + ray * (depth + 1.5)))?;
    let along = far - near;
    let length = along.norm();
    let to_click = nalgebra::Vector2::new(click[0] - near.x, click[1] - near.y);
    if length < 1e-9 {
        return Some(to_click.norm());
    }
    Some((along.x * to_click.y - along.y * to_click.x).abs() / length)
}
