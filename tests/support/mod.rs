//! Clips made by FFmpeg's command line for the integration tests (each test file that needs
//! them declares `mod support;`).

#![allow(dead_code, clippy::expect_used)] // not every test file uses every clip

use std::path::Path;
use std::process::Command;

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
