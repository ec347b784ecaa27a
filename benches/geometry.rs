//! Speed of the geometry solvers: EPnP on 6 points (target ≤ 20 µs), refined PnP, and the
//! floor calibration of one view, of a static camera over 25 key-frames and of a moving
//! camera over 25 key-frames.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Point2, Point3, Rotation3, Vector3};
use rand::SeedableRng;
use rand::rngs::SmallRng;
use std::hint::black_box;

use mocap_annotator::geometry::calibration::{
    FloorView, Intrinsics, MovingCameraPriors, calibrate_moving, calibrate_single_view,
    calibrate_static,
};
use mocap_annotator::geometry::epnp::{PnpIntrinsics, solve_epnp, solve_pnp};
use mocap_annotator_eval::calibration::{
    corners_in_image, moving_shot, random_camera, rectangle_corners,
};

fn pnp_inputs() -> (Vec<Point3<f64>>, Vec<Point2<f64>>, PnpIntrinsics) {
    let world: Vec<Point3<f64>> = [
        [0.1, 0.2, 0.3],
        [-0.4, 0.1, 1.2],
        [0.3, -0.2, 1.7],
        [0.0, 0.25, 0.9],
        [-0.2, -0.3, 0.1],
        [0.45, 0.05, 1.4],
    ]
    .iter()
    .map(|p| Point3::new(p[0], p[1], p[2]))
    .collect();
    let rotation = Rotation3::from_euler_angles(1.9, 0.2, -0.7);
    let translation = Vector3::new(0.3, -0.2, 8.0);
    let k = PnpIntrinsics {
        focal_px: 1800.0,
        principal_point: Point2::new(960.0, 540.0),
    };
    let image = world
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let p = rotation * w.coords + translation;
            let jitter = if i % 2 == 0 { 0.7 } else { -0.9 };
            Point2::new(
                1800.0 * p.x / p.z + 960.0 + jitter,
                1800.0 * p.y / p.z + 540.0 - jitter,
            )
        })
        .collect();
    (world, image, k)
}

fn pnp(c: &mut Criterion) {
    let (world, image, k) = pnp_inputs();
    c.bench_function("epnp 6 points", |b| {
        b.iter(|| solve_epnp(black_box(&world), black_box(&image), &k))
    });
    c.bench_function("epnp + refinement 6 points", |b| {
        b.iter(|| solve_pnp(black_box(&world), black_box(&image), &k))
    });
}

fn calibration(c: &mut Criterion) {
    let mut rng = SmallRng::seed_from_u64(7);
    let intrinsics = Intrinsics {
        principal_point: Point2::new(960.0, 540.0),
        known_focal_px: None,
    };
    let camera = random_camera(&mut rng, 1.0);
    let view = |camera, frame| FloorView {
        frame,
        points_on_floor: rectangle_corners(),
        points_in_image: corners_in_image(camera, -1e9).unwrap_or_default(),
    };
    let one = view(&camera, 0);
    c.bench_function("calibrate one view", |b| {
        b.iter(|| calibrate_single_view(black_box(&one), &intrinsics))
    });
    let views: Vec<FloorView> = (0..25).map(|k| view(&camera, 10 * k)).collect();
    c.bench_function("calibrate static camera, 25 key-frames", |b| {
        b.iter(|| calibrate_static(black_box(&views), &intrinsics))
    });
    let shot = moving_shot(&mut rng, 25);
    let views: Vec<FloorView> = shot
        .iter()
        .enumerate()
        .map(|(k, c)| view(c, 10 * k as u64))
        .collect();
    c.bench_function("calibrate moving camera, 25 key-frames", |b| {
        b.iter(|| {
            calibrate_moving(
                black_box(&views),
                &intrinsics,
                &MovingCameraPriors::default(),
            )
        })
    });
}

criterion_group!(benches, pnp, calibration);
criterion_main!(benches);
