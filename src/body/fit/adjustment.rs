//! Refining the poses: one key-frame alone with the lengths fixed (placement, mirror trials,
//! the re-fit after an edit), or the bundle adjustment of every key-frame's pose and the
//! actor's lengths together (Levenberg–Marquardt, the Schur complement on the globals:
//! [`crate::geometry::least_squares`]); and the cost, whole or split by term, for the
//! diagnostics.

use super::one_view::add_one_view_blocks;
use super::parameters::{
    GLOBAL_PARAMETERS, LN_STATURE, POSE_PARAMETERS, global_parameters, lengths_from_parameters,
    pose_from_parameters, pose_to_parameters,
};
use super::priors::{
    LENGTH_PRIOR_RESIDUALS, Term, add_direction_prior_blocks, add_pose_only_blocks,
    add_pose_prior_blocks, length_prior_residuals,
};
use super::residuals::{BlockRole, Globals, observation_block, observation_residual_count};
use super::{FitSettings, KeyframeObservations};
use crate::body::pose_prior::PosePrior;
use crate::body::{BoneLengths, Joint, Pose};
use crate::geometry::least_squares::{GroupLayout, LeastSquaresProblem, SolverOptions};

/// Adds one key-frame's residual blocks; its pose parameters start at `offset`, the globals
/// at 0 (or are fixed to `fixed_global` when that is given).
/// Returns the term of each block added.
fn add_keyframe_blocks<'a>(
    problem: &mut LeastSquaresProblem<'a>,
    observations: &'a KeyframeObservations,
    offset: usize,
    fixed_global: Option<&'a [f64]>,
    pose_prior: Option<&'a PosePrior>,
) -> Vec<Term> {
    let pose_indices: Vec<usize> = (offset..offset + POSE_PARAMETERS).collect();
    let (indices, globals) = match fixed_global {
        None => {
            let mut indices: Vec<usize> = (0..GLOBAL_PARAMETERS).collect();
            indices.extend(&pose_indices);
            (indices, Globals::Free)
        }
        Some(global) => (
            pose_indices,
            Globals::Fixed(lengths_from_parameters(global), global[LN_STATURE].exp()),
        ),
    };
    // The first view's block holds the floor and the contact too; each other view's only its
    // reprojections and hints.
    let mut terms = Vec::new();
    let robust = !observations.others.is_empty();
    for (index, view) in observations.views().enumerate() {
        let role = BlockRole {
            floor: index == 0,
            robust,
            placed: if index == 0 {
                observations.placed
            } else {
                [None; Joint::COUNT]
            },
        };
        problem.add_block_with_jacobian(
            indices.clone(),
            observation_residual_count(),
            move |p, r, jacobian| observation_block(p, globals, &view, role, r, jacobian),
        );
        terms.push(Term::Observation);
    }
    terms.extend(add_pose_only_blocks(problem, offset));
    terms.extend(add_one_view_blocks(problem, offset, observations));
    if let Some(prior) = &observations.prior {
        terms.extend(add_direction_prior_blocks(problem, offset, prior));
    }
    // Where one view leaves the depth open and no network gave the directions.
    if let Some(pose_prior) = pose_prior
        && observations.others.is_empty()
        && observations.prior.is_none()
    {
        terms.extend(add_pose_prior_blocks(problem, offset, pose_prior));
    }
    terms
}

/// The adjustments stop once an iteration lowers the cost by less than this share of it: the
/// costs are sums of squares in σ of order 10²–10⁴, so what is left is far below the margins
/// the mirror pass compares (measured over the 11 takes: the same errors to 0.03°, and the
/// fit of 30 key-frames a fifth faster than running every iteration).
const COST_TOLERANCE: f64 = 1e-4;

