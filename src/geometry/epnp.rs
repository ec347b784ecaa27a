//! Perspective-n-Point by EPnP (Lepetit, Moreno-Noguer & Fua, "EPnP: An Accurate O(n)
//! Solution to the PnP Problem", IJCV 81, 2009), followed by an optional Gauss–Newton
//! refinement of the reprojection error.
//!
//! The world points are written as weighted sums of 4 control points (3 when the points are
//! coplanar: the planar case of §3.4). Their camera coordinates lie in the null space of the
//! 2n × 12 (or 2n × 9) matrix M; the solution is Σ βᵢ vᵢ over its N smallest eigenvectors, with
//! the βs found by linearization for N = 1, 2, 3 (§3.3) and polished by Gauss–Newton on the
//! control points' distances (§3.5, as OpenCV's `SOLVEPNP_EPNP` does). Every candidate must
//! put all points in front of the camera; the one with the lowest reprojection error wins.
//!
//! Limits: needs 4 or more points that are not collinear; no lens distortion; at
//! 4 points with noise the planar solution can flip between two poses (the classic planar
//! ambiguity), which the refinement does not settle.

use nalgebra::{DMatrix, Matrix3, Point2, Point3, Rotation3, Vector3};
use thiserror::Error;

use super::rotation::nearest_rotation;
use super::symmetric_eigen::symmetric_eigen;

/// Why a pose could not be estimated.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PnpError {
    #[error("PnP needs at least {required} point pairs, got {actual}")]
    InsufficientCorrespondences { required: usize, actual: usize },
    #[error("the point lists differ in length ({world} world points, {image} image points)")]
    MismatchedLengths { world: usize, image: usize },
    #[error("a point or the focal length is not a finite number")]
    NonFinite,
    #[error("the world points are degenerate (repeated or collinear)")]
    Degenerate,
    #[error("no pose puts every point in front of the camera")]
    NoSolutionInFront,
}

/// A pose `camera_from_world` and how well it reprojects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PnpSolution {
    pub rotation: Rotation3<f64>,
    pub translation: Vector3<f64>,
    /// Root-mean-square reprojection error in pixels.
    pub reprojection_rms_px: f64,
}

/// A pinhole with square pixels, as PnP needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PnpIntrinsics {
    pub focal_px: f64,
    pub principal_point: Point2<f64>,
}

