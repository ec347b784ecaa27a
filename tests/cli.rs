#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

//! The real `mocap-annotator` binary driven through `solve PROJECT --cameras OUT.json`
//! (spec `shared/spec/project-format.md`, "Outputs of solve"):
//!
//! - valid projects, built by projecting the floor rectangle through a known camera, give
//!   one camera per frame that matches the truth;
//! - every kind of bad input fails with a non-zero status and one line on stderr that names
//!   the project file (and the key-frame and field where they apply), never a panic, never a
//!   change to the project file and never an output file;
//! - the outputs that are not there yet say so.

mod cli_common;
mod support;

use cli_common::*;
use std::ffi::OsString;
use std::fs;
use std::process::Command;

use mocap_annotator::geometry::PinholeCamera;
use serde_json::{Value, json};

#[test]
fn static_camera_is_recovered_in_every_frame() {
    let outcome = run_solve(&to_text(&valid_project(Motion::Static)));
    let cameras = frames_of(&assert_solves(&outcome), &KEYFRAMES);
    let truth = truth(Motion::Static, 0);
    for (frame, camera) in cameras.iter().enumerate() {
        assert_matches_truth(camera, &truth, frame as u64);
    }
    assert_eq!(
        outcome.files(),
        [CAMERAS_NAME, PROJECT_NAME],
        "no stray files"
    );
}

#[test]
fn moving_camera_is_recovered_at_keyframes_and_followed_in_between() {
    let outcome = run_solve(&to_text(&valid_project(Motion::Moving)));
    let cameras = frames_of(&assert_solves(&outcome), &KEYFRAMES);
    for &frame in &KEYFRAMES {
        assert_matches_truth(
            &cameras[frame as usize],
            &truth(Motion::Moving, frame),
            frame,
        );
    }
    // In between: the centre, which moves in a straight line, is the truth; the focal length
    // lies between its neighbours'.
    for frame in 1..40u64 {
        if KEYFRAMES.contains(&frame) {
            continue;
        }
        let camera = &cameras[frame as usize];
        let centre_error =
            (camera.centre_in_world() - truth(Motion::Moving, frame).centre_in_world()).norm();
        assert!(
            centre_error < CENTRE_TOLERANCE_M,
            "frame {frame}: centre {centre_error} m off"
        );
        let before = cameras[(frame - frame % 10) as usize].focal_px;
        let after = cameras[(frame - frame % 10 + 10) as usize].focal_px;
        assert!(
            (before.min(after)..=before.max(after)).contains(&camera.focal_px),
            "frame {frame}: focal {} is not between {before} and {after}",
            camera.focal_px
        );
    }
    // After the last key-frame the camera is held.
    for frame in 41..FRAME_COUNT {
        assert_eq!(
            cameras[frame as usize], cameras[40],
            "frame {frame} holds key-frame 40"
        );
    }
    assert_eq!(
        outcome.files(),
        [CAMERAS_NAME, PROJECT_NAME],
        "no stray files"
    );
}

#[test]
fn keyframes_may_come_in_any_order_in_the_file() {
    let mut document = valid_project(Motion::Moving);
    let keyframes = document["keyframes"].as_array().unwrap().clone();
    document["keyframes"] = Value::Array(
        [2, 0, 4, 1, 3]
            .iter()
            .map(|&index| keyframes[index].clone())
            .collect(),
    );
    let cameras = frames_of(&assert_solves(&run_solve(&to_text(&document))), &KEYFRAMES);
    for &frame in &KEYFRAMES {
        assert_matches_truth(
            &cameras[frame as usize],
            &truth(Motion::Moving, frame),
            frame,
        );
    }
}

#[test]
fn a_static_camera_keyframe_without_floor_marks_is_fine() {
    let mut document = valid_project(Motion::Static);
    document["keyframes"][3] = json!({ "frame": 30 });
    let cameras = frames_of(&assert_solves(&run_solve(&to_text(&document))), &KEYFRAMES);
    let truth = truth(Motion::Static, 0);
    for (frame, camera) in cameras.iter().enumerate() {
        assert_matches_truth(camera, &truth, frame as u64);
    }
}

// ---------------------------------------------------------------------------------------
// 2. Bad input: one line, naming the file (and the key-frame and field), nothing changed
// ---------------------------------------------------------------------------------------

#[test]
fn malformed_json() {
    let text =
        to_text(&valid_project(Motion::Moving)).replacen("\"version\": 1,", "\"version\": 1,,", 1);
    assert_fails_cleanly(&run_solve(&text), &["line 3, column", "not valid JSON"]);
}