/// Refines one key-frame's pose with the lengths fixed; returns the pose and its cost.
pub(super) fn refine_keyframe(
    observations: &KeyframeObservations,
    global: &[f64],
    pose: &Pose,
    iterations: usize,
    pose_prior: Option<&PosePrior>,
) -> (Pose, f64) {
    let mut x = vec![0.0; POSE_PARAMETERS];
    pose_to_parameters(pose, &mut x);
    let mut problem = LeastSquaresProblem::new(POSE_PARAMETERS);
    add_keyframe_blocks(&mut problem, observations, 0, Some(global), pose_prior);
    let report = problem.solve(
        &mut x,
        &SolverOptions {
            max_iterations: iterations,
            cost_tolerance: COST_TOLERANCE,
            ..SolverOptions::default()
        },
    );
    (pose_from_parameters(&x), report.final_cost)
}

/// Bundle adjustment of every key-frame's pose and the globals.
fn bundle_adjust(
    observations: &[KeyframeObservations],
    global: &mut [f64],
    poses: &mut [Pose],
    settings: &FitSettings,
) {
    let n = observations.len();
    let mut x = global.to_vec();
    x.resize(GLOBAL_PARAMETERS + n * POSE_PARAMETERS, 0.0);
    for (k, pose) in poses.iter().enumerate() {
        let offset = GLOBAL_PARAMETERS + k * POSE_PARAMETERS;
        pose_to_parameters(pose, &mut x[offset..offset + POSE_PARAMETERS]);
    }
    let mut problem = LeastSquaresProblem::new(x.len());
    let settings_copy = *settings;
    problem.add_block(
        (0..GLOBAL_PARAMETERS).collect(),
        LENGTH_PRIOR_RESIDUALS,
        move |p, r| length_prior_residuals(p, &settings_copy, r),
    );
    let mut groups = Vec::with_capacity(n);
    for (k, observation) in observations.iter().enumerate() {
        let offset = GLOBAL_PARAMETERS + k * POSE_PARAMETERS;
        add_keyframe_blocks(&mut problem, observation, offset, None, settings.pose_prior);
        groups.push(offset..offset + POSE_PARAMETERS);
    }
    let layout = GroupLayout {
        global: GLOBAL_PARAMETERS,
        groups,
    };
    problem.solve_grouped(
        &mut x,
        &layout,
        &SolverOptions {
            max_iterations: settings.max_iterations,
            cost_tolerance: COST_TOLERANCE,
            ..SolverOptions::default()
        },
    );
    global.copy_from_slice(&x[..GLOBAL_PARAMETERS]);
    for (k, pose) in poses.iter_mut().enumerate() {
        let offset = GLOBAL_PARAMETERS + k * POSE_PARAMETERS;
        *pose = pose_from_parameters(&x[offset..offset + POSE_PARAMETERS]);
    }
}

/// The bundle adjustment's total cost at the given lengths, stature and poses (one per
/// key-frame, in time order).
pub fn total_cost(
    observations: &[KeyframeObservations],
    settings: &FitSettings,
    lengths: &BoneLengths,
    stature: f64,
    poses: &[Pose],
) -> f64 {
    let mut ordered: Vec<&KeyframeObservations> = observations.iter().collect();
    ordered.sort_by_key(|o| o.frame);
    let global = global_parameters(lengths, stature);
    let mut priors = [0.0; LENGTH_PRIOR_RESIDUALS];
    length_prior_residuals(&global, settings, &mut priors);
    let mut total: f64 = priors.iter().map(|r| r * r).sum();
    for (observation, pose) in ordered.into_iter().zip(poses) {
        let mut problem = LeastSquaresProblem::new(POSE_PARAMETERS);
        add_keyframe_blocks(
            &mut problem,
            observation,
            0,
            Some(&global),
            settings.pose_prior,
        );
        let mut x = vec![0.0; POSE_PARAMETERS];
        pose_to_parameters(pose, &mut x);
        total += problem.cost(&x);
    }
    total
}

