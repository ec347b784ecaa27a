//! Every actor of a project: the key-frame fit ([`crate::body::fit`]) on the clicked joints
//! and the calibrated cameras, then a pose for every frame of the clip. Frames between
//! key-frames interpolate the key-frame poses ([`interpolate_pose`]: linear pelvis position,
//! slerp of the pelvis and chest orientations and of every bone direction); with video,
//! [`super::inbetween`] then fuses that prediction with 2D tracks. Frames before the first and
//! after the last key-frame hold the nearest one; nothing is interpolated across a shot cut
//! ([`super::shots`]).
//!
//! Not cubic curves through the neighbouring key-frames: the key-frame poses carry the fit's
//! noise, which a Catmull–Rom spline amplifies between them (measured worse than slerp on
//! `mocap-eval --bvh --inbetweens`; the README has the figures).

use nalgebra::{Point3, Vector3};

use crate::body::fit::{
    ActorFit, Evidence, FitError, FitSettings, KeyframeObservations, fit_actor,
};
use crate::body::{Bone, Joint, Pose};
use crate::geometry::rotation::slerp_rotation;
use crate::project::types::MAIN_VIEW;
use crate::project::{ClipInfo, Project};

use super::cameras::FrameCamera;
use super::evidence::{
    ExtraEvidence, FrameEvidence, actor_evidence, actor_evidence_of_view, is_placeable,
};
use super::inbetween::JointTrace;
use super::shots::{KeyedFrom, Shots, keyed_from};
use super::views::{ViewCameras, merge_view_evidence};

/// Where a frame's pose of an actor came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PoseSource {
    Keyframe,
    Inbetween,
}

impl PoseSource {
    pub const fn name(self) -> &'static str {
        match self {
            PoseSource::Keyframe => "keyframe",
            PoseSource::Inbetween => "inbetween",
        }
    }
}

/// One actor's solution.
#[derive(Debug, Clone, PartialEq)]
pub struct ActorSolution {
    pub actor_id: String,
    pub fit: ActorFit,
    /// One pose per frame of the clip.
    pub poses: Vec<(Pose, PoseSource)>,
    /// Per frame, per joint: where the value came from and its reprojection error.
    pub traces: Vec<[JointTrace; Joint::COUNT]>,
}

/// A joint placed in 3D that the fit could not bring within [`PLACED_REACH_M`] of where the
/// user placed it (the actor's bones do not reach there).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnreachedPlacement {
    pub frame: u64,
    pub joint: Joint,
    pub position_m: [f64; 3],
    /// How far the fitted joint stays from it, metres.
    pub distance_m: f64,
}

/// How near the fit keeps a joint placed in 3D (the spec's 2 cm).
pub const PLACED_REACH_M: f64 = 0.02;

impl ActorSolution {
    /// The joints this actor's key-frames place in 3D (`position_m`) that the fit left more
    /// than [`PLACED_REACH_M`] away.
    pub fn unreached_placements(&self, project: &Project) -> Vec<UnreachedPlacement> {
        let mut out = Vec::new();
        for keyframe in project.keyframes.iter().filter(|k| k.is_main_view()) {
            let Some(marks) = keyframe.actors.get(&self.actor_id) else {
                continue;
            };
            let Some(fitted) = self
                .fit
                .keyframes
                .iter()
                .find(|k| k.frame == keyframe.frame)
            else {
                continue;
            };
            let joints = fitted.pose.joint_positions(&self.fit.lengths);
            for (joint, mark) in marks.marked_joints() {
                let Some(position_m) = mark.position_m else {
                    continue;
                };
                let distance_m = (joints[joint.index()] - Point3::from(position_m)).norm();
                if distance_m > PLACED_REACH_M {
                    out.push(UnreachedPlacement {
                        frame: keyframe.frame,
                        joint,
                        position_m,
                        distance_m,
                    });
                }
            }
        }
        out
    }

    /// The joints of a frame in world coordinates.
    pub fn joints(&self, frame: usize) -> Option<[Point3<f64>; Joint::COUNT]> {
        self.poses
            .get(frame)
            .map(|(pose, _)| pose.joint_positions(&self.fit.lengths))
    }
}

/// The observations of one actor, one per key-frame that marks any of its joints.
pub fn actor_observations(
    project: &Project,
    actor_id: &str,
    cameras: &[FrameCamera],
) -> Vec<KeyframeObservations> {
    actor_evidence(project, actor_id, cameras, ExtraEvidence::default(), None)
        .into_iter()
        .map(|e| e.observations)
        .collect()
}

