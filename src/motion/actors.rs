//! Every actor of a project: the key-frame fit ([`crate::body::fit`]) on the clicked joints
//! and the calibrated cameras, then a pose for every frame of the clip. Frames between
//! key-frames interpolate the key-frame poses ([`interpolate_pose`]: linear pelvis position,
//! slerp of the pelvis and chest orientations and of every bone direction); with video,
//! [`super::inbetween`] then fuses that prediction with 2D tracks. Frames before the first and
//! after the last key-frame hold the nearest one; nothing is interpolated across a shot cut
//! ([`super::shots`]).
//!
//! Cubic curves through the neighbouring key-frames were measured and not kept: the key-frame
//! poses carry the fit's noise, which a Catmull–Rom spline amplifies between them (`eval --bvh
//! --inbetweens`, 11 takes, panning camera: Hermite blends of every rotation 18.54° against
//! 17.63° for slerp; a spline of the pelvis position alone 266 mm MPJPE against 261 mm).

use nalgebra::{Point2, Point3, Vector3};

use crate::body::fit::{
    ActorFit, DepthOrder, FitError, FitSettings, JointObservation, KeyframeObservations, fit_actor,
};
use crate::body::{Joint, Pose};
use crate::geometry::rotation::slerp_rotation;
use crate::project::{DepthHint, Project};

use super::cameras::FrameCamera;
use super::inbetween::{JointTrace, untracked_traces};
use super::shots::{KeyedFrom, Shots, keyed_from};

/// The click uncertainty of a joint the user marked as seen, in pixels.
pub const CLICK_SIGMA_PX: f64 = 2.0;
/// ... and of one marked occluded (placed by guessing).
pub const OCCLUDED_SIGMA_PX: f64 = 8.0;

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

impl ActorSolution {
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
    let mut observations = Vec::new();
    for keyframe in &project.keyframes {
        let Some(marks) = keyframe.actors.get(actor_id) else {
            continue;
        };
        let Some(camera) = cameras.get(keyframe.frame as usize) else {
            continue;
        };
        let mut joints = [None; Joint::COUNT];
        for (joint, mark) in marks.marked_joints() {
            joints[joint.index()] = Some(JointObservation {
                point_in_image: Point2::new(mark.px[0], mark.px[1]),
                sigma_px: if mark.occluded {
                    OCCLUDED_SIGMA_PX
                } else {
                    CLICK_SIGMA_PX
                },
                depth: mark.depth.map(|d| match d {
                    DepthHint::Nearer => DepthOrder::Nearer,
                    DepthHint::Farther => DepthOrder::Farther,
                }),
            });
        }
        if joints.iter().any(Option::is_some) {
            observations.push(KeyframeObservations {
                frame: keyframe.frame,
                camera: camera.camera,
                joints,
            });
        }
    }
    observations
}

/// Fits every actor that has marks (actors without any are skipped): the solutions, and the
/// actors that could not be fitted yet with why (an actor being annotated may have too few
/// joints; that does not stop the cameras or the other actors).
pub fn solve_actors(
    project: &Project,
    cameras: &[FrameCamera],
    frame_count: u64,
) -> (Vec<ActorSolution>, Vec<(String, FitError)>) {
    let mut solutions = Vec::new();
    let mut failures = Vec::new();
    for actor in &project.actors {
        let observations = actor_observations(project, &actor.id, cameras);
        if observations.is_empty() {
            continue;
        }
        let settings = FitSettings {
            stature_m: actor.height_m,
            ..FitSettings::default()
        };
        match fit_actor(&observations, &settings) {
            Ok(fit) => {
                let poses = interpolate_poses(&fit, &Shots::of_project(project, frame_count));
                let traces = untracked_traces(&fit, project, &actor.id, frame_count);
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

/// One pose per frame of `shots`' clip from the key-frame poses: [`interpolate_pose`]
/// between the key-frames of a shot, the nearest key-frame's pose before its first and after
/// its last, never across a cut ([`keyed_from`]).
pub fn interpolate_poses(fit: &ActorFit, shots: &Shots) -> Vec<(Pose, PoseSource)> {
    let frames: Vec<u64> = fit.keyframes.iter().map(|k| k.frame).collect();
    let pose = |i: usize| fit.keyframes[i].pose;
    keyed_from(&frames, shots)
        .into_iter()
        .map(|from| match from {
            KeyedFrom::Key(i) => (pose(i), PoseSource::Keyframe),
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
