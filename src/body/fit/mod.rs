//! The key-frame fit (Goenetxea et al.): from the joints clicked on an actor's key-frames and
//! the calibrated cameras, a 3D pose per key-frame and one set of bone lengths.
//!
//! 1. Bone lengths start from the stature prior and the default proportions.
//! 2. Each key-frame, in time order: the trunk (pelvis, hips, neck, shoulders, head) is placed
//!    rigidly by EPnP with refinement ([`crate::geometry::epnp`]), and so is its planar
//!    alternative (the trunk leaning the other way); each limb bone is then placed on the ray
//!    of its child joint at its length from its parent: the two intersections of ray and
//!    sphere are the mirror ambiguity, settled by the user's depth hint, then by the joint
//!    limits, then by continuity with the previous key-frame, then by the lower error. A
//!    bone settled without a hint and with both sides plausible is recorded as guessed.
//! 3. Bundle adjustment: Levenberg–Marquardt over every key-frame's pose and the shared bone
//!    lengths together (Schur complement on the lengths), on the reprojection error with
//!    priors (left/right symmetry and proportions of the lengths, the stature; the spine
//!    little bent, the clavicles near rest, the ankle near 90°), the joint limits
//!    ([`crate::body::limits`], one-sided blocks), the floor (no joint below it, the lowest foot
//!    point near it — robustly, so that jumps may leave it) and the depth hints.
//! 4. The trunk is tried leaning the other way in depth and with its hip line on the other
//!    side (kept when the key-frame's cost drops by a margin), then each bone is flipped to
//!    its mirror and kept flipped if the key-frame's cost drops; then a last bundle
//!    adjustment.

//!
//! The pieces, one file each: [`parameters`] (the solver's vector), [`residuals`] (what one
//! key-frame's observations cost, with the analytic Jacobian), [`priors`], [`placement`]
//! (steps 1–2), [`adjustment`] (refinement and bundle adjustment, step 3), [`mirrors`]
//! (step 4); this file holds the types and the order of the steps.

mod adjustment;
mod mirrors;
mod one_view;
mod parameters;
mod placement;
mod priors;
mod residuals;

use nalgebra::{Point2, Point3, Vector3};
use thiserror::Error;

use super::joint::Joint;
use super::pose_prior::PosePrior;
use super::skeleton::{Bone, BoneLengths, Pose};
use crate::geometry::PinholeCamera;
use crate::parallel::map_on_cores;

use adjustment::{adjust, refine_keyframe};
pub use adjustment::{cost_breakdown, total_cost};
pub use mirrors::UNCERTAIN_SIDE_COST;
use mirrors::try_mirrors;
use parameters::{LN_STATURE, global_parameters, lengths_from_parameters};
use placement::{initial_pose, initial_poses, triangulated_lengths};

/// Which side of its parent joint a joint is on, along the camera's line of sight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DepthOrder {
    Nearer,
    Farther,
}

/// One clicked joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointObservation {
    pub point_in_image: Point2<f64>,
    /// The click's uncertainty in pixels (larger for an occluded, guessed joint).
    pub sigma_px: f64,
    pub depth: Option<DepthOrder>,
}

/// Everything known of one actor in one key-frame.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyframeObservations {
    pub frame: u64,
    pub camera: PinholeCamera,
    /// Indexed by [`Joint::index`]; `None` where not marked.
    pub joints: [Option<JointObservation>; Joint::COUNT],
    /// What a pose network says of the bones' directions in this frame, if it was asked.
    pub prior: Option<DirectionPrior>,
    /// Whether the user annotated the frame or only a program did.
    pub evidence: Evidence,
    /// What the other cameras of the same instant saw (several views of one motion).
    pub others: Vec<ViewObservations>,
    /// Where the user placed joints in 3D (spec "joints placed in 3D"), world metres; the
    /// fit holds each there within [`PLACED_SIGMA_M`].
    pub placed: [Option<Point3<f64>>; Joint::COUNT],
}

/// How far a joint placed in 3D may move in the fit (1 σ, metres): the spec keeps it within
/// 2 cm.
pub const PLACED_SIGMA_M: f64 = 0.004;

/// What one camera saw of the actor at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewObservations {
    pub camera: PinholeCamera,
    /// Indexed by [`Joint::index`]; `None` where not marked.
    pub joints: [Option<JointObservation>; Joint::COUNT],
}