#[test]
fn truncated_json() {
    let text = to_text(&valid_project(Motion::Moving));
    let half = &text[..text.len() / 2];
    assert_fails_cleanly(&run_solve(half), &["ends early", "truncated"]);
}

#[test]
fn empty_file() {
    assert_fails_cleanly(&run_solve(""), &["ends early"]);
}

#[test]
fn missing_project_file() {
    let outcome = run_solve_bytes(None);
    assert_fails_cleanly(&outcome, &["cannot read the project file"]);
    // The system's reason once (the error quotes its cause, which the chain repeated).
    assert_eq!(
        outcome.stderr().matches("os error").count(),
        1,
        "{}",
        outcome.stderr()
    );
}

#[test]
fn another_format() {
    let text = moving_with(|document| document["format"] = json!("blender-scene"));
    assert_fails_cleanly(
        &run_solve(&text),
        &[
            "not a mocap-annotator project",
            "format: \"blender-scene\" is not \"mocap-annotator-project\"",
        ],
    );
}

#[test]
fn a_newer_version() {
    let text = moving_with(|document| document["version"] = json!(2));
    assert_fails_cleanly(
        &run_solve(&text),
        &["version: ", "format version 2", "reads version 1"],
    );
}

#[test]
fn version_zero() {
    let text = moving_with(|document| document["version"] = json!(0));
    assert_fails_cleanly(&run_solve(&text), &["version: version 0 does not exist"]);
}

#[test]
fn unknown_joint_name() {
    let text = moving_with(|document| {
        document["keyframes"][0]["actors"]["p1"]["joints"]["left_elbw"] =
            json!({ "px": [900.0, 500.0] });
    });
    assert_fails_cleanly(
        &run_solve(&text),
        &[
            "key-frame 0: actors.p1.joints.left_elbw: ",
            "\"left_elbw\"",
            "not a joint",
        ],
    );
}

#[test]
fn actor_not_in_actors() {
    let text = moving_with(|document| {
        document["keyframes"][1]["actors"] = json!({ "p2": { "joints": {} } });
    });
    assert_fails_cleanly(
        &run_solve(&text),
        &["key-frame 10: actors.p2: ", "\"p2\" is not listed"],
    );
}

#[test]
fn reference_not_in_references() {
    let text = moving_with(|document| {
        document["keyframes"][1]["floor"][0]["reference"] = json!("cort");
    });
    assert_fails_cleanly(
        &run_solve(&text),
        &[
            "key-frame 10: floor[0].reference: ",
            "\"cort\"",
            "\"court\"",
        ],
    );
}

#[test]
fn three_corners() {
    let corners = &true_corners(20)[..3];
    assert_fails_cleanly(
        &run_solve(&corners_of_keyframe_20(json!(corners))),
        &[
            "key-frame 20: floor[0].corners_px: ",
            "3 corners",
            "exactly 4",
        ],
    );
}

#[test]
fn five_corners() {
    let mut corners = true_corners(20);
    corners.push([960.0, 540.0]);
    assert_fails_cleanly(
        &run_solve(&corners_of_keyframe_20(json!(corners))),
        &["key-frame 20: floor[0].corners_px: ", "5 corners"],
    );
}

#[test]
fn repeated_corners() {
    let mut corners = true_corners(20);
    corners[2] = corners[1];
    assert_fails_cleanly(
        &run_solve(&corners_of_keyframe_20(json!(corners))),
        &[
            "key-frame 20: floor[0].corners_px: ",
            "corners 1 and 2 are the same point",
        ],
    );
}

#[test]
fn three_collinear_corners() {
    let corners = json!([
        [800.0, 600.0],
        [1100.0, 600.0],
        [1400.0, 600.0],
        [900.0, 900.0]
    ]);
    assert_fails_cleanly(
        &run_solve(&corners_of_keyframe_20(corners)),
        &[
            "key-frame 20: floor[0].corners_px: ",
            "corners 0, 1 and 2",
            "in a line",
        ],
    );
}

#[test]
fn self_crossing_corners() {
    let mut corners = true_corners(20);
    corners.swap(2, 3);
    assert_fails_cleanly(
        &run_solve(&corners_of_keyframe_20(json!(corners))),
        &["key-frame 20: floor[0].corners_px: ", "crosses itself"],
    );
}

#[test]
fn non_convex_corners() {
    let corners = json!([
        [800.0, 600.0],
        [1400.0, 600.0],
        [1000.0, 700.0],
        [800.0, 900.0]
    ]);
    assert_fails_cleanly(
        &run_solve(&corners_of_keyframe_20(corners)),
        &[
            "key-frame 20: floor[0].corners_px: ",
            "not convex",
            "at corner 2",
        ],
    );
}

