//! BVH export (spec "Outputs of solve", BVH): one file per actor, the hierarchy of the
//! default skeleton with the actor's estimated bone lengths, a root position and all three
//! rotation channels on every joint, every frame of the clip.
//!
//! **Axes and units.** BVH X = world X, BVH Y = world Z (up), BVH Z = −world Y, so Blender's
//! default import (forward −Z, up Y) puts the motion back in the world frame; centimetres by
//! default. Channel order `Zrotation Xrotation Yrotation` means the local rotation is
//! R = Rz·Rx·Ry about the parent's axes (the convention of Blender's importer and of
//! [`crate::bvh`]).
//!
//! **Hierarchy.** Every joint of [`Joint::ALL`] is a BVH joint of the same name placed at that
//! joint, so a bone's head is its joint. Three helper joints carry rotations the posing
//! features cannot: `spine` (at the pelvis: the chest's orientation, which bends and twists
//! the trunk independently of the hips) and `left_clavicle` / `right_clavicle` (at the neck:
//! each clavicle's own direction, the neck joint orienting the head). Each End Site continues
//! its bone by a fraction of its length.
//!
//! **Rest pose.** A T-pose facing BVH +Z (arms horizontal and lateral, legs straight down,
//! feet forward), or an A-pose with the arms 45° below horizontal ([`RestPose`]).
//!
//! **Rotations.** On the first frame each joint's global rotation is the smallest rotation
//! that takes its child's rest offset, as carried by the parent's global rotation, onto the
//! bone's direction (the pelvis and the chest take their full orientation from the pose); on
//! every later frame it is the previous frame's local rotation, carried by the parent, turned
//! by the smallest rotation that aims the bone. So the channels change as little as the
//! motion allows from frame to frame, even through a folded elbow.
//! Euler angles are chosen per frame, between the two ZXY solutions and every 360° turn, as
//! those nearest to the previous frame's, so no channel jumps by 360°.

use std::fmt::Write;

use nalgebra::{Matrix3, Point3, Rotation3, Unit, Vector3};

use crate::body::{Bone, BoneLengths, Joint, Pose};
use crate::motion::ActorSolution;

/// The rest pose the rotations are relative to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RestPose {
    /// Arms horizontal, pointing sideways.
    #[default]
    TPose,
    /// Arms 45° below horizontal.
    APose,
}

/// Length unit of the offsets and root positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BvhUnit {
    #[default]
    Centimetres,
    Metres,
}

impl BvhUnit {
    pub const fn per_metre(self) -> f64 {
        match self {
            BvhUnit::Centimetres => 100.0,
            BvhUnit::Metres => 1.0,
        }
    }
}

/// How to write a BVH file.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BvhSettings {
    pub unit: BvhUnit,
    pub rest: RestPose,
}

/// One joint of the exported hierarchy.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Node {
    name: &'static str,
    /// Index of the parent node (None for the root).
    parent: Option<usize>,
    /// The bone from this node's parent to this node, if it is a bone of the skeleton
    /// (the helper nodes sit at their parent).
    bone: Option<Bone>,
    /// What orients this node: the bone to its one child, or a body frame.
    orientation: Orientation,
    /// Fraction of `end_bone`'s length the End Site continues it (for leaf nodes).
    end_site: Option<(Bone, f64)>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Orientation {
    /// The pose's pelvis orientation.
    Pelvis,
    /// The pose's chest orientation.
    Chest,
    /// The smallest rotation that aims the child bone along its direction.
    Aim(Bone),
    /// The parent's rotation (a leaf).
    Parent,
}

const fn node(
    name: &'static str,
    parent: Option<usize>,
    bone: Option<Bone>,
    orientation: Orientation,
) -> Node {
    Node {
        name,
        parent,
        bone,
        orientation,
        end_site: None,
    }
}

