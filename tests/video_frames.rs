//! Frame-accurate decoding, checked against FFmpeg's own command line on every real clip at
//! hand (the bundled copies, and the full shared data where it is here): frame N of the
//! decoder is the image `ffmpeg -vf select=eq(n\,N)` gives, for frames read in order and for
//! random seeks; the frame count is exact; a truncated file keeps its decodable frames and a
//! missing or corrupt one gives a clear error.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use std::path::{Path, PathBuf};
use std::process::Command;

use mocap_annotator::video::{VideoDecoder, VideoError};

mod support;
use support::{make_576i, make_clip};

/// The bundled clips (the demo's, and the small copies in `tests/data/video`: H.264 at 1080
/// and 1088 wide, VP9 at 1080 × 1920 and the sports clip's 640 × 360), and every clip of the
/// full shared data where it is here.
fn clips() -> Vec<PathBuf> {
    let mut clips = vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo/cam01.mp4")];
    clips.extend(support::video_files_under(&support::bundled("video")));
    if let Some(shared) = support::shared_data("", "every clip decodes as ffmpeg does") {
        clips.extend(support::video_files_under(&shared));
    }
    assert!(clips.len() >= 7, "{clips:?}");
    clips
}

/// Frame `n` as FFmpeg's command line decodes it, in RGBA.
fn ffmpeg_frame(path: &Path, n: u64) -> Vec<u8> {
    ffmpeg_filtered_frame(path, n, "")
}

/// Frame `n` after the filters `before` (ending with a comma), in RGBA.
fn ffmpeg_filtered_frame(path: &Path, n: u64, before: &str) -> Vec<u8> {
    let output = Command::new("ffmpeg")
        .args(["-v", "error", "-i"])
        .arg(path)
        .args([
            "-vf",
            &format!("{before}select=eq(n\\,{n})"),
            "-frames:v",
            "1",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgba",
            "-",
        ])
        .output()
        .expect("ffmpeg runs (apt-get install ffmpeg)");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output.stdout
}

fn ffprobe_frame_count(path: &Path) -> u64 {
    let output = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-select_streams",
            "v:0",
            "-count_frames",
            "-show_entries",
            "stream=nb_read_frames",
            "-of",
            "csv=p=0",
        ])
        .arg(path)
        .output()
        .expect("ffprobe runs");
    // (Some containers add an empty field: "40,".)
    String::from_utf8_lossy(&output.stdout)
        .trim()
        .split(',')
        .next()
        .unwrap_or_default()
        .parse()
        .unwrap()
}

/// Mean absolute difference per channel (the two paths convert YUV to RGB with the same
/// swscale, so frames agree to rounding; a wrong frame differs by far more).
fn mean_difference(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| f64::from(x.abs_diff(*y)))
        .sum::<f64>()
        / a.len() as f64
}

#[test]
fn every_real_clip_decodes_the_same_frames_as_ffmpeg() {
    for clip in clips() {
        let mut decoder = VideoDecoder::open(&clip).unwrap();
        let info = decoder.info().clone();
        assert_eq!(
            info.frame_count,
            ffprobe_frame_count(&clip),
            "{}",
            clip.display()
        );
        let last = info.frame_count - 1;
        // In order, a seek forward past the end of the first frames, back, and to the end.
        let order = [0, 1, 2, last, last / 2, 3];
        for n in order.into_iter().filter(|n| *n <= last) {
            let ours = decoder.frame(n, &mut |_, _| {}).unwrap();
            let theirs = ffmpeg_frame(&clip, n);
            let d = mean_difference(&ours.pixels, &theirs);
            assert!(
                d < 1.5,
                "{} frame {n}: differs from ffmpeg by {d:.2} per channel",
                clip.display()
            );
            // And not the neighbouring frame (the test can tell frames apart).
            if n == last / 2 && n > 0 {
                let neighbour = ffmpeg_frame(&clip, n - 1);
                let d_neighbour = mean_difference(&ours.pixels, &neighbour);
                assert!(d_neighbour >= d, "{} frame {n}", clip.display());
            }
        }
    }
}

