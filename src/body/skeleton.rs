//! The default skeleton: its bones, their lengths, a pose, and forward kinematics.
//!
//! The hierarchy is rooted at the pelvis (midway between the hip joint centres). The pelvis
//! carries the two hip joints rigidly; the chest (its own orientation, so the spine bends and
//! twists) carries the neck at the top of the trunk; the head and the clavicles hang from the
//! neck; each limb is a chain of three bones (upper arm, forearm, hand; thigh, shank, foot).
//!
//! Body frames are right-handed with x towards the actor's right, y forward (anterior) and
//! z up (superior). A pose holds the pelvis position, the pelvis and chest orientations
//! (`world_from_pelvis`, `world_from_chest`) and a unit direction in the world for every bone
//! that hangs freely (head, clavicles, limbs): with the bone lengths that fixes every joint.
//!
//! Default proportions are fractions of stature after Drillis & Contini (1966) as tabulated in
//! D. A. Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed. (2009), Fig. 4.1,
//! with the joint-centre corrections noted beside each value.

use nalgebra::{Point3, Rotation3, Vector3};

use super::joint::Joint;

/// A bone of the default skeleton, from a parent joint to a child joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Bone {
    LeftPelvis,
    RightPelvis,
    Trunk,
    Head,
    LeftClavicle,
    RightClavicle,
    LeftUpperArm,
    RightUpperArm,
    LeftForearm,
    RightForearm,
    LeftHand,
    RightHand,
    LeftThigh,
    RightThigh,
    LeftShank,
    RightShank,
    LeftFoot,
    RightFoot,
}

impl Bone {
    pub const ALL: [Bone; 18] = [
        Bone::LeftPelvis,
        Bone::RightPelvis,
        Bone::Trunk,
        Bone::Head,
        Bone::LeftClavicle,
        Bone::RightClavicle,
        Bone::LeftUpperArm,
        Bone::RightUpperArm,
        Bone::LeftForearm,
        Bone::RightForearm,
        Bone::LeftHand,
        Bone::RightHand,
        Bone::LeftThigh,
        Bone::RightThigh,
        Bone::LeftShank,
        Bone::RightShank,
        Bone::LeftFoot,
        Bone::RightFoot,
    ];
    pub const COUNT: usize = 18;

    /// The bones whose direction is free in a pose (all but the pelvis halves and the trunk,
    /// which the pelvis and chest orientations carry), in parameter order.
    pub const FREE: [Bone; 15] = [
        Bone::Head,
        Bone::LeftClavicle,
        Bone::RightClavicle,
        Bone::LeftUpperArm,
        Bone::RightUpperArm,
        Bone::LeftForearm,
        Bone::RightForearm,
        Bone::LeftHand,
        Bone::RightHand,
        Bone::LeftThigh,
        Bone::RightThigh,
        Bone::LeftShank,
        Bone::RightShank,
        Bone::LeftFoot,
        Bone::RightFoot,
    ];

    pub const fn index(self) -> usize {
        self as usize
    }

