#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

//! The real `mocap-annotator` binary's outputs through `solve`: the joints CSV with its origins,
//! the BVH, the angles and ergonomics, the overlay video, awkward actor ids, interlaced and
//! non-square video (the shared fixtures in `cli_common`).

mod cli_common;
mod support;

use cli_common::*;
use std::fs;
use std::path::Path;
use std::process::Command;

use mocap_annotator::geometry::PinholeCamera;
use nalgebra::{Point2, Point3};
use serde_json::{Value, json};

/// The demo project's path in the repository.
fn demo_project() -> &'static str {
    concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/demo/balancing.mocap.json"
    )
}

/// `solve PROJECT --joints joints.csv --joint-origins EXTRA...` in a scratch folder: the
/// status, stderr and the CSV's rows (header first).
fn solve_with_origins(project: &Path, extra: &[&str]) -> (bool, String, Vec<Vec<String>>) {
    let scratch = tempfile::TempDir::new().unwrap();
    let joints = scratch.path().join("joints.csv");
    let before = fs::read(project).unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_mocap-annotator"))
        .arg("solve")
        .arg(project)
        .arg("--joints")
        .arg(&joints)
        .arg("--joint-origins")
        .args(extra)
        .output()
        .unwrap();
    assert_eq!(
        fs::read(project).unwrap(),
        before,
        "the project file changed"
    );
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    let rows = fs::read_to_string(&joints)
        .map(|text| {
            text.lines()
                .map(|l| l.split(',').map(str::to_owned).collect())
                .collect()
        })
        .unwrap_or_default();
    (output.status.success(), stderr, rows)
}

/// How many of the in-between rows come from each origin.
fn inbetween_origins(rows: &[Vec<String>]) -> std::collections::BTreeMap<String, usize> {
    let mut counts = std::collections::BTreeMap::new();
    for row in &rows[1..] {
        if row[6] == "inbetween" {
            *counts.entry(row[8].clone()).or_insert(0) += 1;
        }
    }
    counts
}

/// With its video and without the pose network, the demo's in-betweens are tracked: most
/// in-between joints say `tracked`, with a confidence and a reprojection error; key-frame
/// joints say `clicked` or `estimated`.
#[test]
fn the_demo_inbetweens_are_tracked_in_its_video() {
    let (ok, stderr, rows) = solve_with_origins(Path::new(demo_project()), &["--no-network"]);
    assert!(ok, "{stderr}");
    assert_eq!(
        rows[0].join(","),
        "frame,actor,joint,x_m,y_m,z_m,source,reprojection_px,origin,confidence"
    );
    assert_eq!(rows.len(), 1 + 100 * 19);
    for row in &rows[1..] {
        assert_eq!(row.len(), 10, "{row:?}");
        let confidence: f64 = row[9].parse().unwrap();
        assert!((0.0..=1.0).contains(&confidence), "{row:?}");
        match row[6].as_str() {
            "keyframe" => assert!(row[8] == "clicked" || row[8] == "estimated", "{row:?}"),
            "inbetween" => {
                assert!(row[8] == "tracked" || row[8] == "interpolated", "{row:?}");
                if row[8] == "tracked" {
                    assert!(confidence > 0.0, "{row:?}");
                    assert!(row[7].parse::<f64>().unwrap().is_finite(), "{row:?}");
                } else {
                    assert_eq!(confidence, 0.0, "{row:?}");
                }
            }
            other => panic!("source {other}"),
        }
    }
    let counts = inbetween_origins(&rows);
    let tracked = counts.get("tracked").copied().unwrap_or(0);
    let total: usize = counts.values().sum();
    assert_eq!(total, 90 * 19);
    assert!(
        tracked * 2 > total,
        "only {tracked} of {total} in-between joints tracked"
    );
}

