//! The annotator window driven through egui_kittest, rendering through wgpu (Mesa's software
//! Vulkan in CI): a project made from a clip, the floor's 4 corners and 14 joints placed by
//! simulated clicks, the solve appearing, a joint dragged, undo, redo, save and reopen; and
//! snapshots of the window with the video view's overlay and the 3D view.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use std::time::Duration;

use eframe::egui::{self, Modifiers, Pos2};
use egui_kittest::Harness;
use mocap_annotator::app::document::EditScope;
use mocap_annotator::app::tools::{CLICK_ORDER, actor_marks};
use mocap_annotator::app::{AnnotatorApp, Tool};
use mocap_annotator::body::{Bone, BoneLengths, Joint, Pose};
use mocap_annotator::geometry::PinholeCamera;
use mocap_annotator::project::load_project;
use nalgebra::{Point2, Point3, Rotation3, Vector3};

mod support;
mod window_harness;

use window_harness::{click, harness, settle, solution_has_origin, step_until};

fn camera() -> PinholeCamera {
    PinholeCamera::looking_at(
        1500.0,
        Point2::new(960.0, 540.0),
        Point3::new(2.0, -6.5, 2.6),
        Point3::new(2.0, 1.5, 0.7),
    )
    .unwrap()
}

/// A person standing on the 4 m × 3 m rectangle, arms apart, as the camera sees it.
type Clicks = Vec<(Joint, [f64; 2])>;

fn clicked_points() -> ([[f64; 2]; 4], Clicks) {
    let camera = camera();
    let project = |p: Point3<f64>| {
        let q = camera.project(&p).unwrap();
        [q.x, q.y]
    };
    let corners = [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]]
        .map(|c| project(Point3::new(c[0], c[1], 0.0)));
    let lengths = BoneLengths::for_stature(1.75);
    let leg = lengths.get(Bone::LeftThigh) + lengths.get(Bone::LeftShank);
    let heading = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3);
    let mut pose = Pose::rest(Point3::new(2.0, 1.5, leg + 0.039 * 1.75), heading);
    pose.set_direction(
        Bone::LeftUpperArm,
        heading * Vector3::new(-0.7, 0.2, -0.6).normalize(),
    );
    pose.set_direction(
        Bone::RightForearm,
        heading * Vector3::new(0.2, 0.7, -0.5).normalize(),
    );
    let joints = pose.joint_positions(&lengths);
    let clicks = CLICK_ORDER[..14]
        .iter()
        .map(|j| (*j, project(joints[j.index()])))
        .collect();
    (corners, clicks)
}

/// The window at the tests' size with `file` opened, rendered through wgpu.
fn harness_opening(file: &std::path::Path) -> Harness<'static, AnnotatorApp> {
    let file = file.to_path_buf();
    Harness::builder()
        .with_size([1400.0, 860.0])
        .with_max_steps(60)
        .wgpu()
        .build_eframe(move |cc| AnnotatorApp::new(cc, Some(&file)))
}

fn screen(harness: &Harness<'_, AnnotatorApp>, px: [f64; 2]) -> Pos2 {
    harness
        .state()
        .image_to_screen(px)
        .expect("the video view was drawn")
}