#[test]
fn a_coordinate_too_large_for_a_number() {
    // serde_json cannot hold 1e999, so write a marker value and replace it in the text.
    let mut corners = true_corners(20);
    corners[1][0] = 1234.5625;
    let text = corners_of_keyframe_20(json!(corners));
    assert_eq!(text.matches("1234.5625").count(), 1);
    let text = text.replace("1234.5625", "1e999");
    // The spec: the message names the file, the key-frame and the field at fault.
    assert_fails_cleanly(
        &run_solve(&text),
        &["too large", "key-frame 20", "floor[0].corners_px"],
    );
}

#[test]
fn a_negative_frame() {
    let text = moving_with(|document| document["keyframes"][2]["frame"] = json!(-20));
    assert_fails_cleanly(
        &run_solve(&text),
        &["keyframes[2].frame: ", "frame -20 is negative"],
    );
}

#[test]
fn a_frame_past_the_end_of_the_clip() {
    let text = moving_with(|document| document["keyframes"][4]["frame"] = json!(FRAME_COUNT));
    assert_fails_cleanly(
        &run_solve(&text),
        &[
            "key-frame 50: frame: ",
            "past the end of the clip",
            "50 frames",
        ],
    );
}

#[test]
fn duplicate_keyframes() {
    let text = moving_with(|document| document["keyframes"][3]["frame"] = json!(10));
    assert_fails_cleanly(
        &run_solve(&text),
        &[
            "key-frame 10: frame: ",
            "keyframes[1] and keyframes[3] are both frame 10",
        ],
    );
}

#[test]
fn reference_width_zero() {
    let text = moving_with(|document| document["references"][0]["width_m"] = json!(0.0));
    assert_fails_cleanly(
        &run_solve(&text),
        &["references[0].width_m: ", "not a rectangle side"],
    );
}

#[test]
fn reference_width_negative() {
    let text = moving_with(|document| document["references"][0]["width_m"] = json!(-2.0));
    assert_fails_cleanly(
        &run_solve(&text),
        &["references[0].width_m: ", "-2.0", "not a rectangle side"],
    );
}

#[test]
fn fps_zero() {
    let text = moving_with(|document| document["video"]["fps"] = json!(0.0));
    assert_fails_cleanly(&run_solve(&text), &["video.fps: ", "not a frame rate"]);
}

#[test]
fn no_video_and_no_width() {
    let text = moving_with(|document| {
        document["video"].as_object_mut().unwrap().remove("width");
    });
    assert_fails_cleanly(&run_solve(&text), &["video.width: ", "missing"]);
}

#[test]
fn reversed_winding_puts_the_camera_under_the_floor() {
    // Clockwise seen from above: the mirror image of the rectangle (corner 0 ↔ 1, 3 ↔ 2),
    // which only a camera under the floor sees.
    let true_order = true_corners(20);
    let clockwise = [true_order[1], true_order[0], true_order[3], true_order[2]];
    assert_fails_cleanly(
        &run_solve(&corners_of_keyframe_20(json!(clockwise))),
        &["key-frame 20: ", "under the floor", "counter-clockwise"],
    );
}

#[test]
fn reversed_winding_of_a_static_camera_names_a_keyframe() {
    let mut document = valid_project(Motion::Static);
    for index in 0..KEYFRAMES.len() {
        let corners = document["keyframes"][index]["floor"][0]["corners_px"].clone();
        document["keyframes"][index]["floor"][0]["corners_px"] =
            json!([corners[1], corners[0], corners[3], corners[2]]);
    }
    assert_fails_cleanly(
        &run_solve(&to_text(&document)),
        &["key-frame 0: ", "under the floor"],
    );
}

#[test]
fn moving_camera_keyframe_without_floor_corners() {
    let text = moving_with(|document| document["keyframes"][3] = json!({ "frame": 30 }));
    assert_fails_cleanly(
        &run_solve(&text),
        &["key-frame 30: ", "moving camera", "floor"],
    );
}

/// The valid moving-camera project with key-frame 20 seen by `camera`.
fn moving_with_keyframe_20_seen_by(camera: &PinholeCamera, focal_px: Option<f64>) -> String {
    let corners = corners_seen_by(camera);
    moving_with(|document| {
        document["keyframes"][2]["floor"][0]["corners_px"] = json!(corners);
        document["camera"]["focal_px"] = json!(focal_px);
    })
}