/// With its video, the pose network looks at every frame: the in-between joints are fitted
/// to its proposals (`proposed`, with its confidence), the key-frames keep their clicks and
/// get the network's joints the user did not click; its results are kept beside the project,
/// and a second solve reuses them. A file that is not the model is refused, naming it.
#[test]
fn the_pose_network_proposes_the_inbetweens_and_keeps_its_results() {
    let scratch = tempfile::TempDir::new().unwrap();
    let demo = Path::new(demo_project());
    for file in ["balancing.mocap.json", "cam01.mp4"] {
        fs::copy(demo.with_file_name(file), scratch.path().join(file)).unwrap();
    }
    let project = scratch.path().join("balancing.mocap.json");
    let started = std::time::Instant::now();
    let (ok, stderr, rows) = solve_with_origins(&project, &[]);
    let first = started.elapsed();
    assert!(ok, "{stderr}");
    assert_eq!(rows.len(), 1 + 100 * 19);
    let mut origins = std::collections::BTreeMap::new();
    for row in &rows[1..] {
        let confidence: f64 = row[9].parse().unwrap();
        assert!((0.0..=1.0).contains(&confidence), "{row:?}");
        *origins.entry((row[6].clone(), row[8].clone())).or_insert(0) += 1;
        if row[8] == "proposed" {
            assert!(
                confidence > 0.0 && row[7].parse::<f64>().unwrap().is_finite(),
                "{row:?}"
            );
        }
    }
    let count = |source: &str, origin: &str| {
        origins
            .get(&(source.to_owned(), origin.to_owned()))
            .copied()
            .unwrap_or(0)
    };
    assert!(
        count("inbetween", "proposed") > 80 * 19 * 8 / 10,
        "{origins:?}"
    );
    assert!(count("keyframe", "clicked") >= 10 * 16, "{origins:?}");
    // The hands, never clicked in the demo, are the network's on the key-frames.
    assert!(count("keyframe", "proposed") >= 10 * 2, "{origins:?}");
    let cache = scratch.path().join("balancing.pose-cache.json");
    assert!(cache.exists(), "no cache beside the project");
    let kept = fs::read(&cache).unwrap();
    let started = std::time::Instant::now();
    let (ok, stderr, again) = solve_with_origins(&project, &[]);
    assert!(ok, "{stderr}");
    let differing = again.iter().zip(&rows).filter(|(a, b)| a != b).count();
    assert_eq!(differing, 0, "the cached results gave another solution");
    assert_eq!(again.len(), rows.len());
    assert_eq!(fs::read(&cache).unwrap(), kept, "nothing new to keep");
    assert!(
        started.elapsed() < first,
        "the second solve ({:?}) ran the network again ({first:?})",
        started.elapsed()
    );
    let garbage = scratch.path().join("model.tflite");
    fs::write(&garbage, b"not a model").unwrap();
    let (ok, stderr, _) =
        solve_with_origins(&project, &["--pose-model", garbage.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        stderr.contains("model.tflite") && stderr.contains("pose landmark model"),
        "{stderr}"
    );
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
}

/// `--no-tracking` interpolates every in-between, and the spec's columns stay the same.
#[test]
fn no_tracking_interpolates_every_inbetween() {
    let (ok, stderr, rows) = solve_with_origins(Path::new(demo_project()), &["--no-tracking"]);
    assert!(ok, "{stderr}");
    let counts = inbetween_origins(&rows);
    assert_eq!(counts.len(), 1, "{counts:?}");
    assert_eq!(counts.get("interpolated"), Some(&(90 * 19)));
    assert!(
        rows[1..]
            .iter()
            .all(|r| r[6] != "inbetween" || r[7].is_empty())
    );
}

/// A project whose video is missing or corrupt does not solve quietly without it: one line
/// names the video and says that `--no-tracking` solves without it, the exit status is not
/// zero and nothing is written; with `--no-tracking` it solves, the in-betweens interpolated.
#[test]
fn a_missing_or_corrupt_video_stops_the_solve_and_names_the_way_out() {
    let scratch = tempfile::TempDir::new().unwrap();
    let mut project: Value = serde_json::from_slice(&fs::read(demo_project()).unwrap()).unwrap();
    for (video, bytes) in [
        ("missing.mp4", None),
        (
            "corrupt.mp4",
            Some(&b"\x00\x00\x00\x18ftypmp42 this is not a video"[..]),
        ),
    ] {
        if let Some(bytes) = bytes {
            fs::write(scratch.path().join(video), bytes).unwrap();
        }
        project["video"]["path"] = Value::from(video);
        let path = scratch.path().join("project.mocap.json");
        fs::write(&path, serde_json::to_vec_pretty(&project).unwrap()).unwrap();
        let (ok, stderr, rows) = solve_with_origins(&path, &[]);
        assert!(!ok, "{stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(
            stderr.contains(video) && stderr.contains("--no-tracking"),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(rows.is_empty(), "a joints CSV was written");
        let (ok, stderr, rows) = solve_with_origins(&path, &["--no-tracking"]);
        assert!(ok, "{stderr}");
        assert!(
            stderr.contains("warning") && stderr.contains(video),
            "{stderr}"
        );
        let counts = inbetween_origins(&rows);
        assert_eq!(counts.get("interpolated"), Some(&(90 * 19)), "{counts:?}");
    }
}

/// Every CSV export is valid CSV whatever the actor ids hold (a comma, quotes, a line break,
/// non-ASCII): read back by the `csv` crate and by Python's `csv` module, every row has the
/// header's fields and the ids come back as they were. Two actors with ids that make the
/// same file name get two BVH files.
#[test]
fn every_csv_export_reads_back_for_awkward_actor_ids() {
    let scratch = tempfile::TempDir::new().unwrap();
    let mut project: Value = serde_json::from_slice(&fs::read(demo_project()).unwrap()).unwrap();
    let ids = ["sub,ject \"1\"", "línea\nnueva, ü"];
    let first = project["actors"][0].clone();
    project["actors"] = json!([
        { "id": ids[0], "name": first["name"], "color": first["color"] },
        { "id": ids[1], "name": "Twin", "color": "#3cb44b" },
    ]);
    let video = Path::new(demo_project()).with_file_name("cam01.mp4");
    project["video"]["path"] = json!(video);
    for keyframe in project["keyframes"].as_array_mut().unwrap() {
        let joints = keyframe["actors"]["subject"].take();
        keyframe["actors"] = json!({ ids[0]: joints.clone(), ids[1]: joints });
    }
    let path = scratch.path().join("awkward.mocap.json");
    fs::write(&path, serde_json::to_vec_pretty(&project).unwrap()).unwrap();
    let (joints, angles, bvh) = (
        scratch.path().join("joints.csv"),
        scratch.path().join("angles.csv"),
        scratch.path().join("bvh/"),
    );
    let output = Command::new(BINARY)
        .arg("solve")
        .arg(&path)
        .arg("--no-tracking")
        .arg("--joint-origins")
        .arg("--joints")
        .arg(&joints)
        .arg("--angles")
        .arg(&angles)
        .arg("--bvh")
        .arg(&bvh)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for (file, rows_per_frame) in [(&joints, 2 * 19), (&angles, 2)] {
        let mut reader = csv::Reader::from_path(file).unwrap();
        let width = reader.headers().unwrap().len();
        let mut seen = std::collections::BTreeMap::new();
        let mut rows = 0;
        for record in reader.records() {
            let record = record.unwrap();
            assert_eq!(record.len(), width, "{}: {record:?}", file.display());
            *seen.entry(record[1].to_owned()).or_insert(0) += 1;
            rows += 1;
        }
        assert_eq!(rows, 100 * rows_per_frame, "{}", file.display());
        assert_eq!(
            seen.keys().map(String::as_str).collect::<Vec<_>>(),
            {
                let mut sorted = ids.to_vec();
                sorted.sort();
                sorted
            },
            "{}",
            file.display()
        );
        // Python's csv module reads the same fields.
        let script = "import csv, json, sys\n\
            rows = list(csv.reader(open(sys.argv[1], newline='', encoding='utf-8')))\n\
            print(json.dumps({'widths': sorted({len(r) for r in rows}), 'rows': len(rows) - 1, \
            'ids': sorted({r[1] for r in rows[1:]})}))";
        match Command::new("python3")
            .arg("-c")
            .arg(script)
            .arg(file)
            .output()
        {
            Ok(python) if python.status.success() => {
                let report: Value = serde_json::from_slice(&python.stdout).unwrap();
                assert_eq!(report["widths"], json!([width]), "{}", file.display());
                assert_eq!(report["rows"], json!(rows), "{}", file.display());
                let mut sorted = ids.to_vec();
                sorted.sort();
                assert_eq!(report["ids"], json!(sorted), "{}", file.display());
            }
            other => println!("note: python3 did not read the CSV ({other:?}); skipped"),
        }
    }
    let mut files: Vec<String> = fs::read_dir(&bvh)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files, ["línea_nueva__ü.bvh", "sub_ject__1_.bvh"]);
}

/// With a video, the clip's size, rate and length are read from it (spec: `video.path`): a
/// project that leaves them out solves, and one that writes a wrong value is told so.
#[test]
fn the_clip_is_read_from_the_video_and_a_wrong_value_reported() {
    let scratch = tempfile::TempDir::new().unwrap();
    let mut project: Value = serde_json::from_slice(&fs::read(demo_project()).unwrap()).unwrap();
    let video = Path::new(demo_project()).with_file_name("cam01.mp4");
    project["video"] = json!({ "path": video });
    let path = scratch.path().join("project.mocap.json");
    fs::write(&path, serde_json::to_vec_pretty(&project).unwrap()).unwrap();
    let (ok, stderr, rows) = solve_with_origins(&path, &["--no-tracking"]);
    assert!(ok, "{stderr}");
    assert!(!stderr.contains("warning"), "{stderr}");
    assert_eq!(rows.len(), 1 + 100 * 19);
    project["video"]["frame_count"] = json!(99);
    fs::write(&path, serde_json::to_vec_pretty(&project).unwrap()).unwrap();
    let (ok, stderr, rows) = solve_with_origins(&path, &["--no-tracking"]);
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("video.frame_count is 99 in the project but 100 in the video"),
        "{stderr}"
    );
    assert_eq!(rows.len(), 1 + 100 * 19, "the video's length is used");
}