/// The hierarchy, in depth-first order (the order BVH writes joints and channels).
fn hierarchy() -> Vec<Node> {
    use Orientation::*;
    let mut nodes = Vec::with_capacity(22);
    let mut push = |n: Node| {
        nodes.push(n);
        nodes.len() - 1
    };
    let pelvis = push(node("pelvis", None, None, Pelvis));
    for (hip, knee, ankle, toe, pelvis_bone, thigh, shank, foot) in [
        (
            Joint::LeftHip,
            Joint::LeftKnee,
            Joint::LeftAnkle,
            Joint::LeftToe,
            Bone::LeftPelvis,
            Bone::LeftThigh,
            Bone::LeftShank,
            Bone::LeftFoot,
        ),
        (
            Joint::RightHip,
            Joint::RightKnee,
            Joint::RightAnkle,
            Joint::RightToe,
            Bone::RightPelvis,
            Bone::RightThigh,
            Bone::RightShank,
            Bone::RightFoot,
        ),
    ] {
        let h = push(node(
            hip.name(),
            Some(pelvis),
            Some(pelvis_bone),
            Aim(thigh),
        ));
        let k = push(node(knee.name(), Some(h), Some(thigh), Aim(shank)));
        let a = push(node(ankle.name(), Some(k), Some(shank), Aim(foot)));
        let mut t = node(toe.name(), Some(a), Some(foot), Parent);
        t.end_site = Some((foot, 0.25));
        push(t);
    }
    let spine = push(node("spine", Some(pelvis), None, Chest));
    let neck = push(node(
        Joint::Neck.name(),
        Some(spine),
        Some(Bone::Trunk),
        Aim(Bone::Head),
    ));
    let mut head = node(Joint::Head.name(), Some(neck), Some(Bone::Head), Parent);
    head.end_site = Some((Bone::Head, 1.0));
    push(head);
    for (clavicle_name, shoulder, elbow, wrist, hand, clavicle, upper, fore, hand_bone) in [
        (
            "left_clavicle",
            Joint::LeftShoulder,
            Joint::LeftElbow,
            Joint::LeftWrist,
            Joint::LeftHand,
            Bone::LeftClavicle,
            Bone::LeftUpperArm,
            Bone::LeftForearm,
            Bone::LeftHand,
        ),
        (
            "right_clavicle",
            Joint::RightShoulder,
            Joint::RightElbow,
            Joint::RightWrist,
            Joint::RightHand,
            Bone::RightClavicle,
            Bone::RightUpperArm,
            Bone::RightForearm,
            Bone::RightHand,
        ),
    ] {
        let c = push(node(clavicle_name, Some(neck), None, Aim(clavicle)));
        let s = push(node(shoulder.name(), Some(c), Some(clavicle), Aim(upper)));
        let e = push(node(elbow.name(), Some(s), Some(upper), Aim(fore)));
        let w = push(node(wrist.name(), Some(e), Some(fore), Aim(hand_bone)));
        let mut h = node(hand.name(), Some(w), Some(hand_bone), Parent);
        h.end_site = Some((hand_bone, 0.5));
        push(h);
    }
    nodes
}

/// The direction of a bone at rest, in world axes (the body faces world −Y, BVH +Z).
fn rest_direction_in_world(bone: Bone, rest: RestPose) -> Vector3<f64> {
    // Body frame (x right, y forward, z up) facing world −Y: right is world −X.
    let world_from_body = Matrix3::new(-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0);
    let arm_down = match rest {
        RestPose::TPose => 0.0,
        RestPose::APose => std::f64::consts::FRAC_PI_4,
    };
    let (s, c) = arm_down.sin_cos();
    let in_body = match bone {
        Bone::LeftUpperArm | Bone::LeftForearm | Bone::LeftHand => Vector3::new(-c, 0.0, -s),
        Bone::RightUpperArm | Bone::RightForearm | Bone::RightHand => Vector3::new(c, 0.0, -s),
        Bone::LeftFoot | Bone::RightFoot => Vector3::y(),
        other => other.rest_direction(),
    };
    world_from_body * in_body
}

/// The rotation from world axes to BVH axes (X, Z, −Y).
fn bvh_from_world() -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0)
}

