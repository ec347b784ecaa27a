//! The human body: the default skeleton's joints and bones, poses and forward kinematics,
//! joint limits, and the key-frame fit (EPnP trunk, limb placement, bundle adjustment).

pub mod fit;
pub mod joint;
pub mod limits;
pub mod pose_prior;
pub mod posture;
pub mod robust;
pub mod skeleton;

pub use joint::Joint;
pub use skeleton::{Bone, BoneLengths, Pose};