/// EPnP without refinement (comparable to OpenCV's `SOLVEPNP_EPNP`).
pub fn solve_epnp(
    points_in_world: &[Point3<f64>],
    points_in_image: &[Point2<f64>],
    intrinsics: &PnpIntrinsics,
) -> Result<PnpSolution, PnpError> {
    check_inputs(points_in_world, points_in_image, intrinsics)?;
    let n = points_in_world.len();
    let f = intrinsics.focal_px;
    let pp = intrinsics.principal_point;
    let normalized: Vec<Point2<f64>> = points_in_image
        .iter()
        .map(|p| Point2::new((p.x - pp.x) / f, (p.y - pp.y) / f))
        .collect();

    // Control points: centroid plus principal directions.
    let centroid = points_in_world
        .iter()
        .fold(Vector3::zeros(), |acc, p| acc + p.coords)
        / n as f64;
    let mut covariance = Matrix3::zeros();
    for p in points_in_world {
        let d = p.coords - centroid;
        covariance += d * d.transpose();
    }
    let covariance_rows: [[f64; 3]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|j| covariance[(i, j)]));
    let eigen = symmetric_eigen(&covariance_rows).ok_or(PnpError::NonFinite)?;
    // Ascending values: the principal directions are the last ones.
    let (largest, middle, smallest) = (eigen.values[2], eigen.values[1], eigen.values[0]);
    if !(largest.is_finite() && largest > 0.0) || middle <= 1e-12 * largest {
        return Err(PnpError::Degenerate);
    }
    let planar = smallest <= 1e-10 * largest;
    let control_count = if planar { 3 } else { 4 };
    let mut directions = Vec::with_capacity(3);
    for k in (0..3).rev().take(control_count - 1) {
        let scale = (eigen.values[k].max(0.0) / n as f64).sqrt();
        directions.push(Vector3::from(eigen.vector(k)) * scale);
    }
    let mut controls_in_world = vec![centroid];
    controls_in_world.extend(directions.iter().map(|d| centroid + d));

    // Barycentric coordinates (the directions are orthogonal).
    let alphas: Vec<[f64; 4]> = points_in_world
        .iter()
        .map(|p| {
            let d = p.coords - centroid;
            let mut a = [0.0; 4];
            let mut rest = 1.0;
            for (k, direction) in directions.iter().enumerate() {
                a[k + 1] = d.dot(direction) / direction.norm_squared();
                rest -= a[k + 1];
            }
            a[0] = rest;
            a
        })
        .collect();

    // MᵀM accumulated point by point, always 12 × 12: in the planar case the fourth control
    // point's block gets a large diagonal so that its eigenvectors never count as null.
    let dim = 3 * control_count;
    let mut mtm = [[0.0_f64; 12]; 12];
    let mut row_u = [0.0; 12];
    let mut row_v = [0.0; 12];
    for (alpha, q) in alphas.iter().zip(&normalized) {
        for j in 0..control_count {
            row_u[3 * j] = alpha[j];
            row_u[3 * j + 2] = -alpha[j] * q.x;
            row_v[3 * j + 1] = alpha[j];
            row_v[3 * j + 2] = -alpha[j] * q.y;
        }
        for a in 0..dim {
            for b in a..dim {
                mtm[b][a] += row_u[a] * row_u[b] + row_v[a] * row_v[b];
            }
        }
    }
    let trace: f64 = (0..dim).map(|a| mtm[a][a]).sum();
    for (a, row) in mtm.iter_mut().enumerate().skip(dim) {
        row[a] = 1e3 * (trace + 1.0);
    }
    // Only the lower triangle is filled; the decomposition reads just that.
    let eigen = symmetric_eigen(&mtm).ok_or(PnpError::NonFinite)?;
    let beta_count = if planar { 3 } else { 4 };
    let null_vectors: Vec<Vec<f64>> = (0..beta_count).map(|k| eigen.vector(k).to_vec()).collect();

    // Differences of the null vectors over each pair of control points, and the pairs'
    // squared distances in the world.
    let mut pairs = Vec::new();
    for a in 0..control_count {
        for b in a + 1..control_count {
            pairs.push((a, b));
        }
    }
    let differences: Vec<Vec<Vector3<f64>>> = pairs
        .iter()
        .map(|&(a, b)| {
            null_vectors
                .iter()
                .map(|v| {
                    Vector3::new(
                        v[3 * a] - v[3 * b],
                        v[3 * a + 1] - v[3 * b + 1],
                        v[3 * a + 2] - v[3 * b + 2],
                    )
                })
                .collect()
        })
        .collect();
    let rho: Vec<f64> = pairs
        .iter()
        .map(|&(a, b)| (controls_in_world[a] - controls_in_world[b]).norm_squared())
        .collect();

    // Candidates compete on the mean reprojection distance, as in OpenCV.
    let mut best: Option<(PnpSolution, f64)> = None;
    for approximation in [1usize, 2, 3] {
        if approximation == 3 && planar {
            continue;
        }
        let Some(mut betas) = approximate_betas(approximation, &differences, &rho, beta_count)
        else {
            continue;
        };
        refine_betas(&mut betas, &differences, &rho);
        let candidate = pose_from_betas(
            &betas,
            &null_vectors,
            &alphas,
            control_count,
            points_in_world,
            points_in_image,
            intrinsics,
        );
        // With 4 or 5 points the linearizations often land far off (OpenCV's EPnP fails on
        // about half of the 4-point cases); refining each candidate before they compete
        // recovers most of them.
        let candidate = candidate.map(|c| {
            if n < 6 {
                refine_pose(&c, points_in_world, points_in_image, None, intrinsics)
            } else {
                c
            }
        });
        if let Some(candidate) = candidate {
            let score = mean_reprojection_distance(
                &candidate,
                points_in_world,
                points_in_image,
                intrinsics,
            );
            if best.is_none_or(|(_, best_score)| score < best_score) {
                best = Some((candidate, score));
            }
        }
    }
    best.map(|(solution, _)| solution)
        .ok_or(PnpError::NoSolutionInFront)
}

