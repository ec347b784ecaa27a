//! mocap-annotator: a semi-automatic annotator that turns monocular video into 3D human
//! motion (Goenetxea et al.; Chu et al.).
//!
//! Layering (see README): [`geometry`] and [`body`] know nothing of video or the window;
//! [`motion`] solves a whole clip from a [`project`]; [`export`] writes the outputs. The
//! headless `solve` command and the window call the same [`motion::solve_project`].

pub mod app;
pub mod atomic_write;
pub mod body;
pub mod bvh;
pub mod ergonomics;
pub mod export;
pub mod geometry;
pub mod image;
pub mod motion;
pub mod parallel;
pub mod pose;
pub mod project;
pub mod render;
pub mod scene;
pub mod video;
