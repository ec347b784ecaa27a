//! Several views of one motion (spec "several views"), through the command line: two
//! cameras a quarter-turn apart, one at another frame rate and started later, each
//! calibrated from the same floor rectangle; the second view measures the depth that one
//! view leaves to priors, the views' order does not matter, a wrong offset is reported, and
//! bad views are refused with a message that names them.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use mocap_annotator::body::{Bone, BoneLengths, Joint, Pose};
use mocap_annotator::geometry::PinholeCamera;
use nalgebra::{Point2, Point3, Rotation3, Vector3};
use serde_json::{Value, json};

const MAIN_FPS: f64 = 30.0;
const MAIN_FRAMES: u64 = 41;
const SIDE_FPS: f64 = 60.0;
const SIDE_OFFSET_S: f64 = 0.2;
const SIDE_FRAMES: u64 = 70;

/// The actor at time `t` (s): walking across the floor, its left arm and right knee
/// swinging through depth, so that one view alone cannot tell their side.
fn pose_at(t: f64, lengths: &BoneLengths) -> Pose {
    let heading = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3 + 0.4 * t);
    let leg = lengths.get(Bone::LeftThigh) + lengths.get(Bone::LeftShank);
    let mut pose = Pose::rest(Point3::new(1.5 + 0.5 * t, 1.5, 0.039 * 1.75 + leg), heading);
    let swing = 0.9 * (2.0 * t).sin();
    pose.set_direction(
        Bone::LeftUpperArm,
        heading * Vector3::new(0.0, swing.sin(), -swing.cos()),
    );
    pose.set_direction(
        Bone::LeftForearm,
        heading * Vector3::new(0.0, (swing + 0.6).sin(), -(swing + 0.6).cos()),
    );
    let knee = 0.6 * (1.0 + (3.0 * t).cos()) / 2.0;
    pose.set_direction(
        Bone::RightThigh,
        heading * Vector3::new(0.0, knee.sin(), -knee.cos()),
    );
    pose
}

fn cameras() -> (PinholeCamera, PinholeCamera) {
    let target = Point3::new(2.0, 1.5, 0.9);
    let front = PinholeCamera::looking_at(
        1500.0,
        Point2::new(960.0, 540.0),
        Point3::new(2.0, -6.0, 1.6),
        target,
    )
    .unwrap();
    let side = PinholeCamera::looking_at(
        1100.0,
        Point2::new(640.0, 360.0),
        Point3::new(9.0, 2.0, 1.8),
        target,
    )
    .unwrap();
    (front, side)
}

fn corners_in(camera: &PinholeCamera) -> Vec<[f64; 2]> {
    [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]]
        .iter()
        .map(|c| {
            let p = camera.project(&Point3::new(c[0], c[1], 0.0)).unwrap();
            [p.x, p.y]
        })
        .collect()
}

/// Key-frames of one camera: its frames `frames` at `fps`, taken at `f / fps + offset_s`
/// on the first view's clock, with the floor on the first.
fn keyframes_of(
    camera: &PinholeCamera,
    frames: impl Iterator<Item = u64>,
    fps: f64,
    offset_s: f64,
    view: Option<&str>,
) -> Vec<Value> {
    let lengths = BoneLengths::for_stature(1.75);
    frames
        .enumerate()
        .map(|(i, frame)| {
            let joints = pose_at(frame as f64 / fps + offset_s, &lengths).joint_positions(&lengths);
            let mut clicked = serde_json::Map::new();
            for joint in Joint::ALL {
                let p = camera.project(&joints[joint.index()]).unwrap();
                clicked.insert(joint.name().into(), json!({ "px": [p.x, p.y] }));
            }
            let mut keyframe = json!({ "frame": frame, "actors": { "a": { "joints": clicked } } });
            if i == 0 {
                keyframe["floor"] =
                    json!([{ "reference": "floor", "corners_px": corners_in(camera) }]);
            }
            if let Some(view) = view {
                keyframe["view"] = json!(view);
            }
            keyframe
        })
        .collect()
}

