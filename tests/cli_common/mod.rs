//! What the command-line tests share: projects built by projecting the floor rectangle
//! through a known camera, running the binary in a scratch folder, and reading its outputs.

#![allow(dead_code)] // each test file uses a part of it

use std::ffi::OsString;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use mocap_annotator::geometry::PinholeCamera;
use nalgebra::{Matrix3, Point2, Point3, Rotation3, Vector3};
use serde_json::{Value, json};
use tempfile::TempDir;

pub(crate) const BINARY: &str = env!("CARGO_BIN_EXE_mocap-annotator");
pub(crate) const PROJECT_NAME: &str = "clip.mocap.json";
pub(crate) const CAMERAS_NAME: &str = "cameras.json";
pub(crate) const WIDTH: u32 = 1920;
pub(crate) const HEIGHT: u32 = 1080;
pub(crate) const FRAME_COUNT: u64 = 50;
pub(crate) const KEYFRAMES: [u64; 5] = [0, 10, 20, 30, 40];
pub(crate) const REFERENCE_WIDTH_M: f64 = 4.0;
pub(crate) const REFERENCE_LENGTH_M: f64 = 3.0;
/// Exact corners: the recovered focal length must be this close, relatively (0.01 %)...
pub(crate) const FOCAL_TOLERANCE: f64 = 1e-4;
/// ...and the camera centre this close, in metres (1 mm).
pub(crate) const CENTRE_TOLERANCE_M: f64 = 1e-3;

// ---------------------------------------------------------------------------------------
// Ground truth and projects
// ---------------------------------------------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Motion {
    Static,
    Moving,
}

impl Motion {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Motion::Static => "static",
            Motion::Moving => "moving",
        }
    }
}

/// The image centre: the principal point when the project says `null`.
pub(crate) fn principal_point() -> Point2<f64> {
    Point2::new(f64::from(WIDTH) / 2.0, f64::from(HEIGHT) / 2.0)
}

/// The reference's corners in the world: counter-clockwise seen from above, 0→1 is +X,
/// 0→3 is +Y, on the floor Z = 0.
pub(crate) fn floor_corners_in_world() -> [Point3<f64>; 4] {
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
pub(crate) fn truth(motion: Motion, frame: u64) -> PinholeCamera {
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
pub(crate) fn looking_down(tilt_deg: f64) -> PinholeCamera {
    looking_down_turned(tilt_deg, 0.0)
}

/// [`looking_down`] with the camera turned `yaw_deg` about the vertical (the image's top
/// towards world +Y at 0°, towards +X at −90°...).
pub(crate) fn looking_down_turned(tilt_deg: f64, yaw_deg: f64) -> PinholeCamera {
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
pub(crate) fn corners_seen_by(camera: &PinholeCamera) -> Vec<[f64; 2]> {
    floor_corners_in_world()
        .iter()
        .map(|corner| {
            let pixel = camera.project(corner).expect("the corner is in front");
            [pixel.x, pixel.y]
        })
        .collect()
}

/// A key-frame with the reference's corners.
pub(crate) fn keyframe(frame: u64, corners: &[[f64; 2]]) -> Value {
    json!({
        "frame": frame,
        "floor": [ { "reference": "court", "corners_px": corners } ]
    })
}

/// A project without video around `keyframes`.
pub(crate) fn project_with_keyframes(motion: Motion, keyframes: Vec<Value>) -> Value {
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
pub(crate) fn valid_project(motion: Motion) -> Value {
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

pub(crate) fn to_text(document: &Value) -> String {
    serde_json::to_string_pretty(document).expect("JSON text")
}

/// The valid moving-camera project after `change`, as text.
pub(crate) fn moving_with(change: impl FnOnce(&mut Value)) -> String {
    let mut document = valid_project(Motion::Moving);
    change(&mut document);
    to_text(&document)
}

/// The corners of the valid moving-camera project in key-frame `frame`.
pub(crate) fn true_corners(frame: u64) -> Vec<[f64; 2]> {
    corners_seen_by(&truth(Motion::Moving, frame))
}

/// Sets the corners of key-frame 20 (file index 2) of a valid moving-camera project.
pub(crate) fn corners_of_keyframe_20(corners: Value) -> String {
    moving_with(|document| document["keyframes"][2]["floor"][0]["corners_px"] = corners)
}

// ---------------------------------------------------------------------------------------
// Running the binary
// ---------------------------------------------------------------------------------------

/// What one run of the binary did.
pub(crate) struct Outcome {
    /// The scratch folder (removed on drop); the run's working directory.
    pub(crate) folder: TempDir,
    /// The project file given to `solve` (absolute).
    pub(crate) project: PathBuf,
    /// The project file's bytes before the run (`None`: there was no file).
    pub(crate) before: Option<Vec<u8>>,
    pub(crate) output: Output,
}

impl Outcome {
    pub(crate) fn stderr(&self) -> String {
        String::from_utf8_lossy(&self.output.stderr).into_owned()
    }

    pub(crate) fn stdout(&self) -> String {
        String::from_utf8_lossy(&self.output.stdout).into_owned()
    }

    pub(crate) fn cameras_path(&self) -> PathBuf {
        self.folder.path().join(CAMERAS_NAME)
    }

    /// The names of the files in the scratch folder after the run, sorted.
    pub(crate) fn files(&self) -> Vec<String> {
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

    pub(crate) fn describe(&self) -> String {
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
pub(crate) fn run_with(
    project: Option<&[u8]>,
    args: impl FnOnce(&Path) -> Vec<OsString>,
) -> Outcome {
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
pub(crate) fn run_solve_bytes(project: Option<&[u8]>) -> Outcome {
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
pub(crate) fn run_solve(project_json: &str) -> Outcome {
    run_solve_bytes(Some(project_json.as_bytes()))
}

/// Asserts a clean failure: non-zero status that is not a panic's, one line on stderr that
/// names the project file and contains every one of `expected`, nothing on stdout, the
/// project file unchanged, and no file created.
pub(crate) fn assert_fails_cleanly(outcome: &Outcome, expected: &[&str]) {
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
pub(crate) fn assert_solves(outcome: &Outcome) -> Value {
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

pub(crate) fn number(value: &Value, what: &str) -> f64 {
    value
        .as_f64()
        .ok_or_else(|| format!("{what} is not a number: {value}"))
        .unwrap()
}

/// The array in `entry[field]`.
pub(crate) fn array<'a>(entry: &'a Value, field: &str) -> &'a Vec<Value> {
    entry[field]
        .as_array()
        .ok_or_else(|| format!("frame {}: {field} is not an array", entry["frame"]))
        .unwrap()
}

/// The camera of one entry of the cameras JSON; checks its fields and that the rotation is
/// a rotation.
pub(crate) fn camera_of(entry: &Value) -> PinholeCamera {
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
pub(crate) fn frames_of(cameras: &Value, keyframes: &[u64]) -> Vec<PinholeCamera> {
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
pub(crate) fn assert_matches_truth(camera: &PinholeCamera, truth: &PinholeCamera, frame: u64) {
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
