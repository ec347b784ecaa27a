//! The fit's priors: on the lengths (the default proportions of the stature, left/right
//! symmetry, the stature itself, known or 1.70 m) and on each pose (the joint limits of
//! [`crate::body::limits`], each direction's unit gauge, the spine little bent, the clavicles
//! near rest, the ankles near 90°).

use nalgebra::{Rotation3, Vector3};

use super::parameters::{
    CHEST_ROTATION, LN_STATURE, PELVIS_ROTATION, direction_offset, unit_direction,
};
use super::{DEFAULT_STATURE_M, DirectionPrior, FitSettings};
use crate::body::Bone;
use crate::body::limits::{
    Side, angle_deg, arm_limit_residuals, head_limit_residual, leg_limit_residuals,
    trunk_limit_residuals,
};
use crate::body::pose_prior::{FEATURES, PosePrior, PriorPart};
use crate::geometry::least_squares::LeastSquaresProblem;
use crate::geometry::rotation::{angle_between_deg, rotation_from_vector};

/// What a residual block of the fit stands for (the cost breakdown's terms).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Term {
    /// One key-frame's reprojections, hints, floor and contact ([`super::residuals`]).
    Observation,
    Limits,
    Spine,
    Clavicle,
    Gauge,
    Ankle,
    /// A pose network's bone directions ([`super::DirectionPrior`]).
    Network,
    /// The priors of a key-frame seen by one camera: the bones' extent along the line of
    /// sight and the trunk upright ([`super::one_view`]).
    OneView,
    /// The pose prior learned from motion capture ([`crate::body::pose_prior`]).
    PosePrior,
}

/// Standard deviation of ln(bone length) around the default proportions of the stature.
pub(super) const PROPORTION_SIGMA: f64 = 0.15;

/// Priors on the lengths and the stature (globals only).
pub(super) fn length_prior_residuals(global: &[f64], settings: &FitSettings, out: &mut [f64]) {
    let ln_stature = global[LN_STATURE];
    let mut k = 0;
    for bone in Bone::ALL {
        out[k] =
            (global[bone.index()] - (bone.stature_fraction().ln() + ln_stature)) / PROPORTION_SIGMA;
        k += 1;
    }
    for bone in Bone::ALL {
        let mirror = bone.mirror();
        if mirror.index() > bone.index() {
            out[k] = (global[bone.index()] - global[mirror.index()]) / 0.03;
            k += 1;
        }
    }
    out[k] = match settings.stature_m {
        Some(h) => (ln_stature - h.ln()) / 0.02,
        None => (ln_stature - DEFAULT_STATURE_M.ln()) / 0.12,
    };
    k += 1;
    // Lengths the user measured: σ 1 %.
    for bone in Bone::ALL {
        out[k] = match settings.known_lengths_m[bone.index()] {
            Some(length) if length > 0.0 => {
                (global[bone.index()] - length.ln()) / KNOWN_LENGTH_SIGMA
            }
            _ => 0.0,
        };
        k += 1;
    }
}

/// The uncertainty of a length the user measured, in ln(length).
const KNOWN_LENGTH_SIGMA: f64 = 0.01;

pub(super) const LENGTH_PRIOR_RESIDUALS: usize = Bone::COUNT + 8 + 1 + Bone::COUNT;

const CLAVICLE_SIGMA_DEG: f64 = 20.0;
const SPINE_SIGMA_DEG: f64 = 30.0;

/// The ankle's prior: the angle between the shank and the foot (ankle to the ball of the
/// foot) near 90° (σ 15°). The foot is the shortest clicked segment after the hand and its
/// depth is the least observed, so it needs a prior more than any other bone; 90° is near
/// the median of the motion capture takes (the README has the measurements).
const ANKLE_NEUTRAL_DEG: f64 = 90.0;
const ANKLE_SIGMA_DEG: f64 = 15.0;

fn ankle_prior_residual(shank: &Vector3<f64>, foot: &Vector3<f64>) -> f64 {
    (angle_deg(shank, foot) - ANKLE_NEUTRAL_DEG) / ANKLE_SIGMA_DEG
}

