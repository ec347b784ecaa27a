//! The BVH export of the bundled demo, checked by the tools a user would open it with:
//! Blender 3.4 headless (Debian's `blender`, installed by `scripts/install-system-packages.sh`)
//! and a second, independent BVH parser (the `bvh_anim` crate), both against the joints CSV
//! of the same solve.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use mocap_annotator::body::Joint;
use nalgebra::{Point3, Rotation3, Vector3};

const DEMO: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/demo/balancing.mocap.json"
);
const DEMO_FRAMES: usize = 100;
const DEMO_FPS: f64 = 60.0;

struct Solved {
    _dir: tempfile::TempDir,
    bvh: PathBuf,
    joints: PathBuf,
}

fn solve_demo(units: &str) -> Solved {
    let dir = tempfile::tempdir().unwrap();
    let bvh = dir.path().join("subject.bvh");
    let joints = dir.path().join("joints.csv");
    let output = Command::new(env!("CARGO_BIN_EXE_mocap-annotator"))
        .args(["solve", DEMO, "--bvh-units", units, "--bvh"])
        .arg(&bvh)
        .arg("--joints")
        .arg(&joints)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "solve failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    Solved {
        _dir: dir,
        bvh,
        joints,
    }
}

/// frame → joint name → world position (m), for the demo's one actor.
fn read_joints_csv(path: &Path) -> HashMap<usize, HashMap<String, Point3<f64>>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut frames: HashMap<usize, HashMap<String, Point3<f64>>> = HashMap::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let p = Point3::new(
            f[3].parse().unwrap(),
            f[4].parse().unwrap(),
            f[5].parse().unwrap(),
        );
        frames
            .entry(f[0].parse().unwrap())
            .or_default()
            .insert(f[2].to_string(), p);
    }
    frames
}

