//! The residuals of one key-frame that depend on its pose and the actor's lengths, with
//! their analytic Jacobian: the reprojection of every clicked joint (in σ units, square
//! pixels), the depth hints (a joint at least 2 cm nearer or farther than its parent), no
//! joint below the floor, and the lower ankle at its standing height (Huber-robust, so that
//! a jump may leave the floor).

use nalgebra::{Point3, Vector3};

use super::parameters::{
    CHEST_ROTATION, GLOBAL_PARAMETERS, LN_STATURE, PELVIS_ROTATION, POSE_PARAMETERS,
    direction_offset, lengths_from_parameters, pose_from_parameters,
};
use super::{DepthOrder, PLACED_SIGMA_M, ViewObservations};
use crate::body::robust::{HUBER_K, huber, huber_slope, smooth_hinge, smooth_hinge_slope};
use crate::body::skeleton::ANKLE_HEIGHT_FRACTION;
use crate::body::{Bone, BoneLengths, Joint, Pose};
use crate::geometry::rotation::rotation_from_vector;

/// Residuals of one key-frame that depend on the pose and the lengths: reprojection (in
/// σ units), depth hints, the floor and the foot contact.
pub(super) const fn observation_residual_count() -> usize {
    2 * Joint::COUNT + Joint::COUNT + Joint::COUNT + 1 + PLACED_ROWS
}

/// The rows of the joints placed in 3D: three per joint, after the contact's.
const PLACED_ROWS: usize = 3 * Joint::COUNT;
const PLACED_ROW: usize = 4 * Joint::COUNT + 1;

/// What one view's block of a key-frame holds besides its reprojections.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct BlockRole {
    /// The floor and the contact (once per key-frame: its first view's block); else those
    /// rows are zero.
    pub floor: bool,
    /// Each joint's reprojection under Huber's loss on its distance in σ (isotropic): where
    /// several views see the key-frame, a view whose click disagrees with the others (an
    /// occluded joint guessed) is outvoted rather than bending the pose. One view has no
    /// second sighting to tell an outlier by, and keeps the plain squares.
    pub robust: bool,
    /// The joints the user placed in 3D, each held there within [`PLACED_SIGMA_M`] (the
    /// first view's block; none in the others).
    pub placed: [Option<Point3<f64>>; Joint::COUNT],
}

/// Where a view's reprojection turns from quadratic to linear (in σ) where several views
/// see a key-frame: a click two σ from the others' consensus starts to be outvoted.
const VIEW_OUTLIER_K: f64 = 2.0;

/// Huber's loss on the length of a 2D residual `r` (in σ): the residual whose square is
/// that loss, and its derivative with respect to `r` (a I + (b − a) n nᵀ, n = r / |r|).
fn robust_pixel_residual(r: [f64; 2]) -> ([f64; 2], [[f64; 2]; 2]) {
    // Huber's loss at VIEW_OUTLIER_K σ: `huber` scaled from its own corner at HUBER_K σ.
    let scale = HUBER_K / VIEW_OUTLIER_K;
    let norm = r[0].hypot(r[1]);
    if norm <= VIEW_OUTLIER_K {
        return (r, [[1.0, 0.0], [0.0, 1.0]]);
    }
    let a = huber(norm * scale) / (norm * scale);
    let b = huber_slope(norm * scale);
    let n = [r[0] / norm, r[1] / norm];
    let d = |i: usize, j: usize| (b - a) * n[i] * n[j] + if i == j { a } else { 0.0 };
    (
        [a * r[0], a * r[1]],
        [[d(0, 0), d(0, 1)], [d(1, 0), d(1, 1)]],
    )
}

