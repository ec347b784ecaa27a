//! Several views in the window (spec "several views"), driven through egui_kittest on wgpu:
//! a second camera's view brought to the front with its key, its floor rectangle and joints
//! marked by simulated clicks on its own image, the solve placing its camera in the first
//! view's world and the joints where both views see them; the offset check on its thread;
//! a view removed and brought back by undo; and File > Add view… on a real video, whose
//! size and rate are written into the project and whose frames follow the first view's clock.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use std::time::{Duration, Instant};

use eframe::egui::{self, Pos2};
use egui_kittest::Harness;
use mocap_annotator::app::document::EditScope;
use mocap_annotator::app::tools::{CLICK_ORDER, actor_marks};
use mocap_annotator::app::{AnnotatorApp, Tool};
use mocap_annotator::body::{Bone, BoneLengths, Joint, Pose};
use mocap_annotator::geometry::PinholeCamera;
use mocap_annotator::project::types::View;
use mocap_annotator::project::{VideoInfo, ViewFrame};
use nalgebra::{Point2, Point3, Rotation3, Vector3};

mod support;
mod window_harness;

use window_harness::{click, harness, settle, step_until};

/// The side view: a portrait phone at 60 fps that started 0.2 s after the first view.
const SIDE_SIZE: [u32; 2] = [1080, 1920];
const SIDE_FPS: f64 = 60.0;
const SIDE_OFFSET_S: f64 = 0.2;
/// The instant marked in both views: the first view's frame 6, the side view's frame 0.
const MAIN_FRAME: u64 = 6;

fn front_camera() -> PinholeCamera {
    PinholeCamera::looking_at(
        1500.0,
        Point2::new(960.0, 540.0),
        Point3::new(2.0, -6.5, 2.6),
        Point3::new(2.0, 1.5, 0.7),
    )
    .unwrap()
}

/// A quarter-turn from the first camera, on the rectangle's right.
fn side_camera() -> PinholeCamera {
    PinholeCamera::looking_at(
        1500.0,
        Point2::new(540.0, 960.0),
        Point3::new(9.0, 1.5, 1.8),
        Point3::new(2.0, 1.5, 0.9),
    )
    .unwrap()
}

/// A person standing on the 4 m × 3 m rectangle, the left arm reaching towards the first
/// camera (a depth one view alone cannot read).
fn joints() -> [Point3<f64>; Joint::COUNT] {
    let lengths = BoneLengths::for_stature(1.75);
    let leg = lengths.get(Bone::LeftThigh) + lengths.get(Bone::LeftShank);
    let heading = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3);
    let mut pose = Pose::rest(Point3::new(2.0, 1.5, leg + 0.039 * 1.75), heading);
    pose.set_direction(
        Bone::LeftUpperArm,
        heading * Vector3::new(-0.3, -0.8, -0.5).normalize(),
    );
    pose.set_direction(
        Bone::LeftForearm,
        heading * Vector3::new(-0.1, -0.9, 0.3).normalize(),
    );
    pose.joint_positions(&lengths)
}

type Clicks = Vec<(Joint, [f64; 2])>;

/// The rectangle's corners and the 14 joints as `camera` sees them.
fn seen_by(camera: &PinholeCamera) -> ([[f64; 2]; 4], Clicks) {
    let project = |p: Point3<f64>| {
        let q = camera.project(&p).unwrap();
        [q.x, q.y]
    };
    let corners = [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]]
        .map(|c| project(Point3::new(c[0], c[1], 0.0)));
    let joints = joints();
    let clicks = CLICK_ORDER[..14]
        .iter()
        .map(|j| (*j, project(joints[j.index()])))
        .collect();
    (corners, clicks)
}

/// Clicks the rectangle's corners with the floor tool and the joints with the joint tool, on
/// the image of the view in front.
fn mark(harness: &mut Harness<'_, AnnotatorApp>, corners: &[[f64; 2]; 4], clicks: &Clicks) {
    harness.state_mut().set_tool(Tool::Floor);
    for corner in corners {
        let at = harness.state().image_to_screen(*corner).unwrap();
        click(harness, at);
    }
    harness.state_mut().set_tool(Tool::Joints);
    for (_, px) in clicks {
        let at = harness.state().image_to_screen(*px).unwrap();
        click(harness, at);
    }
}

fn side_view() -> View {
    View {
        id: "side".into(),
        video: Some(VideoInfo {
            width: Some(SIDE_SIZE[0]),
            height: Some(SIDE_SIZE[1]),
            fps: Some(SIDE_FPS),
            frame_count: Some(100),
            ..Default::default()
        }),
        camera: mocap_annotator::project::CameraSettings {
            motion: mocap_annotator::project::CameraMotion::Static,
            ..Default::default()
        },
        time_offset_s: Some(SIDE_OFFSET_S),
        extra: Default::default(),
    }
}