fn base_project(keyframes: Vec<Value>, fps: f64, frames: u64, size: [u32; 2]) -> Value {
    json!({
        "format": "mocap-annotator-project",
        "version": 1,
        "video": { "path": null, "width": size[0], "height": size[1], "fps": fps, "frame_count": frames },
        "camera": { "motion": "static" },
        "references": [ { "id": "floor", "width_m": 4.0, "length_m": 3.0 } ],
        "actors": [ { "id": "a" } ],
        "keyframes": keyframes,
    })
}

fn main_keyframes() -> Vec<Value> {
    keyframes_of(
        &cameras().0,
        (0..MAIN_FRAMES).step_by(8),
        MAIN_FPS,
        0.0,
        None,
    )
}

/// The side camera's key-frames: every 16th of its frames from the 4th (its clock: 0.2 s
/// later, 60 fps), the instants of the first view's key-frames from the second on.
fn side_keyframes(view: Option<&str>) -> Vec<Value> {
    keyframes_of(
        &cameras().1,
        (4..SIDE_FRAMES).step_by(16),
        SIDE_FPS,
        SIDE_OFFSET_S,
        view,
    )
}

fn side_view(offset_s: f64) -> Value {
    json!({
        "id": "side",
        "video": { "width": 1280, "height": 720, "fps": SIDE_FPS, "frame_count": SIDE_FRAMES },
        "camera": { "motion": "static" },
        "time_offset_s": offset_s,
    })
}

fn two_views(offset_s: f64) -> Value {
    let mut keyframes = main_keyframes();
    keyframes.extend(side_keyframes(Some("side")));
    let mut project = base_project(keyframes, MAIN_FPS, MAIN_FRAMES, [1920, 1080]);
    project["views"] = json!([side_view(offset_s)]);
    project
}

fn write(dir: &Path, name: &str, project: &Value) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(project).unwrap()).unwrap();
    path
}

fn solve(project: &Path, joints: &Path, extra: &[&Path]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_mocap-annotator"));
    command
        .arg("solve")
        .arg(project)
        .arg("--joints")
        .arg(joints);
    if let Some(cameras) = extra.first() {
        command.arg("--cameras").arg(cameras);
    }
    command.output().unwrap()
}

/// Every (frame, joint) position of the joints CSV.
fn read_joints(path: &Path) -> Vec<((u64, String), Point3<f64>)> {
    let mut reader = csv::Reader::from_path(path).unwrap();
    reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            let v = |i: usize| r[i].parse::<f64>().unwrap();
            (
                (r[0].parse().unwrap(), r[2].to_owned()),
                Point3::new(v(3), v(4), v(5)),
            )
        })
        .collect()
}

/// Mean error (m) of the joints CSV over `frames` of the first view's clock.
fn mean_error(path: &Path, frames: impl Fn(u64) -> bool) -> f64 {
    let lengths = BoneLengths::for_stature(1.75);
    let mut errors = Vec::new();
    for ((frame, name), fitted) in read_joints(path) {
        if !frames(frame) {
            continue;
        }
        let joint = Joint::ALL.iter().find(|j| j.name() == name).unwrap();
        let truth = pose_at(frame as f64 / MAIN_FPS, &lengths).joint_positions(&lengths);
        errors.push((fitted - truth[joint.index()]).norm());
    }
    errors.iter().sum::<f64>() / errors.len() as f64
}

fn succeeded(output: &Output) -> String {
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(output.status.success(), "{stderr}");
    stderr
}

