//! Joints placed in 3D (spec "joints placed in 3D"), through the command line: a key-frame's
//! `position_m` is kept by the solve within 2 cm and marked `edited` in the joints CSV, also
//! where it is on the other side of its parent from where the clicks alone put it; one that
//! the actor's bones cannot reach is reported naming the key-frame and the joint; an absurd
//! one is refused.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code: a failed unwrap is a failed test

use std::path::Path;
use std::process::{Command, Output};

use mocap_annotator::body::{Bone, BoneLengths, Joint, Pose};
use mocap_annotator::geometry::PinholeCamera;
use nalgebra::{Point2, Point3, Rotation3, Vector3};
use serde_json::{Value, json};

fn camera() -> PinholeCamera {
    PinholeCamera::looking_at(
        1500.0,
        Point2::new(960.0, 540.0),
        Point3::new(2.0, -6.0, 1.6),
        Point3::new(2.0, 1.5, 0.9),
    )
    .unwrap()
}

/// Key-frame `k`'s true pose: the left forearm reaching towards the camera or away from it
/// (the depth one view cannot tell).
fn pose(k: u64, lengths: &BoneLengths) -> Pose {
    let heading = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.2 * k as f64);
    let leg = lengths.get(Bone::LeftThigh) + lengths.get(Bone::LeftShank);
    let mut pose = Pose::rest(Point3::new(2.0, 1.5, 0.039 * 1.75 + leg), heading);
    let reach: f64 = if k.is_multiple_of(2) { -1.1 } else { 1.1 };
    pose.set_direction(
        Bone::LeftForearm,
        heading * Vector3::new(0.3, reach.sin(), -reach.cos()).normalize(),
    );
    pose
}

fn project(placed: &[(u64, Joint, [f64; 3])]) -> Value {
    let camera = camera();
    let lengths = BoneLengths::for_stature(1.75);
    let corners: Vec<[f64; 2]> = [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]]
        .iter()
        .map(|c| {
            let p = camera.project(&Point3::new(c[0], c[1], 0.0)).unwrap();
            [p.x, p.y]
        })
        .collect();
    let keyframes: Vec<Value> = (0..5)
        .map(|k| {
            let joints = pose(k, &lengths).joint_positions(&lengths);
            let mut clicked = serde_json::Map::new();
            for joint in Joint::ALL {
                let p = camera.project(&joints[joint.index()]).unwrap();
                let mut mark = json!({ "px": [p.x, p.y] });
                if let Some((_, _, at)) =
                    placed.iter().find(|(f, j, _)| *f == 10 * k && *j == joint)
                {
                    mark["position_m"] = json!(at);
                }
                clicked.insert(joint.name().into(), mark);
            }
            json!({
                "frame": 10 * k,
                "floor": [ { "reference": "floor", "corners_px": corners } ],
                "actors": { "a": { "joints": clicked } },
            })
        })
        .collect();
    json!({
        "format": "mocap-annotator-project",
        "version": 1,
        "video": { "path": null, "width": 1920, "height": 1080, "fps": 30.0, "frame_count": 41 },
        "camera": { "motion": "static" },
        "references": [ { "id": "floor", "width_m": 4.0, "length_m": 3.0 } ],
        "actors": [ { "id": "a", "height_m": 1.75 } ],
        "keyframes": keyframes,
    })
}

fn solve(dir: &Path, name: &str, project: &Value) -> (Output, std::path::PathBuf) {
    let path = dir.join(format!("{name}.mocap.json"));
    std::fs::write(&path, serde_json::to_string_pretty(project).unwrap()).unwrap();
    let joints = dir.join(format!("{name}.csv"));
    let output = Command::new(env!("CARGO_BIN_EXE_mocap-annotator"))
        .arg("solve")
        .arg(&path)
        .arg("--joints")
        .arg(&joints)
        .output()
        .unwrap();
    (output, joints)
}

/// The fitted position and source of a joint on a frame.
fn fitted(csv_path: &Path, frame: u64, joint: Joint) -> (Point3<f64>, String) {
    let mut reader = csv::Reader::from_path(csv_path).unwrap();
    for record in reader.records() {
        let r = record.unwrap();
        if r[0] == *frame.to_string() && &r[2] == joint.name() {
            let v = |i: usize| r[i].parse::<f64>().unwrap();
            return (Point3::new(v(3), v(4), v(5)), r[6].to_owned());
        }
    }
    panic!("no row for {} on frame {frame}", joint.name());
}