#[test]
fn a_second_view_is_marked_in_front_and_solved_with_the_first() {
    let mut harness = harness();
    harness.run_steps(2);
    harness
        .state_mut()
        .apply_edit(EditScope::Cameras, false, |p| {
            p.references[0].width_m = 4.0;
            p.references[0].length_m = 3.0;
            p.views.push(side_view());
        });
    harness.state_mut().set_frame(MAIN_FRAME);
    harness.run_steps(2);
    let (main_corners, main_clicks) = seen_by(&front_camera());
    mark(&mut harness, &main_corners, &main_clicks);

    // Key 2: the side view in front, at its frame of the same instant.
    harness.key_press(egui::Key::Num2);
    harness.run_steps(2);
    assert_eq!(harness.state().front_view(), "side");
    assert_eq!(harness.state().front_frame(), Some(0));
    let (side_corners, side_clicks) = seen_by(&side_camera());
    mark(&mut harness, &side_corners, &side_clicks);
    {
        let project = &harness.state().document().unwrap().project;
        let side = ViewFrame::new("side", 0);
        let keyframe = project
            .keyframe_at(side)
            .expect("a key-frame of the side view");
        assert_eq!(keyframe.view.as_deref(), Some("side"));
        assert_eq!(keyframe.floor.len(), 1);
        for (got, want) in keyframe.floor[0].corners_px.iter().zip(side_corners) {
            assert!(
                (got[0] - want[0]).abs() < 1.5 && (got[1] - want[1]).abs() < 1.5,
                "{got:?} vs {want:?}: clicked on the side view's portrait image"
            );
        }
        assert_eq!(
            actor_marks(project, side, "actor1").unwrap().joints.len(),
            14
        );
        // The first view's key-frame is as it was marked.
        assert_eq!(
            actor_marks(project, MAIN_FRAME, "actor1")
                .unwrap()
                .joints
                .len(),
            14
        );
        assert_eq!(project.keyframes.len(), 2);
    }

    // One solve over both views: the side camera lands in the first view's world, and the
    // arm reaching towards the first camera is placed where both see it.
    settle(&mut harness);
    assert!(
        harness.state().solve_error().is_none(),
        "{:?}",
        harness.state().solve_error()
    );
    let solution = harness.state().solution().cloned().unwrap();
    assert_eq!(solution.views.len(), 1);
    assert_eq!(solution.views[0].id, "side");
    let side = solution.views[0].cameras[0].camera;
    let truth = side_camera();
    let moved = (side.centre_in_world() - truth.centre_in_world()).norm();
    assert!(moved < 0.05, "side camera {moved:.3} m from the truth");
    let fitted = solution.actors[0].joints(MAIN_FRAME as usize).unwrap();
    let want = joints();
    let worst = CLICK_ORDER[..14]
        .iter()
        .map(|j| (fitted[j.index()] - want[j.index()]).norm())
        .fold(0.0, f64::max);
    assert!(worst < 0.03, "worst joint {worst:.3} m from the truth");
    // The side view's overlay is drawn through its camera: its snapshot shows the skeleton
    // on the clicks of the portrait image.
    harness.mask(egui::Rect::from_min_max(
        Pos2::new(1000.0, 0.0),
        Pos2::new(1400.0, 22.0),
    ));
    harness.snapshot("window_side_view");

    // The offset check runs on its own thread and finds the offset fits.
    harness.state_mut().check_view_offsets();
    let deadline = Instant::now() + Duration::from_secs(60);
    while harness.state().is_checking_offsets() {
        assert!(Instant::now() < deadline, "the offset check ended");
        harness.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    let findings = harness.state().offset_findings().to_vec();
    assert_eq!(findings.len(), 1, "{}", harness.state().status());
    assert_eq!(findings[0].view, "side");
    assert!((findings[0].current.0 - SIDE_OFFSET_S).abs() < 1e-12);
    assert!(!findings[0].is_doubtful(SIDE_FPS), "{findings:?}");

    // Key 1: the first view again, on the same frame.
    harness.key_press(egui::Key::Num1);
    harness.run_steps(2);
    assert_eq!(harness.state().front_view(), "main");
    assert_eq!(harness.state().front_frame(), Some(MAIN_FRAME));

    // The side view removed with its key-frame; undo brings both back.
    harness.key_press(egui::Key::Num2);
    harness.run_steps(1);
    harness.state_mut().remove_front_view();
    harness.run_steps(2);
    {
        let project = &harness.state().document().unwrap().project;
        assert!(project.views.is_empty());
        assert_eq!(project.keyframes.len(), 1);
    }
    assert_eq!(harness.state().front_view(), "main");
    harness.state_mut().undo();
    harness.run_steps(2);
    let project = &harness.state().document().unwrap().project;
    assert_eq!(project.views.len(), 1);
    assert_eq!(project.keyframes.len(), 2);
}

/// Before the side view started filming there is nothing of it to mark: the tools refuse with
/// a message rather than marking a frame it does not have.
#[test]
fn a_view_that_was_not_filming_is_not_marked() {
    let mut harness = harness();
    harness.run_steps(2);
    harness
        .state_mut()
        .apply_edit(EditScope::Everything, false, |p| p.views.push(side_view()));
    harness.state_mut().set_front_view("side");
    harness.state_mut().set_frame(2);
    harness.run_steps(2);
    assert_eq!(harness.state().front_frame(), None);
    harness.state_mut().set_tool(Tool::Joints);
    harness.state_mut().click_at_image([500.0, 500.0], 10.0);
    assert!(
        harness.state().status().contains("no frame"),
        "{}",
        harness.state().status()
    );
    let project = &harness.state().document().unwrap().project;
    assert!(project.keyframes.is_empty());
    // An unknown view is refused.
    harness.state_mut().set_front_view("nowhere");
    assert_eq!(harness.state().front_view(), "side");
}

/// File > Add view… on a real clip (a lab camera's 11 frames): the view comes to the front,
/// its video opens and its size, rate and length are written into the project; its frames
/// follow the first view's clock through its offset; undo takes the view away.
#[test]
fn a_view_added_from_a_video_opens_it_in_front() {
    let dir = tempfile::tempdir().unwrap();
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/video");
    let video = dir.path().join("cam03.mp4");
    std::fs::copy(data.join("lab_static_cam03.mp4"), &video).unwrap();
    let mut harness = harness();
    harness.run_steps(2);
    harness
        .state_mut()
        .save_as(&dir.path().join("two.mocap.json"));
    harness.state_mut().add_view(&video);
    assert_eq!(harness.state().front_view(), "view2");
    let opened = |h: &Harness<'_, AnnotatorApp>| {
        h.state().document().unwrap().project.views[0]
            .video
            .as_ref()
            .and_then(|v| v.frame_count)
            == Some(11)
    };
    let deadline = Instant::now() + Duration::from_secs(30);
    while !opened(&harness) {
        assert!(Instant::now() < deadline, "the view's video opened");
        harness.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    {
        let view = &harness.state().document().unwrap().project.views[0];
        let written = view.video.as_ref().unwrap();
        assert_eq!(
            written.path.as_deref(),
            Some("cam03.mp4"),
            "relative to the project"
        );
        assert_eq!((written.width, written.height), (Some(1080), Some(1920)));
        assert_eq!(written.fps, Some(60.0));
    }
    // The first view runs at 30 fps: its frame 3 is 0.1 s, the view's frame 6.
    harness.state_mut().set_frame(3);
    assert_eq!(harness.state().front_frame(), Some(6));
    // Started 0.5 s later: not filming at 0.1 s, its frame 0 at the first view's frame 15.
    let id = harness.state().front_view().to_owned();
    harness.state_mut().set_view_offset(&id, 0.5, false);
    assert_eq!(harness.state().front_frame(), None);
    harness.state_mut().set_frame(15);
    assert_eq!(harness.state().front_frame(), Some(0));
    harness.run_steps(3);
    // Undo the offset, then the view itself: the first view comes back to the front.
    harness.state_mut().undo();
    harness.state_mut().undo();
    harness.run_steps(2);
    assert!(harness.state().document().unwrap().project.views.is_empty());
    assert_eq!(harness.state().front_view(), "main");
}

/// A second view with its own video (the lab's camera 2 beside the demo's camera 1): once the
/// first view's in-betweens are tracked, the solver thread tracks the second view's video too
/// and fits every frame to both views' tracks.
#[test]
fn the_second_views_video_is_tracked_too() {
    let dir = tempfile::tempdir().unwrap();
    let file = support::project_with_view(dir.path(), Some(&support::view_video()));
    let mut harness = window_harness::harness_without_network(&file);
    let tracked_frames = |h: &Harness<'_, AnnotatorApp>| {
        h.state()
            .solution()
            .and_then(|s| s.tracks.clone())
            .and_then(|t| Some(t.view(support::VIEW)?.get("subject")?.len()))
            .unwrap_or(0)
    };
    step_until(
        &mut harness,
        Duration::from_secs(240),
        "both views tracked within 4 minutes",
        |h| tracked_frames(h) >= 30 && !h.state().is_solving(),
    );
    harness.run_steps(3);
    assert!(harness.state().solve_error().is_none());
}
