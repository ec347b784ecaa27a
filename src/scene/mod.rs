//! What is drawn: a project and its solution turned into the primitives of the video's
//! overlay and of the 3D view ([`crate::render`] draws primitives and knows nothing of
//! solving). The window and the overlay video draw the same scenes.

pub mod colors;
pub mod overlay;
mod skeletons;
pub mod view3d;

pub use colors::actor_color;
pub use overlay::{OverlayStyle, overlay_primitives, project_segment};
pub use skeletons::{DrawnSkeleton, skeletons_at};
pub use view3d::{Orbit, view3d_primitives};
