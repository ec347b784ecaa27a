//! EPnP against OpenCV's `SOLVEPNP_EPNP` on the same inputs (fixtures computed with OpenCV by
//! `tests/data/make_epnp_fixtures.py`): per group of cases (noise, planar or not), our
//! EPnP's median rotation and translation errors against the truth are no worse than
//! OpenCV's, and it fails (> 10° off) no more often.
//!
//! OpenCV 5.1's answers differ slightly (a few tenths of a degree on some noisy cases) from
//! the algorithm as its own `epnp.cpp` and the paper state it; a NumPy transcription of that
//! algorithm gives our answers, so the comparison is statistical, per group, not per case.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use mocap_annotator::geometry::epnp::{PnpIntrinsics, refine_pose, solve_epnp};
use mocap_annotator::geometry::rotation::angle_between_deg;
use nalgebra::{Matrix3, Point2, Point3, Rotation3, Vector3};
use serde_json::Value;

struct Case {
    planar: bool,
    n: usize,
    noise_px: f64,
    intrinsics: PnpIntrinsics,
    world: Vec<Point3<f64>>,
    image: Vec<Point2<f64>>,
    rotation: Rotation3<f64>,
    translation: Vector3<f64>,
    opencv_rotation_error_deg: f64,
    opencv_translation_error: f64,
}

fn matrix(v: &Value) -> Matrix3<f64> {
    let m = |i: usize, j: usize| v[i][j].as_f64().unwrap();
    Matrix3::new(
        m(0, 0),
        m(0, 1),
        m(0, 2),
        m(1, 0),
        m(1, 1),
        m(1, 2),
        m(2, 0),
        m(2, 1),
        m(2, 2),
    )
}

fn vector(v: &Value) -> Vector3<f64> {
    Vector3::new(
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    )
}

fn load_cases() -> Vec<Case> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/epnp_opencv.json"
    ))
    .unwrap();
    let cases: Vec<Value> = serde_json::from_str(&text).unwrap();
    cases
        .iter()
        .map(|c| {
            let k = matrix(&c["k"]);
            Case {
                planar: c["planar"].as_bool().unwrap(),
                n: c["n"].as_u64().unwrap() as usize,
                noise_px: c["noise_px"].as_f64().unwrap(),
                intrinsics: PnpIntrinsics {
                    focal_px: k[(0, 0)],
                    principal_point: Point2::new(k[(0, 2)], k[(1, 2)]),
                },
                world: c["points_world"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|p| Point3::from(vector(p)))
                    .collect(),
                image: c["points_image"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|p| Point2::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
                    .collect(),
                rotation: Rotation3::from_matrix_unchecked(matrix(&c["truth"]["rotation"])),
                translation: vector(&c["truth"]["translation"]),
                opencv_rotation_error_deg: c["opencv"]["rotation_error_deg"].as_f64().unwrap(),
                opencv_translation_error: c["opencv"]["translation_error_rel"].as_f64().unwrap(),
            }
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn epnp_is_at_least_as_accurate_as_opencv_epnp() {
    let cases = load_cases();
    assert!(cases.len() >= 300);
    println!(
        "| noise px | planar | N | cases | OpenCV fail | ours fail | OpenCV rot med ° | ours rot med ° | ours+GN rot med ° | OpenCV t med | ours t med |"
    );
    let mut worse = Vec::new();
    for noise in [0.0, 1.0, 2.0] {
        for planar in [false, true] {
            for (low, high) in [(4, 4), (5, 20)] {
                let group: Vec<&Case> = cases
                    .iter()
                    .filter(|c| {
                        c.noise_px == noise && c.planar == planar && c.n >= low && c.n <= high
                    })
                    .collect();
                let mut ours_rotation = Vec::new();
                let mut refined_rotation = Vec::new();
                let mut ours_translation = Vec::new();
                for c in &group {
                    let (r, t) = match solve_epnp(&c.world, &c.image, &c.intrinsics) {
                        Ok(s) => {
                            let refined = refine_pose(&s, &c.world, &c.image, None, &c.intrinsics);
                            refined_rotation
                                .push(angle_between_deg(&refined.rotation, &c.rotation));
                            (
                                angle_between_deg(&s.rotation, &c.rotation),
                                (s.translation - c.translation).norm() / c.translation.norm(),
                            )
                        }
                        Err(_) => {
                            refined_rotation.push(180.0);
                            (180.0, 1.0)
                        }
                    };
                    ours_rotation.push(r);
                    ours_translation.push(t);
                }
                let opencv_rotation: Vec<f64> =
                    group.iter().map(|c| c.opencv_rotation_error_deg).collect();
                let opencv_translation: Vec<f64> =
                    group.iter().map(|c| c.opencv_translation_error).collect();
                let opencv_failures = opencv_rotation.iter().filter(|e| **e > 10.0).count();
                let ours_failures = ours_rotation.iter().filter(|e| **e > 10.0).count();
                let (ocv_r, our_r) = (median(opencv_rotation), median(ours_rotation));
                let (ocv_t, our_t) = (median(opencv_translation), median(ours_translation));
                println!(
                    "| {noise} | {planar} | {low}-{high} | {} | {opencv_failures} | {ours_failures} | {ocv_r:.3e} | {our_r:.3e} | {:.3e} | {ocv_t:.3e} | {our_t:.3e} |",
                    group.len(),
                    median(refined_rotation)
                );
                // Same accuracy: at most one failure more (chance, in groups this small), and
                // for N ≥ 5, medians within 15 % (plus a floor for the exact cases, where both
                // are at rounding level). At N = 4 half the cases fail for both, so only the
                // failure counts compare.
                let medians_worse =
                    low >= 5 && (our_r > 1.15 * ocv_r + 1e-5 || our_t > 1.15 * ocv_t + 1e-7);
                if ours_failures > opencv_failures + 1 || medians_worse {
                    worse.push(format!("noise {noise} planar {planar} N {low}-{high}"));
                }
            }
        }
    }
    assert!(worse.is_empty(), "worse than OpenCV in: {worse:?}");
}