/// A static camera looking down from above the rectangle, in every key-frame.
fn static_looking_down(camera: &PinholeCamera, focal_px: Option<f64>) -> String {
    let corners = corners_seen_by(camera);
    let keyframes = KEYFRAMES
        .iter()
        .map(|&frame| keyframe(frame, &corners))
        .collect();
    let mut document = project_with_keyframes(Motion::Static, keyframes);
    document["camera"]["focal_px"] = json!(focal_px);
    to_text(&document)
}

/// Headings of the camera about the vertical for the straight-down views: the calibration's
/// answer must not depend on which way the image's top points.
const YAWS_DEG: [f64; 9] = [0.0, 15.0, 30.0, 45.0, 90.0, 135.0, 180.0, 270.0, 333.0];

#[test]
fn straight_down_view_is_reported_as_fronto_parallel() {
    // Exactly straight down, in key-frame 20 of a moving camera, whichever way it is turned.
    for yaw_deg in YAWS_DEG {
        eprintln!("camera turned {yaw_deg}°");
        let camera = looking_down_turned(0.0, yaw_deg);
        assert_fails_cleanly(
            &run_solve(&moving_with_keyframe_20_seen_by(&camera, None)),
            &["key-frame 20: ", "fronto-parallel", "camera.focal_px"],
        );
    }
}

#[test]
fn nearly_straight_down_view_is_reported_as_fronto_parallel() {
    // A little off straight down (under the 4° limit), in key-frame 20 of a moving camera.
    for tilt_deg in [0.5, 1.5, 3.5] {
        for yaw_deg in YAWS_DEG {
            eprintln!("tilt {tilt_deg}°, camera turned {yaw_deg}°");
            let camera = looking_down_turned(tilt_deg, yaw_deg);
            assert_fails_cleanly(
                &run_solve(&moving_with_keyframe_20_seen_by(&camera, None)),
                &["key-frame 20: ", "fronto-parallel", "camera.focal_px"],
            );
        }
    }
}

#[test]
fn straight_down_static_camera_is_reported_as_fronto_parallel() {
    for tilt_deg in [0.0, 1.5] {
        eprintln!("tilt {tilt_deg}°");
        assert_fails_cleanly(
            &run_solve(&static_looking_down(&looking_down(tilt_deg), None)),
            &["key-frame 0: ", "fronto-parallel", "camera.focal_px"],
        );
    }
}