#[test]
fn a_second_view_measures_the_depth_and_its_cameras_are_exported() {
    let scratch = tempfile::TempDir::new().unwrap();
    let one = write(
        scratch.path(),
        "one.mocap.json",
        &base_project(main_keyframes(), MAIN_FPS, MAIN_FRAMES, [1920, 1080]),
    );
    let two = write(scratch.path(), "two.mocap.json", &two_views(SIDE_OFFSET_S));
    let (one_csv, two_csv, cameras) = (
        scratch.path().join("one.csv"),
        scratch.path().join("two.csv"),
        scratch.path().join("cameras.json"),
    );
    succeeded(&solve(&one, &one_csv, &[]));
    let stderr = succeeded(&solve(&two, &two_csv, &[&cameras]));
    assert!(!stderr.contains("warning"), "{stderr}");
    // The key-frames both views see (the first is the front view's alone).
    let keyframes = |f: u64| f.is_multiple_of(8) && f >= 8;
    let (alone, together) = (
        mean_error(&one_csv, keyframes),
        mean_error(&two_csv, keyframes),
    );
    assert!(
        together < 0.02 && together < alone / 2.0,
        "key-frames: one view {alone} m, two views {together} m"
    );
    // Every frame of the first view's clock, the side view's key-frames between them too.
    assert_eq!(read_joints(&two_csv).len() as u64, MAIN_FRAMES * 19);
    assert!(mean_error(&two_csv, |_| true) < 0.03);

    let cameras: Value = serde_json::from_str(&std::fs::read_to_string(&cameras).unwrap()).unwrap();
    let frames = cameras["frames"].as_array().unwrap();
    let side: Vec<&Value> = frames.iter().filter(|f| f["view"] == "side").collect();
    assert_eq!(frames.len() as u64, MAIN_FRAMES + SIDE_FRAMES);
    assert_eq!(side.len() as u64, SIDE_FRAMES);
    assert!(frames[0].get("view").is_none());
    // The side camera lands in the first view's world: its centre within 5 cm of the truth.
    let rotation: Vec<Vec<f64>> = serde_json::from_value(side[0]["rotation"].clone()).unwrap();
    let translation: Vec<f64> = serde_json::from_value(side[0]["translation_m"].clone()).unwrap();
    let centre: Vec<f64> = (0..3)
        .map(|j| -(0..3).map(|i| rotation[i][j] * translation[i]).sum::<f64>())
        .collect();
    let truth = [9.0, 2.0, 1.8];
    let off = (0..3)
        .map(|i| (centre[i] - truth[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(off < 0.05, "side camera centre {centre:?}");
}

#[test]
fn the_order_of_the_views_does_not_change_the_result() {
    let scratch = tempfile::TempDir::new().unwrap();
    let first = write(
        scratch.path(),
        "front.mocap.json",
        &two_views(SIDE_OFFSET_S),
    );
    // The side camera first: its clock is the outputs' clock, so the front view starts
    // 0.2 s before it (a negative offset).
    let mut keyframes = side_keyframes(None);
    keyframes.extend(keyframes_of(
        &cameras().0,
        (0..MAIN_FRAMES).step_by(8),
        MAIN_FPS,
        0.0,
        Some("front"),
    ));
    let mut swapped = base_project(keyframes, SIDE_FPS, SIDE_FRAMES, [1280, 720]);
    swapped["views"] = json!([{
        "id": "front",
        "video": { "width": 1920, "height": 1080, "fps": MAIN_FPS, "frame_count": MAIN_FRAMES },
        "camera": { "motion": "static" },
        "time_offset_s": -SIDE_OFFSET_S,
    }]);
    let second = write(scratch.path(), "side.mocap.json", &swapped);
    let (a, b) = (scratch.path().join("a.csv"), scratch.path().join("b.csv"));
    succeeded(&solve(&first, &a, &[]));
    succeeded(&solve(&second, &b, &[]));
    // The same instants: the front view's frame f is the side view's 2 f - 12.
    let front = read_joints(&a);
    let side: std::collections::HashMap<(u64, String), Point3<f64>> =
        read_joints(&b).into_iter().collect();
    let mut errors = Vec::new();
    for ((frame, joint), p) in front {
        if !frame.is_multiple_of(8) || frame < 8 {
            continue;
        }
        if let Some(q) = side.get(&(2 * frame - 12, joint)) {
            errors.push((p - q).norm());
        }
    }
    assert!(errors.len() > 50);
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!(mean < 0.005, "the two orders differ by {mean} m");
}

#[test]
fn an_empty_list_of_views_changes_nothing() {
    let scratch = tempfile::TempDir::new().unwrap();
    let plain = base_project(main_keyframes(), MAIN_FPS, MAIN_FRAMES, [1920, 1080]);
    let mut listed = plain.clone();
    listed["views"] = json!([]);
    let (a, b) = (
        write(scratch.path(), "a.mocap.json", &plain),
        write(scratch.path(), "b.mocap.json", &listed),
    );
    let (a_csv, b_csv) = (scratch.path().join("a.csv"), scratch.path().join("b.csv"));
    succeeded(&solve(&a, &a_csv, &[]));
    succeeded(&solve(&b, &b_csv, &[]));
    assert_eq!(std::fs::read(a_csv).unwrap(), std::fs::read(b_csv).unwrap());
}

#[test]
fn a_wrong_time_offset_is_reported_with_the_one_that_fits() {
    let scratch = tempfile::TempDir::new().unwrap();
    // The side view's clicks were taken 0.2 s after its frames' times say.
    let project = write(
        scratch.path(),
        "late.mocap.json",
        &two_views(SIDE_OFFSET_S - 0.1),
    );
    let stderr = succeeded(&solve(&project, &scratch.path().join("j.csv"), &[]));
    assert!(
        stderr.contains("view \"side\"") && stderr.contains("is its offset right?"),
        "{stderr}"
    );
    assert!(
        stderr.contains("at 0.2000")
            || stderr.contains("at 0.1833")
            || stderr.contains("at 0.2167"),
        "{stderr}"
    );
    let right = write(
        scratch.path(),
        "right.mocap.json",
        &two_views(SIDE_OFFSET_S),
    );
    let stderr = succeeded(&solve(&right, &scratch.path().join("k.csv"), &[]));
    assert!(
        stderr.contains("no offset within ±1 s fits clearly better") && !stderr.contains("warning"),
        "{stderr}"
    );
}

#[test]
fn bad_views_are_refused_naming_the_view_and_nothing_is_written() {
    let scratch = tempfile::TempDir::new().unwrap();
    let mut cases = Vec::new();
    // The side view marks another rectangle than the first view's.
    let mut other_floor = two_views(SIDE_OFFSET_S);
    let references = other_floor["references"].as_array_mut().unwrap();
    references.push(json!({ "id": "mat", "width_m": 4.0, "length_m": 3.0 }));
    for keyframe in other_floor["keyframes"].as_array_mut().unwrap() {
        if keyframe["view"] == "side"
            && let Some(floor) = keyframe.get_mut("floor")
        {
            floor[0]["reference"] = json!("mat");
        }
    }
    cases.push((
        "other_floor",
        other_floor,
        vec!["view \"side\"", "key-frame 4", "floor rectangle"],
    ));
    // Its frames end before the first view's begin.
    cases.push((
        "never_overlaps",
        two_views(-10.0),
        vec!["view \"side\"", "never overlap"],
    ));
    // A key-frame of a view that the project does not list.
    let mut unknown = two_views(SIDE_OFFSET_S);
    unknown["keyframes"]
        .as_array_mut()
        .unwrap()
        .last_mut()
        .unwrap()["view"] = json!("top");
    cases.push((
        "unknown",
        unknown,
        vec!["\"top\" is not a view of the project"],
    ));
    for (name, project, expected) in cases {
        let path = write(scratch.path(), &format!("{name}.mocap.json"), &project);
        let before = std::fs::read(&path).unwrap();
        let joints = scratch.path().join(format!("{name}.csv"));
        let output = solve(&path, &joints, &[]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{name}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{name}: {stderr}");
        for text in expected {
            assert!(stderr.contains(text), "{name}: {stderr}");
        }
        assert!(!joints.exists(), "{name}");
        assert_eq!(std::fs::read(&path).unwrap(), before, "{name}");
    }
}