impl ViewObservations {
    /// How many of the trunk's joints (pelvis, hips, neck, shoulders, head) it saw.
    pub fn trunk_joints(&self) -> usize {
        [
            Joint::Pelvis,
            Joint::LeftHip,
            Joint::RightHip,
            Joint::Neck,
            Joint::LeftShoulder,
            Joint::RightShoulder,
            Joint::Head,
        ]
        .iter()
        .filter(|j| self.joints[j.index()].is_some())
        .count()
    }
}

impl KeyframeObservations {
    /// A key-frame the user clicked, without a network's prior.
    pub fn clicked(
        frame: u64,
        camera: PinholeCamera,
        joints: [Option<JointObservation>; Joint::COUNT],
    ) -> KeyframeObservations {
        KeyframeObservations {
            frame,
            camera,
            joints,
            prior: None,
            evidence: Evidence::Keyframe,
            others: Vec::new(),
            placed: [None; Joint::COUNT],
        }
    }

    /// The first view's camera and joints.
    pub fn main_view(&self) -> ViewObservations {
        ViewObservations {
            camera: self.camera,
            joints: self.joints,
        }
    }

    /// Every view, the first first.
    pub fn views(&self) -> impl Iterator<Item = ViewObservations> + '_ {
        std::iter::once(self.main_view()).chain(self.others.iter().copied())
    }
}

/// Who annotated a fitted frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Evidence {
    /// A key-frame: the user's clicks (with detections for the joints not clicked).
    Keyframe,
    /// A frame between key-frames with 2D detections only (a pose network's or another
    /// program's): it weighs less, and is an in-between in the outputs.
    Detections,
}

/// A pose network's opinion of one frame's bones: each bone's direction in the world (unit,
/// parent to child) and how far to trust it (0..1). A soft prior of the fit, below the clicks
/// and hints, robust to the network's mirror mistakes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectionPrior {
    pub bones: [Option<(Vector3<f64>, f64)>; Bone::COUNT],
}

/// Priors of the fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitSettings {
    /// The actor's known stature, if any.
    pub stature_m: Option<f64>,
    /// Bone lengths the user measured, by [`Bone::index`].
    pub known_lengths_m: [Option<f64>; Bone::COUNT],
    /// Iterations of each bundle adjustment (10: measured over the 11 shared takes, 30 gave
    /// the same figures, 8.22 / 12.62° against 8.23 / 12.48° with and without hints, in 336
    /// ms instead of 232 for 30 key-frames).
    pub max_iterations: usize,
    /// The pose prior learned from motion capture (the shipped one by default; none to fit
    /// without it).
    pub pose_prior: Option<&'static PosePrior>,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            stature_m: None,
            known_lengths_m: [None; Bone::COUNT],
            max_iterations: 10,
            pose_prior: PosePrior::shipped(),
        }
    }
}

/// The fitted pose of one key-frame.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyframeFit {
    pub frame: u64,
    pub evidence: Evidence,
    pub pose: Pose,
    /// Bones whose side in depth is uncertain: settled without a hint, and the other side
    /// costs less than [`UNCERTAIN_SIDE_COST`] more (the mirror pass's measure; without that
    /// pass, both sides were plausible at placement). A depth hint there would settle it.
    /// Empty on frames of detections alone, which take no hints.
    pub guessed: Vec<Bone>,
    /// Image distance between each projected joint and its click (None where unmarked).
    pub reprojection_px: [Option<f64>; Joint::COUNT],
}

/// The fit of one actor over all its key-frames.
#[derive(Debug, Clone, PartialEq)]
pub struct ActorFit {
    pub lengths: BoneLengths,
    pub stature_m: f64,
    pub keyframes: Vec<KeyframeFit>,
}

/// Why an actor could not be fitted.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FitError {
    #[error("no key-frame has joints of this actor")]
    NoKeyframes,
    #[error(
        "key-frame {frame}: too few trunk joints to place the body ({found} of pelvis, hips, shoulders, neck, head; at least 4 are needed, or a neighbouring key-frame)"
    )]
    TooFewTrunkJoints { frame: u64, found: usize },
    #[error("key-frame {frame}: the fit did not give a finite pose")]
    NotFinite { frame: u64 },
}

