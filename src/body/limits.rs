//! Joint limits as penalty residuals, for the fit: each is 0 inside the normal range of
//! motion and grows linearly (in units of 10°) beyond it.
//!
//! Ranges are rounded from the normal active ranges of motion in J. M. Soucie et al.,
//! "Range of motion measurements: reference values and a database for comparison studies",
//! *Haemophilia* 17 (2011) 500–507, and the AAOS tables (Greene & Heckman, *The Clinical
//! Measurement of Joint Motion*, 1994), widened a little because the fit sees joint centres,
//! not bones: hip flexion 130°, extension 30°, abduction 50°, adduction 30°; knee flexion
//! 150°, no hyperextension beyond 10°; ankle 45°–150° between shank and foot; elbow flexion
//! 155°; wrist 80°; trunk flexion 90°, extension 30°, lateral bending 40°, axial rotation
//! 50°; neck 70° from the trunk's axis; shoulder extension 60° behind the frontal plane.
//!
//! Humeral and femoral twist are not in the pose (bones are directions), so the knee's hinge
//! is judged in the thigh's frame carried from the pelvis by the swing alone.

use nalgebra::{Rotation3, Vector3};

use super::robust::smooth_hinge;
use super::skeleton::{Bone, Pose};

/// How many residuals [`limit_residuals`] writes.
pub const LIMIT_RESIDUALS: usize = 22;

/// The amount by which `value` leaves `[low, high]` (degrees), in units of 10°.
fn outside(value_deg: f64, low: f64, high: f64) -> f64 {
    smooth_hinge((low - value_deg) / 10.0) + smooth_hinge((value_deg - high) / 10.0)
}

/// The angle between two directions (degrees).
pub(crate) fn angle_deg(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b)).to_degrees()
}

/// The rotation taking unit vector `from` onto unit vector `to` by the shortest arc.
pub fn swing(from: &Vector3<f64>, to: &Vector3<f64>) -> Rotation3<f64> {
    Rotation3::rotation_between(from, to).unwrap_or_else(|| {
        // Opposite vectors: any half turn about an axis perpendicular to `from`.
        let axis = from
            .cross(&Vector3::x())
            .try_normalize(1e-9)
            .unwrap_or_else(Vector3::y);
        Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(axis), std::f64::consts::PI)
    })
}

/// Writes the [`LIMIT_RESIDUALS`] joint-limit residuals of a pose into `out`: the trunk's
/// 3, the head's 1, each arm's 3 (left, right) and each leg's 6 (left, right). The fit
/// evaluates the parts separately (each reads only its own bones, which keeps its numeric
/// Jacobians cheap).
pub fn limit_residuals(pose: &Pose, out: &mut [f64]) {
    let mut all = [0.0; LIMIT_RESIDUALS];
    all[0..3].copy_from_slice(&trunk_limit_residuals(&pose.pelvis, &pose.chest));
    all[3] = head_limit_residual(&pose.chest, &pose.direction(Bone::Head));
    for (slot, side) in [(4, Side::Left), (7, Side::Right)] {
        let [upper, fore, hand] = side.arm();
        all[slot..slot + 3].copy_from_slice(&arm_limit_residuals(
            &pose.chest,
            &pose.direction(upper),
            &pose.direction(fore),
            &pose.direction(hand),
        ));
    }
    for (slot, side) in [(10, Side::Left), (16, Side::Right)] {
        let [thigh, shank, foot] = side.leg();
        all[slot..slot + 6].copy_from_slice(&leg_limit_residuals(
            side,
            &pose.pelvis,
            &pose.direction(thigh),
            &pose.direction(shank),
            &pose.direction(foot),
        ));
    }
    let n = out.len().min(LIMIT_RESIDUALS);
    out[..n].copy_from_slice(&all[..n]);
}

/// The sum of the squared limit residuals of a pose (0 inside every range of motion).
pub fn limit_cost(pose: &Pose) -> f64 {
    let mut residuals = [0.0; LIMIT_RESIDUALS];
    limit_residuals(pose, &mut residuals);
    residuals.iter().map(|r| r * r).sum()
}

/// The actor's left or right.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    /// Upper arm, forearm and hand.
    pub const fn arm(self) -> [Bone; 3] {
        match self {
            Side::Left => [Bone::LeftUpperArm, Bone::LeftForearm, Bone::LeftHand],
            Side::Right => [Bone::RightUpperArm, Bone::RightForearm, Bone::RightHand],
        }
    }

    /// Thigh, shank and foot.
    pub const fn leg(self) -> [Bone; 3] {
        match self {
            Side::Left => [Bone::LeftThigh, Bone::LeftShank, Bone::LeftFoot],
            Side::Right => [Bone::RightThigh, Bone::RightShank, Bone::RightFoot],
        }
    }

    /// Outward along the pelvis's x axis: −1 on the left, +1 on the right.
    const fn outward(self) -> f64 {
        match self {
            Side::Left => -1.0,
            Side::Right => 1.0,
        }
    }
}