/// EPnP followed by Gauss–Newton refinement of the reprojection error.
pub fn solve_pnp(
    points_in_world: &[Point3<f64>],
    points_in_image: &[Point2<f64>],
    intrinsics: &PnpIntrinsics,
) -> Result<PnpSolution, PnpError> {
    let initial = solve_epnp(points_in_world, points_in_image, intrinsics)?;
    Ok(refine_pose(
        &initial,
        points_in_world,
        points_in_image,
        None,
        intrinsics,
    ))
}

fn check_inputs(
    points_in_world: &[Point3<f64>],
    points_in_image: &[Point2<f64>],
    intrinsics: &PnpIntrinsics,
) -> Result<(), PnpError> {
    if points_in_world.len() != points_in_image.len() {
        return Err(PnpError::MismatchedLengths {
            world: points_in_world.len(),
            image: points_in_image.len(),
        });
    }
    if points_in_world.len() < 4 {
        return Err(PnpError::InsufficientCorrespondences {
            required: 4,
            actual: points_in_world.len(),
        });
    }
    let finite = points_in_world
        .iter()
        .all(|p| p.iter().all(|v| v.is_finite()))
        && points_in_image
            .iter()
            .all(|p| p.iter().all(|v| v.is_finite()))
        && intrinsics.focal_px.is_finite()
        && intrinsics.focal_px > 0.0
        && intrinsics.principal_point.iter().all(|v| v.is_finite());
    if finite {
        Ok(())
    } else {
        Err(PnpError::NonFinite)
    }
}

/// Linearized βs for N = `approximation` null vectors (OpenCV's `find_betas_approx_1..3`).
fn approximate_betas(
    approximation: usize,
    differences: &[Vec<Vector3<f64>>],
    rho: &[f64],
    beta_count: usize,
) -> Option<Vec<f64>> {
    // Products βiβj that each approximation solves for, as (i, j).
    let unknowns: Vec<(usize, usize)> = match approximation {
        1 => (0..beta_count).map(|j| (0, j)).collect(),
        2 => vec![(0, 0), (0, 1), (1, 1)],
        _ => vec![(0, 0), (0, 1), (1, 1), (0, 2), (1, 2)],
    };
    // Least squares L·b = ρ by the normal equations (at most 5 unknowns, padded with
    // identity rows), with an SVD of L as the fallback when they are singular.
    let u = unknowns.len();
    let mut ltl = nalgebra::Matrix5::<f64>::identity();
    for a in 0..u {
        ltl[(a, a)] = 0.0;
    }
    let mut ltr = nalgebra::Vector5::<f64>::zeros();
    let mut l = DMatrix::<f64>::zeros(differences.len(), u);
    for (r, (dv, &target)) in differences.iter().zip(rho).enumerate() {
        let mut row = nalgebra::Vector5::<f64>::zeros();
        for (c, &(i, j)) in unknowns.iter().enumerate() {
            let factor = if i == j { 1.0 } else { 2.0 };
            row[c] = factor * dv[i].dot(&dv[j]);
            l[(r, c)] = row[c];
        }
        ltl += row * row.transpose();
        ltr += row * target;
    }
    let solution: Vec<f64> = match ltl.cholesky() {
        Some(cholesky) => cholesky.solve(&ltr).iter().take(u).copied().collect(),
        None => {
            let rhs = nalgebra::DVector::from_column_slice(rho);
            l.svd(true, true)
                .solve(&rhs, 1e-12)
                .ok()?
                .iter()
                .copied()
                .collect()
        }
    };
    let b = solution.as_slice();
    let mut betas = vec![0.0; beta_count];
    match approximation {
        1 => {
            if b[0] < 0.0 {
                betas[0] = (-b[0]).sqrt();
                for j in 1..beta_count {
                    betas[j] = -b[j] / betas[0];
                }
            } else {
                betas[0] = b[0].sqrt();
                for j in 1..beta_count {
                    betas[j] = b[j] / betas[0].max(1e-300);
                }
            }
        }
        _ => {
            if b[0] < 0.0 {
                betas[0] = (-b[0]).sqrt();
                betas[1] = if b[2] < 0.0 { (-b[2]).sqrt() } else { 0.0 };
            } else {
                betas[0] = b[0].sqrt();
                betas[1] = if b[2] > 0.0 { b[2].sqrt() } else { 0.0 };
            }
            if b[1] < 0.0 {
                betas[0] = -betas[0];
            }
            if approximation == 3 {
                betas[2] = b[3] / betas[0];
            }
        }
    }
    betas.iter().all(|v| v.is_finite()).then_some(betas)
}