const DEFAULT_STATURE_M: f64 = 1.70;
fn reprojection_errors(
    pose: &Pose,
    lengths: &BoneLengths,
    observations: &KeyframeObservations,
) -> [Option<f64>; Joint::COUNT] {
    let joints = pose.joint_positions(lengths);
    std::array::from_fn(|i| {
        let observed = observations.joints[i].as_ref()?;
        let projected = observations.camera.project(&joints[i])?;
        Some((projected - observed.point_in_image).norm())
    })
}

/// Fits one actor over its key-frames (any order; they are fitted in time order).
pub fn fit_actor(
    observations: &[KeyframeObservations],
    settings: &FitSettings,
) -> Result<ActorFit, FitError> {
    fit_actor_with(observations, settings, &FitExperiment::default())
}

/// Departures from the normal fit, for experiments that take the fit apart (e.g. starting
/// from a capture's own lengths and poses to see whether the cost's minimum is right).
#[derive(Debug, Clone, Default)]
pub struct FitExperiment {
    /// Start from these bone lengths and stature instead of the default proportions.
    pub start_lengths: Option<(BoneLengths, f64)>,
    /// Keep the lengths (and stature) where they start.
    pub fixed_lengths: bool,
    /// Start from these poses (one per key-frame, in time order) instead of placing them.
    pub start_poses: Option<Vec<Pose>>,
    /// Skip the pass that tries every bone on its other side.
    pub no_flips: bool,
}