/// The residuals of one view of a key-frame ([`BlockRole`] says what else its block holds).
pub(super) fn observation_residuals(
    pose: &Pose,
    lengths: &BoneLengths,
    stature: f64,
    view: &ViewObservations,
    role: BlockRole,
    out: &mut [f64],
) {
    let joints = pose.joint_positions(lengths);
    let camera = &view.camera;
    out.fill(0.0);
    for (i, observed) in view.joints.iter().enumerate() {
        let Some(observed) = observed else { continue };
        let p = camera.point_in_camera(&joints[i]);
        let z = p.z.max(0.05);
        let u = camera.fx() * p.x / z + camera.principal_point.x;
        let v = camera.fy() * p.y / z + camera.principal_point.y;
        // In square pixels (x times the pixel aspect): the user clicks on the frame shown
        // at its true shape, so the click noise is the same across as down.
        let r = [
            (u - observed.point_in_image.x) * camera.pixel_aspect / observed.sigma_px,
            (v - observed.point_in_image.y) / observed.sigma_px,
        ];
        let r = if role.robust {
            robust_pixel_residual(r).0
        } else {
            r
        };
        out[2 * i] = r[0];
        out[2 * i + 1] = r[1];
        // Depth hint against the parent joint, with a 2 cm margin.
        if let (Some(order), Some(bone)) = (observed.depth, Bone::ending_at(Joint::ALL[i])) {
            let parent = bone.joints().0;
            let parent_depth = camera.point_in_camera(&joints[parent.index()]).z;
            let difference = p.z - parent_depth;
            let violation = match order {
                DepthOrder::Nearer => difference + HINT_MARGIN_M,
                DepthOrder::Farther => HINT_MARGIN_M - difference,
            };
            out[2 * Joint::COUNT + i] = HINT_WEIGHT * smooth_hinge(violation / HINT_MARGIN_M);
        }
    }
    for (i, target) in role.placed.iter().enumerate() {
        if let Some(target) = target {
            let off = (joints[i] - target) / PLACED_SIGMA_M;
            out[PLACED_ROW + 3 * i..PLACED_ROW + 3 * i + 3].copy_from_slice(off.as_slice());
        }
    }
    if !role.floor {
        return;
    }
    // No joint below the floor (1 cm scale).
    for (i, joint) in joints.iter().enumerate() {
        out[3 * Joint::COUNT + i] = smooth_hinge(-joint.z / FLOOR_SCALE_M);
    }
    // The lower ankle at its standing height above the floor: a soft minimum, robust (Huber beyond 3σ) so
    // that a jump, which the shared bone lengths place, may leave the floor.
    let ankle_height = ANKLE_HEIGHT_FRACTION * stature;
    // Ankles only: a toe's depth is ill-conditioned when the foot points at the camera, and
    // pulling it down to the floor along its ray stretches the feet; the toes are still kept
    // above the floor.
    let heights = [
        joints[Joint::LeftAnkle.index()].z - ankle_height,
        joints[Joint::RightAnkle.index()].z - ankle_height,
    ];
    let low = heights.iter().copied().fold(f64::INFINITY, f64::min);
    let soft_min = low
        - CONTACT_TEMPERATURE
            * heights
                .iter()
                .map(|h| (-(h - low) / CONTACT_TEMPERATURE).exp())
                .sum::<f64>()
                .ln();
    out[4 * Joint::COUNT] = huber(soft_min / CONTACT_SIGMA);
}

/// A depth hint's margin (m): the joint at least this much nearer or farther than its parent.
pub(super) const HINT_MARGIN_M: f64 = 0.02;
/// The weight of a depth hint's violation.
pub(super) const HINT_WEIGHT: f64 = 10.0;
/// The scale of the below-the-floor penalty (m).
pub(super) const FLOOR_SCALE_M: f64 = 0.01;
/// The soft minimum's temperature over the ankles' heights (m).
pub(super) const CONTACT_TEMPERATURE: f64 = 0.002;
/// The contact residual's scale (m).
pub(super) const CONTACT_SIGMA: f64 = 0.03;

/// Where the globals are in an observation block's local parameters: read from them
/// (the bundle adjustment: 19 globals, then the pose), or fixed (a key-frame alone: the pose).
#[derive(Debug, Clone, Copy)]
pub(super) enum Globals {
    Free,
    Fixed(BoneLengths, f64),
}