/// `video.field_rate`: an interlaced clip of 24 frames is worked as 48 fields, so a key-frame
/// may sit on field 47 and the cameras JSON has 48 entries.
#[test]
fn an_interlaced_clip_at_field_rate_has_twice_the_frames() {
    let media = tempfile::TempDir::new().unwrap();
    let clip = media.path().join("576i.mpg");
    support::make_576i(&clip, 24, &[]);
    let corners = corners_seen_by(&truth(Motion::Static, 0));
    let mut document = project_with_keyframes(
        Motion::Static,
        vec![keyframe(0, &corners), keyframe(47, &corners)],
    );
    document["video"] = json!({ "path": clip, "field_rate": true });
    document["camera"]["principal_point"] = json!([principal_point().x, principal_point().y]);
    let outcome = run_solve(&to_text(&document));
    let cameras = assert_solves(&outcome);
    assert_eq!(
        array(&cameras, "frames").len(),
        48,
        "{}",
        outcome.describe()
    );
    // Without field rate, field 47 is past the end of the 24-frame clip.
    document["video"]["field_rate"] = json!(false);
    let outcome = run_solve(&to_text(&document));
    assert!(!outcome.output.status.success(), "{}", outcome.describe());
    assert!(outcome.stderr().contains("47"), "{}", outcome.describe());
}