/// The smallest rotation taking unit `from` onto unit `to` (a half turn about an axis
/// perpendicular to `from` when they are opposite). The angle comes from atan2 of the cross
/// and dot products, never from an `acos` that rounding can push past 1 (NaN).
fn smallest_rotation(from: &Vector3<f64>, to: &Vector3<f64>) -> Rotation3<f64> {
    let cross = from.cross(to);
    let sine = cross.norm();
    let cosine = from.dot(to);
    if sine > 1e-12 {
        return Rotation3::from_axis_angle(&Unit::new_unchecked(cross / sine), sine.atan2(cosine));
    }
    if cosine > 0.0 {
        return Rotation3::identity();
    }
    let helper = if from.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let axis = Unit::new_normalize(from.cross(&helper));
    Rotation3::from_axis_angle(&axis, std::f64::consts::PI)
}

/// ZXY Euler angles (degrees) of R = Rz(z)·Rx(x)·Ry(y): both solutions, as (z, x, y).
fn euler_zxy_solutions(r: &Matrix3<f64>) -> [[f64; 3]; 2] {
    let x = r[(2, 1)].clamp(-1.0, 1.0).asin();
    let (z, y) = if (r[(2, 1)].abs() - 1.0).abs() < 1e-12 {
        // Gimbal lock: only z − y (x = +90°) or z + y (x = −90°) is defined; put it in z.
        (r[(1, 0)].atan2(r[(0, 0)]), 0.0)
    } else {
        ((-r[(0, 1)]).atan2(r[(1, 1)]), (-r[(2, 0)]).atan2(r[(2, 2)]))
    };
    let first = [z.to_degrees(), x.to_degrees(), y.to_degrees()];
    let second = [first[0] + 180.0, 180.0 - first[1], first[2] + 180.0];
    [first, second]
}

/// `angle` plus the multiple of 360° that brings it nearest to `previous`.
fn unwrap_near(angle: f64, previous: f64) -> f64 {
    angle - 360.0 * ((angle - previous) / 360.0).round()
}

/// The Euler solution of `r` nearest to `previous` (each angle unwrapped towards it), or the
/// one with the smaller |x| when there is no previous frame.
fn continuous_euler_zxy(r: &Matrix3<f64>, previous: Option<[f64; 3]>) -> [f64; 3] {
    let solutions = euler_zxy_solutions(r);
    match previous {
        None => {
            let [a, b] = solutions.map(|s| s.map(|v| unwrap_near(v, 0.0)));
            if a[1].abs() <= b[1].abs() { a } else { b }
        }
        Some(p) => {
            let candidates = solutions.map(|s| {
                let u = [
                    unwrap_near(s[0], p[0]),
                    unwrap_near(s[1], p[1]),
                    unwrap_near(s[2], p[2]),
                ];
                let distance: f64 = (0..3).map(|i| (u[i] - p[i]).powi(2)).sum();
                (u, distance)
            });
            if candidates[0].1 <= candidates[1].1 {
                candidates[0].0
            } else {
                candidates[1].0
            }
        }
    }
}

/// Every node's global rotation (world axes, relative to the rest pose) in one pose. With
/// `previous_locals` (the local rotations of the frame before), each aimed joint starts from
/// its previous local rotation and turns by the smallest rotation that aims its bone: the
/// local rotations then change as little as possible from frame to frame, even where the
/// bone passes close to the opposite of its parent (a folded elbow), where the smallest
/// rotation from the parent alone would swing its axis around.
fn global_rotations(
    nodes: &[Node],
    pose: &Pose,
    rest: RestPose,
    previous_locals: Option<&[Rotation3<f64>]>,
) -> Vec<Rotation3<f64>> {
    // The rest pose's body frame in the world (facing −Y).
    let world_from_rest_body = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
    let mut rotations: Vec<Rotation3<f64>> = Vec::with_capacity(nodes.len());
    for (index, n) in nodes.iter().enumerate() {
        let parent = n
            .parent
            .and_then(|p| rotations.get(p).copied())
            .unwrap_or_else(Rotation3::identity);
        let rotation = match n.orientation {
            Orientation::Pelvis => pose.pelvis * world_from_rest_body.inverse(),
            Orientation::Chest => pose.chest * world_from_rest_body.inverse(),
            Orientation::Parent => parent,
            Orientation::Aim(bone) => {
                let start = match previous_locals.and_then(|l| l.get(index)) {
                    Some(local) => parent * local,
                    None => parent,
                };
                let carried = start * rest_direction_in_world(bone, rest);
                let direction = pose.direction(bone);
                let norm = direction.norm();
                let mut aimed = if norm.is_finite() && norm > 0.0 {
                    smallest_rotation(&carried, &(direction / norm)) * start
                } else {
                    start
                };
                // Products of many rotations drift from orthonormal; keep them exact.
                if aimed.matrix().iter().all(|v| v.is_finite()) {
                    aimed.renormalize();
                }
                aimed
            }
        };
        rotations.push(rotation);
    }
    rotations
}

