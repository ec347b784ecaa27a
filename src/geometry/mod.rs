//! Geometry of one camera: the pinhole model, floor homographies, camera calibration from a
//! floor rectangle, PnP, rotations and the least-squares solver they share. Knows nothing of
//! video, projects or windows.

pub mod calibration;
pub mod camera;
pub mod epnp;
pub mod homography;
pub mod least_squares;
pub mod rotation;
pub mod symmetric_eigen;
pub mod triangulation;

pub use camera::PinholeCamera;