#[test]
fn annotate_solve_drag_undo_redo_save_and_reopen() {
    let mut harness = harness();
    harness.run_steps(2);
    harness
        .state_mut()
        .apply_edit(EditScope::Cameras, false, |p| {
            p.references[0].width_m = 4.0;
            p.references[0].length_m = 3.0;
        });
    let (corners, clicks) = clicked_points();

    // The floor tool: 4 clicks.
    harness.state_mut().set_tool(Tool::Floor);
    for corner in corners {
        let at = screen(&harness, corner);
        click(&mut harness, at);
    }
    {
        let project = &harness.state().document().unwrap().project;
        let floor = &project
            .keyframe(0)
            .expect("frame 0 became a key-frame")
            .floor;
        assert_eq!(floor.len(), 1, "one floor mark");
        for (got, want) in floor[0].corners_px.iter().zip(corners) {
            assert!(
                (got[0] - want[0]).abs() < 1.5 && (got[1] - want[1]).abs() < 1.5,
                "{got:?} vs {want:?}"
            );
        }
    }

    // The joint tool: 14 clicks in the template's order.
    harness.state_mut().set_tool(Tool::Joints);
    for (_, px) in &clicks {
        let at = screen(&harness, *px);
        click(&mut harness, at);
    }
    {
        let project = &harness.state().document().unwrap().project;
        let marks = actor_marks(project, 0, "actor1").unwrap();
        assert_eq!(marks.joints.len(), 14);
        for (joint, px) in &clicks {
            let got = marks.joints[joint.name()].px.unwrap();
            assert!(
                (got[0] - px[0]).abs() < 1.5 && (got[1] - px[1]).abs() < 1.5,
                "{joint:?}"
            );
        }
    }

    // The solve result appears.
    settle(&mut harness);
    let solution = harness.state().solution().cloned().expect("a solution");
    assert!(
        harness.state().solve_error().is_none(),
        "{:?}",
        harness.state().solve_error()
    );
    let actor = &solution.actors[0];
    let errors: Vec<f64> = actor.fit.keyframes[0]
        .reprojection_px
        .iter()
        .flatten()
        .copied()
        .collect();
    assert_eq!(errors.len(), 14);
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!(mean < 3.0, "mean reprojection {mean} px");
    // The solve's duration in the menu bar changes from run to run.
    harness.mask(egui::Rect::from_min_max(
        Pos2::new(1000.0, 0.0),
        Pos2::new(1400.0, 22.0),
    ));
    harness.snapshot("window_annotated");

    // Drag the left wrist 40 px to the right.
    harness.state_mut().set_tool(Tool::Select);
    let wrist = clicks
        .iter()
        .find(|(j, _)| *j == Joint::LeftWrist)
        .unwrap()
        .1;
    let from = screen(&harness, wrist);
    let to_px = [wrist[0] + 40.0, wrist[1]];
    let to = screen(&harness, to_px);
    harness.hover_at(from);
    harness.step();
    harness.drag_at(from);
    harness.step();
    for i in 1..=5 {
        let t = i as f32 / 5.0;
        harness.hover_at(from + (to - from) * t);
        harness.step();
    }
    harness.drop_at(to);
    harness.step();
    let moved = |h: &Harness<'_, AnnotatorApp>| {
        actor_marks(&h.state().document().unwrap().project, 0, "actor1")
            .unwrap()
            .joints["left_wrist"]
            .px
            .unwrap()
    };
    let after_drag = moved(&harness);
    assert!(
        (after_drag[0] - to_px[0]).abs() < 2.0,
        "dragged to {after_drag:?}"
    );
    settle(&mut harness);

    // Undo puts it back (the whole drag is one step); redo moves it again.
    harness.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    harness.run_steps(2);
    let undone = moved(&harness);
    assert!((undone[0] - wrist[0]).abs() < 1.5, "undone to {undone:?}");
    harness.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, egui::Key::Z);
    harness.run_steps(2);
    assert_eq!(moved(&harness), after_drag);

    // Save, and the file reopens to the same project.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("clip.mocap.json");
    harness.state_mut().save_as(&path);
    assert!(!harness.state().document().unwrap().is_dirty());
    let saved = load_project(&path).unwrap();
    assert_eq!(saved, harness.state().document().unwrap().project);
    let mut reopened = harness_opening(&path);
    reopened.run_steps(2);
    assert_eq!(reopened.state().document().unwrap().project, saved);
    settle(&mut reopened);
    assert!(reopened.state().solution().is_some());
}

#[test]
fn the_help_panel_lists_the_shortcuts() {
    let mut harness = harness();
    harness.run_steps(2);
    harness.key_press(egui::Key::F1);
    harness.run_steps(2);
    use egui_kittest::kittest::Queryable as _;
    assert!(harness.query_by_label("Shortcuts").is_some());
    assert!(harness.query_by_label("undo / redo").is_some());
}

