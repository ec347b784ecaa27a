//! The pose network: MediaPipe's BlazePose GHUM 3D landmark model (Bazarevsky et al.,
//! *BlazePose: On-device Real-time Body Pose tracking*, 2020; the model card "BlazePose GHUM
//! 3D"), run offline on the CPU in pure Rust through tract. Given a frame and a region about
//! the body ([`Roi`]: from the user's clicks, the solution's joints or the previous frame's
//! landmarks, as MediaPipe tracks), it gives the 33 landmarks in the image with their
//! visibility, and metric 3D points about the hips in the camera's axes.
//!
//! The layer knows images (`crate::image`) and the skeleton's joint names, nothing of video,
//! solving or the window: [`crate::motion`] turns its landmarks into 2D proposals and a 3D
//! prior of the fit, and runs it where it pays, on background threads.
//!
//! MediaPipe's person detector (`pose_detection.tflite`) is not used: it needs `DENSIFY` and
//! `DEPTH_TO_SPACE`, which tract-tflite lacks, and the annotator always has a region to look
//! in.

pub mod cache;
pub mod crop;
pub mod import;
pub mod landmarks;
pub mod model;
pub mod roi;

use thiserror::Error;

use crate::image::RgbaFrame;

pub use crop::{Crop, cut_crop};
pub use landmarks::{LANDMARKS, NetworkJoint, PoseLandmarks, decode};
pub use model::{LandmarkModel, LandmarkRunner, RawOutputs};
pub use roi::Roi;

/// Why the network gave nothing.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PoseError {
    #[error("{what}: cannot use it as the pose landmark model: {reason}")]
    Model { what: String, reason: String },
    #[error("the pose network failed: {reason}")]
    Inference { reason: String },
    #[error(
        "the region to look for the body in is outside the frame or degenerate (centre ({x:.0}, {y:.0}), side {side:.0} px)"
    )]
    RoiOutsideFrame { x: f64, y: f64, side: f64 },
}

/// The least presence for which the landmarks are taken (MediaPipe's own threshold).
pub const MIN_PRESENCE: f32 = 0.5;

/// Runs the network on frames, on one thread.
#[derive(Debug)]
pub struct PoseEstimator {
    runner: LandmarkRunner,
}

impl PoseEstimator {
    pub fn new(model: &LandmarkModel) -> Result<PoseEstimator, PoseError> {
        Ok(PoseEstimator {
            runner: model.runner()?,
        })
    }

    /// The landmarks of the body in `roi` of `frame`. A region that is degenerate or lies
    /// wholly outside the frame is an error; a crop without a person gives landmarks whose
    /// `presence` is below [`MIN_PRESENCE`].
    pub fn estimate(&mut self, frame: &RgbaFrame, roi: &Roi) -> Result<PoseLandmarks, PoseError> {
        let (w, h) = (f64::from(frame.width), f64::from(frame.height));
        let half = roi.side_px / 2.0;
        let outside = roi.centre.x + half < 0.0
            || roi.centre.y + half < 0.0
            || roi.centre.x - half > w
            || roi.centre.y - half > h;
        if !roi.is_valid() || outside || frame.width == 0 || frame.height == 0 {
            return Err(PoseError::RoiOutsideFrame {
                x: roi.centre.x,
                y: roi.centre.y,
                side: roi.side_px,
            });
        }
        let crop = cut_crop(frame, roi);
        let raw = self.runner.run(&crop)?;
        Ok(decode(&raw, roi))
    }
}