/// `video.shot_cuts`: a static camera is calibrated per shot (two tripods cut together), and
/// a moving camera is held, not interpolated, up to a cut and from it.
#[test]
fn each_shot_has_its_own_cameras_and_nothing_crosses_a_cut() {
    // Static: key-frames 0 and 10 seen by one camera, 30 and 40 by another; cut at 20.
    let (first, second) = (truth(Motion::Static, 0), looking_down_turned(30.0, 20.0));
    let mut document = project_with_keyframes(
        Motion::Static,
        vec![
            keyframe(0, &corners_seen_by(&first)),
            keyframe(10, &corners_seen_by(&first)),
            keyframe(30, &corners_seen_by(&second)),
            keyframe(40, &corners_seen_by(&second)),
        ],
    );
    document["video"]["shot_cuts"] = json!([20]);
    let cameras = frames_of(
        &assert_solves(&run_solve(&to_text(&document))),
        &[0, 10, 30, 40],
    );
    for (frame, camera) in cameras.iter().enumerate() {
        let truth = if frame < 20 { &first } else { &second };
        assert_matches_truth(camera, truth, frame as u64);
    }
    // Moving: key-frames 0, 10 | cut at 20 | 30, 40.
    let mut document = valid_project(Motion::Moving);
    document["keyframes"]
        .as_array_mut()
        .unwrap()
        .retain(|k| k["frame"] != json!(20));
    document["video"]["shot_cuts"] = json!([20]);
    let cameras = frames_of(
        &assert_solves(&run_solve(&to_text(&document))),
        &[0, 10, 30, 40],
    );
    for (frame, camera) in cameras.iter().enumerate().take(30).skip(11) {
        let held_from = if frame < 20 { 10 } else { 30 };
        assert_matches_truth(camera, &truth(Motion::Moving, held_from), frame as u64);
    }
    // A shot without key-frames is said on stderr.
    document["video"]["shot_cuts"] = json!([20, 25]);
    let outcome = run_solve(&to_text(&document));
    assert_solves(&outcome);
    assert!(
        outcome.stderr().contains("frames 20–24 has no key-frame"),
        "{}",
        outcome.describe()
    );
}