/// A copy of the demo (project and video) in a temporary folder, and the project's path.
fn demo_copy() -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let demo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo");
    for file in ["balancing.mocap.json", "cam01.mp4"] {
        std::fs::copy(demo.join(file), dir.path().join(file)).unwrap();
    }
    let path = dir.path().join("balancing.mocap.json");
    (dir, path)
}

/// The demo opened in the window: once its video is open, the solver thread follows the full
/// solve with the in-betweens tracked in the video, as `solve` does headless.
#[test]
fn the_window_tracks_the_inbetweens_in_the_video() {
    use mocap_annotator::motion::JointOrigin;
    let (_dir, path) = demo_copy();
    let demo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo");
    let mut harness = harness_opening(&path);
    let tracked = |h: &Harness<'_, AnnotatorApp>| {
        h.state().solution().is_some_and(|s| {
            s.actors.iter().any(|a| {
                a.traces
                    .iter()
                    .flatten()
                    .any(|t| t.origin == JointOrigin::Tracked)
            })
        })
    };
    let deadline = std::time::Instant::now() + Duration::from_secs(120);
    while !tracked(&harness) {
        assert!(
            std::time::Instant::now() < deadline,
            "no tracked in-betweens within 2 minutes"
        );
        harness.step();
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(harness.state().solve_error().is_none());
    // Opening and solving changed nothing on disk.
    assert_eq!(
        std::fs::read(&path).unwrap(),
        std::fs::read(demo.join("balancing.mocap.json")).unwrap()
    );
}

/// The Export menu's overlay video is written on a thread of its own while the window goes on
/// (progress in the menu bar), and plays with every frame; the ergonomics summary is written
/// too.
#[test]
fn the_window_exports_the_overlay_video_without_waiting_for_it() {
    use mocap_annotator::app::ExportKind;
    let (dir, path) = demo_copy();
    let mut harness = harness_opening(&path);
    let deadline = std::time::Instant::now() + Duration::from_secs(120);
    while harness.state().solution().is_none() {
        assert!(std::time::Instant::now() < deadline, "no solution");
        harness.step();
        std::thread::sleep(Duration::from_millis(50));
    }
    let summary = dir.path().join("ergonomics.json");
    harness
        .state_mut()
        .export(ExportKind::ErgonomicsSummary, &summary);
    let text = std::fs::read_to_string(&summary).unwrap();
    assert!(text.contains("rula"), "{text}");
    let video = dir.path().join("overlay.mp4");
    harness.state_mut().export(ExportKind::OverlayVideo, &video);
    assert!(harness.state().overlay_export_progress().is_some());
    let deadline = std::time::Instant::now() + Duration::from_secs(300);
    while harness.state().overlay_export_progress().is_some() {
        assert!(
            std::time::Instant::now() < deadline,
            "the overlay video took too long"
        );
        harness.step();
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(
        harness
            .state()
            .status()
            .starts_with("Exported the overlay video"),
        "{}",
        harness.state().status()
    );
    let probe = std::process::Command::new("ffprobe")
        .args(["-v", "error", "-select_streams", "v:0", "-count_frames"])
        .args(["-show_entries", "stream=nb_read_frames", "-of", "csv=p=0"])
        .arg(&video)
        .output()
        .unwrap();
    assert_eq!(String::from_utf8_lossy(&probe.stdout).trim(), "100");
}

/// An interlaced video offers field rate: turned on, the clip has twice the frames and the
/// key-frames move to their first fields; undo turns it off again; back to frame rate is
/// refused while both fields of a frame are key-frames.
#[test]
fn field_rate_doubles_the_clip_and_moves_the_keyframes() {
    use mocap_annotator::project::Keyframe;
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("576i.mpg");
    support::make_576i(&clip, 24, &[]);
    let mut harness = harness_opening(&clip);
    let wait_for_frames = |harness: &mut Harness<'_, AnnotatorApp>, frames: u64| {
        let deadline = std::time::Instant::now() + Duration::from_secs(30);
        while harness.state().clip().map(|c| c.frame_count) != Some(frames) {
            assert!(
                std::time::Instant::now() < deadline,
                "the clip never had {frames} frames: {:?}",
                harness.state().clip()
            );
            harness.step();
            std::thread::sleep(Duration::from_millis(20));
        }
    };
    wait_for_frames(&mut harness, 24);
    let keyframes = |harness: &Harness<'_, AnnotatorApp>| -> Vec<u64> {
        let doc = harness.state().document().unwrap();
        doc.project.keyframes.iter().map(|k| k.frame).collect()
    };
    harness
        .state_mut()
        .apply_edit(EditScope::Everything, false, |p| {
            p.keyframes.push(Keyframe::new(5));
            if let Some(video) = p.video.as_mut() {
                video.shot_cuts = vec![12];
            }
        });
    harness.state_mut().set_frame(7);
    harness.state_mut().set_field_rate(true);
    assert_eq!(keyframes(&harness), [10]);
    let cuts =
        |h: &Harness<'_, AnnotatorApp>| h.state().document().unwrap().project.shot_cuts().to_vec();
    assert_eq!(cuts(&harness), [24], "the cut moved with its picture");
    wait_for_frames(&mut harness, 48);
    assert_eq!(
        harness.state().current_frame(),
        14,
        "the same picture, as a field"
    );
    let fps = harness.state().clip().unwrap().fps;
    assert!((fps - 50.0).abs() < 1e-6, "{fps}");
    assert!(harness.state().document().unwrap().project.field_rate());
    harness.state_mut().undo();
    assert_eq!(keyframes(&harness), [5]);
    assert_eq!(cuts(&harness), [12]);
    wait_for_frames(&mut harness, 24);
    assert_eq!(
        harness.state().current_frame(),
        7,
        "undo takes the picture back too"
    );
    harness.state_mut().set_field_rate(true);
    harness
        .state_mut()
        .apply_edit(EditScope::Everything, false, |p| {
            p.keyframes.push(Keyframe::new(11));
        });
    harness.state_mut().set_field_rate(false);
    assert_eq!(keyframes(&harness), [10, 11], "refused");
    assert!(
        harness.state().status().contains("Both fields of frame 5"),
        "{}",
        harness.state().status()
    );
}

