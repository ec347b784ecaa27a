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
