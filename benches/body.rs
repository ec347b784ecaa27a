//! Speed of the key-frame fit: 30 key-frames of one actor (target ≤ 200 ms), and re-fitting
//! one key-frame after an edit with the lengths fixed (target ≤ 30 ms).

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Point2, Point3, Rotation3, Vector3};
use std::hint::black_box;

use mocap_annotator::body::fit::{
    FitSettings, JointObservation, KeyframeObservations, fit_actor, refit_keyframe,
};
use mocap_annotator::body::{Bone, BoneLengths, Joint, Pose};
use mocap_annotator::geometry::PinholeCamera;

fn observations(count: usize) -> Vec<KeyframeObservations> {
    let lengths = BoneLengths::for_stature(1.75);
    let camera = PinholeCamera::looking_at(
        1800.0,
        Point2::new(960.0, 540.0),
        Point3::new(1.0, -8.0, 2.5),
        Point3::new(0.0, 0.0, 0.9),
    )
    .unwrap_or_else(|| unreachable!("a valid camera"));
    (0..count)
        .map(|k| {
            let t = k as f64 * 0.7;
            let heading = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3 * t.sin());
            let mut pose = Pose::rest(Point3::new(0.05 * t, 0.0, 0.9), heading);
            let swing = |angle: f64| heading * Vector3::new(0.0, angle.sin(), -angle.cos());
            pose.set_direction(Bone::LeftThigh, swing(0.5 * t.sin()));
            pose.set_direction(Bone::RightThigh, swing(-0.5 * t.sin()));
            pose.set_direction(Bone::LeftShank, swing(0.5 * t.sin() - 0.4));
            pose.set_direction(Bone::LeftUpperArm, swing(-0.6 * t.sin()));
            pose.set_direction(Bone::RightForearm, swing(0.6 * t.sin() + 1.2));
            pose.set_direction(Bone::RightHand, swing(0.6 * t.sin() + 1.4));
            let joints = pose.joint_positions(&lengths);
            let marks = std::array::from_fn(|i| {
                let point_in_image = camera.project(&joints[i])?;
                Some(JointObservation {
                    point_in_image,
                    sigma_px: 2.0,
                    depth: None,
                })
            });
            KeyframeObservations::clicked(10 * k as u64, camera, marks)
        })
        .collect()
}

fn fit(c: &mut Criterion) {
    let thirty = observations(30);
    let mut group = c.benchmark_group("body fit");
    group.sample_size(10);
    group.bench_function("fit 30 key-frames", |b| {
        b.iter(|| fit_actor(black_box(&thirty), &FitSettings::default()))
    });
    if let Ok(fitted) = fit_actor(&thirty, &FitSettings::default()) {
        let previous = fitted.keyframes[12].pose;
        let mut edited = thirty[12].clone();
        if let Some(mark) = edited.joints[Joint::LeftWrist.index()].as_mut() {
            mark.point_in_image.x += 15.0;
        }
        group.bench_function("refit one key-frame after an edit", |b| {
            b.iter(|| refit_keyframe(&fitted, black_box(&edited), Some(&previous)))
        });
    }
    group.finish();
}

criterion_group!(benches, fit);
criterion_main!(benches);
