//! Clips made by FFmpeg's command line for the integration tests (each test file that needs
//! them declares `mod support;`).

#![allow(dead_code, clippy::expect_used)] // not every test file uses every clip

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{Value, json};

/// A clip made by FFmpeg from a lavfi `source` (size and rate): `frames` frames, then `args`
/// (filters and codec), written to `path`.
pub fn make_clip(path: &Path, source: &str, frames: u32, args: &[&str]) {
    let status = Command::new("ffmpeg")
        .args(["-v", "error", "-f", "lavfi", "-i", source])
        .args(["-frames:v", &frames.to_string()])
        .args(args)
        .arg(path)
        .status()
        .expect("ffmpeg runs");
    assert!(status.success(), "{}", path.display());
}

/// 576i broadcast material: FFmpeg's moving test pattern interlaced top field first (50
/// fields a second), `frames` frames of MPEG-2 at 8 Mb/s, a key frame every 12, then `extra`.
pub fn make_576i(path: &Path, frames: u32, extra: &[&str]) {
    let mut args = vec![
        "-vf",
        "interlace=scan=tff",
        "-flags",
        "+ilme+ildct",
        "-top",
        "1",
        "-c:v",
        "mpeg2video",
        "-b:v",
        "8M",
        "-g",
        "12",
    ];
    args.extend_from_slice(extra);
    make_clip(path, "testsrc2=size=720x576:rate=50", frames, &args);
}

/// A file or folder of the repository's own small copies of real data (`tests/data/…`).
pub fn bundled(path: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(path)
}

/// The full real data that the project's own machines and CI keep beside the repository
/// (the folder that `MOCAP_SHARED_DATA` names; `.ci/run` sets it), joined with `path`; `None`
/// where it is absent, after a one-line note that names the test that skips it (a user's
/// clone has only the small copies in `tests/data`).
pub fn shared_data(path: &str, test: &str) -> Option<std::path::PathBuf> {
    let found = std::env::var_os("MOCAP_SHARED_DATA")
        .map(|root| Path::new(&root).join(path))
        .filter(|p| p.exists());
    if found.is_none() {
        println!(
            "note: {test}: the full shared data ({path}) is not here (set MOCAP_SHARED_DATA to \
             its folder); only the copies in tests/data are tested"
        );
    }
    found
}

/// Every video file (mp4, webm, mkv, avi, mov) under `root`, sorted.
pub fn video_files_under(root: &Path) -> Vec<std::path::PathBuf> {
    let mut clips = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| {
                ["mp4", "webm", "mkv", "avi", "mov"].contains(&e.to_str().unwrap_or(""))
            }) {
                clips.push(path);
            }
        }
    }
    clips.sort();
    clips
}

/// The second view of the lab clip that the demo (its camera 1) has a video of: camera 2's
/// first 40 frames (`tests/data/video/lab_balancing_cam02_first40.mp4`), OpenPose's keypoints
/// of the subject on each (`tests/data/pose2sim/balancing_cam02_subject.json`).
pub const VIEW: &str = "cam02";
pub const VIEW_FRAMES: u64 = 40;

/// Camera 2's keypoints: by frame, by joint name, (x, y, confidence); and its plate corners.
pub struct ViewFixture {
    pub frames: BTreeMap<u64, BTreeMap<String, [f64; 3]>>,
    pub corners: Value,
}

pub fn view_fixture() -> ViewFixture {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/pose2sim/balancing_cam02_subject.json");
    let value: Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("the fixture reads"))
            .expect("the fixture reads");
    let frames = value["frames"]
        .as_object()
        .expect("the fixture reads")
        .iter()
        .map(|(frame, joints)| {
            let joints = joints
                .as_object()
                .expect("the fixture reads")
                .iter()
                .map(|(name, v)| {
                    let v: Vec<f64> = serde_json::from_value(v.clone()).expect("the fixture reads");
                    (name.clone(), [v[0], v[1], v[2]])
                })
                .collect();
            (frame.parse().expect("the fixture reads"), joints)
        })
        .collect();
    ViewFixture {
        frames,
        corners: value["plate_corners_px"].clone(),
    }
}

/// The demo project with camera 2 as a second view (`view_video`: its video's path, or none),
/// written into `dir`.
pub fn project_with_view(dir: &Path, view_video: Option<&Path>) -> PathBuf {
    let demo = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo");
    let mut project: Value = serde_json::from_str(
        &std::fs::read_to_string(demo.join("balancing.mocap.json")).expect("the fixture reads"),
    )
    .expect("the fixture reads");
    project["video"]["path"] = json!(demo.join("cam01.mp4"));
    let fixture = view_fixture();
    let keyframes = project["keyframes"]
        .as_array_mut()
        .expect("the fixture reads");
    for frame in (0..VIEW_FRAMES).step_by(10) {
        let joints: serde_json::Map<String, Value> = fixture.frames[&frame]
            .iter()
            .map(|(name, [x, y, confidence])| {
                let mark = if *confidence < 0.3 {
                    json!({ "px": [x, y], "occluded": true })
                } else {
                    json!({ "px": [x, y] })
                };
                (name.clone(), mark)
            })
            .collect();
        let mut keyframe = json!({
            "frame": frame,
            "view": VIEW,
            "actors": { "subject": { "joints": joints } },
        });
        if frame == 0 {
            keyframe["floor"] = json!([{ "reference": "plate", "corners_px": fixture.corners }]);
        }
        keyframes.push(keyframe);
    }
    project["views"] = json!([{
        "id": VIEW,
        "video": {
            "path": view_video,
            "width": 1080, "height": 1920, "fps": 60.0, "frame_count": VIEW_FRAMES,
        },
        "camera": { "motion": "static" },
        "time_offset_s": 0.0,
    }]);
    let path = dir.join("two views.mocap.json");
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&project).expect("the fixture reads"),
    )
    .expect("the fixture reads");
    path
}

pub fn view_video() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/video/lab_balancing_cam02_first40.mp4")
}