/// Fits every actor that has marks (actors without any are skipped): the solutions, and the
/// actors that could not be fitted yet with why (an actor being annotated may have too few
/// joints; that does not stop the cameras or the other actors). `extra` adds what a pose
/// network found ([`actor_evidence`]).
pub fn solve_actors(
    project: &Project,
    cameras: &[FrameCamera],
    views: &[ViewCameras],
    clip: &ClipInfo,
    extra: ExtraEvidence<'_>,
) -> (Vec<ActorSolution>, Vec<(String, FitError)>) {
    let frame_count = clip.frame_count;
    let main = project.main_view_only();
    let view_projects: Vec<(&ViewCameras, Project)> = views
        .iter()
        .filter_map(|v| Some((v, project.view_project(&v.id)?)))
        .collect();
    let mut solutions = Vec::new();
    let mut failures = Vec::new();
    for actor in &project.actors {
        let tracked_in = |view: &str| extra.tracks?.view(view)?.get(&actor.id);
        let evidence = if view_projects.is_empty() {
            actor_evidence(&main, &actor.id, cameras, extra, tracked_in(MAIN_VIEW))
        } else {
            let evidence =
                actor_evidence_of_view(&main, &actor.id, cameras, extra, tracked_in(MAIN_VIEW));
            let others: Vec<(&ViewCameras, Vec<FrameEvidence>)> = view_projects
                .iter()
                .map(|(view, view_project)| {
                    let seen = actor_evidence_of_view(
                        view_project,
                        &actor.id,
                        &view.cameras,
                        ExtraEvidence::default(),
                        tracked_in(&view.id),
                    );
                    (*view, seen)
                })
                .collect();
            let mut merged = merge_view_evidence(evidence, &others, cameras, clip);
            merged.retain(is_placeable);
            merged
        };
        if evidence.is_empty() {
            continue;
        }
        let settings = FitSettings {
            stature_m: actor.height_m,
            known_lengths_m: std::array::from_fn(|i| {
                actor.bone_lengths_m.get(Bone::ALL[i].name()).copied()
            }),
            pose_prior: extra.pose_prior.prior(),
            ..FitSettings::default()
        };
        let observations: Vec<KeyframeObservations> =
            evidence.iter().map(|e| e.observations.clone()).collect();
        match fit_actor(&observations, &settings) {
            Ok(fit) => {
                let shots = Shots::of_project(&main, frame_count);
                let mut poses = interpolate_poses(&fit, &shots);
                let mut traces = fitted_traces(&fit, &evidence, frame_count);
                // Frames several views saw: their depth is measured.
                let several_views: std::collections::BTreeSet<u64> = evidence
                    .iter()
                    .filter(|e| !e.observations.others.is_empty())
                    .map(|e| e.observations.frame)
                    .collect();
                let blended =
                    blend_with_keyframes(&mut poses, &fit, &several_views, &shots, clip.fps);
                update_reprojections(&mut traces, &poses, &fit, cameras, &blended);
                solutions.push(ActorSolution {
                    actor_id: actor.id.clone(),
                    fit,
                    poses,
                    traces,
                });
            }
            Err(error) => failures.push((actor.id.clone(), error)),
        }
    }
    (solutions, failures)
}

/// Per frame, per joint: on the fitted frames where each target came from and how far the
/// fit lies from it; interpolated elsewhere.
pub fn fitted_traces(
    fit: &ActorFit,
    evidence: &[FrameEvidence],
    frame_count: u64,
) -> Vec<[JointTrace; Joint::COUNT]> {
    let mut traces = vec![[JointTrace::INTERPOLATED; Joint::COUNT]; frame_count as usize];
    for keyframe in &fit.keyframes {
        let (Some(slot), Some(found)) = (
            traces.get_mut(keyframe.frame as usize),
            evidence
                .iter()
                .find(|e| e.observations.frame == keyframe.frame),
        ) else {
            continue;
        };
        *slot = std::array::from_fn(|i| JointTrace {
            reprojection_px: keyframe.reprojection_px[i],
            ..found.traces[i]
        });
    }
    traces
}

/// How near a user's key-frame the interpolation of the key-frames is trusted as much as the
/// frames the fit saw through a program (detections, the pose network, several views'
/// tracks), in seconds: see [`blend_with_keyframes`].
pub const KEYFRAME_TRUST_S: f64 = 0.05;

