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

use std::ffi::OsString;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use mocap_annotator::geometry::PinholeCamera;
use nalgebra::{Matrix3, Point2, Point3, Rotation3, Vector3};
use serde_json::{Value, json};
use tempfile::TempDir;

mod support;

const BINARY: &str = env!("CARGO_BIN_EXE_mocap-annotator");
const PROJECT_NAME: &str = "clip.mocap.json";
const CAMERAS_NAME: &str = "cameras.json";
const WIDTH: u32 = 1920;
const HEIGHT: u32 = 1080;
const FRAME_COUNT: u64 = 50;
const KEYFRAMES: [u64; 5] = [0, 10, 20, 30, 40];
const REFERENCE_WIDTH_M: f64 = 4.0;
const REFERENCE_LENGTH_M: f64 = 3.0;
/// Exact corners: the recovered focal length must be this close, relatively (0.01 %)...
const FOCAL_TOLERANCE: f64 = 1e-4;
/// ...and the camera centre this close, in metres (1 mm).
const CENTRE_TOLERANCE_M: f64 = 1e-3;

// ---------------------------------------------------------------------------------------
// Ground truth and projects
// ---------------------------------------------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Motion {
    Static,
    Moving,
}

impl Motion {
    fn name(self) -> &'static str {
        match self {
            Motion::Static => "static",
            Motion::Moving => "moving",
        }
    }
}

/// The image centre: the principal point when the project says `null`.
fn principal_point() -> Point2<f64> {
    Point2::new(f64::from(WIDTH) / 2.0, f64::from(HEIGHT) / 2.0)
}

/// The reference's corners in the world: counter-clockwise seen from above, 0→1 is +X,
/// 0→3 is +Y, on the floor Z = 0.
fn floor_corners_in_world() -> [Point3<f64>; 4] {
    [
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(REFERENCE_WIDTH_M, 0.0, 0.0),
        Point3::new(REFERENCE_WIDTH_M, REFERENCE_LENGTH_M, 0.0),
        Point3::new(0.0, REFERENCE_LENGTH_M, 0.0),
    ]
}

/// The true camera of `frame`. A static camera never moves; a moving one travels in a straight
/// line, pans and zooms at a constant rate (zero second differences, so the smoothness priors
/// of the moving-camera fit do not pull it off the truth).
fn truth(motion: Motion, frame: u64) -> PinholeCamera {
    let t = frame as f64;
    let (focal_px, centre, target) = match motion {
        Motion::Static => (
            1400.0,
            Point3::new(-3.0, -6.0, 5.0),
            Point3::new(2.0, 1.5, 0.0),
        ),
        Motion::Moving => (
            1400.0 * (0.004 * t).exp(),
            Point3::new(-3.0 + 0.05 * t, -6.0 + 0.02 * t, 5.0 + 0.01 * t),
            Point3::new(1.6 + 0.02 * t, 1.5, 0.0),
        ),
    };
    PinholeCamera::looking_at(focal_px, principal_point(), centre, target).expect("a camera")
}

/// A camera right above the rectangle looking at the floor `tilt_deg` away from straight down
/// (0: exactly straight down, the image plane parallel to the floor).
fn looking_down(tilt_deg: f64) -> PinholeCamera {
    looking_down_turned(tilt_deg, 0.0)
}

/// [`looking_down`] with the camera turned `yaw_deg` about the vertical (the image's top
/// towards world +Y at 0°, towards +X at −90°...).
fn looking_down_turned(tilt_deg: f64, yaw_deg: f64) -> PinholeCamera {
    let focal_px = 1400.0;
    let centre = Point3::new(2.0, 1.5, 8.0);
    let (sin, cos) = (yaw_deg.to_radians() + std::f64::consts::FRAC_PI_2).sin_cos();
    if tilt_deg == 0.0 {
        // `looking_at` cannot say which way is up when looking along -Z. Rows: image x,
        // image y (down the image, so away from the image's top), optical axis (-Z).
        let rotation = Rotation3::from_matrix_unchecked(Matrix3::new(
            sin, -cos, 0.0, //
            -cos, -sin, 0.0, //
            0.0, 0.0, -1.0,
        ));
        return PinholeCamera {
            focal_px,
            principal_point: principal_point(),
            rotation,
            translation: -(rotation * centre.coords),
            pixel_aspect: 1.0,
        };
    }
    let reach = 8.0 * tilt_deg.to_radians().tan();
    let target = Point3::new(2.0 + reach * cos, 1.5 + reach * sin, 0.0);
    PinholeCamera::looking_at(focal_px, principal_point(), centre, target).expect("a camera")
}