/// The bundle adjustment's cost split by kind: reprojection, depth hints, below the floor,
/// ankle contact, joint limits, spine, clavicles, the direction gauge, the length priors,
/// the ankles' prior, the network's directions, the one-view priors, the pose prior.
pub fn cost_breakdown(
    observations: &[KeyframeObservations],
    settings: &FitSettings,
    lengths: &BoneLengths,
    stature: f64,
    poses: &[Pose],
) -> [f64; 13] {
    let mut ordered: Vec<&KeyframeObservations> = observations.iter().collect();
    ordered.sort_by_key(|o| o.frame);
    let global = global_parameters(lengths, stature);
    let mut out = [0.0; 13];
    let mut priors = [0.0; LENGTH_PRIOR_RESIDUALS];
    length_prior_residuals(&global, settings, &mut priors);
    out[8] = priors.iter().map(|r| r * r).sum();
    for (observation, pose) in ordered.into_iter().zip(poses) {
        let mut problem = LeastSquaresProblem::new(POSE_PARAMETERS);
        let terms = add_keyframe_blocks(
            &mut problem,
            observation,
            0,
            Some(&global),
            settings.pose_prior,
        );
        let mut x = vec![0.0; POSE_PARAMETERS];
        pose_to_parameters(pose, &mut x);
        let sq = |s: &[f64]| s.iter().map(|v| v * v).sum::<f64>();
        for (term, r) in terms.into_iter().zip(problem.block_residuals(&x)) {
            match term {
                Term::Observation => {
                    out[0] += sq(&r[..2 * Joint::COUNT]);
                    out[1] += sq(&r[2 * Joint::COUNT..3 * Joint::COUNT]);
                    out[2] += sq(&r[3 * Joint::COUNT..4 * Joint::COUNT]);
                    out[3] += sq(&r[4 * Joint::COUNT..=4 * Joint::COUNT]);
                }
                Term::Limits => out[4] += sq(&r),
                Term::Spine => out[5] += sq(&r),
                Term::Clavicle => out[6] += sq(&r),
                Term::Gauge => out[7] += sq(&r),
                Term::Ankle => out[9] += sq(&r),
                Term::Network => out[10] += sq(&r),
                Term::OneView => out[11] += sq(&r),
                Term::PosePrior => out[12] += sq(&r),
            }
        }
    }
    out
}

/// Bundle adjustment, or with the lengths fixed each key-frame's refinement alone.
pub(super) fn adjust(
    observations: &[KeyframeObservations],
    global: &mut [f64],
    poses: &mut [Pose],
    settings: &FitSettings,
    fixed_lengths: bool,
) {
    if fixed_lengths {
        for (observation, pose) in observations.iter().zip(poses.iter_mut()) {
            *pose = refine_keyframe(
                observation,
                global,
                pose,
                settings.max_iterations,
                settings.pose_prior,
            )
            .0;
        }
    } else {
        bundle_adjust(observations, global, poses, settings);
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_poses::{observe, synthetic_poses};
    use super::*;

    #[test]
    fn the_cost_split_by_term_sums_to_the_total() {
        use rand::rngs::SmallRng;
        use rand::{Rng, SeedableRng};
        let mut rng = SmallRng::seed_from_u64(7);
        let lengths = BoneLengths::for_stature(1.75);
        let truth = synthetic_poses(&lengths);
        let observations: Vec<_> = truth
            .iter()
            .enumerate()
            .map(|(k, p)| observe(p, &lengths, 10 * k as u64, true))
            .collect();
        // Away from the truth, so that every term costs something somewhere.
        let poses: Vec<Pose> = truth
            .iter()
            .map(|pose| {
                let mut x = vec![0.0; POSE_PARAMETERS];
                pose_to_parameters(pose, &mut x);
                for v in &mut x {
                    *v += rng.random_range(-0.3..0.3);
                }
                pose_from_parameters(&x)
            })
            .collect();
        let settings = FitSettings::default();
        let total = total_cost(&observations, &settings, &lengths, 1.75, &poses);
        let split = cost_breakdown(&observations, &settings, &lengths, 1.75, &poses);
        let sum: f64 = split.iter().sum();
        assert!((sum - total).abs() <= 1e-9 * total, "{sum} against {total}");
        // The reprojections, the limits, the gauges and the length priors at least.
        for term in [0, 4, 7, 8] {
            assert!(split[term] > 0.0, "{split:?}");
        }
    }
}