/// Interlaced SD (576i MPEG-2, made by FFmpeg's interlace filter from a moving test pattern)
/// is detected and deinterlaced by bwdif, as `ffmpeg -vf bwdif` does, frames in order, after
/// seeks into the middle of a group of pictures, back, and at the end (where the filter is
/// flushed); a progressive clip is left as it is. (After a seek the first frame lacks the
/// previous frame the filter would have had in order: still within the tolerance.)
#[test]
fn interlaced_video_is_deinterlaced_as_ffmpeg_s_bwdif_does() {
    let dir = tempfile::tempdir().unwrap();
    // An MPEG program stream (DVD, broadcast archives) and a transport stream (DVB captures):
    // their timestamps do not start at 0, which a timestamp seek to the first frame missed;
    // AVI: no presentation timestamps at all (the decoder's delay shifted the guessed ones by
    // a frame), so its frames are counted.
    for container in ["mpg", "ts", "avi"] {
        let clip = dir.path().join(format!("576i.{container}"));
        make_576i(&clip, 40, &[]);
        let mut decoder = VideoDecoder::open(&clip).unwrap();
        let info = decoder.info().clone();
        assert!(info.interlaced, "{container}");
        assert_eq!((info.width, info.height, info.frame_count), (720, 576, 40));
        assert_eq!(info.frame_count, ffprobe_frame_count(&clip));
        let bwdif = "bwdif=mode=send_frame:parity=auto:deint=interlaced,";
        for n in [0, 1, 2, 17, 30, 5, 39] {
            let ours = decoder.frame(n, &mut |_, _| {}).unwrap();
            let theirs = ffmpeg_filtered_frame(&clip, n, bwdif);
            let d = mean_difference(&ours.pixels, &theirs);
            assert!(
                d < 1.5,
                "{container} frame {n}: differs from ffmpeg's bwdif by {d:.2}"
            );
            let combed = mean_difference(&ffmpeg_frame(&clip, n), &theirs);
            assert!(
                combed > d,
                "{container} frame {n}: the test cannot tell ({combed:.2} against {d:.2})"
            );
        }
    }
    let progressive = VideoDecoder::open(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/demo/cam01.mp4"
    )))
    .unwrap();
    assert!(!progressive.info().interlaced);
}

/// At field rate (`video.field_rate`) every field of an interlaced clip is an image of its own:
/// twice the frames and the rate, field N the image `ffmpeg -vf bwdif=mode=send_field` gives
/// as its frame N, read in order and after seeks; progressive video is unaffected.
#[test]
fn interlaced_video_at_field_rate_gives_every_field_as_ffmpeg_does() {
    let dir = tempfile::tempdir().unwrap();
    // (B-frames in a program stream: packets without timestamps, placed by their decoding
    // time, whose fields must still be found.)
    for (container, b_frames) in [("mpg", "0"), ("avi", "0"), ("mpg", "2")] {
        let clip = dir.path().join(format!("576i-bf{b_frames}.{container}"));
        make_576i(&clip, 24, &["-bf", b_frames]);
        let mut decoder = VideoDecoder::open_with(&clip, true).unwrap();
        let info = decoder.info().clone();
        assert!(info.interlaced && info.field_rate, "{container}");
        assert_eq!(info.frame_count, 48, "{container}");
        assert!((info.fps - 50.0).abs() < 1e-9, "{container}: {}", info.fps);
        let send_field = "bwdif=mode=send_field:parity=auto:deint=all,";
        let mut previous: Option<Vec<u8>> = None;
        for n in [0, 1, 2, 3, 25, 26, 47, 11, 4, 46] {
            let ours = decoder.frame(n, &mut |_, _| {}).unwrap();
            let theirs = ffmpeg_filtered_frame(&clip, n, send_field);
            let d = mean_difference(&ours.pixels, &theirs);
            assert!(
                d < 1.5,
                "{container} field {n}: differs from ffmpeg's bwdif send_field by {d:.2}"
            );
            if let Some(previous) = previous.take() {
                let other = mean_difference(&previous, &theirs);
                assert!(other > d, "{container} field {n}: the test cannot tell");
            }
            previous = Some(ours.pixels.clone());
        }
    }
    let progressive = VideoDecoder::open_with(
        Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/assets/demo/cam01.mp4"
        )),
        true,
    )
    .unwrap();
    assert!(!progressive.info().field_rate);
    assert_eq!(progressive.info().frame_count, 100);
}

/// Other containers and codecs FFmpeg reads, made from a moving test pattern: every frame read
/// in order and after seeks is the image `ffmpeg -vf select` gives, and the count is exact.
#[test]
fn avi_mjpeg_mov_and_mpeg2_decode_the_same_frames_as_ffmpeg() {
    let dir = tempfile::tempdir().unwrap();
    for (name, codec) in [
        ("mjpeg.avi", "mjpeg"),
        ("mpeg4.avi", "mpeg4"),
        ("mjpeg.mov", "mjpeg"),
        ("h264.mov", "libx264"),
        ("mpeg2.mpg", "mpeg2video"),
        ("mpeg2.mkv", "mpeg2video"),
        ("mpeg2.avi", "mpeg2video"),
    ] {
        let clip = dir.path().join(name);
        make_clip(
            &clip,
            "testsrc2=size=640x360:rate=25",
            30,
            &["-pix_fmt", "yuv420p", "-g", "10", "-c:v", codec],
        );
        let mut decoder = VideoDecoder::open(&clip).unwrap();
        assert_eq!(decoder.info().frame_count, 30, "{name}");
        assert_eq!(ffprobe_frame_count(&clip), 30, "{name}");
        for n in [0, 1, 2, 15, 29, 7] {
            let ours = decoder.frame(n, &mut |_, _| {}).unwrap();
            let d = mean_difference(&ours.pixels, &ffmpeg_frame(&clip, n));
            assert!(d < 1.5, "{name} frame {n}: differs from ffmpeg by {d:.2}");
        }
    }
}

