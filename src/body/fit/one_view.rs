//! The priors of a key-frame seen by one camera. One view bounds each bone's length only
//! from below and leaves the side of each bone in depth to the other terms (the mirror
//! ambiguity of Goenetxea et al.'s ray–sphere placement); where nothing else decides, the
//! plain OpenCV baseline's rule, the solution nearer the image plane, was measured to beat
//! any side the fit chose (README, "The key-frame body fit"). As soft terms of the bundle
//! adjustment:
//!
//! - **least depth**: each limb bone's component along its parent's line of sight, in σ
//!   ([`LEAST_DEPTH_SIGMA`]). Summed over the key-frames it also keeps the lengths from
//!   growing where the clicks do not bound them (a longer bone must tilt out of the plane).
//!   A bone whose child has a depth hint is left to the hint; in a key-frame the user hinted
//!   throughout ([`HINTED_SHARE`]), a bone without one is taken to be near its parent's depth
//!   (a hint says "clearly nearer / farther", so its absence says "not clearly":
//!   [`HINTED_SIGMA`]);
//! - **upright**: the chest's axis near the vertical (Cauchy-robust, [`UPRIGHT_SIGMA_DEG`]),
//!   so that the planar trunk's lean in depth goes to the upright side where the trunk's
//!   seven clicks leave it open, without resisting a bend the clicks show.
//!
//! Neither applies where several views measure the depth, nor where a pose network gives
//! the key-frame's bone directions, depth included (on the lab clip with the network the
//! figures are the same either way: key-frame MPJPE 134.5 mm with, 134.7 mm without).
//!
//! Measured on the 11 shared takes (`mocap-eval --bvh`, static camera, key-frames): mean
//! segment direction 16.5° → 10.0° with hints and 35.1° → 21.2° without (with the foot's
//! heading limit of [`crate::body::limits`]); the σ were chosen on those runs (no hints:
//! 0.2 / 0.25 / 0.3 / 0.4 / 0.5 / 1.0 gave 23.9 / 23.2 / 23.2 / 25.2 / 26.5 / 30.0°;
//! a Cauchy-robust least depth was worse, 23.5–25.1°).

use nalgebra::Vector3;

use super::KeyframeObservations;
use super::parameters::{CHEST_ROTATION, direction_offset, unit_direction};
use super::placement::LIMB_BONES;
use super::priors::{Term, cauchy};
use crate::body::Joint;
use crate::geometry::least_squares::LeastSquaresProblem;
use crate::geometry::rotation::rotation_from_vector;

/// How far a bone may point along the line of sight for one σ of cost: the sine of its
/// angle out of the image plane.
pub(super) const LEAST_DEPTH_SIGMA: f64 = 0.3;

/// [`LEAST_DEPTH_SIGMA`] for a bone without a hint in a key-frame the user hinted throughout.
pub(super) const HINTED_SIGMA: f64 = 0.1;

/// A key-frame is taken as hinted throughout where the user hinted at least this share of its
/// limb bones (6 of 15): then a bone without a hint is one that was not clearly out of the
/// plane. Where the user answered only the fit's uncertain sides (a few bones), the absence
/// of a hint says nothing, and the bones keep [`LEAST_DEPTH_SIGMA`].
pub(super) const HINTED_SHARE: f64 = 0.4;

/// The chest's angle from the vertical that costs one σ (Cauchy: a bend of 60° costs
/// ln 5 ≈ 1.6, not 4).
pub(super) const UPRIGHT_SIGMA_DEG: f64 = 30.0;