/// The residuals of a pose alone (its parameters at `offset`): each direction's unit gauge,
/// the joint limits, and the priors that the spine is little bent, the clavicles near rest
/// and the ankles near 90°; as separate blocks, each reading only the bones it judges (the
/// trunk, the head, each clavicle, each arm, each leg), so that each block's numeric
/// Jacobian perturbs 6 to 12 parameters instead of the pose's 54 (measured: a single block
/// was 38 % of the fit's time). Returns the term of each block added, in order.
pub(super) fn add_pose_only_blocks(
    problem: &mut LeastSquaresProblem<'_>,
    offset: usize,
) -> Vec<Term> {
    let mut terms = Vec::new();
    let pelvis_and_chest = || (PELVIS_ROTATION.start..CHEST_ROTATION.end).collect::<Vec<_>>();
    let chest = || CHEST_ROTATION.collect::<Vec<_>>();
    let pelvis = || PELVIS_ROTATION.collect::<Vec<_>>();
    let rotation = |p: &[f64]| rotation_from_vector(&Vector3::new(p[0], p[1], p[2]));
    let with_directions = |first: Vec<usize>, bones: &[Bone]| {
        let mut indices: Vec<usize> = first.iter().map(|i| offset + i).collect();
        for bone in bones {
            let d = offset + direction_offset(*bone);
            indices.extend(d..d + 3);
        }
        indices
    };
    // Each free direction's unit gauge, with its derivative 10·d/|d|.
    for bone in Bone::FREE {
        terms.push(Term::Gauge);
        problem.add_block_with_jacobian(with_directions(Vec::new(), &[bone]), 1, |p, r, j| {
            let d = Vector3::new(p[0], p[1], p[2]);
            let norm = d.norm();
            r[0] = (norm - 1.0) * 10.0;
            if !j.is_empty() {
                let slope = if norm > 1e-12 {
                    d * (10.0 / norm)
                } else {
                    Vector3::zeros()
                };
                j[..3].copy_from_slice(slope.as_slice());
            }
        });
    }
    terms.push(Term::Limits);
    problem.add_hinge_block(with_directions(pelvis_and_chest(), &[]), 3, move |p, r| {
        let (pelvis, chest) = (rotation(&p[0..3]), rotation(&p[3..6]));
        r.copy_from_slice(&trunk_limit_residuals(&pelvis, &chest));
    });
    // A weak prior that the spine is not bent or twisted (the trunk's length is otherwise
    // free to slide the neck along its line of sight).
    terms.push(Term::Spine);
    problem.add_block(with_directions(pelvis_and_chest(), &[]), 1, move |p, r| {
        r[0] = angle_between_deg(&rotation(&p[0..3]), &rotation(&p[3..6])) / SPINE_SIGMA_DEG;
    });
    terms.push(Term::Limits);
    problem.add_hinge_block(with_directions(chest(), &[Bone::Head]), 1, move |p, r| {
        let head = unit_direction(&p[3..6]);
        r[0] = head_limit_residual(&rotation(&p[0..3]), &head);
    });
    // The clavicles stay near their rest direction in the chest (they move ±20° or so).
    for bone in [Bone::LeftClavicle, Bone::RightClavicle] {
        terms.push(Term::Clavicle);
        problem.add_block(with_directions(chest(), &[bone]), 1, move |p, r| {
            let clavicle = unit_direction(&p[3..6]);
            r[0] = clavicle_angle_deg(&rotation(&p[0..3]), &clavicle, bone) / CLAVICLE_SIGMA_DEG;
        });
    }
    for side in [Side::Left, Side::Right] {
        let three = |p: &[f64]| [3, 6, 9].map(|at| unit_direction(&p[at..at + 3]));
        let arm = side.arm();
        terms.push(Term::Limits);
        problem.add_hinge_block(with_directions(chest(), &arm), 3, move |p, r| {
            let [upper, fore, hand] = three(p);
            r.copy_from_slice(&arm_limit_residuals(
                &rotation(&p[0..3]),
                &upper,
                &fore,
                &hand,
            ));
        });
        let leg = side.leg();
        terms.push(Term::Limits);
        problem.add_hinge_block(with_directions(pelvis(), &leg), 6, move |p, r| {
            let [thigh, shank, foot] = three(p);
            r.copy_from_slice(&leg_limit_residuals(
                side,
                &rotation(&p[0..3]),
                &thigh,
                &shank,
                &foot,
            ));
        });
        let [_, shank, foot] = leg;
        terms.push(Term::Ankle);
        problem.add_block(
            with_directions(Vec::new(), &[shank, foot]),
            1,
            move |p, r| {
                let shank = unit_direction(&p[0..3]);
                let foot = unit_direction(&p[3..6]);
                r[0] = ankle_prior_residual(&shank, &foot);
            },
        );
    }
    terms
}

/// The angle between a clavicle's direction in the chest frame and its rest direction.
fn clavicle_angle_deg(chest: &Rotation3<f64>, clavicle: &Vector3<f64>, bone: Bone) -> f64 {
    angle_deg(&(chest.inverse() * clavicle), &bone.rest_direction())
}

