//! Forward kinematics of a [`BvhMotion`]: every joint's and End Site's position in the file's
//! own axes and units.
//!
//! For each joint, the local rotation is the product of its rotation channels **in the order
//! written**, each a right-handed rotation by the value in degrees about the named axis of the
//! parent's frame: `CHANNELS 3 Zrotation Xrotation Yrotation` gives R = Rz·Rx·Ry. The local
//! translation is the `OFFSET` plus the joint's position channels (a root usually has a zero
//! `OFFSET` and absolute position channels, and then the two conventions in use, "channels
//! replace the offset" and "channels add to it", agree); where a position channel sits among
//! the rotation channels does not matter (translation first, then rotation). Then
//! `R_global = R_global(parent) · R_local` and
//! `p = p(parent) + R_global(parent) · (OFFSET + positions)`; a root's parent is the
//! identity at the origin. An End Site is `p(joint) + R_global(joint) · OFFSET`.

use nalgebra::{Point3, Rotation3, Vector3};

use super::parse::{BvhMotion, Channel};

/// The posed skeleton of one frame, in file axes and units.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhPose {
    /// Position of each joint, indexed like [`BvhMotion::joints`].
    pub joints: Vec<Point3<f64>>,
    /// Global orientation of each joint (the frame its children's offsets are given in).
    pub rotations: Vec<Rotation3<f64>>,
    /// Position of each End Site, indexed like [`BvhMotion::end_sites`].
    pub end_sites: Vec<Point3<f64>>,
}

/// A right-handed rotation about one of the axes (0 = X, 1 = Y, 2 = Z) by `degrees`.
pub fn axis_rotation(axis: usize, degrees: f64) -> Rotation3<f64> {
    let angle = degrees.to_radians();
    match axis {
        0 => Rotation3::from_axis_angle(&Vector3::x_axis(), angle),
        1 => Rotation3::from_axis_angle(&Vector3::y_axis(), angle),
        _ => Rotation3::from_axis_angle(&Vector3::z_axis(), angle),
    }
}

impl BvhMotion {
    /// The pose given by one data line's values (missing values count as 0).
    pub fn pose_from_values(&self, values: &[f64]) -> BvhPose {
        let count = self.joints.len();
        let mut joints = Vec::with_capacity(count);
        let mut rotations = Vec::with_capacity(count);
        let mut next_value = 0usize;
        for joint in &self.joints {
            let mut translation = Vector3::from(joint.offset);
            let mut local = Rotation3::identity();
            for channel in &joint.channels {
                let value = values.get(next_value).copied().unwrap_or(0.0);
                next_value += 1;
                if channel.is_rotation() {
                    local *= axis_rotation(channel.axis(), value);
                } else {
                    translation[channel.axis()] += value;
                }
            }
            // A parent always comes first in a parsed file; a hand-built motion whose
            // parent index is not earlier is treated as a root rather than panicking.
            let parent = joint
                .parent
                .and_then(|p| Some((joints.get(p).copied()?, rotations.get(p).copied()?)));
            match parent {
                Some((parent_position, parent_rotation)) => {
                    let parent_rotation: Rotation3<f64> = parent_rotation;
                    joints.push(parent_position + parent_rotation * translation);
                    rotations.push(parent_rotation * local);
                }
                None => {
                    joints.push(Point3::from(translation));
                    rotations.push(local);
                }
            }
        }
        let end_sites = self
            .end_sites
            .iter()
            .map(|site| {
                let offset = Vector3::from(site.offset);
                match (joints.get(site.parent), rotations.get(site.parent)) {
                    (Some(position), Some(rotation)) => position + rotation * offset,
                    _ => Point3::from(offset),
                }
            })
            .collect();
        BvhPose {
            joints,
            rotations,
            end_sites,
        }
    }

    /// The pose of a frame (0-based index into [`BvhMotion::frames`]), or `None` past the
    /// last frame.
    pub fn pose(&self, frame: usize) -> Option<BvhPose> {
        self.frames
            .get(frame)
            .map(|values| self.pose_from_values(values))
    }

