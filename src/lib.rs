//! mocap-annotator: a semi-automatic annotator that turns monocular video into 3D human
//! motion (Goenetxea et al.; Chu et al.).
//!
//! The layers, what each may use and the way from a click to a BVH file are in
//! `ARCHITECTURE.md`: [`geometry`] and [`body`] know nothing of video or the window;
//! [`motion`] solves a whole clip from a [`project`]; [`export`] writes the outputs. The
//! headless `solve` command and the window call the same [`motion::solve_project`]. The
//! utilities that only the crate itself uses (atomic writes, the work shared among the
//! cores) are not public.

pub mod app;
pub(crate) mod atomic_write;
pub mod body;
pub mod bvh;
pub mod ergonomics;
pub mod export;
pub mod geometry;
pub mod image;
pub mod motion;
pub(crate) mod parallel;
pub mod pose;
pub mod project;
pub mod render;
pub mod scene;
pub mod video;