/// A file name stem for an actor's BVH (`<stem>.bvh`): the actor id with every character
/// but letters, digits, `-` and `_` replaced by `_`, so that no id can name another folder.
pub fn bvh_file_stem(actor_id: &str) -> String {
    let mut stem: String = actor_id
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if stem.is_empty() {
        stem.push_str("actor");
    }
    stem
}

/// The BVH text of one actor over every frame of its solution.
pub fn actor_bvh(actor: &ActorSolution, fps: f64, settings: &BvhSettings) -> String {
    let poses: Vec<Pose> = actor.poses.iter().map(|(pose, _)| *pose).collect();
    bvh_text(&poses, &actor.fit.lengths, fps, settings)
}

/// The BVH text of a sequence of poses with one set of bone lengths.
pub fn bvh_text(poses: &[Pose], lengths: &BoneLengths, fps: f64, settings: &BvhSettings) -> String {
    let nodes = hierarchy();
    let scale = settings.unit.per_metre();
    let to_bvh = bvh_from_world();
    let offset_of = |bone: Option<Bone>, fraction: f64| -> Vector3<f64> {
        match bone {
            Some(b) => {
                to_bvh
                    * rest_direction_in_world(b, settings.rest)
                    * (lengths.get(b) * fraction * scale)
            }
            None => Vector3::zeros(),
        }
    };

    let mut text = String::with_capacity(2048 + poses.len() * nodes.len() * 30);
    text.push_str("HIERARCHY\n");
    // Depth-first writing: close the braces of finished subtrees before each node.
    let mut open: Vec<usize> = Vec::new();
    for (index, n) in nodes.iter().enumerate() {
        while let Some(&top) = open.last() {
            if Some(top) == n.parent {
                break;
            }
            open.pop();
            let _ = writeln!(text, "{}}}", "\t".repeat(open.len()));
        }
        let indent = "\t".repeat(open.len());
        let offset = offset_of(n.bone, 1.0);
        if n.parent.is_none() {
            let _ = writeln!(text, "{indent}ROOT {}", n.name);
        } else {
            let _ = writeln!(text, "{indent}JOINT {}", n.name);
        }
        let _ = writeln!(text, "{indent}{{");
        let _ = writeln!(
            text,
            "{indent}\tOFFSET {:.6} {:.6} {:.6}",
            offset.x, offset.y, offset.z
        );
        if n.parent.is_none() {
            let _ = writeln!(
                text,
                "{indent}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
            );
        } else {
            let _ = writeln!(text, "{indent}\tCHANNELS 3 Zrotation Xrotation Yrotation");
        }
        if let Some((bone, fraction)) = n.end_site {
            let site = offset_of(Some(bone), fraction);
            let _ = writeln!(text, "{indent}\tEnd Site");
            let _ = writeln!(text, "{indent}\t{{");
            let _ = writeln!(
                text,
                "{indent}\t\tOFFSET {:.6} {:.6} {:.6}",
                site.x, site.y, site.z
            );
            let _ = writeln!(text, "{indent}\t}}");
        }
        open.push(index);
    }
    while open.pop().is_some() {
        let _ = writeln!(text, "{}}}", "\t".repeat(open.len()));
    }

    let frame_time = if fps.is_finite() && fps > 0.0 {
        1.0 / fps
    } else {
        1.0 / 30.0
    };
    let _ = writeln!(
        text,
        "MOTION\nFrames: {}\nFrame Time: {frame_time:.8}",
        poses.len()
    );
    let mut previous: Vec<Option<[f64; 3]>> = vec![None; nodes.len()];
    let mut previous_locals: Option<Vec<Rotation3<f64>>> = None;
    for pose in poses {
        let globals = global_rotations(&nodes, pose, settings.rest, previous_locals.as_deref());
        let locals: Vec<Rotation3<f64>> = nodes
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let parent = n
                    .parent
                    .and_then(|p| globals.get(p).copied())
                    .unwrap_or_else(Rotation3::identity);
                parent.inverse() * globals[i]
            })
            .collect();
        let root = to_bvh * pose.pelvis_position.coords * scale;
        let _ = write!(text, "{:.5} {:.5} {:.5}", root.x, root.y, root.z);
        for (local, previous) in locals.iter().zip(previous.iter_mut()) {
            let local = to_bvh * local.matrix() * to_bvh.transpose();
            let angles = continuous_euler_zxy(&local, *previous);
            *previous = Some(angles);
            let _ = write!(text, " {:.5} {:.5} {:.5}", angles[0], angles[1], angles[2]);
        }
        text.push('\n');
        previous_locals = Some(locals);
    }
    text
}