/// The trunk's flexion, lateral bending and axial rotation: the chest in the pelvis frame.
pub fn trunk_limit_residuals(pelvis: &Rotation3<f64>, chest: &Rotation3<f64>) -> [f64; 3] {
    let relative = pelvis.inverse() * chest;
    let trunk_axis = relative * Vector3::z();
    let flexion = trunk_axis.y.atan2(trunk_axis.z).to_degrees();
    let lateral = trunk_axis.x.atan2(trunk_axis.z).to_degrees();
    let chest_right = relative * Vector3::x();
    let twist = chest_right.y.atan2(chest_right.x).to_degrees();
    [
        outside(flexion, -30.0, 90.0),
        outside(lateral, -40.0, 40.0),
        outside(twist, -50.0, 50.0),
    ]
}

/// The head within 70° of the chest's axis.
pub fn head_limit_residual(chest: &Rotation3<f64>, head: &Vector3<f64>) -> f64 {
    let head = chest.inverse() * head;
    outside(angle_deg(&head, &Vector3::z()), 0.0, 70.0)
}

/// One arm from its bones' world directions: the shoulder not more than 60° behind the
/// frontal plane, the elbow's flexion up to 155°, the wrist's bend up to 80°.
pub fn arm_limit_residuals(
    chest: &Rotation3<f64>,
    upper: &Vector3<f64>,
    fore: &Vector3<f64>,
    hand: &Vector3<f64>,
) -> [f64; 3] {
    let arm = chest.inverse() * upper;
    let behind = (-arm.y).clamp(-1.0, 1.0).asin().to_degrees();
    [
        outside(behind, -90.0, 60.0),
        outside(angle_deg(upper, fore), 0.0, 155.0),
        outside(angle_deg(fore, hand), 0.0, 80.0),
    ]
}

/// One leg from its bones' world directions: the hip's flexion and abduction (the thigh in
/// the pelvis frame), the knee's flexion up to 150° and no hyperextension beyond 10° (the
/// shank in the thigh frame carried from the pelvis), the ankle between 45° and 150°, and
/// the foot's heading in the pelvis frame between 40° inward and 70° outward (the hip's and
/// knee's axial rotation together: a foot does not point backwards of its pelvis), weighed
/// by how horizontal the foot is (its heading is undefined when it points down).
pub fn leg_limit_residuals(
    side: Side,
    pelvis: &Rotation3<f64>,
    thigh: &Vector3<f64>,
    shank: &Vector3<f64>,
    foot: &Vector3<f64>,
) -> [f64; 6] {
    let t = pelvis.inverse() * thigh;
    let f = pelvis.inverse() * foot;
    let horizontal = f.x.hypot(f.y);
    let heading = (side.outward() * f.x).atan2(f.y).to_degrees();
    let hip_flexion = t.y.atan2(-t.z).to_degrees();
    let abduction = (side.outward() * t.x).clamp(-1.0, 1.0).asin().to_degrees();
    let thigh_frame = pelvis * swing(&-Vector3::z(), &t);
    let shank_in_thigh = thigh_frame.inverse() * shank;
    let forward = shank_in_thigh.y.clamp(-1.0, 1.0).asin().to_degrees();
    [
        outside(hip_flexion, -30.0, 130.0),
        outside(abduction, -30.0, 50.0),
        outside(angle_deg(thigh, shank), 0.0, 150.0),
        outside(forward, -90.0, 10.0),
        outside(angle_deg(shank, foot), 45.0, 150.0),
        horizontal * outside(heading, -40.0, 70.0),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;

    fn total(pose: &Pose) -> f64 {
        let mut r = [0.0; LIMIT_RESIDUALS];
        limit_residuals(pose, &mut r);
        r.iter().map(|v| v * v).sum()
    }

    #[test]
    fn rest_pose_is_inside_every_limit_and_a_backward_knee_is_not() {
        let mut pose = Pose::rest(Point3::new(0.0, 0.0, 0.9), Rotation3::identity());
        assert_eq!(total(&pose), 0.0);
        // Knee bent the wrong way: the shank swings forward of the thigh.
        pose.set_direction(Bone::LeftShank, Vector3::new(0.0, 0.7, -0.7).normalize());
        assert!(total(&pose) > 1.0);
        // The same bend backwards is a normal knee.
        pose.set_direction(Bone::LeftShank, Vector3::new(0.0, -0.7, -0.7).normalize());
        assert_eq!(total(&pose), 0.0);
    }

    #[test]
    fn a_kick_with_the_thigh_forward_and_shank_down_is_normal() {
        let mut pose = Pose::rest(Point3::new(0.0, 0.0, 0.9), Rotation3::identity());
        pose.set_direction(Bone::RightThigh, Vector3::y());
        pose.set_direction(Bone::RightShank, -Vector3::z());
        pose.set_direction(Bone::RightFoot, Vector3::y());
        let mut r = [0.0; LIMIT_RESIDUALS];
        limit_residuals(&pose, &mut r);
        assert_eq!(total(&pose), 0.0, "{r:?}");
    }
}