#[test]
fn straight_down_view_solves_with_a_known_focal_length() {
    for tilt_deg in [0.0, 1.5] {
        for yaw_deg in YAWS_DEG {
            // Static camera: recovered exactly.
            eprintln!("static camera, tilt {tilt_deg}°, turned {yaw_deg}°");
            let truth = looking_down_turned(tilt_deg, yaw_deg);
            let outcome = run_solve(&static_looking_down(&truth, Some(truth.focal_px)));
            let cameras = frames_of(&assert_solves(&outcome), &KEYFRAMES);
            for (frame, camera) in cameras.iter().enumerate() {
                assert_matches_truth(camera, &truth, frame as u64);
            }
        }
    }
    // Moving camera with key-frame 20 looking down, whichever way it is turned (the other
    // key-frames' true focal lengths differ a little from the one given, and the smoothness
    // priors pull key-frame 20 towards its neighbours, so only success is asserted).
    for tilt_deg in [0.0, 1.5] {
        for yaw_deg in YAWS_DEG {
            eprintln!("moving camera, tilt {tilt_deg}°, turned {yaw_deg}°");
            let truth = looking_down_turned(tilt_deg, yaw_deg);
            let outcome = run_solve(&moving_with_keyframe_20_seen_by(
                &truth,
                Some(truth.focal_px),
            ));
            let cameras = frames_of(&assert_solves(&outcome), &KEYFRAMES);
            assert!(
                cameras
                    .iter()
                    .all(|camera| camera.focal_px == truth.focal_px),
                "the known focal length is kept"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// 4. Other command lines
// ---------------------------------------------------------------------------------------

#[test]
fn no_subcommand_on_a_missing_file_does_not_panic() {
    let outcome = run_with(None, |path| vec![path.into()]);
    let report = outcome.describe();
    let code = outcome.output.status.code();
    assert!(
        code.is_some() && code != Some(0) && code != Some(101),
        "{report}"
    );
    assert!(!outcome.stderr().contains("panicked"), "{report}");
    assert!(
        outcome.stderr().ends_with('\n') && outcome.stderr().matches('\n').count() == 1,
        "not one line:\n{report}"
    );
    assert!(outcome.files().is_empty(), "{report}");
}

#[test]
fn help_does_not_panic() {
    for args in [vec!["--help"], vec!["solve", "--help"], vec!["help"]] {
        let outcome = run_with(None, |_| args.iter().map(OsString::from).collect());
        let report = outcome.describe();
        assert!(outcome.output.status.success(), "{args:?}:\n{report}");
        assert!(!outcome.stderr().contains("panicked"), "{report}");
        assert!(outcome.stdout().contains("solve"), "{args:?}:\n{report}");
        assert!(outcome.files().is_empty(), "{report}");
    }
}

#[test]
fn solve_without_a_project_is_a_usage_error() {
    let outcome = run_with(None, |_| vec!["solve".into()]);
    let report = outcome.describe();
    let code = outcome.output.status.code();
    assert!(
        code.is_some() && code != Some(0) && code != Some(101),
        "{report}"
    );
    assert!(!outcome.stderr().contains("panicked"), "{report}");
}

/// The demo project solves end to end and its joints CSV has a row per frame per joint.
#[test]
fn the_demo_writes_a_joints_row_for_every_frame_and_joint() {
    let scratch = tempfile::TempDir::new().unwrap();
    let joints = scratch.path().join("joints.csv");
    let demo = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/demo/balancing.mocap.json"
    );
    let before = fs::read(demo).unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_mocap-annotator"))
        .args(["solve", demo, "--joints"])
        .arg(&joints)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert_eq!(fs::read(demo).unwrap(), before, "the project file changed");
    let text = fs::read_to_string(&joints).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("frame,actor,joint,x_m,y_m,z_m,source,reprojection_px")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 100 * 19);
    for row in &rows {
        assert_eq!(row.len(), 8);
        for value in &row[3..6] {
            assert!(value.parse::<f64>().unwrap().is_finite());
        }
        assert!(row[6] == "keyframe" || row[6] == "inbetween");
    }
    // Key-frames every 10th frame, with reprojection errors on the marked joints.
    let keyframe_rows = rows.iter().filter(|r| r[6] == "keyframe").count();
    assert_eq!(keyframe_rows, 10 * 19);
    assert!(rows.iter().any(|r| r[6] == "keyframe" && !r[7].is_empty()));
}

/// An actor with too few joints does not stop the cameras: `solve --cameras` succeeds and
/// warns, naming the actor and the key-frame; `--joints` needs every actor and fails.
#[test]
fn an_actor_being_annotated_warns_for_cameras_and_fails_for_joints() {
    let scratch = tempfile::TempDir::new().unwrap();
    let project = scratch.path().join("p.mocap.json");
    fs::write(
        &project,
        r#"{"format":"mocap-annotator-project","version":1,
        "video":{"path":null,"width":1920,"height":1080,"fps":25,"frame_count":10},
        "camera":{"motion":"static"},"references":[{"id":"r","width_m":4,"length_m":3}],
        "actors":[{"id":"p1"}],
        "keyframes":[{"frame":0,"floor":[{"reference":"r","corners_px":[[700,880],[1410,905],[1320,655],[812,640]]}],
        "actors":{"p1":{"joints":{"head":{"px":[1012,310]}}}}}]}"#,
    )
    .unwrap();
    let run = |option: &str, file: &str| {
        Command::new(env!("CARGO_BIN_EXE_mocap-annotator"))
            .arg("solve")
            .arg(&project)
            .arg(option)
            .arg(scratch.path().join(file))
            .output()
            .unwrap()
    };
    let cameras = run("--cameras", "c.json");
    let stderr = String::from_utf8_lossy(&cameras.stderr);
    assert!(cameras.status.success(), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("warning") && stderr.contains("actor p1") && stderr.contains("key-frame 0"),
        "{stderr}"
    );
    assert!(scratch.path().join("c.json").exists());
    let joints = run("--joints", "j.csv");
    let stderr = String::from_utf8_lossy(&joints.stderr);
    assert_eq!(joints.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("actor p1") && !stderr.contains("panicked"),
        "{stderr}"
    );
    assert!(!scratch.path().join("j.csv").exists());
    // Asking for every output at once writes none of them, the cameras included.
    for option in ["--bvh", "--angles"] {
        let output = Command::new(env!("CARGO_BIN_EXE_mocap-annotator"))
            .arg("solve")
            .arg(&project)
            .arg("--cameras")
            .arg(scratch.path().join("all.json"))
            .arg(option)
            .arg(scratch.path().join("out"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{option}: {stderr}");
        assert!(stderr.contains("actor p1"), "{option}: {stderr}");
        assert!(!scratch.path().join("all.json").exists(), "{option}");
        assert!(!scratch.path().join("out").exists(), "{option}");
    }
}