/// A video of non-square pixels (16:9 PAL, 720 × 576 at 64:45): the window writes its pixel
/// aspect in the project (the spec's pixels are square unless the project says otherwise),
/// shows the frame at 16:9, and a saved and reopened project keeps it.
#[test]
fn non_square_pixels_are_shown_at_their_shape_and_kept_in_the_project() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("pal169.mpg");
    support::make_clip(
        &clip,
        "testsrc2=size=720x576:rate=25",
        10,
        &["-vf", "setsar=64/45", "-c:v", "mpeg2video"],
    );
    let aspect = 64.0 / 45.0;
    let open = |path: &std::path::Path| {
        let path = path.to_path_buf();
        let mut harness = harness_opening(&path);
        let deadline = std::time::Instant::now() + Duration::from_secs(30);
        while harness.state().clip().is_none_or(|c| c.frame_count != 10) {
            assert!(
                std::time::Instant::now() < deadline,
                "the video did not open"
            );
            harness.step();
            std::thread::sleep(Duration::from_millis(20));
        }
        harness.run_steps(3);
        harness
    };
    let shown_shape = |harness: &Harness<'_, AnnotatorApp>| {
        let top_left = harness.state().image_to_screen([0.0, 0.0]).unwrap();
        let bottom_right = harness.state().image_to_screen([720.0, 576.0]).unwrap();
        (bottom_right.x - top_left.x) / (bottom_right.y - top_left.y)
    };
    let mut harness = open(&clip);
    let written = harness.state().document().unwrap().project.pixel_aspect();
    assert!(
        written.is_some_and(|a| (a - aspect).abs() < 1e-9),
        "{written:?}"
    );
    assert!((harness.state().clip().unwrap().pixel_aspect - aspect).abs() < 1e-9);
    let shape = shown_shape(&harness);
    assert!((shape - 16.0 / 9.0).abs() < 0.01, "shown {shape}:1");
    // Undo: the pixels are taken as square again, as `solve` would take the file.
    harness.state_mut().undo();
    harness.run_steps(2);
    assert_eq!(
        harness.state().document().unwrap().project.pixel_aspect(),
        None
    );
    assert!((shown_shape(&harness) - 720.0 / 576.0).abs() < 0.01);
    harness.state_mut().redo();
    harness.run_steps(2);
    assert!((shown_shape(&harness) - 16.0 / 9.0).abs() < 0.01);
    let project = dir.path().join("pal169.mocap.json");
    harness.state_mut().save_as(&project);
    drop(harness);
    let reopened = open(&project);
    assert!((reopened.state().clip().unwrap().pixel_aspect - aspect).abs() < 1e-9);
    assert!((shown_shape(&reopened) - 16.0 / 9.0).abs() < 0.01);
}

