//! Shot-cut detection on real footage: an edit of the bundled real clips (three cameras of the
//! lab capture and the outdoor sports clip, cut together at known frames) is cut where it was
//! cut, and no real clip, each a single shot, is cut anywhere (the sports clip flickers as
//! the jumper passes in front of the sun: a run of large differences that is not a cut). The
//! full shared data's clips are checked too where they are here.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use std::path::Path;
use std::process::Command;

use mocap_annotator::project::load_project;
use mocap_annotator::video::cut_detection::detect_cuts;
use mocap_annotator::video::{FrameSource, SourceOptions};

mod support;

const BINARY: &str = env!("CARGO_BIN_EXE_mocap-annotator");

/// Where the edit of [`make_edit`] is cut, and its length.
const EDIT_CUTS: [u64; 4] = [40, 80, 91, 151];
const EDIT_FRAMES: u64 = 191;

/// Segments of the bundled real clips, scaled to one size and cut together: (clip, first
/// frame, frames): the lab's camera 1 (the demo), 2 and 3 (the same room seen from another
/// side, the hard case), the sports clip, camera 1 again. The cuts fall at [`EDIT_CUTS`].
fn make_edit(path: &Path) {
    let demo = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo/cam01.mp4");
    let segments = [
        (demo.clone(), 0, 40),
        (
            support::bundled("video/lab_balancing_cam02_first40.mp4"),
            0,
            40,
        ),
        (support::bundled("video/lab_static_cam03.mp4"), 0, 11),
        (support::bundled("video/sports2d_demo_640.mp4"), 0, 60),
        (demo, 60, 40),
    ];
    let mut command = Command::new("ffmpeg");
    command.args(["-v", "error", "-y"]);
    let mut graph = String::new();
    for (index, (clip, first, frames)) in segments.iter().enumerate() {
        command.arg("-i").arg(clip);
        graph.push_str(&format!(
            "[{index}:v]trim=start_frame={first}:end_frame={},scale=540:960,setsar=1,\
             settb=1/25,setpts=N[s{index}];",
            first + frames
        ));
    }
    for index in 0..segments.len() {
        graph.push_str(&format!("[s{index}]"));
    }
    graph.push_str(&format!("concat=n={}:v=1[out]", segments.len()));
    let status = command
        .args(["-filter_complex", &graph, "-map", "[out]", "-r", "25"])
        .args(["-c:v", "libx264", "-pix_fmt", "yuv420p"])
        .arg(path)
        .status()
        .expect("ffmpeg runs");
    assert!(status.success());
}

#[test]
fn an_edit_of_real_clips_is_cut_where_it_was_cut() {
    let dir = tempfile::tempdir().unwrap();
    let edit = dir.path().join("edit.mp4");
    make_edit(&edit);
    let output = Command::new(BINARY)
        .arg("detect-cuts")
        .arg(&edit)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(report["frame_count"], EDIT_FRAMES);
    assert_eq!(report["shot_cuts"], serde_json::json!(EDIT_CUTS));

    // --write stores them in a project whose video it is, and the project still loads.
    let project_path = dir.path().join("edit.mocap.json");
    let mut project: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo/balancing.mocap.json"),
        )
        .unwrap(),
    )
    .unwrap();
    project["video"] = serde_json::json!({ "path": "edit.mp4" });
    project["keyframes"] = serde_json::json!([]);
    std::fs::write(&project_path, serde_json::to_vec_pretty(&project).unwrap()).unwrap();
    let status = Command::new(BINARY)
        .arg("detect-cuts")
        .arg(&project_path)
        .arg("--write")
        .output()
        .unwrap();
    assert!(status.status.success(), "{status:?}");
    let project = load_project(&project_path).unwrap();
    assert_eq!(project.shot_cuts(), EDIT_CUTS);
    // --write on a video is refused, and says why.
    let refused = Command::new(BINARY)
        .arg("detect-cuts")
        .arg(&edit)
        .arg("--write")
        .output()
        .unwrap();
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("give the project"));
}

#[test]
fn no_real_clip_is_cut() {
    let mut clips = vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo/cam01.mp4")];
    clips.extend(support::video_files_under(&support::bundled("video")));
    assert!(clips.len() >= 7, "{clips:?}");
    if let Some(shared) = support::shared_data("", "no real clip is cut") {
        let full = support::video_files_under(&shared);
        assert!(full.len() >= 10, "{full:?}");
        clips.extend(full);
    }
    for clip in clips {
        let mut frames = FrameSource::open(&clip, SourceOptions::frame_rate(25.0)).unwrap();
        let count = frames.info().frame_count;
        let cuts = detect_cuts(&mut frames, count, &mut |_, _| true).unwrap();
        assert!(cuts.is_empty(), "{}: cuts {cuts:?}", clip.display());
    }
}

/// A new project made from an edited video finds its cuts on its own (one edit: undo takes
/// it back), draws them on the timeline, and X adds or removes one at the current frame.
#[test]
fn the_window_detects_the_cuts_of_a_new_video_and_x_toggles_one() {
    use egui_kittest::Harness;
    use mocap_annotator::app::AnnotatorApp;
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let edit = dir.path().join("edit.mp4");
    make_edit(&edit);
    let mut harness = Harness::builder()
        .with_size([1400.0, 860.0])
        .with_max_steps(60)
        .wgpu()
        .build_eframe(|cc| AnnotatorApp::new(cc, Some(&edit)));
    let cuts = |h: &Harness<'_, AnnotatorApp>| -> Vec<u64> {
        h.state()
            .document()
            .map(|d| d.project.shot_cuts().to_vec())
            .unwrap_or_default()
    };
    let deadline = Instant::now() + Duration::from_secs(60);
    while cuts(&harness).is_empty() {
        assert!(
            Instant::now() < deadline,
            "no cuts within a minute: {}",
            harness.state().status()
        );
        harness.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(cuts(&harness), EDIT_CUTS);
    assert!(
        harness
            .state()
            .status()
            .contains("4 shot cuts (frames 40, 80, 91, 151)"),
        "{}",
        harness.state().status()
    );
    harness.state_mut().undo();
    assert!(cuts(&harness).is_empty());
    harness.state_mut().redo();
    harness.state_mut().set_frame(80);
    harness.key_press(eframe::egui::Key::X);
    harness.run_steps(2);
    assert_eq!(cuts(&harness), [40, 91, 151], "X removed the cut at 80");
    harness.state_mut().set_frame(120);
    harness.key_press(eframe::egui::Key::X);
    harness.run_steps(2);
    assert_eq!(cuts(&harness), [40, 91, 120, 151], "X added one at 120");
}