/// The BVH joint names in file order (posing features and helper joints).
pub fn joint_names() -> Vec<&'static str> {
    hierarchy().iter().map(|n| n.name).collect()
}

/// World position (metres) of each posing feature given by the BVH hierarchy and rotations of
/// one pose: the same forward kinematics a BVH reader does, for tests and checks.
pub fn joints_through_bvh(
    pose: &Pose,
    lengths: &BoneLengths,
    rest: RestPose,
) -> [Point3<f64>; Joint::COUNT] {
    let nodes = hierarchy();
    let globals = global_rotations(&nodes, pose, rest, None);
    let mut positions: Vec<Point3<f64>> = Vec::with_capacity(nodes.len());
    for n in &nodes {
        let p = match n.parent {
            None => pose.pelvis_position,
            Some(parent) => {
                let offset = n
                    .bone
                    .map(|b| rest_direction_in_world(b, rest) * lengths.get(b))
                    .unwrap_or_else(Vector3::zeros);
                positions[parent] + globals[parent] * offset
            }
        };
        positions.push(p);
    }
    let mut joints = [pose.pelvis_position; Joint::COUNT];
    for joint in Joint::ALL {
        if let Some(i) = nodes.iter().position(|n| n.name == joint.name()) {
            joints[joint.index()] = positions[i];
        }
    }
    joints
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::parse_bvh;
    use rand::rngs::SmallRng;
    use rand::{Rng, SeedableRng};

    #[test]
    fn file_stems_cannot_leave_the_folder() {
        assert_eq!(bvh_file_stem("subject"), "subject");
        assert_eq!(bvh_file_stem("../../etc/passwd"), "______etc_passwd");
        assert_eq!(bvh_file_stem(".hidden"), "_hidden");
        assert_eq!(bvh_file_stem("a/b\\c"), "a_b_c");
        assert_eq!(bvh_file_stem(""), "actor");
        assert_eq!(bvh_file_stem("jugador-7_ñ"), "jugador-7_ñ");
    }

    fn random_unit(rng: &mut SmallRng) -> Vector3<f64> {
        loop {
            let v = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            let n = v.norm();
            if n > 0.1 && n < 1.0 {
                return v / n;
            }
        }
    }

    fn random_rotation(rng: &mut SmallRng) -> Rotation3<f64> {
        let axis = Unit::new_normalize(random_unit(rng));
        Rotation3::from_axis_angle(&axis, rng.random_range(-3.1..3.1))
    }

    fn random_pose(rng: &mut SmallRng) -> Pose {
        let mut pose = Pose::rest(
            Point3::new(
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(0.5..1.2),
            ),
            random_rotation(rng),
        );
        pose.chest = random_rotation(rng);
        for d in &mut pose.free_directions {
            *d = random_unit(rng);
        }
        pose
    }

    #[test]
    fn the_hierarchy_reproduces_every_joint_of_any_pose() {
        let mut rng = SmallRng::seed_from_u64(7);
        let lengths = BoneLengths::for_stature(1.63);
        for _ in 0..200 {
            let pose = random_pose(&mut rng);
            let expected = pose.joint_positions(&lengths);
            for rest in [RestPose::TPose, RestPose::APose] {
                let through = joints_through_bvh(&pose, &lengths, rest);
                for joint in Joint::ALL {
                    let error = (through[joint.index()] - expected[joint.index()]).norm();
                    assert!(error < 1e-9, "{joint:?} {rest:?} off by {error} m");
                }
            }
        }
    }

    #[test]
    fn euler_zxy_solutions_rebuild_the_rotation() {
        let mut rng = SmallRng::seed_from_u64(3);
        let axis = |i: usize, deg: f64| crate::bvh::axis_rotation(i, deg);
        for _ in 0..500 {
            let r = random_rotation(&mut rng);
            for [z, x, y] in euler_zxy_solutions(r.matrix()) {
                let rebuilt = axis(2, z) * axis(0, x) * axis(1, y);
                assert!((rebuilt.matrix() - r.matrix()).norm() < 1e-9);
            }
        }
    }

    #[test]
    fn a_turning_root_never_jumps_by_a_full_turn() {
        let lengths = BoneLengths::for_stature(1.70);
        // Three full turns about the vertical, 5° per frame.
        let poses: Vec<Pose> = (0..216)
            .map(|i| {
                let heading =
                    Rotation3::from_axis_angle(&Vector3::z_axis(), (5.0 * i as f64).to_radians());
                Pose::rest(Point3::new(0.0, 0.0, 0.95), heading)
            })
            .collect();
        let text = bvh_text(&poses, &lengths, 30.0, &BvhSettings::default());
        let motion = parse_bvh(&text).unwrap();
        let frames = &motion.frames;
        for pair in frames.windows(2) {
            for (a, b) in pair[0].iter().zip(&pair[1]).skip(3) {
                assert!((a - b).abs() < 10.0, "a channel jumps from {a} to {b}");
            }
        }
        // The root's yaw (BVH Yrotation) accumulates: 3 turns = 1080° − 5°.
        let yaw_last = frames[frames.len() - 1][5] - frames[0][5];
        assert!((yaw_last.abs() - 1075.0).abs() < 1e-6, "{yaw_last}");
    }

    #[test]
    fn our_reader_gets_back_every_joint_from_the_written_file() {
        let mut rng = SmallRng::seed_from_u64(11);
        let lengths = BoneLengths::for_stature(1.58);
        let poses: Vec<Pose> = (0..20).map(|_| random_pose(&mut rng)).collect();
        for unit in [BvhUnit::Centimetres, BvhUnit::Metres] {
            let settings = BvhSettings {
                unit,
                rest: RestPose::TPose,
            };
            let text = bvh_text(&poses, &lengths, 25.0, &settings);
            let motion = parse_bvh(&text).unwrap();
            assert_eq!(motion.frame_count(), 20);
            assert!((motion.frame_time - 0.04).abs() < 1e-9);
            for (frame, pose) in poses.iter().enumerate() {
                let read = motion.pose_from_values(&motion.frames[frame]);
                let expected = pose.joint_positions(&lengths);
                for joint in Joint::ALL {
                    let i = motion.joint_index(joint.name()).unwrap();
                    let p = read.joints[i] / unit.per_metre();
                    // BVH (X, Y, Z) = world (X, Z, −Y).
                    let world = Point3::new(p.x, -p.z, p.y);
                    let error = (world - expected[joint.index()]).norm();
                    assert!(error < 1e-4, "frame {frame} {joint:?}: {error} m");
                }
            }
        }
    }
}