/// Where `camera` sees the rectangle's corners, in corner order.
fn corners_seen_by(camera: &PinholeCamera) -> Vec<[f64; 2]> {
    floor_corners_in_world()
        .iter()
        .map(|corner| {
            let pixel = camera.project(corner).expect("the corner is in front");
            [pixel.x, pixel.y]
        })
        .collect()
}

/// A key-frame with the reference's corners.
fn keyframe(frame: u64, corners: &[[f64; 2]]) -> Value {
    json!({
        "frame": frame,
        "floor": [ { "reference": "court", "corners_px": corners } ]
    })
}

/// A project without video around `keyframes`.
fn project_with_keyframes(motion: Motion, keyframes: Vec<Value>) -> Value {
    json!({
        "format": "mocap-annotator-project",
        "version": 1,
        "video": {
            "path": null, "width": WIDTH, "height": HEIGHT, "fps": 25.0,
            "frame_count": FRAME_COUNT
        },
        "camera": { "motion": motion.name(), "principal_point": null, "focal_px": null },
        "references": [
            { "id": "court", "width_m": REFERENCE_WIDTH_M, "length_m": REFERENCE_LENGTH_M }
        ],
        "actors": [ { "id": "p1", "name": "Player 1", "color": "#e6194b" } ],
        "keyframes": keyframes
    })
}

/// The valid project: key-frames 0, 10, 20, 30, 40 (file index = frame / 10), each with the
/// floor corners the true camera sees, and a few joints of actor `p1` in key-frame 0.
fn valid_project(motion: Motion) -> Value {
    let keyframes = KEYFRAMES
        .iter()
        .map(|&frame| keyframe(frame, &corners_seen_by(&truth(motion, frame))))
        .collect();
    let mut document = project_with_keyframes(motion, keyframes);
    document["keyframes"][0]["actors"] = json!({
        "p1": { "joints": {
            "head": { "px": [1000.0, 400.0] },
            "pelvis": { "px": [1000.0, 600.0] },
            "left_elbow": { "px": [960.0, 480.0], "occluded": true, "depth": "nearer" }
        } }
    });
    document
}

fn to_text(document: &Value) -> String {
    serde_json::to_string_pretty(document).expect("JSON text")
}

/// The valid moving-camera project after `change`, as text.
fn moving_with(change: impl FnOnce(&mut Value)) -> String {
    let mut document = valid_project(Motion::Moving);
    change(&mut document);
    to_text(&document)
}

/// The corners of the valid moving-camera project in key-frame `frame`.
fn true_corners(frame: u64) -> Vec<[f64; 2]> {
    corners_seen_by(&truth(Motion::Moving, frame))
}

/// Sets the corners of key-frame 20 (file index 2) of a valid moving-camera project.
fn corners_of_keyframe_20(corners: Value) -> String {
    moving_with(|document| document["keyframes"][2]["floor"][0]["corners_px"] = corners)
}

// ---------------------------------------------------------------------------------------
// Running the binary
// ---------------------------------------------------------------------------------------

/// What one run of the binary did.
struct Outcome {
    /// The scratch folder (removed on drop); the run's working directory.
    folder: TempDir,
    /// The project file given to `solve` (absolute).
    project: PathBuf,
    /// The project file's bytes before the run (`None`: there was no file).
    before: Option<Vec<u8>>,
    output: Output,
}

impl Outcome {
    fn stderr(&self) -> String {
        String::from_utf8_lossy(&self.output.stderr).into_owned()
    }

    fn stdout(&self) -> String {
        String::from_utf8_lossy(&self.output.stdout).into_owned()
    }

    fn cameras_path(&self) -> PathBuf {
        self.folder.path().join(CAMERAS_NAME)
    }