/// `video.pixel_aspect` (non-square pixels, as SD broadcast stores them): the floor corners
/// are clicked in stored pixels, the camera is calibrated in square ones and given back with
/// its pixel aspect (cameras JSON `pixel_aspect`, `focal_px_x`); it reprojects the clicks and
/// sits where the true camera is. Taken for square, the same clicks put it far from there.
#[test]
fn non_square_pixels_are_honoured_in_calibration() {
    let aspect = 64.0 / 45.0; // 16:9 PAL
    // The true camera in square pixels: the stored image is WIDTH / aspect pixels wide, the
    // principal point at its centre.
    let stored_width = (f64::from(WIDTH) / aspect).round();
    let square_truth = PinholeCamera::looking_at(
        1400.0,
        Point2::new(stored_width * aspect / 2.0, f64::from(HEIGHT) / 2.0),
        Point3::new(-3.0, -6.0, 5.0),
        Point3::new(2.0, 1.5, 0.0),
    )
    .unwrap();
    let stored_corners: Vec<[f64; 2]> = corners_seen_by(&square_truth)
        .iter()
        .map(|c| [c[0] / aspect, c[1]])
        .collect();
    let mut document = project_with_keyframes(
        Motion::Static,
        vec![keyframe(0, &stored_corners), keyframe(40, &stored_corners)],
    );
    document["video"]["width"] = json!(stored_width as u32);
    document["video"]["pixel_aspect"] = json!(aspect);
    let cameras = assert_solves(&run_solve(&to_text(&document)));
    let entry = &cameras["frames"][0];
    assert!((number(&entry["pixel_aspect"], "pixel_aspect") - aspect).abs() < 1e-12);
    let camera = camera_of(entry);
    assert!((number(&entry["focal_px_x"], "focal_px_x") - camera.fx()).abs() < 1e-9);
    assert!((camera.fy() - 1400.0).abs() < 0.1, "fy {}", camera.fy());
    assert!(
        (camera.fx() - 1400.0 / aspect).abs() < 0.1,
        "fx {}",
        camera.fx()
    );
    let centre_error = (camera.centre_in_world() - square_truth.centre_in_world()).norm();
    assert!(centre_error < CENTRE_TOLERANCE_M, "{centre_error} m");
    for (corner, clicked) in floor_corners_in_world().iter().zip(&stored_corners) {
        let pixel = camera.project(corner).unwrap();
        assert!((pixel - Point2::new(clicked[0], clicked[1])).norm() < 0.05);
    }
    // The same clicks taken for square pixels: another camera, far from the truth.
    document["video"]
        .as_object_mut()
        .unwrap()
        .remove("pixel_aspect");
    let cameras = assert_solves(&run_solve(&to_text(&document)));
    assert!(cameras["frames"][0].get("pixel_aspect").is_none());
    let square = camera_of(&cameras["frames"][0]);
    let wrong = (square.centre_in_world() - square_truth.centre_in_world()).norm();
    assert!(
        wrong > 0.3,
        "square pixels put the camera only {wrong} m off"
    );
}