/// The frames between key-frames shaped by what a program saw through one view (detections,
/// the pose network, tracks; not those in `several_views`), drawn towards the interpolation of the user's
/// key-frames alone, the more the nearer a key-frame: a fraction `1 / (1 + (Δt /
/// KEYFRAME_TRUST_S)²)` of the way, Δt the time to the key-frame the interpolation comes
/// from (the same shot only). One view leaves such a frame's depth to the priors and the
/// program's noise (the pose network's bones are 18° off on average), where the clicked
/// poses a few frames away, and the motion between, are known better. On the lab clip, each
/// camera alone, clicks every 10th frame with the network: root-relative 109.7 / 117.2 /
/// 99.4 / 114.3 mm -> 106.6 / 106.1 / 92.9 / 113.2 (all frames 128 / 141 / 115 / 146 -> 113
/// / 118 / 95 / 131); at 0.1 s 109.0 / 105.6 / 91.3 / 115.7, at 0.2 s worse with clicks on
/// the first and last frames only (123.8 against 115.2 mm on average), the interpolation
/// alone 114.4 / 107.5 / 92.4 / 119.7. Frames several views saw are measured, not guessed:
/// blended too, the four cameras' OpenPose detections on every frame went from 25.2 to 27.5
/// mm. Returns the frames changed.
pub fn blend_with_keyframes(
    poses: &mut [(Pose, PoseSource)],
    fit: &ActorFit,
    several_views: &std::collections::BTreeSet<u64>,
    shots: &Shots,
    fps: f64,
) -> Vec<usize> {
    let mut keyed = fit.clone();
    keyed.keyframes.retain(|k| k.evidence == Evidence::Keyframe);
    if keyed.keyframes.is_empty() || keyed.keyframes.len() == fit.keyframes.len() || fps <= 0.0 {
        return Vec::new();
    }
    let frames: Vec<u64> = keyed.keyframes.iter().map(|k| k.frame).collect();
    let from_keys = interpolate_poses(&keyed, shots);
    let sources = keyed_from(&frames, shots);
    let mut changed = Vec::new();
    for (f, ((pose, source), ((key_pose, _), from))) in poses
        .iter_mut()
        .zip(from_keys.iter().zip(&sources))
        .enumerate()
    {
        let frame = f as u64;
        if *source != PoseSource::Inbetween || several_views.contains(&frame) {
            continue;
        }
        let frames_away = match *from {
            KeyedFrom::Key(_) => continue,
            KeyedFrom::Between(a, b, _) => (frame - frames[a]).min(frames[b] - frame),
            KeyedFrom::Held(i) if shots.same_shot(frame, frames[i]) => frame.abs_diff(frames[i]),
            KeyedFrom::Held(_) => continue,
        };
        let seconds = frames_away as f64 / fps;
        let toward_keys = 1.0 / (1.0 + (seconds / KEYFRAME_TRUST_S).powi(2));
        *pose = interpolate_pose(pose, key_pose, toward_keys);
        changed.push(f);
    }
    changed
}

/// The traces' reprojection errors of the `changed` frames, for their poses as they are now.
fn update_reprojections(
    traces: &mut [[JointTrace; Joint::COUNT]],
    poses: &[(Pose, PoseSource)],
    fit: &ActorFit,
    cameras: &[FrameCamera],
    changed: &[usize],
) {
    for &f in changed {
        let (Some(trace), Some((pose, _)), Some(camera)) =
            (traces.get_mut(f), poses.get(f), cameras.get(f))
        else {
            continue;
        };
        let joints = pose.joint_positions(&fit.lengths);
        for (i, joint) in trace.iter_mut().enumerate() {
            if joint.reprojection_px.is_none() {
                continue;
            }
            joint.reprojection_px = joint.target_px.and_then(|[x, y]| {
                let p = camera.camera.project(&joints[i])?;
                Some((p - nalgebra::Point2::new(x, y)).norm())
            });
        }
    }
}