    /// The rest pose: the offsets alone, every channel 0 (for the CMU files a T-pose with the
    /// legs slightly apart; for others whatever the hierarchy was built in).
    pub fn rest_pose(&self) -> BvhPose {
        self.pose_from_values(&[])
    }

    /// Every joint's position in a frame, in the file's axes and units, **followed by every
    /// End Site's**: entry `j < joints.len()` is joint `j`, entry `joints.len() + k` is
    /// End Site `k` (see [`BvhMotion::end_sites`], whose `parent` names its joint). Empty
    /// when `frame` is past the last frame.
    pub fn global_positions(&self, frame: usize) -> Vec<[f64; 3]> {
        match self.pose(frame) {
            Some(pose) => pose
                .joints
                .iter()
                .chain(pose.end_sites.iter())
                .map(|p| [p.x, p.y, p.z])
                .collect(),
            None => Vec::new(),
        }
    }

    /// The value of one channel of a joint in a frame, if both exist.
    pub fn channel_value(&self, frame: usize, joint: usize, channel: Channel) -> Option<f64> {
        let first: usize = self
            .joints
            .get(..joint)?
            .iter()
            .map(|j| j.channels.len())
            .sum();
        let within = self
            .joints
            .get(joint)?
            .channels
            .iter()
            .position(|c| *c == channel)?;
        self.frames.get(frame)?.get(first + within).copied()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use crate::bvh::parse_bvh;

    /// A root turned by one frame's rotation channels (in `order`) with a child at
    /// (1, 2, 3) and an End Site beyond it.
    fn one_rotation(order: &str, values: &str) -> BvhMotion {
        let text = format!(
            "HIERARCHY\nROOT A\n{{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition {order}\n JOINT B\n {{\n  OFFSET 1 2 3\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {{\n   OFFSET 0 0 1\n  }}\n }}\n}}\nMOTION\nFrames: 1\nFrame Time: 0.01\n10 20 30 {values} 0 0 0\n"
        );
        parse_bvh(&text).unwrap()
    }

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    /// Rotations of +90° by hand: Rx: (x, y, z) → (x, −z, y); Ry: → (z, y, −x);
    /// Rz: → (−y, x, z). The child offset v = (1, 2, 3) with all three angles 90°:
    /// ZXY: Rz·Rx·Ry·v = Rz·Rx·(3, 2, −1) = Rz·(3, 1, 2) = (−1, 3, 2);
    /// ZYX: Rz·Ry·Rx·v = Rz·Ry·(1, −3, 2) = Rz·(2, −3, −1) = (3, 2, −1);
    /// XYZ: Rx·Ry·Rz·v = Rx·Ry·(−2, 1, 3) = Rx·(3, 1, 2) = (3, −2, 1).
    #[test]
    fn rotation_channels_compose_in_the_written_order_at_right_angles() {
        for (order, expected) in [
            ("Zrotation Xrotation Yrotation", [-1.0, 3.0, 2.0]),
            ("Zrotation Yrotation Xrotation", [3.0, 2.0, -1.0]),
            ("Xrotation Yrotation Zrotation", [3.0, -2.0, 1.0]),
        ] {
            let motion = one_rotation(order, "90 90 90");
            let positions = motion.global_positions(0);
            let child = positions[1];
            let offset = [child[0] - 10.0, child[1] - 20.0, child[2] - 30.0];
            assert!(close(offset, expected), "{order}: {offset:?}");
            assert!(close(positions[0], [10.0, 20.0, 30.0]));
        }
    }

    /// General angles against rotation matrices written out by hand (not nalgebra's).
    #[test]
    fn rotation_channels_match_hand_written_matrices() {
        let (a, b, c) = (30.0f64, -50.0f64, 75.0f64);
        let rx = |t: f64| {
            let (s, c) = t.to_radians().sin_cos();
            [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
        };
        let ry = |t: f64| {
            let (s, c) = t.to_radians().sin_cos();
            [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
        };
        let rz = |t: f64| {
            let (s, c) = t.to_radians().sin_cos();
            [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
        };
        let mul = |m: [[f64; 3]; 3], n: [[f64; 3]; 3]| {
            let mut out = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    out[i][j] = (0..3).map(|k| m[i][k] * n[k][j]).sum();
                }
            }
            out
        };
        let apply = |m: [[f64; 3]; 3], v: [f64; 3]| {
            [0, 1, 2].map(|i| (0..3).map(|k| m[i][k] * v[k]).sum::<f64>())
        };
        for (order, matrix) in [
            (
                "Zrotation Xrotation Yrotation",
                mul(mul(rz(a), rx(b)), ry(c)),
            ),
            (
                "Zrotation Yrotation Xrotation",
                mul(mul(rz(a), ry(b)), rx(c)),
            ),
            (
                "Xrotation Yrotation Zrotation",
                mul(mul(rx(a), ry(b)), rz(c)),
            ),
            (
                "Yrotation Zrotation Xrotation",
                mul(mul(ry(a), rz(b)), rx(c)),
            ),
        ] {
            let motion = one_rotation(order, &format!("{a} {b} {c}"));
            let positions = motion.global_positions(0);
            let child = positions[1];
            let expected = apply(matrix, [1.0, 2.0, 3.0]);
            let offset = [child[0] - 10.0, child[1] - 20.0, child[2] - 30.0];
            assert!(
                close(offset, expected),
                "{order}: {offset:?} vs {expected:?}"
            );
            // The End Site hangs from B, whose own rotation is 0: p_B + R_A · (0, 0, 1).
            let site = positions[2];
            let expected_site = apply(matrix, [0.0, 0.0, 1.0]);
            let site_offset = [site[0] - child[0], site[1] - child[1], site[2] - child[2]];
            assert!(close(site_offset, expected_site), "{order}");
        }
    }

    #[test]
    fn parent_rotations_accumulate_down_the_chain() {
        // A turns 90° about Z, B another 90° about X: B's End Site (0, 1, 0) goes through
        // R_A · R_B: Rx90 (0, 1, 0) = (0, 0, 1), then Rz90 (0, 0, 1) = (0, 0, 1); B itself is at
        // Rz90 (1, 0, 0) = (0, 1, 0).
        let text = "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n JOINT B\n {\n  OFFSET 1 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n90 0 0 0 90 0\n";
        let motion = parse_bvh(text).unwrap();
        let positions = motion.global_positions(0);
        assert!(close(positions[0], [0.0, 0.0, 0.0]));
        assert!(close(positions[1], [0.0, 1.0, 0.0]));
        assert!(close(positions[2], [0.0, 1.0, 1.0]));
        assert!(motion.global_positions(1).is_empty());
        let rest = motion.rest_pose();
        assert!(close(rest.end_sites[0].into(), [1.0, 1.0, 0.0]));
    }

    #[test]
    fn position_channels_add_to_the_offset_on_any_joint() {
        let text = "HIERARCHY\nROOT A\n{\n OFFSET 1 1 1\n CHANNELS 2 Yposition Zrotation\n JOINT B\n {\n  OFFSET 1 0 0\n  CHANNELS 1 Xposition\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n5 90 2\n";
        let motion = parse_bvh(text).unwrap();
        let positions = motion.global_positions(0);
        assert!(close(positions[0], [1.0, 6.0, 1.0]));
        // B: A + Rz90 · (1 + 2, 0, 0) = A + (0, 3, 0).
        assert!(close(positions[1], [1.0, 9.0, 1.0]));
    }

    #[test]
    fn hand_built_motions_with_bad_indices_do_not_panic() {
        let mut motion = one_rotation("Zrotation Xrotation Yrotation", "0 0 0");
        motion.joints[0].parent = Some(7);
        motion.end_sites[0].parent = 99;
        motion.frames[0].truncate(2);
        let positions = motion.global_positions(0);
        assert_eq!(positions.len(), 3);
    }
}