/// The angle between a bone and the network's direction that costs one σ of the direction
/// prior (at full confidence).
pub(super) const DIRECTION_PRIOR_SIGMA_DEG: f64 = 20.0;

/// Where the direction prior's Cauchy loss turns from quadratic to logarithmic, in σ: the
/// network's directions are 18° off on average (σ is 20°), so its ordinary errors stay in the
/// quadratic part and only its mistakes (a limb mirrored in depth, 90° and more) are
/// discounted. (At 1 σ the prior gave a trunk 80° off 2.8 against 0.5 on its own side: not
/// enough to move it. Measured on the lab clip, each camera alone, with the video: key-frames
/// 116.5 mm on average against 131.2, root-relative 110.5 against 114.1; 3 σ gave 121.2 and
/// 111.3.)
pub(super) const DIRECTION_PRIOR_CAUCHY_SCALE: f64 = 2.0;

/// The network's bone directions as one block per bone (reading that bone's direction
/// only): the angle to the network's direction in σ, Cauchy-robust (its cost grows as
/// c² ln(1 + x²/c²), c = [`DIRECTION_PRIOR_CAUCHY_SCALE`]), so that where the clicks, the
/// limits and the other bones disagree with a network's mistake (a limb mirrored in depth, a
/// swapped side), the prior yields instead of pulling the pose apart. Weighted by the square
/// root of the network's confidence.
pub(super) fn add_direction_prior_blocks<'a>(
    problem: &mut LeastSquaresProblem<'a>,
    offset: usize,
    prior: &'a DirectionPrior,
) -> Vec<Term> {
    let mut terms = Vec::new();
    for bone in Bone::ALL {
        let Some((target, confidence)) = prior.bones[bone.index()] else {
            continue;
        };
        if confidence.is_nan() || confidence <= 0.0 || !target.iter().all(|v| v.is_finite()) {
            continue;
        }
        let weight = confidence.sqrt() / DIRECTION_PRIOR_SIGMA_DEG.to_radians();
        type Direction = fn(&[f64], Bone) -> Vector3<f64>;
        let (first, direction): (usize, Direction) = match bone {
            Bone::LeftPelvis | Bone::RightPelvis => (PELVIS_ROTATION.start, |p, bone| {
                rotation_from_vector(&Vector3::new(p[0], p[1], p[2])) * bone.rest_direction()
            }),
            Bone::Trunk => (CHEST_ROTATION.start, |p, _| {
                rotation_from_vector(&Vector3::new(p[0], p[1], p[2])) * Vector3::z()
            }),
            _ => (direction_offset(bone), |p, _| unit_direction(p)),
        };
        terms.push(Term::Network);
        problem.add_block(
            (offset + first..offset + first + 3).collect(),
            1,
            move |p, r| {
                let d = direction(p, bone);
                let angle = d.cross(&target).norm().atan2(d.dot(&target));
                let c = DIRECTION_PRIOR_CAUCHY_SCALE;
                r[0] = c * cauchy(weight * angle / c);
            },
        );
    }
    terms
}

/// A residual whose square is Cauchy's loss ln(1 + x²), with the sign of x.
pub(super) fn cauchy(x: f64) -> f64 {
    x.signum() * x.mul_add(x, 1.0).ln().sqrt()
}

/// The pose prior's weight on a key-frame's cost: its squared residuals count as this many
/// squared pixel-σ of the clicks.
pub(super) const POSE_PRIOR_WEIGHT: f64 = 1.0;

