//! The posing features of the default skeleton (spec: "Joint names of the default skeleton").
//!
//! A [`Joint`] is a named point of the body that the user can click in an image. The 14
//! posing features are always part of the skeleton; `neck`, the toes and the hands are
//! optional markers that the fit estimates where they are not clicked.

use std::fmt;

/// A posing feature of the default skeleton.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Joint {
    Pelvis,
    LeftHip,
    RightHip,
    LeftKnee,
    RightKnee,
    LeftAnkle,
    RightAnkle,
    LeftShoulder,
    RightShoulder,
    LeftElbow,
    RightElbow,
    LeftWrist,
    RightWrist,
    Head,
    Neck,
    LeftToe,
    RightToe,
    LeftHand,
    RightHand,
}

impl Joint {
    /// Every joint of the default skeleton, the 14 posing features first.
    pub const ALL: [Joint; 19] = [
        Joint::Pelvis,
        Joint::LeftHip,
        Joint::RightHip,
        Joint::LeftKnee,
        Joint::RightKnee,
        Joint::LeftAnkle,
        Joint::RightAnkle,
        Joint::LeftShoulder,
        Joint::RightShoulder,
        Joint::LeftElbow,
        Joint::RightElbow,
        Joint::LeftWrist,
        Joint::RightWrist,
        Joint::Head,
        Joint::Neck,
        Joint::LeftToe,
        Joint::RightToe,
        Joint::LeftHand,
        Joint::RightHand,
    ];

    /// The 14 posing features (the joints that are not optional markers), in [`Joint::ALL`]
    /// order.
    pub const POSING_FEATURES: [Joint; 14] = [
        Joint::Pelvis,
        Joint::LeftHip,
        Joint::RightHip,
        Joint::LeftKnee,
        Joint::RightKnee,
        Joint::LeftAnkle,
        Joint::RightAnkle,
        Joint::LeftShoulder,
        Joint::RightShoulder,
        Joint::LeftElbow,
        Joint::RightElbow,
        Joint::LeftWrist,
        Joint::RightWrist,
        Joint::Head,
    ];

    /// Number of joints in [`Joint::ALL`].
    pub const COUNT: usize = 19;

    /// The name used in the project file and every output.
    pub const fn name(self) -> &'static str {
        match self {
            Joint::Pelvis => "pelvis",
            Joint::LeftHip => "left_hip",
            Joint::RightHip => "right_hip",
            Joint::LeftKnee => "left_knee",
            Joint::RightKnee => "right_knee",
            Joint::LeftAnkle => "left_ankle",
            Joint::RightAnkle => "right_ankle",
            Joint::LeftShoulder => "left_shoulder",
            Joint::RightShoulder => "right_shoulder",
            Joint::LeftElbow => "left_elbow",
            Joint::RightElbow => "right_elbow",
            Joint::LeftWrist => "left_wrist",
            Joint::RightWrist => "right_wrist",
            Joint::Head => "head",
            Joint::Neck => "neck",
            Joint::LeftToe => "left_toe",
            Joint::RightToe => "right_toe",
            Joint::LeftHand => "left_hand",
            Joint::RightHand => "right_hand",
        }
    }

    /// The joint of that name, or `None` for a name the default skeleton does not have.
    pub fn from_name(name: &str) -> Option<Joint> {
        Joint::ALL
            .iter()
            .copied()
            .find(|joint| joint.name() == name)
    }

    /// Index of this joint in [`Joint::ALL`].
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Whether this joint is one of the optional markers (neck, toes, hands).
    pub const fn is_optional(self) -> bool {
        matches!(
            self,
            Joint::Neck | Joint::LeftToe | Joint::RightToe | Joint::LeftHand | Joint::RightHand
        )
    }

    /// The parent a `depth` hint refers to (spec table). Shoulders and head refer to `neck`
    /// when the neck is marked in that key-frame, else to `pelvis`; `neck_marked` says which.
    pub fn depth_parent(self, neck_marked: bool) -> Option<Joint> {
        let upper = if neck_marked {
            Joint::Neck
        } else {
            Joint::Pelvis
        };
        match self {
            Joint::Pelvis => None,
            Joint::LeftHip | Joint::RightHip | Joint::Neck => Some(Joint::Pelvis),
            Joint::LeftKnee => Some(Joint::LeftHip),
            Joint::RightKnee => Some(Joint::RightHip),
            Joint::LeftAnkle => Some(Joint::LeftKnee),
            Joint::RightAnkle => Some(Joint::RightKnee),
            Joint::LeftShoulder | Joint::RightShoulder | Joint::Head => Some(upper),
            Joint::LeftElbow => Some(Joint::LeftShoulder),
            Joint::RightElbow => Some(Joint::RightShoulder),
            Joint::LeftWrist => Some(Joint::LeftElbow),
            Joint::RightWrist => Some(Joint::RightElbow),
            Joint::LeftToe => Some(Joint::LeftAnkle),
            Joint::RightToe => Some(Joint::RightAnkle),
            Joint::LeftHand => Some(Joint::LeftWrist),
            Joint::RightHand => Some(Joint::RightWrist),
        }
    }
}

impl fmt::Display for Joint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_indices_match_order() {
        for (index, joint) in Joint::ALL.iter().enumerate() {
            assert_eq!(Joint::from_name(joint.name()), Some(*joint));
            assert_eq!(joint.index(), index);
        }
        assert_eq!(Joint::from_name("left_elbw"), None);
        let posing: Vec<Joint> = Joint::ALL
            .iter()
            .copied()
            .filter(|j| !j.is_optional())
            .collect();
        assert_eq!(posing, Joint::POSING_FEATURES);
    }

    #[test]
    fn depth_parent_follows_the_spec_table() {
        assert_eq!(Joint::Head.depth_parent(true), Some(Joint::Neck));
        assert_eq!(Joint::Head.depth_parent(false), Some(Joint::Pelvis));
        assert_eq!(Joint::LeftWrist.depth_parent(false), Some(Joint::LeftElbow));
        assert_eq!(Joint::Pelvis.depth_parent(true), None);
    }
}