    /// The bone's name in the project file (`actors[].bone_lengths_m`) and the outputs.
    pub const fn name(self) -> &'static str {
        match self {
            Bone::LeftPelvis => "left_pelvis",
            Bone::RightPelvis => "right_pelvis",
            Bone::Trunk => "trunk",
            Bone::Head => "head",
            Bone::LeftClavicle => "left_clavicle",
            Bone::RightClavicle => "right_clavicle",
            Bone::LeftUpperArm => "left_upper_arm",
            Bone::RightUpperArm => "right_upper_arm",
            Bone::LeftForearm => "left_forearm",
            Bone::RightForearm => "right_forearm",
            Bone::LeftHand => "left_hand",
            Bone::RightHand => "right_hand",
            Bone::LeftThigh => "left_thigh",
            Bone::RightThigh => "right_thigh",
            Bone::LeftShank => "left_shank",
            Bone::RightShank => "right_shank",
            Bone::LeftFoot => "left_foot",
            Bone::RightFoot => "right_foot",
        }
    }

    /// The bone of that name.
    pub fn from_name(name: &str) -> Option<Bone> {
        Bone::ALL.iter().copied().find(|b| b.name() == name)
    }

    /// (parent joint, child joint).
    pub const fn joints(self) -> (Joint, Joint) {
        match self {
            Bone::LeftPelvis => (Joint::Pelvis, Joint::LeftHip),
            Bone::RightPelvis => (Joint::Pelvis, Joint::RightHip),
            Bone::Trunk => (Joint::Pelvis, Joint::Neck),
            Bone::Head => (Joint::Neck, Joint::Head),
            Bone::LeftClavicle => (Joint::Neck, Joint::LeftShoulder),
            Bone::RightClavicle => (Joint::Neck, Joint::RightShoulder),
            Bone::LeftUpperArm => (Joint::LeftShoulder, Joint::LeftElbow),
            Bone::RightUpperArm => (Joint::RightShoulder, Joint::RightElbow),
            Bone::LeftForearm => (Joint::LeftElbow, Joint::LeftWrist),
            Bone::RightForearm => (Joint::RightElbow, Joint::RightWrist),
            Bone::LeftHand => (Joint::LeftWrist, Joint::LeftHand),
            Bone::RightHand => (Joint::RightWrist, Joint::RightHand),
            Bone::LeftThigh => (Joint::LeftHip, Joint::LeftKnee),
            Bone::RightThigh => (Joint::RightHip, Joint::RightKnee),
            Bone::LeftShank => (Joint::LeftKnee, Joint::LeftAnkle),
            Bone::RightShank => (Joint::RightKnee, Joint::RightAnkle),
            Bone::LeftFoot => (Joint::LeftAnkle, Joint::LeftToe),
            Bone::RightFoot => (Joint::RightAnkle, Joint::RightToe),
        }
    }

    /// The bone ending at `joint` (every joint but the pelvis has one).
    pub fn ending_at(joint: Joint) -> Option<Bone> {
        Bone::ALL.iter().copied().find(|b| b.joints().1 == joint)
    }

    /// The same bone on the other side (itself for the trunk and head).
    pub const fn mirror(self) -> Bone {
        match self {
            Bone::LeftPelvis => Bone::RightPelvis,
            Bone::RightPelvis => Bone::LeftPelvis,
            Bone::LeftClavicle => Bone::RightClavicle,
            Bone::RightClavicle => Bone::LeftClavicle,
            Bone::LeftUpperArm => Bone::RightUpperArm,
            Bone::RightUpperArm => Bone::LeftUpperArm,
            Bone::LeftForearm => Bone::RightForearm,
            Bone::RightForearm => Bone::LeftForearm,
            Bone::LeftHand => Bone::RightHand,
            Bone::RightHand => Bone::LeftHand,
            Bone::LeftThigh => Bone::RightThigh,
            Bone::RightThigh => Bone::LeftThigh,
            Bone::LeftShank => Bone::RightShank,
            Bone::RightShank => Bone::LeftShank,
            Bone::LeftFoot => Bone::RightFoot,
            Bone::RightFoot => Bone::LeftFoot,
            other => other,
        }
    }

    /// Length as a fraction of stature (Drillis & Contini via Winter, Fig. 4.1).
    pub const fn stature_fraction(self) -> f64 {
        match self {
            // Hip joint centres are about 0.10 H apart (the bony hip width is 0.191 H).
            Bone::LeftPelvis | Bone::RightPelvis => 0.052,
            // Hip joint centres at about 0.50 H, C7 at about 0.82 H.
            Bone::Trunk => 0.31,
            // C7 to the centre of the head (about 0.93 H).
            Bone::Head => 0.11,
            // Shoulder joint centres about 0.21 H apart (biacromial breadth 0.259 H).
            Bone::LeftClavicle | Bone::RightClavicle => 0.105,
            Bone::LeftUpperArm | Bone::RightUpperArm => 0.186,
            Bone::LeftForearm | Bone::RightForearm => 0.146,
            // Wrist to the knuckles, about half of the 0.108 H wrist-to-fingertip.
            Bone::LeftHand | Bone::RightHand => 0.055,
            Bone::LeftThigh | Bone::RightThigh => 0.245,
            Bone::LeftShank | Bone::RightShank => 0.246,
            // Ankle centre (0.039 H above the floor) to the ball of the foot.
            Bone::LeftFoot | Bone::RightFoot => 0.10,
        }
    }

    /// The direction of the bone in its parent body frame at rest (standing, arms down).
    pub fn rest_direction(self) -> Vector3<f64> {
        match self {
            Bone::LeftPelvis | Bone::LeftClavicle => -Vector3::x(),
            Bone::RightPelvis | Bone::RightClavicle => Vector3::x(),
            Bone::Trunk | Bone::Head => Vector3::z(),
            Bone::LeftFoot | Bone::RightFoot => Vector3::new(0.0, 0.92, -0.39).normalize(),
            _ => -Vector3::z(),
        }
    }
}