/// [`observation_residuals`] and, when `jacobian` is not empty, their derivatives (row-major)
/// with respect to the block's local parameters, by the chain rule through the forward
/// kinematics (each joint is the pelvis plus a sum of bones, each `length × direction`; the
/// two rotation vectors' derivatives are taken by central differences of the rotation alone).
/// The numeric Jacobian of the whole block took 146 evaluations of the body.
pub(super) fn observation_block(
    local: &[f64],
    globals: Globals,
    view: &ViewObservations,
    role: BlockRole,
    out: &mut [f64],
    jacobian: &mut [f64],
) {
    let (lengths, stature, pose_at) = match globals {
        Globals::Free => (
            lengths_from_parameters(&local[..GLOBAL_PARAMETERS]),
            local[LN_STATURE].exp(),
            GLOBAL_PARAMETERS,
        ),
        Globals::Fixed(lengths, stature) => (lengths, stature, 0),
    };
    let pose_parameters = &local[pose_at..pose_at + POSE_PARAMETERS];
    let pose = pose_from_parameters(pose_parameters);
    observation_residuals(&pose, &lengths, stature, view, role, out);
    if jacobian.is_empty() {
        return;
    }
    let k = local.len();
    let m = observation_residual_count();
    jacobian[..m * k].fill(0.0);

    // d(joint)/d(parameter) for every joint: 3 rows of k.
    let mut d_joint = vec![[0.0f64; 3]; Joint::COUNT * k];
    let at = |joint: usize, parameter: usize| joint * k + parameter;
    for joint in 0..Joint::COUNT {
        for axis in 0..3 {
            d_joint[at(joint, pose_at + axis)][axis] = 1.0;
        }
    }
    // The derivatives of R(v)·a for the pelvis and chest rotation vectors.
    let rotation_derivatives = |first: usize| -> [nalgebra::Matrix3<f64>; 3] {
        let v = Vector3::new(
            pose_parameters[first],
            pose_parameters[first + 1],
            pose_parameters[first + 2],
        );
        std::array::from_fn(|i| {
            let h = 1e-6 * v[i].abs().max(1.0);
            let mut plus = v;
            plus[i] += h;
            let mut minus = v;
            minus[i] -= h;
            (rotation_from_vector(&plus).into_inner() - rotation_from_vector(&minus).into_inner())
                / (2.0 * h)
        })
    };
    let d_pelvis = rotation_derivatives(PELVIS_ROTATION.start);
    let d_chest = rotation_derivatives(CHEST_ROTATION.start);
    for bone in Bone::ALL {
        let (parent, child) = bone.joints();
        let (parent, child) = (parent.index(), child.index());
        for parameter in 0..k {
            d_joint[at(child, parameter)] = d_joint[at(parent, parameter)];
        }
        let length = lengths.get(bone);
        let direction = pose.direction(bone);
        let mut add = |parameter: usize, d: Vector3<f64>| {
            let entry = &mut d_joint[at(child, parameter)];
            for axis in 0..3 {
                entry[axis] += d[axis];
            }
        };
        if matches!(globals, Globals::Free) {
            add(bone.index(), direction * length);
        }
        match bone {
            Bone::LeftPelvis | Bone::RightPelvis => {
                for (i, d) in d_pelvis.iter().enumerate() {
                    add(
                        pose_at + PELVIS_ROTATION.start + i,
                        d * bone.rest_direction() * length,
                    );
                }
            }
            Bone::Trunk => {
                for (i, d) in d_chest.iter().enumerate() {
                    add(
                        pose_at + CHEST_ROTATION.start + i,
                        d * Vector3::z() * length,
                    );
                }
            }
            _ => {
                let offset = pose_at + direction_offset(bone);
                let raw = Vector3::new(local[offset], local[offset + 1], local[offset + 2]);
                let norm = raw.norm();
                if norm > 1e-12 {
                    // d(raw/|raw|) = (I − n·nᵀ)/|raw|.
                    let projector = (nalgebra::Matrix3::identity()
                        - direction * direction.transpose())
                        * (length / norm);
                    for i in 0..3 {
                        add(offset + i, projector.column(i).into_owned());
                    }
                }
            }
        }
    }
    let d_of = |joint: usize, parameter: usize| -> Vector3<f64> {
        let d = d_joint[at(joint, parameter)];
        Vector3::new(d[0], d[1], d[2])
    };

    let joints = pose.joint_positions(&lengths);
    let camera = &view.camera;
    let rotation = camera.rotation.matrix();
    let row = |i: usize| -> Vector3<f64> { rotation.row(i).transpose() };
    let (row_x, row_y, row_z) = (row(0), row(1), row(2));
    for (i, observed) in view.joints.iter().enumerate() {
        let Some(observed) = observed else { continue };
        let p = camera.point_in_camera(&joints[i]);
        let (z, z_free) = if p.z > 0.05 {
            (p.z, true)
        } else {
            (0.05, false)
        };
        // (Residuals in square pixels: fx times the pixel aspect is fy.)
        let (scale_u, scale_v) = (
            camera.fx() * camera.pixel_aspect / (z * observed.sigma_px),
            camera.fy() / (z * observed.sigma_px),
        );
        // du/dp_world and dv/dp_world.
        let (du, dv) = if z_free {
            (
                (row_x - row_z * (p.x / z)) * scale_u,
                (row_y - row_z * (p.y / z)) * scale_v,
            )
        } else {
            (row_x * scale_u, row_y * scale_v)
        };
        let chain = if role.robust {
            let r = [
                (camera.fx() * p.x / z + camera.principal_point.x - observed.point_in_image.x)
                    * camera.pixel_aspect
                    / observed.sigma_px,
                (camera.fy() * p.y / z + camera.principal_point.y - observed.point_in_image.y)
                    / observed.sigma_px,
            ];
            robust_pixel_residual(r).1
        } else {
            [[1.0, 0.0], [0.0, 1.0]]
        };
        for parameter in 0..k {
            let d = d_of(i, parameter);
            let (ju, jv) = (du.dot(&d), dv.dot(&d));
            jacobian[(2 * i) * k + parameter] = chain[0][0] * ju + chain[0][1] * jv;
            jacobian[(2 * i + 1) * k + parameter] = chain[1][0] * ju + chain[1][1] * jv;
        }
        if let (Some(order), Some(bone)) = (observed.depth, Bone::ending_at(Joint::ALL[i])) {
            let parent = bone.joints().0.index();
            let parent_depth = camera.point_in_camera(&joints[parent]).z;
            let difference = p.z - parent_depth;
            let (violation, sign) = match order {
                DepthOrder::Nearer => (difference + HINT_MARGIN_M, 1.0),
                DepthOrder::Farther => (HINT_MARGIN_M - difference, -1.0),
            };
            let slope =
                HINT_WEIGHT * smooth_hinge_slope(violation / HINT_MARGIN_M) * sign / HINT_MARGIN_M;
            if slope != 0.0 {
                let r = 2 * Joint::COUNT + i;
                for parameter in 0..k {
                    let d = d_of(i, parameter) - d_of(parent, parameter);
                    jacobian[r * k + parameter] = slope * row_z.dot(&d);
                }
            }
        }
    }
    for (i, target) in role.placed.iter().enumerate() {
        if target.is_some() {
            for parameter in 0..k {
                let d = d_of(i, parameter) / PLACED_SIGMA_M;
                for axis in 0..3 {
                    jacobian[(PLACED_ROW + 3 * i + axis) * k + parameter] = d[axis];
                }
            }
        }
    }
    if !role.floor {
        return;
    }
    for (i, joint) in joints.iter().enumerate() {
        let slope = -smooth_hinge_slope(-joint.z / FLOOR_SCALE_M) / FLOOR_SCALE_M;
        if slope != 0.0 {
            let r = 3 * Joint::COUNT + i;
            for parameter in 0..k {
                jacobian[r * k + parameter] = slope * d_joint[at(i, parameter)][2];
            }
        }
    }
    // The ankle contact: a soft minimum of the two ankles' heights, Huber-robust.
    let ankle_height = ANKLE_HEIGHT_FRACTION * stature;
    let ankles = [Joint::LeftAnkle.index(), Joint::RightAnkle.index()];
    let heights = ankles.map(|a| joints[a].z - ankle_height);
    let low = heights[0].min(heights[1]);
    let weights = heights.map(|h| (-(h - low) / CONTACT_TEMPERATURE).exp());
    let total: f64 = weights.iter().sum();
    let soft_min = low - CONTACT_TEMPERATURE * total.ln();
    let slope = huber_slope(soft_min / CONTACT_SIGMA) / CONTACT_SIGMA;
    let r = 4 * Joint::COUNT;
    for parameter in 0..k {
        jacobian[r * k + parameter] = slope
            * ankles
                .iter()
                .zip(weights)
                .map(|(a, w)| w / total * d_joint[at(*a, parameter)][2])
                .sum::<f64>();
    }
    if matches!(globals, Globals::Free) {
        // d(ankle height)/d(ln stature) = ankle height.
        jacobian[r * k + LN_STATURE] -= slope * ankle_height;
    }
}

