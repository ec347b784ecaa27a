//! The annotator window under egui_kittest on wgpu, as the window tests drive it (each that
//! needs it declares `mod window_harness;`): a window on a new project of [`CLIP`], a click,
//! and waiting for the solver.

#![allow(dead_code, clippy::expect_used)] // not every test file uses every helper

use std::time::Duration;

use eframe::egui::Pos2;
use egui_kittest::Harness;
use mocap_annotator::app::AnnotatorApp;
use mocap_annotator::project::ClipInfo;

/// The clip of a new project: 1920 × 1080, 30 fps, 60 frames.
pub const CLIP: ClipInfo = ClipInfo {
    width: 1920,
    height: 1080,
    fps: 30.0,
    frame_count: 60,
    pixel_aspect: 1.0,
};

/// A 1400 × 860 window on a new project of [`CLIP`].
pub fn harness() -> Harness<'static, AnnotatorApp> {
    Harness::builder()
        .with_size([1400.0, 860.0])
        .with_max_steps(60)
        .wgpu()
        .build_eframe(|cc| {
            let mut app = AnnotatorApp::new(cc, None);
            app.new_project_for_clip(CLIP);
            app
        })
}

/// A 1400 × 860 window opening `file` with the pose network off (`--no-network`).
pub fn harness_without_network(file: &std::path::Path) -> Harness<'static, AnnotatorApp> {
    let file = file.to_path_buf();
    Harness::builder()
        .with_size([1400.0, 860.0])
        .with_max_steps(60)
        .wgpu()
        .build_eframe(move |cc| {
            AnnotatorApp::with_options(
                cc,
                Some(&file),
                mocap_annotator::app::WindowOptions { use_network: false },
            )
        })
}

/// A mouse click at `at` (press and release, a frame each).
pub fn click(harness: &mut Harness<'_, AnnotatorApp>, at: Pos2) {
    harness.hover_at(at);
    harness.step();
    harness.drag_at(at);
    harness.step();
    harness.drop_at(at);
    harness.step();
}

/// Waits for the solver's answer, then lets the window draw it.
pub fn settle(harness: &mut Harness<'_, AnnotatorApp>) {
    assert!(
        harness.state_mut().wait_for_solver(Duration::from_secs(60)),
        "the solver answered"
    );
    harness.run_steps(3);
}

/// Steps the window until `done` holds, failing with `what` after `timeout` (for the
/// background work that answers in its own time: tracking, the pose network, imports).
pub fn step_until(
    harness: &mut Harness<'_, AnnotatorApp>,
    timeout: Duration,
    what: &str,
    done: impl Fn(&Harness<'_, AnnotatorApp>) -> bool,
) {
    let deadline = std::time::Instant::now() + timeout;
    while !done(harness) {
        assert!(std::time::Instant::now() < deadline, "{what}");
        harness.step();
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Whether the window's solution has a joint whose value came from `origin` (on `frame`
/// only, when given).
pub fn solution_has_origin(
    harness: &Harness<'_, AnnotatorApp>,
    origin: mocap_annotator::motion::JointOrigin,
    frame: Option<usize>,
) -> bool {
    harness.state().solution().is_some_and(|s| {
        s.actors.iter().any(|a| {
            a.traces
                .iter()
                .enumerate()
                .filter(|(f, _)| frame.is_none_or(|only| *f == only))
                .any(|(_, t)| t.iter().any(|j| j.origin == origin))
        })
    })
}
