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
                let poses = interpolate_poses(&fit, &Shots::of_project(&main, frame_count));
                let traces = fitted_traces(&fit, &evidence, frame_count);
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