/// The demo squeezed horizontally into pixels 64/45 times as wide as high (every click and
/// corner x divided by the aspect, `video.pixel_aspect` said) is the same scene: its joints
/// come out where the square-pixel demo's do.
#[test]
fn a_clip_of_non_square_pixels_solves_as_its_square_equivalent() {
    let scratch = tempfile::TempDir::new().unwrap();
    let mut square: Value = serde_json::from_slice(&fs::read(demo_project()).unwrap()).unwrap();
    square["video"] = json!({ "width": 1080, "height": 1920, "fps": 60.0, "frame_count": 100 });
    let aspect = 64.0 / 45.0;
    let mut squeezed = square.clone();
    squeezed["video"]["width"] = json!(759);
    squeezed["video"]["pixel_aspect"] = json!(aspect);
    squeezed["camera"]["principal_point"] = json!([540.0 / aspect, 960.0]);
    for keyframe in squeezed["keyframes"].as_array_mut().unwrap() {
        let floor = keyframe.get_mut("floor").and_then(Value::as_array_mut);
        for mark in floor.into_iter().flatten() {
            for corner in mark["corners_px"].as_array_mut().unwrap() {
                corner[0] = json!(corner[0].as_f64().unwrap() / aspect);
            }
        }
        let actors = keyframe.get_mut("actors").and_then(Value::as_object_mut);
        for marks in actors.into_iter().flat_map(|a| a.values_mut()) {
            for joint in marks["joints"].as_object_mut().unwrap().values_mut() {
                joint["px"][0] = json!(joint["px"][0].as_f64().unwrap() / aspect);
            }
        }
    }
    let positions = |document: &Value, name: &str| -> Vec<[f64; 3]> {
        let path = scratch.path().join(name);
        fs::write(&path, serde_json::to_vec_pretty(document).unwrap()).unwrap();
        let (ok, stderr, rows) = solve_with_origins(&path, &[]);
        assert!(ok, "{stderr}");
        rows[1..]
            .iter()
            .map(|r| [3, 4, 5].map(|c| r[c].parse::<f64>().unwrap()))
            .collect()
    };
    let (a, b) = (
        positions(&square, "square.mocap.json"),
        positions(&squeezed, "squeezed.mocap.json"),
    );
    assert_eq!(a.len(), 100 * 19);
    let distances: Vec<f64> = a
        .iter()
        .zip(&b)
        .map(|(p, q)| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .collect();
    let mean = distances.iter().sum::<f64>() / distances.len() as f64;
    let max = distances.iter().copied().fold(0.0, f64::max);
    assert!(mean < 0.01 && max < 0.05, "mean {mean} m, max {max} m");
}

/// `import-detections --openpose DIR` adds the actor's person of every OpenPose file (two
/// people a frame here: the subject chosen near the clicks and followed) as the project's
/// detections, rewriting it atomically; the solve then fits the frames between key-frames to
/// them (`detected`). A folder that is not OpenPose's is refused and the project kept.
#[test]
fn openpose_detections_are_imported_for_the_actor_and_used() {
    let scratch = tempfile::TempDir::new().unwrap();
    let project = scratch.path().join("demo.mocap.json");
    let mut document: Value = serde_json::from_slice(&fs::read(demo_project()).unwrap()).unwrap();
    document["video"] = json!({ "width": 1080, "height": 1920, "fps": 60.0, "frame_count": 100 });
    fs::write(&project, serde_json::to_vec_pretty(&document).unwrap()).unwrap();
    let folder =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pose2sim/balancing_cam01_json");
    let output = Command::new(BINARY)
        .args(["import-detections"])
        .arg(&project)
        .arg("--openpose")
        .arg(&folder)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let imported: Value = serde_json::from_slice(&fs::read(&project).unwrap()).unwrap();
    let detections = &imported["detections"][0];
    assert_eq!(detections["actor"], "subject");
    assert_eq!(detections["source"], "openpose-body25b");
    let frames = detections["frames"].as_object().unwrap();
    assert_eq!(frames.len(), 20);
    // On the key-frames (the demo's clicks are these files' subject) the same points.
    for frame in [0u64, 10] {
        let click = &imported["keyframes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|k| k["frame"] == frame)
            .unwrap()["actors"]["subject"]["joints"]["left_knee"]["px"];
        let detected = &frames[&frame.to_string()]["left_knee"];
        for axis in 0..2 {
            let (c, d) = (
                click[axis].as_f64().unwrap(),
                detected[axis].as_f64().unwrap(),
            );
            assert!(
                (c - d).abs() < 0.1,
                "frame {frame}: click {c}, detection {d}"
            );
        }
    }
    let (ok, stderr, rows) = solve_with_origins(&project, &[]);
    assert!(ok, "{stderr}");
    let detected = rows[1..]
        .iter()
        .filter(|r| r[6] == "inbetween" && r[8] == "detected")
        .count();
    assert!(detected > 18 * 14, "{detected} detected in-between joints");
    // Not OpenPose's: refused, the project as it was.
    let before = fs::read(&project).unwrap();
    let bad = scratch.path().join("bad");
    fs::create_dir(&bad).unwrap();
    fs::write(
        bad.join("frame_0001.json"),
        b"{\"people\": [{\"pose_keypoints_2d\": [1, 2]}]}",
    )
    .unwrap();
    let output = Command::new(BINARY)
        .args(["import-detections"])
        .arg(&project)
        .arg("--openpose")
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("frame_0001.json") && stderr.contains("75"),
        "{stderr}"
    );
    assert_eq!(fs::read(&project).unwrap(), before);
}
