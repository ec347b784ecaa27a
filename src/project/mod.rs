//! The project file (`*.mocap.json`), format version 1: its serde types, loading with
//! validation, and atomic saving. The format is the product's public contract
//! (`shared/spec/project-format.md`); this module is its only reader and writer.
//!
//! - [`types`]: [`Project`] and its parts, mirroring the file; unknown fields are kept.
//! - [`load_project`] / [`parse_project`]: read a file and check it; the first problem found
//!   is returned as a [`ProjectError`] whose one-line message names the file, the key-frame
//!   and the field.
//! - [`validate_project`]: the checks alone, for a project built in memory.
//! - [`save_project`]: write a project atomically, never over a newer project or a file that
//!   is not a project.
//!
//! Migrations: version 1 is the first version, so there are none yet. A reader for a later
//! version goes in `load.rs`, after the header check, and turns the older file into the
//! current types.

mod error;
mod json_path;
mod load;
mod save;
pub mod types;
mod validate;
pub mod view_clock;

#[cfg(test)]
mod mutation_tests;
#[cfg(test)]
mod test_files;

pub use error::ProjectError;
pub use load::{load_project, parse_project};
pub use save::save_project;
pub use types::{
    Actor, ActorMarks, CameraMotion, CameraSettings, ClipInfo, DEFAULT_SKELETON, DepthHint,
    ExtraFields, FORMAT_VERSION, FloorMark, JointMark, Keyframe, PROJECT_FORMAT, Project,
    Reference, VideoInfo,
};
pub use validate::{
    HUMAN_HEIGHT_RANGE_M, MAX_FLOOR_EXTENT_M, MAX_FOCAL_PX, MAX_FPS, MAX_IMAGE_SIDE_PX,
    MAX_IMAGE_SIZES_OUTSIDE, MIN_CORNER_OFF_LINE_FRACTION, MIN_CORNER_OFF_LINE_PX,
    MIN_CORNER_SEPARATION_PX, check_keyframes_in_clip, validate_project,
};
pub use view_clock::{ViewClock, ViewFrame};
