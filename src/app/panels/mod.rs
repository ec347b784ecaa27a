//! One file per part of the window, each an `impl AnnotatorApp` that lays it out: the menu
//! bar, the tools panel (and its views' part), the video view, the 3D view, the timeline, and the modal prompts.
//! They read and change the window's state ([`super::AnnotatorApp`]) and never wait on its
//! background work.

mod menu_bar;
mod prompts;
mod timeline;
mod tools_panel;
mod video_view;
mod view_3d;
mod views_panel;
