//! The human body: the default skeleton's joints (and, as the fit lands, its hierarchy,
//! forward kinematics, limb IK, joint limits and the key-frame fit).

pub mod joint;

pub use joint::Joint;