/// Slow motion and looping: `-` slows the playback down, `L` loops it over the current shot,
/// and both are shown in the timeline; a looping playback of a short shot comes back to its
/// first frame instead of stopping.
#[test]
fn playback_runs_slower_and_loops_over_the_shot() {
    use egui_kittest::kittest::Queryable as _;
    let (_dir, path) = demo_copy();
    let mut harness = harness_opening(&path);
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while harness.state().clip().is_none() {
        assert!(
            std::time::Instant::now() < deadline,
            "the demo never opened"
        );
        harness.step();
    }
    let fps = harness.state().clip().unwrap().fps;
    harness.key_press(egui::Key::Minus);
    harness.key_press(egui::Key::Minus);
    harness.run_steps(2);
    assert_eq!(harness.state().playback_speed(), 0.25);
    assert!(
        harness.query_by_value("0.25×").is_some() || harness.query_by_label("0.25×").is_some(),
        "the timeline does not show the speed"
    );
    harness.key_press(egui::Key::L);
    harness.run_steps(1);
    assert!(harness.state().loops_playback());

    // From frame 0 at a quarter of 60 fps: about 15 frames a second.
    harness.key_press(egui::Key::Space);
    let started = std::time::Instant::now();
    while started.elapsed() < Duration::from_millis(1000) {
        harness.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(harness.state().is_playing());
    let reached = harness.state().current_frame();
    let expected = (started.elapsed().as_secs_f64() * fps * 0.25) as u64;
    assert!(
        reached >= 5 && reached <= expected + 2,
        "frame {reached} after 1 s at 0.25× (at most {expected} expected)"
    );

    // At 2× from near the end of the clip (one shot): past its last frame it starts again.
    let last = harness.state().clip().unwrap().frame_count - 1;
    harness.key_press(egui::Key::Space);
    harness.run_steps(1);
    harness.state_mut().set_speed_index(5);
    harness.state_mut().set_frame(last - 5);
    harness.key_press(egui::Key::Space);
    let started = std::time::Instant::now();
    let mut came_back = false;
    while started.elapsed() < Duration::from_secs(5) && !came_back {
        harness.step();
        came_back = harness.state().current_frame() < last - 5;
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(
        came_back,
        "the looping playback never came back to the start"
    );
    assert!(harness.state().is_playing());
}

/// A project whose video is not where it says: the tools panel says so and offers to locate
/// it; the file chosen becomes the project's video (an undoable edit) and opens.
#[test]
fn a_missing_video_is_offered_to_be_located() {
    use egui_kittest::kittest::Queryable as _;
    let dir = tempfile::tempdir().unwrap();
    let demo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo");
    let path = dir.path().join("balancing.mocap.json");
    std::fs::copy(demo.join("balancing.mocap.json"), &path).unwrap();
    let moved = dir.path().join("footage");
    std::fs::create_dir(&moved).unwrap();
    std::fs::copy(demo.join("cam01.mp4"), moved.join("cam01.mp4")).unwrap();
    let mut harness = harness_opening(&path);
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    while harness.query_by_label("Locate the video…").is_none() {
        assert!(
            std::time::Instant::now() < deadline,
            "no offer to locate the video: {}",
            harness.state().status()
        );
        harness.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        harness
            .query_by_label("The video cannot be opened")
            .is_some()
    );
    harness.get_by_label("Locate the video…").click();
    harness.run_steps(2);
    assert!(
        harness
            .query_by_label("Where is the project's video?")
            .is_some()
    );
    harness.state_mut().relocate_video(&moved.join("cam01.mp4"));
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    while harness.state().video_info().is_none() {
        assert!(
            std::time::Instant::now() < deadline,
            "the video did not open"
        );
        harness.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    let project = &harness.state().document().unwrap().project;
    assert_eq!(project.video_path(), Some("footage/cam01.mp4"));
    harness.state_mut().undo();
    assert_eq!(
        harness.state().document().unwrap().project.video_path(),
        Some("cam01.mp4")
    );
}

/// The paper's last step: a joint dragged in the 3D view becomes its `position_m` on the
/// key-frame, on its click's line of sight, one undoable edit, and the next solve keeps it
/// within 2 cm.
#[test]
fn a_joint_dragged_in_the_3d_view_is_kept_by_the_next_solve() {
    let (corners, clicks) = clicked_points();
    let joints: serde_json::Map<String, serde_json::Value> = clicks
        .iter()
        .map(|(j, px)| (j.name().to_owned(), serde_json::json!({ "px": px })))
        .collect();
    let project = serde_json::json!({
        "format": "mocap-annotator-project",
        "version": 1,
        "video": { "path": null, "width": 1920, "height": 1080, "fps": 30.0, "frame_count": 60 },
        "camera": { "motion": "static" },
        "references": [ { "id": "floor", "width_m": 4.0, "length_m": 3.0 } ],
        "actors": [ { "id": "actor1" } ],
        "keyframes": [
            { "frame": 0, "floor": [ { "reference": "floor", "corners_px": corners } ],
              "actors": { "actor1": { "joints": joints.clone() } } },
            { "frame": 30, "actors": { "actor1": { "joints": joints } } },
        ],
    });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("drag3d.mocap.json");
    std::fs::write(&path, serde_json::to_string_pretty(&project).unwrap()).unwrap();
    let mut harness = harness_opening(&path);
    harness.run_steps(3);
    settle(&mut harness);
    harness.state_mut().set_frame(0);
    harness.run_steps(3);
    let wrist = |h: &Harness<'_, AnnotatorApp>| {
        h.state().solution().unwrap().actors[0].joints(0).unwrap()[Joint::LeftWrist.index()]
    };
    let before = wrist(&harness);
    let ppp = harness.ctx.pixels_per_point();
    let from = harness
        .state()
        .view_3d_point_on_screen(&before, ppp)
        .expect("the 3D view was drawn");
    let to = from + egui::vec2(35.0, -25.0);
    harness.hover_at(from);
    harness.step();
    harness.drag_at(from);
    harness.step();
    for i in 1..=5 {
        harness.hover_at(from + (to - from) * (i as f32 / 5.0));
        harness.step();
    }
    harness.drop_at(to);
    harness.step();
    let placed = |h: &Harness<'_, AnnotatorApp>| {
        actor_marks(&h.state().document().unwrap().project, 0, "actor1")
            .unwrap()
            .joints["left_wrist"]
            .position_m
    };
    let position = placed(&harness).expect("the drag placed the wrist in 3D");
    let position = Point3::from(position);
    assert!(
        (position - before).norm() > 0.05,
        "moved {} m",
        (position - before).norm()
    );
    settle(&mut harness);
    let after = wrist(&harness);
    assert!(
        (after - position).norm() < 0.02,
        "the solve left the wrist {} m from where it was dragged",
        (after - position).norm()
    );
    // On its click's line of sight: it still projects onto the click.
    let click = clicks
        .iter()
        .find(|(j, _)| *j == Joint::LeftWrist)
        .unwrap()
        .1;
    let camera = harness.state().solution().unwrap().cameras[0].camera;
    let seen = camera.project(&position).unwrap();
    assert!(
        (seen.x - click[0]).hypot(seen.y - click[1]) < 1.0,
        "seen at {seen}"
    );
    // One undoable edit.
    harness.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    harness.run_steps(2);
    assert_eq!(placed(&harness), None);
}

/// The actor panel's stature and measured bone lengths are edits of the project (undoable).
#[test]
fn the_actor_panel_takes_the_stature_and_measured_bone_lengths() {
    use egui_kittest::kittest::Queryable;
    let mut harness = harness();
    harness.run_steps(2);
    harness.get_by_label("stature").click();
    harness.run_steps(2);
    let actor =
        |h: &Harness<'_, AnnotatorApp>| h.state().document().unwrap().project.actors[0].clone();
    assert_eq!(actor(&harness).height_m, Some(1.70));
    harness.get_by_label("Measured bone lengths").click();
    harness.run_steps(2);
    harness.get_by_label("left_thigh").click();
    harness.run_steps(2);
    assert_eq!(
        actor(&harness).bone_lengths_m.get("left_thigh"),
        Some(&0.30)
    );
    harness.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    harness.run_steps(2);
    assert!(actor(&harness).bone_lengths_m.is_empty());
    assert_eq!(actor(&harness).height_m, Some(1.70));
}

/// File > Import detections: an OpenPose folder read on a thread of its own, given to the
/// current actor as one edit that undo takes back and that the solve uses; a folder that is
/// not OpenPose's is refused with its file named, the project as it was; nothing written to
/// the project file.
#[test]
fn detections_are_imported_in_the_window_and_undone() {
    let (_dir, path) = demo_copy();
    let before = std::fs::read(&path).unwrap();
    let mut harness = harness_opening(&path);
    let wait_import = |harness: &mut Harness<'_, AnnotatorApp>| {
        step_until(harness, Duration::from_secs(60), "the import ended", |h| {
            !h.state().importing_detections()
        });
        harness.step();
    };
    let detections = |harness: &Harness<'_, AnnotatorApp>| {
        harness
            .state()
            .document()
            .map(|d| d.project.detections.clone())
            .unwrap_or_default()
    };
    let folder = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/pose2sim/balancing_cam01_json");
    harness.state_mut().import_detections(&folder);
    assert!(harness.state().importing_detections());
    wait_import(&mut harness);
    let imported = detections(&harness);
    assert_eq!(imported.len(), 1, "{}", harness.state().status());
    assert_eq!(imported[0].actor, "subject");
    assert_eq!(imported[0].frames.len(), 20);
    assert!(
        harness.state().status().contains("20 frames"),
        "{}",
        harness.state().status()
    );
    // The solve uses them: the in-betweens near the detected frames are detected, not
    // interpolated.
    step_until(
        &mut harness,
        Duration::from_secs(120),
        "the solve used the detections within 2 minutes",
        |h| solution_has_origin(h, mocap_annotator::motion::JointOrigin::Detected, None),
    );

    harness.state_mut().undo();
    harness.step();
    assert!(detections(&harness).is_empty());

    // Not OpenPose's: refused, the project unchanged.
    let bad = tempfile::tempdir().unwrap();
    std::fs::write(
        bad.path().join("frame_0001.json"),
        b"{\"people\": [{\"pose_keypoints_2d\": [1, 2]}]}",
    )
    .unwrap();
    harness.state_mut().import_detections(bad.path());
    wait_import(&mut harness);
    assert!(detections(&harness).is_empty());
    let status = harness.state().status().to_owned();
    assert!(
        status.contains("not imported") && status.contains("frame_0001.json"),
        "{status}"
    );
    // A path that is not there: said at once.
    harness
        .state_mut()
        .import_detections(&bad.path().join("missing"));
    assert!(harness.state().status().contains("no such file"));
    assert_eq!(std::fs::read(&path).unwrap(), before);
}