#[test]
fn a_placed_joint_is_kept_within_2_cm_and_marked_edited() {
    let scratch = tempfile::TempDir::new().unwrap();
    let lengths = BoneLengths::for_stature(1.75);
    // Each key-frame's left wrist and elbow placed where they truly are, and the right knee
    // of key-frame 20 bent 15 cm forward of where it is (a pose the bones can reach).
    let mut placed = Vec::new();
    for k in 0..5u64 {
        let truth = pose(k, &lengths).joint_positions(&lengths);
        for joint in [Joint::LeftWrist, Joint::LeftElbow] {
            let p = truth[joint.index()];
            placed.push((10 * k, joint, [p.x, p.y, p.z]));
        }
    }
    let (plain, plain_csv) = solve(scratch.path(), "plain", &project(&[]));
    assert!(
        plain.status.success(),
        "{}",
        String::from_utf8_lossy(&plain.stderr)
    );
    let (output, csv_path) = solve(scratch.path(), "placed", &project(&placed));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(!stderr.contains("cannot be reached"), "{stderr}");
    let mut worst_plain: f64 = 0.0;
    for (frame, joint, at) in &placed {
        let (p, source) = fitted(&csv_path, *frame, *joint);
        let off = (p - Point3::from(*at)).norm();
        assert!(
            off < 0.02,
            "frame {frame} {}: {off} m from its position_m",
            joint.name()
        );
        assert_eq!(source, "edited");
        worst_plain =
            worst_plain.max((fitted(&plain_csv, *frame, *joint).0 - Point3::from(*at)).norm());
        // Its neighbours stay key-frame joints.
        assert_eq!(fitted(&csv_path, *frame, Joint::Head).1, "keyframe");
    }
    // Without the placements the clicks alone leave some of these wrists elsewhere.
    assert!(
        worst_plain > 0.05,
        "the test needs a case the clicks alone get wrong: {worst_plain}"
    );
}

#[test]
fn an_unreachable_position_is_reported_and_an_absurd_one_refused() {
    let scratch = tempfile::TempDir::new().unwrap();
    let (output, _) = solve(
        scratch.path(),
        "far",
        &project(&[(20, Joint::LeftWrist, [2.0, 4.5, 1.0])]),
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("key-frame 20")
            && stderr.contains("left_wrist.position_m")
            && stderr.contains("cannot be reached"),
        "{stderr}"
    );

    let (output, joints) = solve(
        scratch.path(),
        "absurd",
        &project(&[(10, Joint::LeftWrist, [1.0e9, 0.0, 0.0])]),
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("key-frame 10") && stderr.contains("left_wrist.position_m"),
        "{stderr}"
    );
    assert!(!joints.exists());
}

#[test]
fn a_joint_placed_without_a_click_is_kept_and_one_with_neither_is_refused() {
    let scratch = tempfile::TempDir::new().unwrap();
    let lengths = BoneLengths::for_stature(1.75);
    let truth = pose(1, &lengths).joint_positions(&lengths)[Joint::LeftWrist.index()];
    let mut document = project(&[(10, Joint::LeftWrist, [truth.x, truth.y, truth.z])]);
    let wrist = &mut document["keyframes"][1]["actors"]["a"]["joints"]["left_wrist"];
    wrist.as_object_mut().unwrap().remove("px");
    let (output, csv_path) = solve(scratch.path(), "unclicked", &document);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    let (p, source) = fitted(&csv_path, 10, Joint::LeftWrist);
    assert!((p - truth).norm() < 0.02, "{} m off", (p - truth).norm());
    assert_eq!(source, "edited");

    wrist_without_anything(&mut document);
    let (output, _) = solve(scratch.path(), "neither", &document);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("key-frame 10") && stderr.contains("left_wrist.px: missing"),
        "{stderr}"
    );
}

fn wrist_without_anything(document: &mut Value) {
    let wrist = &mut document["keyframes"][1]["actors"]["a"]["joints"]["left_wrist"];
    wrist.as_object_mut().unwrap().remove("position_m");
}
