//! The pose network in pure Rust against LiteRT and MediaPipe (`tests/data/pose`, made by
//! `scripts/pose_model/make_reference.py`): the converted model run by tract on the same
//! crop gives LiteRT's outputs; decoded, MediaPipe's landmarks; and the crop cut here from
//! the demo's frame 10 gives MediaPipe's own graph result on that frame. A file that is not
//! the model is refused with a message.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use mocap_annotator::pose::{Crop, LandmarkModel, PoseEstimator, Roi, decode};
use mocap_annotator::video::VideoDecoder;
use nalgebra::Point2;
use serde_json::Value;

mod support;

fn reference() -> Value {
    let text = std::fs::read_to_string(support::bundled("pose/crop_cam01_reference.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn floats(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// The reference ROI, in the project's image frame (MediaPipe's pixel indices + 0.5).
fn reference_roi(reference: &Value) -> Roi {
    let roi = &reference["roi_px"];
    Roi {
        centre: Point2::new(
            roi["x_center"].as_f64().unwrap() + 0.5,
            roi["y_center"].as_f64().unwrap() + 0.5,
        ),
        side_px: roi["width"].as_f64().unwrap(),
        rotation_rad: roi["rotation_rad"].as_f64().unwrap(),
    }
}

#[test]
fn tract_gives_litert_s_outputs_and_the_decoding_mediapipe_s_landmarks() {
    let reference = reference();
    let png = image::open(support::bundled("pose/crop_cam01.png"))
        .unwrap()
        .to_rgb8();
    assert_eq!(png.dimensions(), (256, 256));
    let roi = reference_roi(&reference);
    let crop = Crop {
        roi,
        rgb: png.as_raw().iter().map(|&v| f32::from(v) / 255.0).collect(),
    };
    let model = LandmarkModel::bundled().unwrap();
    let raw = model.runner().unwrap().run(&crop).unwrap();
    let outputs = &reference["outputs"];
    let landmarks = floats(&outputs["Identity"]["values"]);
    let worst_landmark = raw
        .landmarks
        .iter()
        .zip(&landmarks)
        .enumerate()
        // x, y, z in crop pixels; the logits are compared below.
        .filter(|(i, _)| i % 5 < 3)
        .map(|(_, (a, b))| (f64::from(*a) - b).abs())
        .fold(0.0, f64::max);
    assert!(
        worst_landmark < 2e-3,
        "landmarks differ by {worst_landmark} crop px"
    );
    let world = floats(&outputs["Identity_4"]["values"]);
    let worst_world = raw
        .world
        .iter()
        .zip(&world)
        .map(|(a, b)| (f64::from(*a) - b).abs())
        .fold(0.0, f64::max);
    assert!(worst_world < 1e-4, "world points differ by {worst_world} m");
    let presence = floats(&outputs["Identity_1"]["values"])[0];
    assert!((f64::from(raw.presence) - presence).abs() < 1e-4);

    // Decoded (heatmap refinement, back to the frame): MediaPipe's landmarks, in its pixel
    // indices (half a pixel before ours).
    let decoded = decode(&raw, &roi);
    let expected = &reference["decoded"]["image_landmarks"];
    let mut worst = 0.0f64;
    for (i, point) in decoded.points_in_image.iter().enumerate() {
        let e = floats(&expected[i]);
        worst = worst.max(
            (point.x - 0.5 - e[0])
                .abs()
                .max((point.y - 0.5 - e[1]).abs()),
        );
        assert!(
            (f64::from(decoded.visibility[i]) - e[3]).abs() < 1e-3,
            "landmark {i}"
        );
    }
    assert!(worst < 0.02, "decoded landmarks differ by {worst} px");
    assert!(decoded.presence > 0.99);
}

#[test]
fn the_crop_cut_here_from_the_demo_gives_mediapipe_s_own_result() {
    let reference = reference();
    let roi = reference_roi(&reference);
    let demo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo/cam01.mp4");
    let mut decoder = VideoDecoder::open(&demo).unwrap();
    let frame = decoder.frame(10, &mut |_, _| {}).unwrap();
    let model = LandmarkModel::bundled().unwrap();
    let mut estimator = PoseEstimator::new(&model).unwrap();
    let found = estimator.estimate(&frame, &roi).unwrap();
    let check = &reference["decoded_check"];
    let mut worst_px = 0.0f64;
    let mut worst_m = 0.0f64;
    for i in 0..33 {
        let e = floats(&check["image_landmarks_px"][i]);
        let p = found.points_in_image[i];
        worst_px = worst_px.max((p.x - 0.5 - e[0]).hypot(p.y - 0.5 - e[1]));
        let w = floats(&check["world_landmarks_m"][i]);
        let ours = found.world_in_camera[i];
        worst_m = worst_m.max(
            (ours.x - w[0])
                .abs()
                .max((ours.y - w[1]).abs())
                .max((ours.z - w[2]).abs()),
        );
    }
    // MediaPipe links another OpenCV (its crop differs by a level here and there) and our
    // decoder's colour conversion is not FFmpeg's command line's: well under a pixel.
    assert!(worst_px < 1.5, "landmarks {worst_px} px from MediaPipe's");
    assert!(worst_m < 0.01, "world points {worst_m} m from MediaPipe's");
    assert!(found.presence > 0.99);
}

#[test]
fn a_file_that_is_not_the_model_is_refused_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let garbage = dir.path().join("model.tflite");
    std::fs::write(&garbage, b"TFL3 certainly not a flatbuffer").unwrap();
    let message = LandmarkModel::from_file(&garbage).unwrap_err().to_string();
    assert!(
        message.contains("model.tflite") && message.contains("cannot use it"),
        "{message}"
    );
    let missing = LandmarkModel::from_file(&dir.path().join("missing.tflite"))
        .unwrap_err()
        .to_string();
    assert!(missing.contains("missing.tflite"), "{missing}");
    // A region outside the frame is refused, not run.
    let model = LandmarkModel::bundled().unwrap();
    let mut estimator = PoseEstimator::new(&model).unwrap();
    let frame = mocap_annotator::image::RgbaFrame {
        width: 64,
        height: 64,
        pixels: vec![0; 64 * 64 * 4],
    };
    let roi = Roi {
        centre: Point2::new(-900.0, 40.0),
        side_px: 100.0,
        rotation_rad: 0.0,
    };
    assert!(estimator.estimate(&frame, &roi).is_err());
}

/// The network looks at the frames between key-frames again on the region its own result
/// suggests (as MediaPipe frames a body from its last result): there each result is the one
/// of the region it suggests, within the cache's tolerance, or was refined as often as
/// allowed; a key-frame keeps the region its clicks give.
#[test]
fn the_regions_between_keyframes_are_the_ones_the_network_suggests() {
    use mocap_annotator::motion::network::{NetworkSettings, REFINEMENTS, roi_of, run_network};
    use mocap_annotator::motion::solve_project;
    use mocap_annotator::pose::cache::{CacheKey, PoseCache, rois_match};
    use mocap_annotator::project::load_project;
    use mocap_annotator::video::{FrameSource, SourceOptions};

    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo/balancing.mocap.json");
    let project = load_project(&path).unwrap();
    let clip = project.clip().unwrap();
    let solution = solve_project(&project, &clip).unwrap();
    let video = path.with_file_name("cam01.mp4");
    let mut frames = FrameSource::open(&video, SourceOptions::frame_rate(clip.fps)).unwrap();
    let settings = NetworkSettings {
        model: LandmarkModel::bundled().unwrap(),
        step: 25,
    };
    let mut cache = PoseCache::new(CacheKey::new(settings.model.name(), &video, false));
    let (evidence, stats) = run_network(
        &project,
        &solution,
        &mut frames,
        &settings,
        &mut cache,
        &mut |_, _| true,
    )
    .unwrap();
    let seen = &evidence.actors["subject"];
    // Key-frames 0, 10, ..., 90 and the frames 25 and 75 between them.
    assert_eq!(seen.len(), 12, "{:?}", seen.keys().collect::<Vec<_>>());
    let mut refined = 0;
    for (&frame, found) in seen {
        let keyframe = project.keyframe(frame);
        if let Some(keyframe) = keyframe {
            let clicks: [Option<Point2<f64>>; mocap_annotator::body::Joint::COUNT] =
                std::array::from_fn(|i| {
                    let joint = mocap_annotator::body::Joint::ALL[i];
                    let px = keyframe.actors["subject"].joints.get(joint.name())?.px?;
                    Some(Point2::new(px[0], px[1]))
                });
            let from_clicks = roi_of(&clicks).unwrap();
            assert!(rois_match(&found.roi, &from_clicks), "key-frame {frame}");
            continue;
        }
        let results = cache.result_count(frame);
        let landmarks = cache.get(frame, &found.roi).unwrap();
        let suggested = Roi::from_alignment_points(landmarks.alignment[0], landmarks.alignment[1]);
        assert!(
            rois_match(&found.roi, &suggested) || results == REFINEMENTS + 1,
            "frame {frame}: {:?} against {suggested:?} after {results} results",
            found.roi
        );
        refined += results - 1;
    }
    assert!(refined >= 1, "at least one region refined");
    assert_eq!(stats.crops_run as usize, 10 + 2 + refined);
}