/// [`fit_actor`] with the departures of `experiment`.
pub fn fit_actor_with(
    observations: &[KeyframeObservations],
    settings: &FitSettings,
    experiment: &FitExperiment,
) -> Result<ActorFit, FitError> {
    if observations.is_empty() {
        return Err(FitError::NoKeyframes);
    }
    let mut ordered: Vec<&KeyframeObservations> = observations.iter().collect();
    ordered.sort_by_key(|o| o.frame);
    let observations: Vec<KeyframeObservations> = ordered.into_iter().cloned().collect();
    let stature = settings.stature_m.unwrap_or(DEFAULT_STATURE_M);
    let mut global = match &experiment.start_lengths {
        Some((lengths, stature)) => global_parameters(lengths, *stature),
        None => {
            // Measured lengths first, then those several views triangulate, then the
            // default proportions of the stature.
            let mut lengths = BoneLengths::for_stature(stature);
            let triangulated = triangulated_lengths(&observations);
            for bone in Bone::ALL {
                let known = settings.known_lengths_m[bone.index()].filter(|l| *l > 0.0);
                if let Some(length) = known.or(triangulated[bone.index()]) {
                    lengths.0[bone.index()] = length;
                }
            }
            global_parameters(&lengths, stature)
        }
    };

    let (mut fitted, guessed) = match &experiment.start_poses {
        Some(poses) if poses.len() == observations.len() => {
            (poses.clone(), vec![Vec::new(); poses.len()])
        }
        _ => initial_poses(&observations, &global, settings.pose_prior)?,
    };

    adjust(
        &observations,
        &mut global,
        &mut fitted,
        settings,
        experiment.fixed_lengths,
    );

    // Try the other side of every bone, key-frame by key-frame: each is independent (the
    // lengths are fixed here), so the key-frames are shared among the cores (the same
    // result as one by one).
    let lengths = lengths_from_parameters(&global);
    let mut guessed = guessed;
    let changed = !experiment.no_flips && {
        let tried = map_on_cores(observations.len(), |k| {
            let mut pose = fitted[k];
            let trials = try_mirrors(
                &observations[k],
                &global,
                &lengths,
                &mut pose,
                settings.pose_prior,
            );
            (pose, trials)
        });
        let mut any = false;
        for (((pose, guessed), (tried_pose, trials)), observation) in fitted
            .iter_mut()
            .zip(guessed.iter_mut())
            .zip(tried)
            .zip(&observations)
        {
            *pose = tried_pose;
            // Only a key-frame's sides are asked about: a frame of detections alone cannot
            // take a hint (the window would mark every frame the network saw).
            *guessed = match observation.evidence {
                Evidence::Keyframe => trials.uncertain,
                Evidence::Detections => Vec::new(),
            };
            any |= trials.changed;
        }
        any
    };
    if changed {
        adjust(
            &observations,
            &mut global,
            &mut fitted,
            settings,
            experiment.fixed_lengths,
        );
    }

    let lengths = lengths_from_parameters(&global);
    let keyframes = observations
        .iter()
        .zip(fitted)
        .zip(guessed)
        .map(|((observation, pose), guessed)| {
            if !(pose.pelvis_position.iter().all(|v| v.is_finite())) {
                return Err(FitError::NotFinite {
                    frame: observation.frame,
                });
            }
            Ok(KeyframeFit {
                frame: observation.frame,
                evidence: observation.evidence,
                reprojection_px: reprojection_errors(&pose, &lengths, observation),
                pose,
                guessed,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ActorFit {
        lengths,
        stature_m: global[LN_STATURE].exp(),
        keyframes,
    })
}

/// Re-fits one key-frame with the actor's lengths fixed (after an edit), starting from its
/// previous pose when there is one; with the shipped pose prior, as [`FitSettings`]' default.
pub fn refit_keyframe(
    fit: &ActorFit,
    observations: &KeyframeObservations,
    previous: Option<&Pose>,
) -> Option<KeyframeFit> {
    let global = global_parameters(&fit.lengths, fit.stature_m);
    let (pose, guessed) = match previous {
        Some(pose) => (*pose, Vec::new()),
        None => initial_pose(observations, &global, None, PosePrior::shipped())?,
    };
    let (pose, _) = refine_keyframe(observations, &global, &pose, 20, PosePrior::shipped());
    Some(KeyframeFit {
        frame: observations.frame,
        evidence: observations.evidence,
        reprojection_px: reprojection_errors(&pose, &fit.lengths, observations),
        pose,
        guessed,
    })
}

#[cfg(test)]
mod test_poses;

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::test_poses::{mpjpe_mm, observe, synthetic_poses};
    use super::*;

    #[test]
    fn exact_clicks_of_the_skeletons_own_poses_are_recovered() {
        let lengths = BoneLengths::for_stature(1.75);
        let truth = synthetic_poses(&lengths);
        let observations: Vec<_> = truth
            .iter()
            .enumerate()
            .map(|(k, p)| observe(p, &lengths, 10 * k as u64, true))
            .collect();
        // A regression guard at today's figures (49 mm without the learned pose prior,
        // 101 mm with it: these swinging poses are the skeleton's, not people's, and the
        // prior, learned from motion capture, pulls them towards people's): with exact
        // clicks the truth still has a lower cost than where the bundle adjustment stops
        // (local minima; the figure moves between 36 and 101 mm with small changes of the
        // priors — see the README), so this guards against breakage, not for accuracy.
        for (pose_prior, bound_mm, stature_tolerance) in
            [(None, 70.0, 0.05), (PosePrior::shipped(), 115.0, 0.08)]
        {
            let settings = FitSettings {
                pose_prior,
                ..FitSettings::default()
            };
            let fit = fit_actor(&observations, &settings).unwrap();
            let error = mpjpe_mm(&fit, &truth, &lengths);
            assert!(
                error < bound_mm,
                "MPJPE {error} mm, stature {}",
                fit.stature_m
            );
            assert!(
                (fit.stature_m - 1.75).abs() < stature_tolerance,
                "stature {}",
                fit.stature_m
            );
            for k in &fit.keyframes {
                for e in k.reprojection_px.iter().flatten() {
                    assert!(*e < 3.0, "reprojection {e} px");
                }
            }
        }
    }

    #[test]
    fn half_the_joints_unmarked_still_fits_and_estimates_the_rest() {
        let lengths = BoneLengths::for_stature(1.75);
        let truth = synthetic_poses(&lengths);
        let observations: Vec<_> = truth
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let mut o = observe(p, &lengths, 10 * k as u64, true);
                if k == 3 {
                    for joint in [
                        Joint::LeftElbow,
                        Joint::LeftWrist,
                        Joint::RightKnee,
                        Joint::RightAnkle,
                        Joint::LeftToe,
                        Joint::RightToe,
                        Joint::LeftHand,
                        Joint::RightHand,
                        Joint::Neck,
                    ] {
                        o.joints[joint.index()] = None;
                    }
                }
                o
            })
            .collect();
        let fit = fit_actor(&observations, &FitSettings::default()).unwrap();
        let joints = fit.keyframes[3].pose.joint_positions(&fit.lengths);
        assert!(joints.iter().all(|p| p.iter().all(|v| v.is_finite())));
        assert!(fit.keyframes[3].reprojection_px[Joint::LeftElbow.index()].is_none());
    }

    #[test]
    fn too_few_trunk_joints_everywhere_is_an_error_naming_the_keyframe() {
        let lengths = BoneLengths::for_stature(1.75);
        let truth = synthetic_poses(&lengths);
        let mut o = observe(&truth[0], &lengths, 40, false);
        for joint in [
            Joint::Pelvis,
            Joint::LeftHip,
            Joint::RightHip,
            Joint::Neck,
            Joint::LeftShoulder,
        ] {
            o.joints[joint.index()] = None;
        }
        let error = fit_actor(&[o], &FitSettings::default()).unwrap_err();
        assert!(
            matches!(error, FitError::TooFewTrunkJoints { frame: 40, .. }),
            "{error}"
        );
    }

    #[test]
    fn a_bent_knee_without_a_hint_lands_on_the_plausible_side() {
        // The knees bend a lot (backwards); no depth hints at all. The mirror of a bent knee
        // bends it forwards, which the joint limits rule out.
        let lengths = BoneLengths::for_stature(1.75);
        let mut truth = synthetic_poses(&lengths);
        for pose in &mut truth {
            let heading = pose.pelvis;
            let back = heading * Vector3::new(0.0, -0.8, -0.6).normalize();
            pose.set_direction(Bone::LeftShank, back);
            pose.set_direction(Bone::RightShank, back);
        }
        let observations: Vec<_> = truth
            .iter()
            .enumerate()
            .map(|(k, p)| observe(p, &lengths, 10 * k as u64, false))
            .collect();
        let fit = fit_actor(&observations, &FitSettings::default()).unwrap();
        // Plausible: no knee bends forwards of its thigh beyond the limit (the mirror of a
        // strongly bent knee would, by ~50°). Which of the plausible leg configurations is
        // chosen without hints is not asserted: thigh and shank mirrored together can also
        // be plausible.
        for k in &fit.keyframes {
            for (thigh, shank) in [
                (Bone::LeftThigh, Bone::LeftShank),
                (Bone::RightThigh, Bone::RightShank),
            ] {
                let thigh_in_pelvis = k.pose.pelvis.inverse() * k.pose.direction(thigh);
                let frame =
                    k.pose.pelvis * crate::body::limits::swing(&-Vector3::z(), &thigh_in_pelvis);
                let shank_in_thigh = frame.inverse() * k.pose.direction(shank);
                let forward_deg = shank_in_thigh.y.clamp(-1.0, 1.0).asin().to_degrees();
                assert!(
                    forward_deg < 15.0,
                    "key-frame {}: {shank:?} bends {forward_deg:.0}° forwards",
                    k.frame
                );
            }
        }
    }

    #[test]
    fn a_fully_stretched_arm_is_fitted_without_a_swivel() {
        // Elbow angle 180°: the swivel of the elbow about the shoulder–wrist axis is undefined.
        let lengths = BoneLengths::for_stature(1.75);
        let mut truth = synthetic_poses(&lengths);
        for pose in &mut truth {
            let out = pose.pelvis * Vector3::new(1.0, 0.3, 0.0).normalize();
            pose.set_direction(Bone::RightUpperArm, out);
            pose.set_direction(Bone::RightForearm, out);
            pose.set_direction(Bone::RightHand, out);
        }
        let observations: Vec<_> = truth
            .iter()
            .enumerate()
            .map(|(k, p)| observe(p, &lengths, 10 * k as u64, true))
            .collect();
        let fit = fit_actor(&observations, &FitSettings::default()).unwrap();
        for (k, pose) in fit.keyframes.iter().zip(&truth) {
            let fitted = k.pose.joint_positions(&fit.lengths);
            let expected = pose.joint_positions(&lengths);
            assert!(fitted.iter().all(|p| p.iter().all(|v| v.is_finite())));
            let wrist =
                (fitted[Joint::RightWrist.index()] - expected[Joint::RightWrist.index()]).norm();
            assert!(wrist < 0.25, "key-frame {}: wrist {wrist} m off", k.frame);
        }
    }

    #[test]
    fn a_joint_exactly_on_the_floor_is_allowed() {
        let lengths = BoneLengths::for_stature(1.75);
        let truth = synthetic_poses(&lengths);
        let observations: Vec<_> = truth
            .iter()
            .enumerate()
            .map(|(k, p)| observe(p, &lengths, 10 * k as u64, true))
            .collect();
        let fit = fit_actor(&observations, &FitSettings::default()).unwrap();
        for k in &fit.keyframes {
            let joints = k.pose.joint_positions(&fit.lengths);
            let lowest = joints.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
            assert!(lowest > -0.02, "a joint {lowest} m below the floor");
        }
    }
}
