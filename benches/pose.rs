//! Speed of the pose network on one core (target ≤ 60 ms a frame): cutting the 256 × 256 crop
//! out of the demo's 1080 × 1920 frame 10, the landmark model run by tract, and decoding.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

use mocap_annotator::pose::{LandmarkModel, PoseEstimator, Roi, cut_crop};
use mocap_annotator::video::VideoDecoder;
use nalgebra::Point2;

const DEMO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/demo/cam01.mp4");

fn pose(c: &mut Criterion) {
    let mut decoder =
        VideoDecoder::open(std::path::Path::new(DEMO)).unwrap_or_else(|e| panic!("{e}"));
    let frame = decoder
        .frame(10, &mut |_, _| {})
        .unwrap_or_else(|e| panic!("{e}"));
    // MediaPipe's own ROI of that frame (tests/data/pose/crop_cam01_reference.json).
    let roi = Roi {
        centre: Point2::new(431.78, 751.23),
        side_px: 1054.25,
        rotation_rad: 0.2556,
    };
    let model = LandmarkModel::bundled().unwrap_or_else(|e| panic!("{e}"));
    let mut estimator = PoseEstimator::new(&model).unwrap_or_else(|e| panic!("{e}"));
    c.bench_function("pose crop 256x256 from a 1080x1920 frame", |b| {
        b.iter(|| black_box(cut_crop(&frame, &roi)))
    });
    c.bench_function("pose network, one frame (crop, model, decoding)", |b| {
        b.iter(|| black_box(estimator.estimate(&frame, &roi)))
    });
    c.bench_function("pose model load and optimize", |b| {
        b.iter(|| black_box(LandmarkModel::bundled()))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = pose
}
criterion_main!(benches);