/// Gauss–Newton on ‖Σ βᵢ dvᵢ‖² = ρ over every pair of control points (5 steps, as in the
/// paper and OpenCV), on the normal equations of the K βs.
fn refine_betas(betas: &mut [f64], differences: &[Vec<Vector3<f64>>], rho: &[f64]) {
    let k = betas.len().min(4);
    for _ in 0..5 {
        // Unused βs (3 in the planar case) get an identity row so that their step is 0.
        let mut jtj = nalgebra::Matrix4::<f64>::identity();
        for a in 0..k {
            jtj[(a, a)] = 0.0;
        }
        let mut jtr = nalgebra::Vector4::<f64>::zeros();
        for (dv, &target) in differences.iter().zip(rho) {
            let combined: Vector3<f64> = dv.iter().zip(betas.iter()).map(|(d, b)| d * *b).sum();
            let residual = target - combined.norm_squared();
            let mut gradient = nalgebra::Vector4::<f64>::zeros();
            for a in 0..k {
                gradient[a] = 2.0 * combined.dot(&dv[a]);
            }
            jtj += gradient * gradient.transpose();
            jtr += gradient * residual;
        }
        let Some(step) = jtj.lu().solve(&jtr) else {
            return;
        };
        if !step.iter().all(|v| v.is_finite()) {
            return;
        }
        for (b, s) in betas.iter_mut().zip(step.iter()) {
            *b += s;
        }
    }
}

/// The pose that the βs imply, if every point comes out in front of the camera.
fn pose_from_betas(
    betas: &[f64],
    null_vectors: &[Vec<f64>],
    alphas: &[[f64; 4]],
    control_count: usize,
    points_in_world: &[Point3<f64>],
    points_in_image: &[Point2<f64>],
    intrinsics: &PnpIntrinsics,
) -> Option<PnpSolution> {
    let controls_in_camera: Vec<Vector3<f64>> = (0..control_count)
        .map(|j| {
            betas
                .iter()
                .zip(null_vectors)
                .fold(Vector3::zeros(), |acc, (b, v)| {
                    acc + Vector3::new(v[3 * j], v[3 * j + 1], v[3 * j + 2]) * *b
                })
        })
        .collect();
    let mut points_in_camera: Vec<Vector3<f64>> = alphas
        .iter()
        .map(|a| {
            (0..control_count)
                .map(|j| controls_in_camera[j] * a[j])
                .sum()
        })
        .collect();
    let mean_depth = points_in_camera.iter().map(|p| p.z).sum::<f64>();
    if mean_depth < 0.0 {
        for p in &mut points_in_camera {
            *p = -*p;
        }
    }
    if points_in_camera.iter().any(|p| p.z.is_nan() || p.z <= 0.0) {
        return None;
    }
    let (rotation, rigid_translation) = absolute_orientation(points_in_world, &points_in_camera)?;
    let translation =
        translation_given_rotation(&rotation, points_in_world, points_in_image, intrinsics)
            .unwrap_or(rigid_translation);
    let reprojection_rms_px = reprojection_rms(
        &rotation,
        &translation,
        points_in_world,
        points_in_image,
        intrinsics,
    );
    // The rigid fit can still put a point behind the camera.
    let in_front = points_in_world
        .iter()
        .all(|p| (rotation * p.coords + translation).z > 0.0);
    (in_front && reprojection_rms_px.is_finite()).then_some(PnpSolution {
        rotation,
        translation,
        reprojection_rms_px,
    })
}