/// The window runs the pose network after the tracking, as `solve` does: its proposals reach
/// the solution, its results are kept beside the project, and Video > Pose network turns it
/// off (the next answer has no proposals).
#[test]
fn the_window_runs_the_pose_network_and_turns_it_off() {
    use mocap_annotator::motion::JointOrigin;
    let (_dir, path) = demo_copy();
    let mut harness = harness_opening(&path);
    let wait = |harness: &mut Harness<'_, AnnotatorApp>, want: bool, what: &str| {
        step_until(harness, Duration::from_secs(240), what, |h| {
            solution_has_origin(h, JointOrigin::Proposed, None) == want
        });
    };
    wait(
        &mut harness,
        true,
        "the network's proposals within 4 minutes",
    );
    assert!(harness.state().solve_error().is_none());
    // Where a joint's value came from the network, its centre says so.
    {
        use mocap_annotator::scene::colors::PROPOSED_COLOR;
        use mocap_annotator::scene::{OverlayStyle, overlay_primitives};
        let state = harness.state();
        let project = &state.document().expect("the demo").project;
        let solution = state.solution().expect("a solution");
        let proposed_centres =
            overlay_primitives(project, Some(solution), 15, 15, &OverlayStyle::default())
                .iter()
                .filter(|p| p.color == PROPOSED_COLOR)
                .count();
        assert!(proposed_centres > 0, "no proposed joint drawn on frame 15");
    }
    assert!(
        path.with_file_name("balancing.pose-cache.json").is_file(),
        "the network's results kept beside the project"
    );
    harness.state_mut().set_use_network(false);
    wait(&mut harness, false, "a solution without the network");
}