/// Adds the one-view priors of a key-frame whose pose parameters start at `offset` (none
/// where several views saw it); returns the term of each block added.
pub(super) fn add_one_view_blocks(
    problem: &mut LeastSquaresProblem<'_>,
    offset: usize,
    observations: &KeyframeObservations,
) -> Vec<Term> {
    let mut terms = Vec::new();
    if !observations.others.is_empty() || observations.prior.is_some() {
        return terms;
    }
    let camera = &observations.camera;
    let line_of_sight = |joint: Joint| {
        observations.joints[joint.index()].map(|o| camera.ray_in_world(&o.point_in_image))
    };
    // The line of sight to the body: through the pelvis's click, else the clicks' mean.
    let body = line_of_sight(Joint::Pelvis).or_else(|| {
        observations
            .joints
            .iter()
            .flatten()
            .map(|o| camera.ray_in_world(&o.point_in_image))
            .sum::<Vector3<f64>>()
            .try_normalize(1e-9)
    });
    let Some(body) = body else {
        return terms;
    };

    let chest = offset + CHEST_ROTATION.start;
    terms.push(Term::OneView);
    problem.add_block((chest..chest + 3).collect(), 1, move |p, r| {
        let up = rotation_from_vector(&Vector3::new(p[0], p[1], p[2])) * Vector3::z();
        let angle_deg = up.z.clamp(-1.0, 1.0).acos().to_degrees();
        r[0] = cauchy(angle_deg / UPRIGHT_SIGMA_DEG);
    });

    let hints = observations
        .joints
        .iter()
        .flatten()
        .filter(|o| o.depth.is_some())
        .count();
    let hinted = hints > 0 && hints as f64 >= HINTED_SHARE * LIMB_BONES.len() as f64;
    let sigma = if hinted {
        HINTED_SIGMA
    } else {
        LEAST_DEPTH_SIGMA
    };
    for bone in LIMB_BONES {
        let (parent, child) = bone.joints();
        if observations.joints[child.index()].is_some_and(|o| o.depth.is_some()) {
            continue;
        }
        let sight = line_of_sight(parent).unwrap_or(body);
        let d = offset + direction_offset(bone);
        terms.push(Term::OneView);
        problem.add_block((d..d + 3).collect(), 1, move |p, r| {
            r[0] = unit_direction(p).dot(&sight) / sigma;
        });
    }
    terms
}

#[cfg(test)]
mod tests {
    use super::super::test_poses::{observe, synthetic_poses};
    use super::*;
    use crate::body::BoneLengths;

    fn blocks(observations: &KeyframeObservations) -> usize {
        let mut problem = LeastSquaresProblem::new(super::super::parameters::POSE_PARAMETERS);
        add_one_view_blocks(&mut problem, 0, observations).len()
    }

    #[test]
    fn hinted_bones_and_several_views_are_left_alone() {
        let lengths = BoneLengths::for_stature(1.75);
        let pose = synthetic_poses(&lengths)[0];
        let unhinted = observe(&pose, &lengths, 0, false);
        // The upright block and one per limb bone.
        assert_eq!(blocks(&unhinted), 1 + LIMB_BONES.len());
        let hinted = observe(&pose, &lengths, 0, true);
        let hints = LIMB_BONES
            .iter()
            .filter(|b| hinted.joints[b.joints().1.index()].is_some_and(|o| o.depth.is_some()))
            .count();
        assert!(hints > 0);
        assert_eq!(blocks(&hinted), 1 + LIMB_BONES.len() - hints);
        let mut two_views = unhinted.clone();
        two_views.others.push(unhinted.main_view());
        assert_eq!(blocks(&two_views), 0);
        let mut with_network = unhinted.clone();
        with_network.prior = Some(super::super::DirectionPrior {
            bones: [None; crate::body::Bone::COUNT],
        });
        assert_eq!(blocks(&with_network), 0);
    }

    #[test]
    fn a_bone_along_the_line_of_sight_costs_more_than_one_across_it() {
        let lengths = BoneLengths::for_stature(1.75);
        let pose = synthetic_poses(&lengths)[0];
        let observations = observe(&pose, &lengths, 0, false);
        let sight = observations.camera.ray_in_world(
            &observations.joints[Joint::LeftShoulder.index()]
                .unwrap()
                .point_in_image,
        );
        let across = sight.cross(&Vector3::z()).normalize();
        let cost = |direction: Vector3<f64>| {
            let mut p = pose;
            p.set_direction(crate::body::Bone::LeftUpperArm, direction);
            let mut x = vec![0.0; super::super::parameters::POSE_PARAMETERS];
            super::super::parameters::pose_to_parameters(&p, &mut x);
            let mut problem = LeastSquaresProblem::new(x.len());
            add_one_view_blocks(&mut problem, 0, &observations);
            problem
                .block_residuals(&x)
                .iter()
                .map(|r| r.iter().map(|v| v * v).sum::<f64>())
                .sum::<f64>()
        };
        assert!(cost(sight) > cost(across) + 5.0);
    }
}
