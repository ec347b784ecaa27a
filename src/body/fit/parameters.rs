//! The fit's unknowns as the least-squares solver sees them: per key-frame a pose (the pelvis
//! position, the pelvis and chest rotation vectors, and the 15 free bone directions, not
//! normalized in the solver: a gauge residual keeps them unit), and once per actor the
//! globals (ln of each bone length, then ln of the stature). The layout is named here and
//! nowhere else.

use std::ops::Range;

use nalgebra::{Point3, Vector3};

use crate::body::{Bone, BoneLengths, Pose};
use crate::geometry::rotation::{rotation_from_vector, rotation_to_vector};

/// The pelvis position in a pose's parameters.
pub(super) const PELVIS_POSITION: Range<usize> = 0..3;
/// The pelvis rotation vector.
pub(super) const PELVIS_ROTATION: Range<usize> = 3..6;
/// The chest rotation vector.
pub(super) const CHEST_ROTATION: Range<usize> = 6..9;
/// The first free direction; each takes 3 parameters, in [`Bone::FREE`] order.
const FIRST_DIRECTION: usize = 9;
/// A pose's parameter count.
pub(super) const POSE_PARAMETERS: usize = FIRST_DIRECTION + 3 * Bone::FREE.len();
/// The globals' count: ln of each bone length, then ln stature.
pub(super) const GLOBAL_PARAMETERS: usize = Bone::COUNT + 1;
/// Where ln stature sits among the globals.
pub(super) const LN_STATURE: usize = Bone::COUNT;

/// The `i`-th free direction's parameters.
const fn direction_range(i: usize) -> Range<usize> {
    FIRST_DIRECTION + 3 * i..FIRST_DIRECTION + 3 * i + 3
}

/// Writes a pose as parameters.
pub(super) fn pose_to_parameters(pose: &Pose, out: &mut [f64]) {
    out[PELVIS_POSITION].copy_from_slice(pose.pelvis_position.coords.as_slice());
    out[PELVIS_ROTATION].copy_from_slice(rotation_to_vector(&pose.pelvis).as_slice());
    out[CHEST_ROTATION].copy_from_slice(rotation_to_vector(&pose.chest).as_slice());
    for (i, d) in pose.free_directions.iter().enumerate() {
        out[direction_range(i)].copy_from_slice(d.as_slice());
    }
}

/// The pose that parameters describe (each direction normalized).
pub(super) fn pose_from_parameters(p: &[f64]) -> Pose {
    let v =
        |range: Range<usize>| Vector3::new(p[range.start], p[range.start + 1], p[range.start + 2]);
    let free_directions = std::array::from_fn(|i| {
        let d = v(direction_range(i));
        d.try_normalize(1e-12).unwrap_or_else(|| -Vector3::z())
    });
    Pose {
        pelvis_position: Point3::from(v(PELVIS_POSITION)),
        pelvis: rotation_from_vector(&v(PELVIS_ROTATION)),
        chest: rotation_from_vector(&v(CHEST_ROTATION)),
        free_directions,
    }
}

/// The bone lengths the globals hold.
pub(super) fn lengths_from_parameters(global: &[f64]) -> BoneLengths {
    BoneLengths(std::array::from_fn(|i| global[i].exp()))
}

/// The globals of a set of lengths and a stature.
pub(super) fn global_parameters(lengths: &BoneLengths, stature: f64) -> Vec<f64> {
    let mut global: Vec<f64> = lengths.0.iter().map(|l| l.ln()).collect();
    global.push(stature.ln());
    global
}

/// Where a bone's free direction sits in a pose's parameters (0 for a bone that has none).
pub(super) fn direction_offset(bone: Bone) -> usize {
    Bone::FREE
        .iter()
        .position(|b| *b == bone)
        .map_or(0, |i| direction_range(i).start)
}

/// A free direction read from its three parameters, normalized as [`pose_from_parameters`]
/// does.
pub(super) fn unit_direction(p: &[f64]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
        .try_normalize(1e-12)
        .unwrap_or_else(|| -Vector3::z())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pose_round_trips_through_its_parameters() {
        let mut pose = Pose::rest(
            Point3::new(0.3, -1.0, 0.9),
            nalgebra::Rotation3::from_euler_angles(0.1, -0.2, 0.7),
        );
        pose.set_direction(Bone::LeftForearm, Vector3::new(0.6, 0.0, -0.8));
        let mut p = [0.0; POSE_PARAMETERS];
        pose_to_parameters(&pose, &mut p);
        let back = pose_from_parameters(&p);
        assert!((back.pelvis_position - pose.pelvis_position).norm() < 1e-12);
        assert!(
            (back.direction(Bone::LeftForearm) - pose.direction(Bone::LeftForearm)).norm() < 1e-12
        );
        let at = direction_offset(Bone::LeftForearm);
        assert!((unit_direction(&p[at..at + 3]) - Vector3::new(0.6, 0.0, -0.8)).norm() < 1e-12);
    }
}