#[test]
fn a_truncated_file_keeps_its_decodable_frames_and_bad_files_say_so() {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo/cam01.mp4");
    let dir = tempfile::tempdir().unwrap();
    // A fragmented copy cut in half: the first half's frames stay readable.
    let fragmented = dir.path().join("fragmented.mp4");
    let status = Command::new("ffmpeg")
        .args(["-v", "error", "-i"])
        .arg(&source)
        .args(["-c", "copy", "-movflags", "frag_keyframe+empty_moov"])
        .arg(&fragmented)
        .status()
        .unwrap();
    assert!(status.success());
    let bytes = std::fs::read(&fragmented).unwrap();
    let cut = dir.path().join("cut.mp4");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let mut decoder = VideoDecoder::open(&cut).unwrap();
    let count = decoder.info().frame_count;
    assert!(count > 5 && count < 100, "{count} frames in half a file");
    assert!(decoder.frame(0, &mut |_, _| {}).is_ok());
    assert!(decoder.frame(count / 2, &mut |_, _| {}).is_ok());
    assert!(matches!(
        decoder.frame(count + 5, &mut |_, _| {}),
        Err(VideoError::FrameOutOfRange { .. })
    ));

    let garbage = dir.path().join("garbage.mp4");
    std::fs::write(&garbage, b"this is not a video at all").unwrap();
    let error = VideoDecoder::open(&garbage).unwrap_err().to_string();
    assert!(error.contains("garbage.mp4"), "{error}");
    let error = VideoDecoder::open(&dir.path().join("missing.mp4"))
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("missing.mp4") && error.contains("no such file"),
        "{error}"
    );
}

/// The stream's sample aspect ratio is read (SD broadcast: 720 × 576 stored for 4:3 or 16:9).
#[test]
fn the_sample_aspect_ratio_is_read() {
    let dir = tempfile::tempdir().unwrap();
    for (name, codec, sar, expected) in [
        ("pal43.mpg", "mpeg2video", "16/15", 16.0 / 15.0),
        ("pal169.mp4", "libx264", "64/45", 64.0 / 45.0),
        ("square.mp4", "libx264", "1", 1.0),
    ] {
        let clip = dir.path().join(name);
        make_clip(
            &clip,
            "testsrc2=size=720x576:rate=25",
            5,
            &["-vf", &format!("setsar={sar}"), "-c:v", codec],
        );
        let decoder = VideoDecoder::open(&clip).unwrap();
        let found = decoder.info().sample_aspect_ratio;
        assert!((found - expected).abs() < 1e-6, "{name}: {found}");
    }
}

/// A frame reduced for a view that shows it smaller is the full frame averaged over 2 × 2 or
/// 4 × 4 pixels, read in order and after a seek; odd sizes are rounded up.
#[test]
fn reduced_frames_are_the_full_frames_averaged() {
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("even.mp4");
    // A key frame every 10, B-frames.
    make_clip(
        &clip,
        "testsrc2=size=320x240:rate=25",
        30,
        &[
            "-c:v", "libx264", "-pix_fmt", "yuv444p", "-g", "10", "-bf", "2",
        ],
    );
    let mut decoder = VideoDecoder::open(&clip).unwrap();
    for (index, reduction) in [(3u64, 2u32), (4, 4), (25, 2), (7, 1)] {
        let full = decoder.frame(index, &mut |_, _| {}).unwrap();
        let reduced = decoder
            .frame_reduced(index, reduction, &mut |_, _| {})
            .unwrap();
        let r = reduction as usize;
        let (w, h) = (full.width as usize / r, full.height as usize / r);
        assert_eq!(
            (reduced.width as usize, reduced.height as usize),
            (w, h),
            "frame {index} / {reduction}"
        );
        let mut error = 0.0;
        for y in 0..h {
            for x in 0..w {
                for c in 0..3 {
                    let mut sum = 0.0;
                    for dy in 0..r {
                        for dx in 0..r {
                            let at = ((y * r + dy) * full.width as usize + x * r + dx) * 4 + c;
                            sum += f64::from(full.pixels[at]);
                        }
                    }
                    let got = f64::from(reduced.pixels[(y * w + x) * 4 + c]);
                    error += (got - sum / (r * r) as f64).abs();
                }
            }
        }
        let mean_error = error / (w * h * 3) as f64;
        assert!(
            mean_error < 2.0,
            "frame {index} reduced {reduction}: {mean_error:.2} levels from the box average"
        );
    }
    let odd = dir.path().join("odd.mp4");
    make_clip(
        &odd,
        "testsrc2=size=320x240:rate=25",
        3,
        &[
            "-vf",
            "scale=325:243",
            "-c:v",
            "libx264",
            "-pix_fmt",
            "yuv444p",
        ],
    );
    let mut decoder = VideoDecoder::open(&odd).unwrap();
    let full = decoder.frame(1, &mut |_, _| {}).unwrap();
    let reduced = decoder.frame_reduced(1, 4, &mut |_, _| {}).unwrap();
    assert_eq!((full.width, full.height), (325, 243));
    assert_eq!((reduced.width, reduced.height), (82, 61));
    assert_eq!(reduced.pixels.len(), 82 * 61 * 4);
}