    /// The names of the files in the scratch folder after the run, sorted.
    fn files(&self) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(self.folder.path())
            .expect("the scratch folder")
            .map(|entry| {
                entry
                    .expect("an entry")
                    .file_name()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect();
        names.sort();
        names
    }

    fn describe(&self) -> String {
        format!(
            "status {:?}\n--- stderr ---\n{}--- stdout ---\n{}",
            self.output.status,
            self.stderr(),
            self.stdout()
        )
    }
}

/// Runs the binary in a fresh scratch folder holding `project` (unless `None`) as
/// [`PROJECT_NAME`]; `args` gets the project's absolute path.
fn run_with(project: Option<&[u8]>, args: impl FnOnce(&Path) -> Vec<OsString>) -> Outcome {
    let folder = TempDir::new().expect("a scratch folder");
    let project_path = folder.path().join(PROJECT_NAME);
    if let Some(bytes) = project {
        fs::write(&project_path, bytes).expect("the project file");
    }
    let before = fs::read(&project_path).ok();
    let output = Command::new(BINARY)
        .args(args(&project_path))
        .current_dir(folder.path())
        .env("RUST_BACKTRACE", "0")
        .output()
        .expect("the binary runs");
    Outcome {
        folder,
        project: project_path,
        before,
        output,
    }
}

/// `solve PROJECT --cameras cameras.json` (paths in the scratch folder) on `project`'s bytes.
fn run_solve_bytes(project: Option<&[u8]>) -> Outcome {
    run_with(project, |path| {
        vec![
            "solve".into(),
            path.into(),
            "--cameras".into(),
            CAMERAS_NAME.into(),
        ]
    })
}

/// `solve PROJECT --cameras cameras.json` on a project file with this text.
fn run_solve(project_json: &str) -> Outcome {
    run_solve_bytes(Some(project_json.as_bytes()))
}

/// Asserts a clean failure: non-zero status that is not a panic's, one line on stderr that
/// names the project file and contains every one of `expected`, nothing on stdout, the
/// project file unchanged, and no file created.
fn assert_fails_cleanly(outcome: &Outcome, expected: &[&str]) {
    let report = outcome.describe();
    let stderr = outcome.stderr();
    let code = outcome.output.status.code();
    assert!(code.is_some(), "killed by a signal:\n{report}");
    assert_ne!(code, Some(0), "succeeded on bad input:\n{report}");
    assert_ne!(code, Some(101), "exit status of a panic:\n{report}");
    assert!(!stderr.contains("panicked"), "panicked:\n{report}");
    assert!(
        stderr.ends_with('\n') && stderr.matches('\n').count() == 1,
        "stderr is not exactly one line:\n{report}"
    );
    let project = outcome.project.display().to_string();
    assert!(
        stderr.contains(&project),
        "stderr does not name the project file {project}:\n{report}"
    );
    for word in expected {
        assert!(
            stderr.contains(word),
            "{word:?} is not on stderr:\n{report}"
        );
    }
    assert!(
        outcome.stdout().is_empty(),
        "printed on stdout while failing:\n{report}"
    );
    assert_eq!(
        fs::read(&outcome.project).ok(),
        outcome.before,
        "the project file changed:\n{report}"
    );
    assert!(
        !outcome.cameras_path().exists(),
        "the cameras file was written:\n{report}"
    );
    let expected_files: Vec<String> = if outcome.before.is_some() {
        vec![PROJECT_NAME.to_owned()]
    } else {
        Vec::new()
    };
    assert_eq!(
        outcome.files(),
        expected_files,
        "files were created:\n{report}"
    );
    // Last, so that the checks above are known to pass when only this one fails.
    assert!(
        stderr.matches("key-frame ").count() <= 1,
        "the message repeats itself:\n{report}"
    );
}

/// Asserts success with the project file unchanged; returns the cameras JSON.
fn assert_solves(outcome: &Outcome) -> Value {
    let report = outcome.describe();
    assert!(outcome.output.status.success(), "failed:\n{report}");
    assert!(
        !outcome.stderr().contains("panicked"),
        "panicked:\n{report}"
    );
    assert_eq!(
        fs::read(&outcome.project).ok(),
        outcome.before,
        "the project file changed:\n{report}"
    );
    let text = fs::read_to_string(outcome.cameras_path()).expect("the cameras file");
    serde_json::from_str(&text).expect("the cameras file is JSON")
}

// ---------------------------------------------------------------------------------------
// Reading the cameras JSON
// ---------------------------------------------------------------------------------------

fn number(value: &Value, what: &str) -> f64 {
    value
        .as_f64()
        .ok_or_else(|| format!("{what} is not a number: {value}"))
        .unwrap()
}

/// The array in `entry[field]`.
fn array<'a>(entry: &'a Value, field: &str) -> &'a Vec<Value> {
    entry[field]
        .as_array()
        .ok_or_else(|| format!("frame {}: {field} is not an array", entry["frame"]))
        .unwrap()
}