#[test]
fn blender_imports_the_demo_bvh_with_its_bones_on_the_joints() {
    let solved = solve_demo("cm");
    let report = solved.bvh.with_extension("blender.json");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/blender_check_bvh.py");
    let output = Command::new("blender")
        .args(["-b", "--factory-startup", "--python", script, "--"])
        .arg(&solved.bvh)
        .arg(&solved.joints)
        .args(["subject", "cm"])
        .arg(&report)
        .output()
        .unwrap_or_else(|e| {
            panic!("cannot run blender ({e}): run scripts/install-system-packages.sh first")
        });
    assert!(
        output.status.success() && report.exists(),
        "blender failed:\n{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let bones: Vec<&str> = report["bones"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b.as_str().unwrap())
        .collect();
    let posing: Vec<&str> = Joint::POSING_FEATURES
        .iter()
        .map(|j| j.name())
        .filter(|name| bones.contains(name))
        .collect();
    assert_eq!(posing.len(), 14, "bones: {bones:?}");
    assert_eq!(report["frames"].as_u64(), Some(DEMO_FRAMES as u64));
    assert!((report["fps"].as_f64().unwrap() - DEMO_FPS).abs() < 0.01);
    let checked = report["checked"].as_object().unwrap();
    let mut frames: Vec<usize> = checked.keys().map(|k| k.parse().unwrap()).collect();
    frames.sort_unstable();
    assert_eq!(frames, [0, DEMO_FRAMES / 2, DEMO_FRAMES - 1]);
    for (frame, error) in checked {
        let error = error.as_f64().unwrap();
        assert!(
            error < 0.02,
            "frame {frame}: a bone head is {error} m from its joint: {}",
            report["errors_m"][frame]
        );
    }
}

/// Forward kinematics of a file read by `bvh_anim`, in f64: joint name → position (file
/// units, BVH axes) of one frame. Written here from the BVH definition, independent of the
/// crate's own reader and of mocap-annotator's.
fn bvh_anim_positions(bvh: &bvh_anim::Bvh, frame: usize) -> HashMap<String, Point3<f64>> {
    let motion = bvh.frames().nth(frame).unwrap();
    let mut globals: Vec<(Point3<f64>, Rotation3<f64>)> = Vec::new();
    let mut positions = HashMap::new();
    for joint in bvh.joints() {
        let data = joint.data();
        let offset = data.offset();
        let mut translation = Vector3::new(offset.x as f64, offset.y as f64, offset.z as f64);
        let mut local = Rotation3::identity();
        for channel in data.channels() {
            let value = f64::from(motion[channel]);
            let axis = match channel.channel_type().axis() {
                bvh_anim::Axis::X => Vector3::x_axis(),
                bvh_anim::Axis::Y => Vector3::y_axis(),
                bvh_anim::Axis::Z => Vector3::z_axis(),
            };
            if channel.channel_type().is_rotation() {
                local *= Rotation3::from_axis_angle(&axis, value.to_radians());
            } else {
                translation[channel.channel_type().axis() as usize] += value;
            }
        }
        let (position, rotation) = match data.parent_index() {
            None => (Point3::from(translation), local),
            Some(parent) => {
                let (p, r) = globals[parent];
                (p + r * translation, r * local)
            }
        };
        assert_eq!(globals.len(), data.index());
        globals.push((position, rotation));
        positions.insert(data.name().to_string(), position);
    }
    positions
}

#[test]
fn an_independent_parser_reads_back_every_joint_of_every_frame() {
    for (units, per_metre) in [("cm", 100.0), ("m", 1.0)] {
        let solved = solve_demo(units);
        let joints = read_joints_csv(&solved.joints);
        let bvh = bvh_anim::from_bytes(std::fs::read(&solved.bvh).unwrap()).unwrap();
        assert_eq!(bvh.frames().count(), DEMO_FRAMES);
        assert!((bvh.frame_time().as_secs_f64() - 1.0 / DEMO_FPS).abs() < 1e-6);
        let mut worst = 0.0f64;
        for frame in 0..DEMO_FRAMES {
            let read = bvh_anim_positions(&bvh, frame);
            for joint in Joint::ALL {
                let p = read[joint.name()] / per_metre;
                // BVH (X, Y, Z) = world (X, Z, −Y).
                let world = Point3::new(p.x, -p.z, p.y);
                let error = (world - joints[&frame][joint.name()]).norm();
                worst = worst.max(error);
            }
        }
        // The CSV has 5 decimals (10 µm), the BVH file rotations 5 decimals of a degree
        // and the crate reads f32.
        assert!(worst < 1e-3, "{units}: worst joint {worst} m");
    }
}

/// Rotations are continuous from frame to frame: every joint's Z, X, Y rotation triple is, of
/// all the triples that give the same rotation (each angle plus any multiple of 360°, and
/// the twin solution z + 180°, 180° − x, y + 180°), the nearest to the frame before's. A
/// channel may still change by a lot where the skeleton moves a lot, or near gimbal lock
/// (x near ±90°), where z and y turn in opposite senses while the rotation barely changes.
#[test]
fn the_demo_bvh_channels_are_continuous() {
    let solved = solve_demo("cm");
    let bvh = bvh_anim::from_bytes(std::fs::read(&solved.bvh).unwrap()).unwrap();
    let frames: Vec<Vec<f64>> = bvh
        .frames()
        .map(|f| f.as_slice().iter().map(|&v| f64::from(v)).collect())
        .collect();
    let unwrap_near =
        |angle: f64, previous: f64| angle - 360.0 * ((angle - previous) / 360.0).round();
    let distance = |a: [f64; 3], b: [f64; 3]| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>();
    let channels = frames[0].len();
    assert_eq!((channels - 3) % 3, 0);
    for (index, pair) in frames.windows(2).enumerate() {
        for joint in 0..(channels - 3) / 3 {
            let at = |frame: &Vec<f64>| {
                let c = 3 + 3 * joint;
                [frame[c], frame[c + 1], frame[c + 2]]
            };
            let (before, written) = (at(&pair[0]), at(&pair[1]));
            let twin = [written[0] + 180.0, 180.0 - written[1], written[2] + 180.0];
            for equivalent in [written, twin] {
                let nearest = [0, 1, 2].map(|i| unwrap_near(equivalent[i], before[i]));
                assert!(
                    distance(written, before) <= distance(nearest, before) + 1e-3,
                    "frame {index}→{}: joint {joint}'s rotation {written:?} follows {before:?}, \
                     but the same rotation as {nearest:?} is nearer",
                    index + 1
                );
            }
        }
    }
}