/// The length of every bone of one actor, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoneLengths(pub [f64; Bone::COUNT]);

impl BoneLengths {
    /// The default proportions for a stature.
    pub fn for_stature(stature_m: f64) -> Self {
        BoneLengths(Bone::ALL.map(|b| b.stature_fraction() * stature_m))
    }

    pub fn get(&self, bone: Bone) -> f64 {
        self.0[bone.index()]
    }
}

/// Height of the ankle joint centre above the floor when standing, as a fraction of stature.
pub const ANKLE_HEIGHT_FRACTION: f64 = 0.039;

/// One pose of an actor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// The pelvis (root) position in the world, metres.
    pub pelvis_position: Point3<f64>,
    /// `world_from_pelvis`.
    pub pelvis: Rotation3<f64>,
    /// `world_from_chest`.
    pub chest: Rotation3<f64>,
    /// Unit direction in the world of each bone in [`Bone::FREE`] order.
    pub free_directions: [Vector3<f64>; 15],
}

impl Pose {
    /// Standing at rest at `pelvis_position`, facing `heading` (a rotation about world Z).
    pub fn rest(pelvis_position: Point3<f64>, heading: Rotation3<f64>) -> Self {
        let free_directions = Bone::FREE.map(|bone| heading * bone.rest_direction());
        Pose {
            pelvis_position,
            pelvis: heading,
            chest: heading,
            free_directions,
        }
    }

    /// The world direction of any bone.
    pub fn direction(&self, bone: Bone) -> Vector3<f64> {
        match bone {
            Bone::LeftPelvis | Bone::RightPelvis => self.pelvis * bone.rest_direction(),
            Bone::Trunk => self.chest * Vector3::z(),
            _ => {
                let index = Bone::FREE.iter().position(|b| *b == bone).unwrap_or(0);
                self.free_directions[index]
            }
        }
    }

    /// Sets the direction of a free bone (ignored for the pelvis halves and the trunk).
    pub fn set_direction(&mut self, bone: Bone, direction: Vector3<f64>) {
        if let Some(index) = Bone::FREE.iter().position(|b| *b == bone) {
            self.free_directions[index] = direction;
        }
    }

    /// Forward kinematics: every joint's world position, indexed by [`Joint::index`].
    pub fn joint_positions(&self, lengths: &BoneLengths) -> [Point3<f64>; Joint::COUNT] {
        let mut positions = [self.pelvis_position; Joint::COUNT];
        // Bone::ALL is in an order where every parent joint comes before its children.
        for bone in Bone::ALL {
            let (parent, child) = bone.joints();
            positions[child.index()] =
                positions[parent.index()] + self.direction(bone) * lengths.get(bone);
        }
        positions
    }
}