/// `mocap-annotator --no-network PROJECT` opens the window with the pose network off: the
/// solver's last answer is the tracked one, nothing was proposed and nothing kept beside the
/// project.
#[test]
fn the_window_opened_without_the_network_never_runs_it() {
    use mocap_annotator::motion::JointOrigin;
    let (_dir, path) = demo_copy();
    let mut harness = window_harness::harness_without_network(&path);
    step_until(
        &mut harness,
        Duration::from_secs(240),
        "the tracked answer within 4 minutes",
        |h| solution_has_origin(h, JointOrigin::Tracked, None) && !h.state().is_solving(),
    );
    assert!(!solution_has_origin(&harness, JointOrigin::Proposed, None));
    assert!(!path.with_file_name("balancing.pose-cache.json").exists());
}

/// `P` on a frame between key-frames proposes the actor's joints there from the solution (the
/// pose network's, once it ran) as clicks, making it a key-frame, as one edit that undo takes
/// back; the joints already marked are kept.
#[test]
fn joints_are_proposed_on_a_new_keyframe_and_undone() {
    use mocap_annotator::motion::JointOrigin;
    let (_dir, path) = demo_copy();
    let mut harness = harness_opening(&path);
    step_until(
        &mut harness,
        Duration::from_secs(240),
        "the network's answer",
        |h| solution_has_origin(h, JointOrigin::Proposed, Some(15)),
    );
    let marks_at = |h: &Harness<'_, AnnotatorApp>, frame: u64| {
        h.state().document().and_then(|d| {
            d.project
                .keyframes
                .iter()
                .find(|k| k.is_main_view() && k.frame == frame)
                .and_then(|k| k.actors.get("subject"))
                .map(|m| m.joints.len())
        })
    };
    assert_eq!(marks_at(&harness, 15), None);
    harness.state_mut().set_frame(15);
    harness.state_mut().accept_proposal();
    let proposed_marks = marks_at(&harness, 15).expect("frame 15 became a key-frame");
    assert!(proposed_marks >= 14, "{proposed_marks} joints proposed");
    assert!(
        harness.state().status().contains("from the pose network"),
        "{}",
        harness.state().status()
    );
    // Again: nothing left to propose, nothing changed.
    harness.state_mut().accept_proposal();
    assert_eq!(marks_at(&harness, 15), Some(proposed_marks));
    harness.state_mut().undo();
    assert_eq!(marks_at(&harness, 15), None);
}