/// The pose prior as one block per part, each reading the rotations and bones that part
/// judges ([`PriorPart::reads_rotations`], [`PriorPart::bones`]). The Jacobian is analytic in
/// the directions (the features are the frame's transpose times each unit direction) and
/// central differences in the rotations, at the component chosen at the point itself (the
/// numeric Jacobian of the whole block was a fifth of the fit's time).
pub(super) fn add_pose_prior_blocks<'a>(
    problem: &mut LeastSquaresProblem<'a>,
    offset: usize,
    prior: &'a PosePrior,
) -> Vec<Term> {
    let mut terms = Vec::new();
    let scale = POSE_PRIOR_WEIGHT.sqrt();
    for part in PriorPart::ALL {
        let Some(mixture) = prior.mixture(part) else {
            continue;
        };
        let (reads_pelvis, reads_chest) = part.reads_rotations();
        let mut indices = Vec::new();
        if reads_pelvis {
            indices.extend(offset + PELVIS_ROTATION.start..offset + PELVIS_ROTATION.end);
        }
        if reads_chest {
            indices.extend(offset + CHEST_ROTATION.start..offset + CHEST_ROTATION.end);
        }
        let rotations = indices.len();
        for bone in part.bones() {
            let d = offset + direction_offset(*bone);
            indices.extend(d..d + 3);
        }
        let columns = indices.len();
        let bones = part.bones().len();
        // The features at local parameters p.
        let features = move |p: &[f64]| {
            let rotation =
                |at: usize| rotation_from_vector(&Vector3::new(p[at], p[at + 1], p[at + 2]));
            let pelvis = if reads_pelvis {
                rotation(0)
            } else {
                Rotation3::identity()
            };
            let chest = if reads_chest {
                rotation(rotations - 3)
            } else {
                Rotation3::identity()
            };
            let mut directions = [Vector3::zeros(); 3];
            for (k, d) in directions.iter_mut().enumerate().take(bones) {
                *d = unit_direction(&p[rotations + 3 * k..rotations + 3 * k + 3]);
            }
            (
                part.features(&pelvis, &chest, &directions[..bones]),
                pelvis,
                chest,
            )
        };
        terms.push(Term::PosePrior);
        problem.add_block_with_jacobian(indices, FEATURES + 1, move |p, r, jacobian| {
            let (f, pelvis, chest) = features(p);
            let k = mixture.best_component(&f);
            mixture.component_residuals(k, &f, r);
            for v in r.iter_mut() {
                *v *= scale;
            }
            if jacobian.is_empty() {
                return;
            }
            jacobian.fill(0.0);
            // The rotations: central differences of the chosen component's residuals.
            let step = 1e-6;
            let mut shifted = p.to_vec();
            let (mut plus, mut minus) = ([0.0; FEATURES + 1], [0.0; FEATURES + 1]);
            for column in 0..rotations {
                shifted[column] = p[column] + step;
                mixture.component_residuals(k, &features(&shifted).0, &mut plus);
                shifted[column] = p[column] - step;
                mixture.component_residuals(k, &features(&shifted).0, &mut minus);
                shifted[column] = p[column];
                for row in 0..FEATURES {
                    jacobian[row * columns + column] =
                        scale * (plus[row] - minus[row]) / (2.0 * step);
                }
            }
            // The directions: feature block b of bone j is frameᵀ·d/|d|, whose derivative
            // is frameᵀ·(I − d̂d̂ᵀ)/|d|.
            for j in 0..bones {
                let at = rotations + 3 * j;
                let d = Vector3::new(p[at], p[at + 1], p[at + 2]);
                let norm = d.norm();
                if norm < 1e-12 {
                    continue;
                }
                let unit = d / norm;
                let frame = match part {
                    PriorPart::LeftLeg | PriorPart::RightLeg => pelvis,
                    _ => chest,
                };
                let projection = (nalgebra::Matrix3::identity() - unit * unit.transpose()) / norm;
                let derivative = frame.inverse().matrix() * projection;
                // The trunk's head is its third feature block; a limb's bone j its j-th.
                let block = if part == PriorPart::Trunk { 2 } else { j };
                for row in 0..FEATURES {
                    for c in 0..3 {
                        let mut v = 0.0;
                        for m in 0..3 {
                            v += mixture.whitening(k, row, 3 * block + m) * derivative[(m, c)];
                        }
                        jacobian[row * columns + at + c] = scale * v;
                    }
                }
            }
        });
    }
    terms
}

#[cfg(test)]
mod tests {
    use super::super::parameters::{POSE_PARAMETERS, pose_to_parameters};
    use super::super::test_poses::synthetic_poses;
    use super::*;
    use crate::body::BoneLengths;

    #[test]
    fn the_pose_prior_jacobian_matches_central_differences() {
        let prior = PosePrior::shipped().expect("the shipped prior");
        let lengths = BoneLengths::for_stature(1.75);
        for (k, pose) in synthetic_poses(&lengths).iter().enumerate() {
            let mut x = vec![0.0; POSE_PARAMETERS];
            pose_to_parameters(pose, &mut x);
            // Off the unit sphere and rotated, as the solver's iterates are.
            for (i, v) in x.iter_mut().enumerate() {
                *v *= 1.0 + 0.01 * ((i + k) % 5) as f64;
            }
            let mut problem = LeastSquaresProblem::new(POSE_PARAMETERS);
            assert_eq!(add_pose_prior_blocks(&mut problem, 0, prior).len(), 5);
            let error = problem.analytic_jacobian_error(&x);
            assert!(error < 1e-4, "pose {k}: {error}");
        }
    }
}