#[cfg(test)]
mod tests {
    use super::super::parameters::{global_parameters, pose_to_parameters};
    use super::super::test_poses::{observe, synthetic_poses};
    use super::*;

    #[test]
    fn the_observation_jacobian_matches_central_differences() {
        use rand::rngs::SmallRng;
        use rand::{Rng, SeedableRng};
        let mut rng = SmallRng::seed_from_u64(11);
        let lengths = BoneLengths::for_stature(1.75);
        let mut checked_rows = 0;
        for (k, truth) in synthetic_poses(&lengths).iter().enumerate() {
            let observations = observe(truth, &lengths, k as u64, true);
            // Away from the truth: the hints, the floor and the contact all active somewhere.
            let mut pose_parameters = [0.0; POSE_PARAMETERS];
            pose_to_parameters(truth, &mut pose_parameters);
            for v in pose_parameters.iter_mut() {
                *v += rng.random_range(-0.15..0.15);
            }
            pose_parameters[2] -= 0.05 * k as f64;
            let global: Vec<f64> = global_parameters(&lengths, 1.75)
                .iter()
                .map(|g| g + rng.random_range(-0.1..0.1))
                .collect();
            let roles = [
                BlockRole {
                    floor: true,
                    robust: false,
                    placed: std::array::from_fn(|i| {
                        (i % 3 == 0).then(|| {
                            truth.joint_positions(&lengths)[i] + Vector3::new(0.05, -0.02, 0.03)
                        })
                    }),
                },
                BlockRole {
                    floor: false,
                    robust: true,
                    placed: [None; Joint::COUNT],
                },
            ];
            for (globals, role) in [
                Globals::Free,
                Globals::Fixed(lengths_from_parameters(&global), global[Bone::COUNT].exp()),
            ]
            .into_iter()
            .flat_map(|g| roles.map(|r| (g, r)))
            {
                let mut local: Vec<f64> = match globals {
                    Globals::Free => global.clone(),
                    Globals::Fixed(..) => Vec::new(),
                };
                local.extend_from_slice(&pose_parameters);
                let (m, n) = (observation_residual_count(), local.len());
                let mut residuals = vec![0.0; m];
                let mut analytic = vec![0.0; m * n];
                observation_block(
                    &local,
                    globals,
                    &observations.main_view(),
                    role,
                    &mut residuals,
                    &mut analytic,
                );
                let view = observations.main_view();
                let mut plus = vec![0.0; m];
                let mut minus = vec![0.0; m];
                let mut numeric = vec![0.0; m * n];
                for j in 0..n {
                    let h = 1e-6 * local[j].abs().max(1.0);
                    let mut x = local.clone();
                    x[j] += h;
                    observation_block(&x, globals, &view, role, &mut plus, &mut []);
                    x[j] -= 2.0 * h;
                    observation_block(&x, globals, &view, role, &mut minus, &mut []);
                    for i in 0..m {
                        numeric[i * n + j] = (plus[i] - minus[i]) / (2.0 * h);
                    }
                }
                for i in 0..m {
                    let row = |v: &[f64]| v[i * n..(i + 1) * n].to_vec();
                    let (a, b) = (row(&analytic), row(&numeric));
                    let scale = b.iter().fold(1e-3_f64, |s, v| s.max(v.abs()));
                    for j in 0..n {
                        assert!(
                            (a[j] - b[j]).abs() <= 1e-4 * scale,
                            "pose {k}, {globals:?}, {role:?}, residual {i}, parameter {j}: {} against {}",
                            a[j],
                            b[j]
                        );
                    }
                    if b.iter().any(|v| *v != 0.0) {
                        checked_rows += 1;
                    }
                }
            }
        }
        // Reprojections, and some hints, floor and contact rows among them.
        assert!(checked_rows > 16 * 38, "{checked_rows}");
    }
}