/// The translation that best fits the projections for a known rotation: the projection
/// equations are linear in t, f·(r₁·X + tx) = (u − cx)·(r₃·X + tz) and likewise for v, solved in
/// least squares with each point weighted by its inverse depth (so that the residuals are
/// close to pixels).
fn translation_given_rotation(
    rotation: &Rotation3<f64>,
    points_in_world: &[Point3<f64>],
    points_in_image: &[Point2<f64>],
    intrinsics: &PnpIntrinsics,
) -> Option<Vector3<f64>> {
    let f = intrinsics.focal_px;
    let pp = intrinsics.principal_point;
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for (w, q) in points_in_world.iter().zip(points_in_image) {
        let rx = rotation * w.coords;
        let (du, dv) = (q.x - pp.x, q.y - pp.y);
        // Rows: [f, 0, −du]·t = du·(r₃·X) − f·(r₁·X), and the same for v.
        let rows = [
            (Vector3::new(f, 0.0, -du), du * rx.z - f * rx.x),
            (Vector3::new(0.0, f, -dv), dv * rx.z - f * rx.y),
        ];
        for (a, b) in rows {
            ata += a * a.transpose();
            atb += a * b;
        }
    }
    let t = ata.try_inverse()? * atb;
    t.iter().all(|v| v.is_finite()).then_some(t)
}

/// The rigid motion taking `world` onto `camera` in least squares (Horn / Kabsch).
fn absolute_orientation(
    world: &[Point3<f64>],
    camera: &[Vector3<f64>],
) -> Option<(Rotation3<f64>, Vector3<f64>)> {
    let n = world.len() as f64;
    let world_centroid = world.iter().fold(Vector3::zeros(), |acc, p| acc + p.coords) / n;
    let camera_centroid = camera.iter().fold(Vector3::zeros(), |acc, p| acc + p) / n;
    let mut cross = Matrix3::zeros();
    for (w, c) in world.iter().zip(camera) {
        cross += (c - camera_centroid) * (w.coords - world_centroid).transpose();
    }
    let rotation = nearest_rotation(&cross)?;
    let translation = camera_centroid - rotation * world_centroid;
    Some((rotation, translation))
}

fn mean_reprojection_distance(
    solution: &PnpSolution,
    points_in_world: &[Point3<f64>],
    points_in_image: &[Point2<f64>],
    intrinsics: &PnpIntrinsics,
) -> f64 {
    let mut sum = 0.0;
    for (w, q) in points_in_world.iter().zip(points_in_image) {
        let p = solution.rotation * w.coords + solution.translation;
        let u = intrinsics.focal_px * p.x / p.z + intrinsics.principal_point.x;
        let v = intrinsics.focal_px * p.y / p.z + intrinsics.principal_point.y;
        sum += ((u - q.x).powi(2) + (v - q.y).powi(2)).sqrt();
    }
    sum / points_in_world.len() as f64
}

fn reprojection_rms(
    rotation: &Rotation3<f64>,
    translation: &Vector3<f64>,
    points_in_world: &[Point3<f64>],
    points_in_image: &[Point2<f64>],
    intrinsics: &PnpIntrinsics,
) -> f64 {
    let mut sum = 0.0;
    for (w, q) in points_in_world.iter().zip(points_in_image) {
        let p = rotation * w.coords + translation;
        let u = intrinsics.focal_px * p.x / p.z + intrinsics.principal_point.x;
        let v = intrinsics.focal_px * p.y / p.z + intrinsics.principal_point.y;
        sum += (u - q.x).powi(2) + (v - q.y).powi(2);
    }
    (sum / points_in_world.len() as f64).sqrt()
}

