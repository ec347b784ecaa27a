//! Poses made by the skeleton itself and their exact clicks, for the fit's unit tests.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use nalgebra::{Point2, Point3, Rotation3, Vector3};

use super::{ActorFit, DepthOrder, JointObservation, KeyframeObservations};
use crate::body::{Bone, BoneLengths, Joint, Pose};
use crate::geometry::PinholeCamera;

/// A camera 8 m away, 15° above, looking at the origin.
pub(super) fn camera() -> PinholeCamera {
    PinholeCamera::looking_at(
        1800.0,
        Point2::new(960.0, 540.0),
        Point3::new(1.0, -8.0, 2.5),
        Point3::new(0.0, 0.0, 0.9),
    )
    .unwrap()
}

/// Key-frames of a pose made by the skeleton itself: legs and arms swinging, a turn.
pub(super) fn synthetic_poses(lengths: &BoneLengths) -> Vec<Pose> {
    (0..8)
        .map(|k| {
            let t = k as f64 * 0.7;
            let heading = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3 * t.sin());
            let mut pose = Pose::rest(Point3::origin(), heading);
            let swing = |angle: f64| heading * Vector3::new(0.0, angle.sin(), -angle.cos());
            pose.set_direction(Bone::LeftThigh, swing(0.5 * t.sin()));
            pose.set_direction(Bone::RightThigh, swing(-0.5 * t.sin()));
            pose.set_direction(Bone::LeftShank, swing(0.5 * t.sin() - 0.4));
            pose.set_direction(Bone::RightShank, swing(-0.5 * t.sin() - 0.6));
            pose.set_direction(Bone::LeftUpperArm, swing(-0.6 * t.sin()));
            pose.set_direction(Bone::RightUpperArm, swing(0.6 * t.sin() + 0.3));
            pose.set_direction(Bone::LeftForearm, swing(-0.6 * t.sin() + 0.8));
            pose.set_direction(Bone::RightForearm, swing(0.6 * t.sin() + 1.2));
            pose.set_direction(Bone::LeftHand, swing(-0.6 * t.sin() + 1.0));
            pose.set_direction(Bone::RightHand, swing(0.6 * t.sin() + 1.4));
            // Stand on the lower foot.
            let joints = pose.joint_positions(lengths);
            let lowest = [Joint::LeftToe, Joint::RightToe]
                .iter()
                .map(|j| joints[j.index()].z)
                .fold(f64::INFINITY, f64::min);
            pose.pelvis_position = Point3::new(0.1 * t, 0.05 * t, -lowest);
            pose
        })
        .collect()
}

pub(super) fn observe(
    pose: &Pose,
    lengths: &BoneLengths,
    frame: u64,
    hints: bool,
) -> KeyframeObservations {
    let camera = camera();
    let joints = pose.joint_positions(lengths);
    let marks = std::array::from_fn(|i| {
        let point_in_image = camera.project(&joints[i])?;
        let depth = Bone::ending_at(Joint::ALL[i])
            .filter(|_| hints)
            .and_then(|bone| {
                let parent = bone.joints().0;
                let d = camera.point_in_camera(&joints[i]).z
                    - camera.point_in_camera(&joints[parent.index()]).z;
                if d < -0.03 {
                    Some(DepthOrder::Nearer)
                } else if d > 0.03 {
                    Some(DepthOrder::Farther)
                } else {
                    None
                }
            });
        Some(JointObservation {
            point_in_image,
            sigma_px: 2.0,
            depth,
        })
    });
    KeyframeObservations::clicked(frame, camera, marks)
}

pub(super) fn mpjpe_mm(fit: &ActorFit, truth: &[Pose], lengths: &BoneLengths) -> f64 {
    let mut total = 0.0;
    let mut count = 0.0;
    for (k, pose) in fit.keyframes.iter().zip(truth) {
        let a = k.pose.joint_positions(&fit.lengths);
        let b = pose.joint_positions(lengths);
        for i in 0..Joint::COUNT {
            total += (a[i] - b[i]).norm();
            count += 1.0;
        }
    }
    1000.0 * total / count
}
