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

use super::skeleton::{Bone, Pose};

/// How many residuals [`limit_residuals`] writes.
pub const LIMIT_RESIDUALS: usize = 20;

/// The amount by which `value` leaves `[low, high]` (degrees), in units of 10°.
fn outside(value_deg: f64, low: f64, high: f64) -> f64 {
    super::fit::smooth_hinge((low - value_deg) / 10.0)
        + super::fit::smooth_hinge((value_deg - high) / 10.0)
}

fn angle_deg(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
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

/// Writes the [`LIMIT_RESIDUALS`] joint-limit residuals of a pose into `out`.
pub fn limit_residuals(pose: &Pose, out: &mut [f64]) {
    let pelvis_inverse = pose.pelvis.inverse();
    let chest_inverse = pose.chest.inverse();
    let mut k = 0;
    let mut push = |value: f64, out: &mut [f64]| {
        if k < out.len() {
            out[k] = value;
        }
        k += 1;
    };

    // Trunk: chest in the pelvis frame.
    let relative = pelvis_inverse * pose.chest;
    let trunk_axis = relative * Vector3::z();
    let flexion = trunk_axis.y.atan2(trunk_axis.z).to_degrees();
    let lateral = trunk_axis.x.atan2(trunk_axis.z).to_degrees();
    let chest_right = relative * Vector3::x();
    let twist = chest_right.y.atan2(chest_right.x).to_degrees();
    push(outside(flexion, -30.0, 90.0), out);
    push(outside(lateral, -40.0, 40.0), out);
    push(outside(twist, -50.0, 50.0), out);

    // Head: within 70° of the chest's axis.
    let head = chest_inverse * pose.direction(Bone::Head);
    push(outside(angle_deg(&head, &Vector3::z()), 0.0, 70.0), out);

    for (upper, fore, hand) in [
        (Bone::LeftUpperArm, Bone::LeftForearm, Bone::LeftHand),
        (Bone::RightUpperArm, Bone::RightForearm, Bone::RightHand),
    ] {
        // Shoulder: not more than 60° behind the frontal plane.
        let arm = chest_inverse * pose.direction(upper);
        let behind = (-arm.y).clamp(-1.0, 1.0).asin().to_degrees();
        push(outside(behind, -90.0, 60.0), out);
        push(
            outside(
                angle_deg(&pose.direction(upper), &pose.direction(fore)),
                0.0,
                155.0,
            ),
            out,
        );
        push(
            outside(
                angle_deg(&pose.direction(fore), &pose.direction(hand)),
                0.0,
                80.0,
            ),
            out,
        );
    }

    for (side, thigh, shank, foot) in [
        (-1.0, Bone::LeftThigh, Bone::LeftShank, Bone::LeftFoot),
        (1.0, Bone::RightThigh, Bone::RightShank, Bone::RightFoot),
    ] {
        // Hip: thigh in the pelvis frame; outward is −x on the left, +x on the right.
        let t = pelvis_inverse * pose.direction(thigh);
        let hip_flexion = t.y.atan2(-t.z).to_degrees();
        let abduction = (side * t.x).clamp(-1.0, 1.0).asin().to_degrees();
        push(outside(hip_flexion, -30.0, 130.0), out);
        push(outside(abduction, -30.0, 50.0), out);
        // Knee: flexion up to 150°, and the shank may not swing forward of the thigh (in the
        // thigh frame carried from the pelvis) by more than 10°.
        let thigh_world = pose.direction(thigh);
        let shank_world = pose.direction(shank);
        push(
            outside(angle_deg(&thigh_world, &shank_world), 0.0, 150.0),
            out,
        );
        let thigh_frame = pose.pelvis * swing(&-Vector3::z(), &t);
        let shank_in_thigh = thigh_frame.inverse() * shank_world;
        let forward = shank_in_thigh.y.clamp(-1.0, 1.0).asin().to_degrees();
        push(outside(forward, -90.0, 10.0), out);
        // Ankle: between 45° and 150° from the shank.
        push(
            outside(angle_deg(&shank_world, &pose.direction(foot)), 45.0, 150.0),
            out,
        );
    }
    debug_assert_eq!(k, LIMIT_RESIDUALS);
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