/// The pose and per-bone lengths that best represent measured joint positions (a motion
/// capture's, for experiments): every bone along its measured direction; the pelvis frame's x
/// towards the right hip and z towards the neck (orthogonalized), the chest's z towards the
/// neck and x towards the right shoulder. `None` where the joints are degenerate.
pub fn pose_from_joints(joints: &[Point3<f64>; Joint::COUNT]) -> Option<Pose> {
    let at = |j: Joint| joints[j.index()];
    let frame = |x: Vector3<f64>, z: Vector3<f64>| -> Option<Rotation3<f64>> {
        let z = z.try_normalize(1e-9)?;
        let x = (x - z * x.dot(&z)).try_normalize(1e-9)?;
        let y = z.cross(&x);
        Some(Rotation3::from_matrix_unchecked(
            nalgebra::Matrix3::from_columns(&[x, y, z]),
        ))
    };
    let up = at(Joint::Neck) - at(Joint::Pelvis);
    let hips = at(Joint::RightHip) - at(Joint::LeftHip);
    let shoulders = at(Joint::RightShoulder) - at(Joint::LeftShoulder);
    // The pelvis: x along the hips exactly, z the trunk made perpendicular to it.
    let x = hips.try_normalize(1e-9)?;
    let z = (up - x * up.dot(&x)).try_normalize(1e-9)?;
    let pelvis =
        Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, z.cross(&x), z]));
    let chest = frame(shoulders, up)?;
    let mut free_directions = [Vector3::z(); 15];
    for (slot, bone) in free_directions.iter_mut().zip(Bone::FREE) {
        let (a, b) = bone.joints();
        *slot = (at(b) - at(a)).try_normalize(1e-9)?;
    }
    Some(Pose {
        pelvis_position: at(Joint::Pelvis),
        pelvis,
        chest,
        free_directions,
    })
}

/// The mean length of every bone over sets of measured joint positions.
pub fn lengths_from_joints(frames: &[[Point3<f64>; Joint::COUNT]]) -> BoneLengths {
    BoneLengths(Bone::ALL.map(|bone| {
        let (a, b) = bone.joints();
        frames
            .iter()
            .map(|j| (j[b.index()] - j[a.index()]).norm())
            .sum::<f64>()
            / frames.len().max(1) as f64
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rest_pose_stands_upright_with_the_left_side_on_the_left() {
        let lengths = BoneLengths::for_stature(1.70);
        let pelvis = Point3::new(0.0, 0.0, 0.53 * 1.70 - 0.039 * 1.70 + 0.039 * 1.70);
        let pose = Pose::rest(pelvis, Rotation3::identity());
        let joints = pose.joint_positions(&lengths);
        // Facing +Y with x to the right: the left side has negative x.
        assert!(joints[Joint::LeftShoulder.index()].x < 0.0);
        assert!(joints[Joint::RightHip.index()].x > 0.0);
        assert!(joints[Joint::Head.index()].z > joints[Joint::Neck.index()].z);
        assert!(joints[Joint::LeftToe.index()].y > joints[Joint::LeftAnkle.index()].y);
        let leg = lengths.get(Bone::LeftThigh) + lengths.get(Bone::LeftShank);
        let ankle = joints[Joint::LeftAnkle.index()];
        assert!((pelvis.z - ankle.z - leg).abs() < 1e-12);
        for bone in Bone::ALL {
            let (p, c) = bone.joints();
            let length = (joints[c.index()] - joints[p.index()]).norm();
            assert!((length - lengths.get(bone)).abs() < 1e-12, "{bone:?}");
            assert_eq!(bone.mirror().mirror(), bone);
            assert_eq!(Bone::ending_at(c), Some(bone));
        }
        // The proportions stack up to about the stature.
        let top = lengths.get(Bone::LeftShank)
            + lengths.get(Bone::LeftThigh)
            + lengths.get(Bone::Trunk)
            + lengths.get(Bone::Head)
            + (0.039 + 0.06) * 1.70;
        assert!((top - 1.70).abs() < 0.05 * 1.70, "{top}");
    }
}