/// Gauss–Newton (with Levenberg damping) on the weighted reprojection error, the rotation
/// updated on the left by exp(δω). `weights` default to 1 per point.
pub fn refine_pose(
    initial: &PnpSolution,
    points_in_world: &[Point3<f64>],
    points_in_image: &[Point2<f64>],
    weights: Option<&[f64]>,
    intrinsics: &PnpIntrinsics,
) -> PnpSolution {
    let f = intrinsics.focal_px;
    let pp = intrinsics.principal_point;
    let weight = |i: usize| weights.and_then(|w| w.get(i)).copied().unwrap_or(1.0);
    let cost_of = |rotation: &Rotation3<f64>, translation: &Vector3<f64>| {
        let mut cost = 0.0;
        for (i, (w, q)) in points_in_world.iter().zip(points_in_image).enumerate() {
            let p = rotation * w.coords + translation;
            if p.z <= 1e-9 {
                return f64::INFINITY;
            }
            let du = f * p.x / p.z + pp.x - q.x;
            let dv = f * p.y / p.z + pp.y - q.y;
            cost += weight(i) * (du * du + dv * dv);
        }
        cost
    };
    let mut rotation = initial.rotation;
    let mut translation = initial.translation;
    let mut cost = cost_of(&rotation, &translation);
    let mut lambda = 1e-4;
    for _ in 0..20 {
        let mut jtj = nalgebra::Matrix6::<f64>::zeros();
        let mut jtr = nalgebra::Vector6::<f64>::zeros();
        for (i, (w, q)) in points_in_world.iter().zip(points_in_image).enumerate() {
            let rotated = rotation * w.coords;
            let p = rotated + translation;
            let (x, y, z) = (p.x, p.y, p.z);
            let ru = f * x / z + pp.x - q.x;
            let rv = f * y / z + pp.y - q.y;
            // d(u, v)/dp, then dp/d(δω) = −[R·X]×, dp/dt = I.
            let du = Vector3::new(f / z, 0.0, -f * x / (z * z));
            let dv = Vector3::new(0.0, f / z, -f * y / (z * z));
            let ju_rot = rotated.cross(&du);
            let jv_rot = rotated.cross(&dv);
            let ju = nalgebra::Vector6::new(ju_rot.x, ju_rot.y, ju_rot.z, du.x, du.y, du.z);
            let jv = nalgebra::Vector6::new(jv_rot.x, jv_rot.y, jv_rot.z, dv.x, dv.y, dv.z);
            let wi = weight(i);
            jtj += wi * (ju * ju.transpose() + jv * jv.transpose());
            jtr += wi * (ju * ru + jv * rv);
        }
        let mut accepted = false;
        for _ in 0..10 {
            let mut damped = jtj;
            for d in 0..6 {
                damped[(d, d)] += lambda * jtj[(d, d)].max(1e-12);
            }
            let Some(step) = damped.cholesky().map(|c| c.solve(&(-jtr))) else {
                lambda *= 10.0;
                continue;
            };
            let delta_rotation = Rotation3::new(Vector3::new(step[0], step[1], step[2]));
            let new_rotation = delta_rotation * rotation;
            let new_translation = translation + Vector3::new(step[3], step[4], step[5]);
            let new_cost = cost_of(&new_rotation, &new_translation);
            if new_cost < cost {
                let converged = (cost - new_cost) < 1e-12 * cost.max(1e-300) || step.norm() < 1e-12;
                rotation = new_rotation;
                translation = new_translation;
                cost = new_cost;
                lambda = (lambda * 0.1).max(1e-12);
                accepted = !converged;
                break;
            }
            lambda *= 10.0;
        }
        if !accepted {
            break;
        }
    }
    let reprojection_rms_px = reprojection_rms(
        &rotation,
        &translation,
        points_in_world,
        points_in_image,
        intrinsics,
    );
    PnpSolution {
        rotation,
        translation,
        reprojection_rms_px,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rotation::angle_between_deg;

    fn scene(
        planar: bool,
    ) -> (
        Vec<Point3<f64>>,
        Rotation3<f64>,
        Vector3<f64>,
        PnpIntrinsics,
    ) {
        let points: Vec<Point3<f64>> = [
            [0.1, 0.2, 0.3],
            [-0.4, 0.1, 1.2],
            [0.3, -0.2, 1.7],
            [0.0, 0.25, 0.9],
            [-0.2, -0.3, 0.1],
            [0.45, 0.05, 1.4],
            [-0.1, 0.15, 0.6],
        ]
        .iter()
        .map(|p| Point3::new(p[0], p[1], if planar { 0.0 } else { p[2] }))
        .collect();
        let rotation = Rotation3::from_euler_angles(1.9, 0.2, -0.7);
        let translation = Vector3::new(0.3, -0.2, 8.0);
        let intrinsics = PnpIntrinsics {
            focal_px: 1800.0,
            principal_point: Point2::new(960.0, 540.0),
        };
        (points, rotation, translation, intrinsics)
    }

    fn project(
        points: &[Point3<f64>],
        r: &Rotation3<f64>,
        t: &Vector3<f64>,
        k: &PnpIntrinsics,
    ) -> Vec<Point2<f64>> {
        points
            .iter()
            .map(|w| {
                let p = r * w.coords + t;
                Point2::new(
                    k.focal_px * p.x / p.z + k.principal_point.x,
                    k.focal_px * p.y / p.z + k.principal_point.y,
                )
            })
            .collect()
    }

    #[test]
    fn exact_points_give_the_exact_pose_general_and_planar() {
        for planar in [false, true] {
            let (points, r, t, k) = scene(planar);
            let image = project(&points, &r, &t, &k);
            for count in [5, 6, 7] {
                let solution = solve_epnp(&points[..count], &image[..count], &k).unwrap();
                let err = angle_between_deg(&solution.rotation, &r);
                assert!(err < 1e-6, "planar {planar} n {count}: {err} {solution:?}");
                assert!((solution.translation - t).norm() < 1e-6);
                assert!(solution.reprojection_rms_px < 1e-6);
            }
        }
    }

    #[test]
    fn refinement_lowers_the_error_of_noisy_points() {
        let (points, r, t, k) = scene(false);
        let mut image = project(&points, &r, &t, &k);
        let noise = [0.8, -1.1, 0.4, 1.5, -0.7, -0.2, 0.9];
        for (i, p) in image.iter_mut().enumerate() {
            p.x += noise[i];
            p.y -= noise[(i + 3) % 7];
        }
        let raw = solve_epnp(&points, &image, &k).unwrap();
        let refined = refine_pose(&raw, &points, &image, None, &k);
        assert!(refined.reprojection_rms_px <= raw.reprojection_rms_px + 1e-12);
        assert!(angle_between_deg(&refined.rotation, &r) < 1.0);
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        let (_, r, t, k) = scene(false);
        let line: Vec<Point3<f64>> = (0..5)
            .map(|i| Point3::new(i as f64 * 0.1, 0.0, 0.0))
            .collect();
        let image = project(&line, &r, &t, &k);
        assert_eq!(solve_epnp(&line, &image, &k), Err(PnpError::Degenerate));
        assert!(matches!(
            solve_epnp(&line[..3], &image[..3], &k),
            Err(PnpError::InsufficientCorrespondences {
                required: 4,
                actual: 3
            })
        ));
        let mut bad = image.clone();
        bad[1].y = f64::NAN;
        assert_eq!(solve_epnp(&line, &bad, &k), Err(PnpError::NonFinite));
    }
}