/// One pose per frame of `shots`' clip from the key-frame poses: [`interpolate_pose`]
/// between the key-frames of a shot, the nearest key-frame's pose before its first and after
/// its last, never across a cut ([`keyed_from`]).
pub fn interpolate_poses(fit: &ActorFit, shots: &Shots) -> Vec<(Pose, PoseSource)> {
    let frames: Vec<u64> = fit.keyframes.iter().map(|k| k.frame).collect();
    let pose = |i: usize| fit.keyframes[i].pose;
    let source = |i: usize| match fit.keyframes[i].evidence {
        Evidence::Keyframe => PoseSource::Keyframe,
        Evidence::Detections => PoseSource::Inbetween,
    };
    keyed_from(&frames, shots)
        .into_iter()
        .map(|from| match from {
            KeyedFrom::Key(i) => (pose(i), source(i)),
            KeyedFrom::Between(a, b, s) => (
                interpolate_pose(&pose(a), &pose(b), s),
                PoseSource::Inbetween,
            ),
            KeyedFrom::Held(i) => (pose(i), PoseSource::Inbetween),
        })
        .collect()
}

/// The pose a fraction `s` of the way from `a` to `b`.
pub fn interpolate_pose(a: &Pose, b: &Pose, s: f64) -> Pose {
    let direction = |u: &Vector3<f64>, v: &Vector3<f64>| {
        let angle = u.cross(v).norm().atan2(u.dot(v));
        if angle < 1e-9 {
            return *u;
        }
        let (sa, sb) = (((1.0 - s) * angle).sin(), (s * angle).sin());
        let blended = (u * sa + v * sb) / angle.sin();
        blended.try_normalize(1e-12).unwrap_or(*u)
    };
    Pose {
        pelvis_position: a.pelvis_position + (b.pelvis_position - a.pelvis_position) * s,
        pelvis: slerp_rotation(&a.pelvis, &b.pelvis, s),
        chest: slerp_rotation(&a.chest, &b.chest, s),
        free_directions: std::array::from_fn(|i| {
            direction(&a.free_directions[i], &b.free_directions[i])
        }),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use std::collections::BTreeSet;

    use nalgebra::{Point3, Rotation3};

    use super::*;
    use crate::body::BoneLengths;
    use crate::body::fit::KeyframeFit;

    fn fitted(frame: u64, evidence: Evidence, x: f64) -> KeyframeFit {
        KeyframeFit {
            frame,
            evidence,
            pose: Pose::rest(Point3::new(x, 0.0, 1.0), Rotation3::identity()),
            guessed: Vec::new(),
            reprojection_px: [None; Joint::COUNT],
        }
    }

    /// Key-frames 0 and 10 with the pelvis at x = 0; a program's frames 1–9 put it at x = 1.
    fn fit() -> ActorFit {
        let mut keyframes = vec![fitted(0, Evidence::Keyframe, 0.0)];
        keyframes.extend((1..10).map(|f| fitted(f, Evidence::Detections, 1.0)));
        keyframes.push(fitted(10, Evidence::Keyframe, 0.0));
        ActorFit {
            lengths: BoneLengths::for_stature(1.75),
            stature_m: 1.75,
            keyframes,
        }
    }

    #[test]
    fn a_programs_frames_are_drawn_to_the_keyframes_the_more_the_nearer() {
        let fit = fit();
        let shots = Shots::single(11);
        let mut poses = interpolate_poses(&fit, &shots);
        let several_views = BTreeSet::from([5]);
        let changed = blend_with_keyframes(&mut poses, &fit, &several_views, &shots, 60.0);
        assert_eq!(changed, vec![1, 2, 3, 4, 6, 7, 8, 9]);
        let x = |f: usize| poses[f].0.pelvis_position.x;
        // One frame from a key-frame at 60 fps: 1/60 s, a fraction 1 / (1 + (1/3)²) = 0.9 of
        // the way to the key-frames' interpolation.
        assert!((x(1) - 0.1).abs() < 1e-9, "{}", x(1));
        assert!((x(9) - 0.1).abs() < 1e-9, "{}", x(9));
        // Four frames away: 1 / (1 + (4/3)²) = 0.36.
        assert!((x(4) - 0.64).abs() < 1e-9, "{}", x(4));
        // Seen by several views, and the key-frames themselves: as fitted.
        assert_eq!(x(5), 1.0);
        assert_eq!((x(0), x(10)), (0.0, 0.0));
    }

    #[test]
    fn without_a_programs_frames_nothing_is_blended() {
        let mut fit = fit();
        fit.keyframes.retain(|k| k.evidence == Evidence::Keyframe);
        let shots = Shots::single(11);
        let mut poses = interpolate_poses(&fit, &shots);
        let before = poses.clone();
        let changed = blend_with_keyframes(&mut poses, &fit, &BTreeSet::new(), &shots, 60.0);
        assert!(changed.is_empty());
        assert_eq!(poses, before);
    }
}