/// The camera of one entry of the cameras JSON; checks its fields and that the rotation is
/// a rotation.
fn camera_of(entry: &Value) -> PinholeCamera {
    let frame = &entry["frame"];
    let focal_px = number(&entry["focal_px"], "focal_px");
    let principal = array(entry, "principal_point");
    assert_eq!(principal.len(), 2, "frame {frame}: principal_point");
    let rows = array(entry, "rotation");
    assert_eq!(rows.len(), 3, "frame {frame}: rotation has 3 rows");
    for row in rows {
        assert_eq!(
            row.as_array().map(Vec::len),
            Some(3),
            "frame {frame}: rotation rows have 3 numbers"
        );
    }
    let r = |i: usize, j: usize| number(&rows[i][j], "rotation");
    let matrix = Matrix3::new(
        r(0, 0),
        r(0, 1),
        r(0, 2),
        r(1, 0),
        r(1, 1),
        r(1, 2),
        r(2, 0),
        r(2, 1),
        r(2, 2),
    );
    let off_orthonormal = (matrix * matrix.transpose() - Matrix3::identity()).norm();
    assert!(
        off_orthonormal < 1e-9,
        "frame {frame}: rotation is not orthonormal (|R Rᵀ − I| = {off_orthonormal:e})"
    );
    assert!(
        (matrix.determinant() - 1.0).abs() < 1e-9,
        "frame {frame}: rotation has determinant {}",
        matrix.determinant()
    );
    let translation = array(entry, "translation_m");
    assert_eq!(translation.len(), 3, "frame {frame}: translation_m");
    PinholeCamera {
        focal_px,
        principal_point: Point2::new(
            number(&principal[0], "principal_point"),
            number(&principal[1], "principal_point"),
        ),
        rotation: Rotation3::from_matrix_unchecked(matrix),
        translation: Vector3::new(
            number(&translation[0], "translation_m"),
            number(&translation[1], "translation_m"),
            number(&translation[2], "translation_m"),
        ),
        pixel_aspect: entry["pixel_aspect"].as_f64().unwrap_or(1.0),
    }
}

/// The frames of a cameras JSON: checks there is one per frame of the clip, in order, each
/// with its fields and `source`; returns the cameras.
fn frames_of(cameras: &Value, keyframes: &[u64]) -> Vec<PinholeCamera> {
    let frames = cameras["frames"].as_array().expect("a \"frames\" array");
    assert_eq!(frames.len() as u64, FRAME_COUNT, "one entry per frame");
    frames
        .iter()
        .enumerate()
        .map(|(index, entry)| {
            assert_eq!(
                entry["frame"].as_u64(),
                Some(index as u64),
                "frames[{index}]"
            );
            let expected = if keyframes.contains(&(index as u64)) {
                "keyframe"
            } else {
                "inbetween"
            };
            assert_eq!(
                entry["source"].as_str(),
                Some(expected),
                "frames[{index}].source"
            );
            camera_of(entry)
        })
        .collect()
}

/// Asserts that `camera` is `truth` (focal within 0.01 %, centre within 1 mm, same principal
/// point) and reprojects the rectangle where `truth` sees it.
fn assert_matches_truth(camera: &PinholeCamera, truth: &PinholeCamera, frame: u64) {
    let focal_error = (camera.focal_px - truth.focal_px).abs() / truth.focal_px;
    assert!(
        focal_error < FOCAL_TOLERANCE,
        "frame {frame}: focal {} px, truth {} px",
        camera.focal_px,
        truth.focal_px
    );
    let centre_error = (camera.centre_in_world() - truth.centre_in_world()).norm();
    assert!(
        centre_error < CENTRE_TOLERANCE_M,
        "frame {frame}: centre {:?}, truth {:?} ({centre_error} m off)",
        camera.centre_in_world(),
        truth.centre_in_world()
    );
    assert!(
        (camera.principal_point - truth.principal_point).norm() < 1e-9,
        "frame {frame}: principal point {:?}",
        camera.principal_point
    );
    for (corner, expected) in floor_corners_in_world().iter().zip(corners_seen_by(truth)) {
        let pixel = camera.project(corner).expect("the floor is in front");
        let error = (pixel - Point2::new(expected[0], expected[1])).norm();
        assert!(
            error < 0.05,
            "frame {frame}: corner {corner:?} reprojects {error} px off"
        );
    }
}

// ---------------------------------------------------------------------------------------
// 1. Valid projects
// ---------------------------------------------------------------------------------------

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
    assert_fails_cleanly(&run_solve_bytes(None), &["cannot read the project file"]);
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
