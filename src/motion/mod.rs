//! The whole clip: cameras for every frame (and, as the fit lands, poses), from a project.
//! [`solve_project`] is the one solving function that both the headless `solve` command and
//! the window run.

pub mod cameras;

use thiserror::Error;

use crate::geometry::calibration::CalibrationError;
use crate::project::{ClipInfo, Project};

pub use cameras::{CameraSource, FrameCamera};

/// Why a project could not be solved. Each names the key-frame at fault.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SolveError {
    #[error("camera calibration failed")]
    Calibration {
        #[source]
        source: CalibrationError,
    },
    #[error(
        "key-frame {frame}: a moving camera needs the floor rectangle's corners in every key-frame"
    )]
    MissingFloor { frame: u64 },
}

impl SolveError {
    /// The key-frame at fault, when there is one (for the window to show it there).
    pub fn frame(&self) -> Option<u64> {
        match self {
            SolveError::MissingFloor { frame } => Some(*frame),
            SolveError::Calibration { source } => source.frame(),
        }
    }
}

/// Everything solved for a clip.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// One camera per frame, in frame order.
    pub cameras: Vec<FrameCamera>,
}

/// Solves a validated project over its whole clip.
pub fn solve_project(project: &Project, clip: &ClipInfo) -> Result<Solution, SolveError> {
    let cameras = cameras::solve_cameras(project, clip)?;
    Ok(Solution { cameras })
}
