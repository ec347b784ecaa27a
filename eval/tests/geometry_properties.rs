//! Property tests of the geometry over random cameras and poses (the README's conventions):
//! exact inputs are recovered to rounding level, and noisy ones to the accuracy the
//! calibration experiment measures.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use mocap_annotator::geometry::PinholeCamera;
use mocap_annotator::geometry::calibration::{
    FloorView, Intrinsics, MovingCameraPriors, calibrate_single_view, calibrate_static,
};
use mocap_annotator::geometry::epnp::{PnpIntrinsics, refine_pose, solve_epnp, solve_pnp};
use mocap_annotator::geometry::homography::{apply_homography, estimate_homography};
use mocap_annotator::geometry::rotation::angle_between_deg;
use mocap_annotator_eval::calibration::{moving_camera, rectangle_corners, static_camera};
use nalgebra::{Point2, Point3, Rotation3, Vector3};
use proptest::prelude::*;

fn camera_from(
    distance: f64,
    elevation_deg: f64,
    azimuth_deg: f64,
    focal_px: f64,
) -> PinholeCamera {
    let target = Point3::new(2.0, 1.5, 0.0);
    let (e, a) = (elevation_deg.to_radians(), azimuth_deg.to_radians());
    let centre = target
        + Vector3::new(
            distance * e.cos() * a.cos(),
            distance * e.cos() * a.sin(),
            distance * e.sin(),
        );
    PinholeCamera::looking_at(focal_px, Point2::new(960.0, 540.0), centre, target).unwrap()
}

fn exact_view(camera: &PinholeCamera) -> FloorView {
    FloorView {
        frame: 0,
        points_on_floor: rectangle_corners(),
        points_in_image: rectangle_corners()
            .iter()
            .map(|c| camera.project(&Point3::new(c.x, c.y, 0.0)).unwrap())
            .collect(),
    }
}

fn free_focal() -> Intrinsics {
    Intrinsics {
        principal_point: Point2::new(960.0, 540.0),
        known_focal_px: None,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, failure_persistence: None, ..ProptestConfig::default() })]

    /// A point seen exactly by two to four cameras at least 20° apart around it is found
    /// within 0.1 mm.
    #[test]
    fn triangulation_finds_exactly_seen_points(
        x in 0.0..4.0f64, y in 0.0..3.0f64, z in 0.0..2.0f64,
        azimuths in proptest::collection::vec(0.0..360.0f64, 2..5),
        elevation in 5.0..50.0f64,
    ) {
        use mocap_annotator::geometry::triangulation::{Sighting, triangulate};
        let apart = azimuths.iter().enumerate().any(|(i, a)| {
            azimuths[..i].iter().any(|b| {
                let d = (a - b).rem_euclid(360.0);
                d.min(360.0 - d) > 20.0 && d.min(360.0 - d) < 160.0
            })
        });
        prop_assume!(apart);
        let point = Point3::new(x, y, z);
        let sightings: Vec<Sighting> = azimuths
            .iter()
            .map(|a| {
                let camera = camera_from(8.0, elevation, *a, 1500.0);
                Sighting { camera, point_in_image: camera.project(&point).unwrap(), sigma_px: 2.0 }
            })
            .collect();
        let found = triangulate(&sightings).unwrap();
        prop_assert!((found - point).norm() < 1e-4, "{found} against {point}");
    }

    /// Exact corners of a 4 m × 3 m rectangle: f within 0.01 %, rotation within 0.01°.
    #[test]
    fn exact_corners_recover_focal_and_rotation(
        distance in 5.0..30.0f64,
        elevation in 10.0..60.0f64,
        azimuth in 0.0..360.0f64,
        focal in 800.0..4000.0f64,
    ) {
        let truth = camera_from(distance, elevation, azimuth, focal);
        let view = exact_view(&truth);
        let one = calibrate_single_view(&view, &free_focal()).unwrap();
        prop_assert!((one.focal_px - focal).abs() / focal < 1e-4, "f {} vs {}", one.focal_px, focal);
        prop_assert!(angle_between_deg(&one.rotation, &truth.rotation) < 0.01);
        prop_assert!((one.centre_in_world() - truth.centre_in_world()).norm() < 1e-3 * distance);
        let many = calibrate_static(&[view.clone(), view.clone(), view], &free_focal()).unwrap();
        prop_assert!((many.focal_px - focal).abs() / focal < 1e-4);
        prop_assert!(angle_between_deg(&many.rotation, &truth.rotation) < 0.01);
    }

    /// The DLT homography maps every correspondence exactly for any non-degenerate H.
    #[test]
    fn homography_reproduces_its_correspondences(
        h in proptest::collection::vec(-2.0..2.0f64, 8),
        points in proptest::collection::vec((-5.0..5.0f64, -5.0..5.0f64), 4..12),
    ) {
        let truth = nalgebra::Matrix3::new(1.0 + h[0], h[1], h[2] * 100.0, h[3], 1.0 + h[4], h[5] * 100.0, h[6] * 0.01, h[7] * 0.01, 1.0);
        prop_assume!(truth.determinant().abs() > 1e-3);
        let plane: Vec<Point2<f64>> = points.iter().map(|&(x, y)| Point2::new(x, y)).collect();
        let image: Option<Vec<Point2<f64>>> = plane.iter().map(|p| apply_homography(&truth, p)).collect();
        let image = image.unwrap();
        prop_assume!(image.iter().all(|p| p.coords.norm() < 1e6));
        if let Ok(estimate) = estimate_homography(&plane, &image) {
            for (p, q) in plane.iter().zip(&image) {
                let mapped = apply_homography(&estimate, p).unwrap();
                prop_assert!((mapped - q).norm() < 1e-6 * (1.0 + q.coords.norm()), "{mapped} vs {q}");
            }
        }
    }

    /// EPnP on exact points of a body-sized cloud (general or planar) recovers the pose, and
    /// the refinement never makes a noisy solution worse.
    #[test]
    fn epnp_recovers_random_poses(
        axis_angle in proptest::collection::vec(-3.0..3.0f64, 3),
        distance in 3.0..30.0f64,
        focal in 800.0..4000.0f64,
        cloud in proptest::collection::vec((-0.5..0.5f64, -0.3..0.3f64, 0.0..1.8f64), 5..20),
        planar in any::<bool>(),
        noise in proptest::collection::vec(-1.0..1.0f64, 40),
    ) {
        let rotation = Rotation3::new(Vector3::new(axis_angle[0], axis_angle[1], axis_angle[2]));
        let world: Vec<Point3<f64>> = cloud
            .iter()
            .map(|&(x, y, z)| Point3::new(x, if planar { 0.0 } else { y }, z - 0.9))
            .collect();
        let translation = Vector3::new(0.1, -0.2, distance);
        let k = PnpIntrinsics { focal_px: focal, principal_point: Point2::new(960.0, 540.0) };
        let project = |w: &Point3<f64>| {
            let p = rotation * w.coords + translation;
            Point2::new(focal * p.x / p.z + 960.0, focal * p.y / p.z + 540.0)
        };
        let image: Vec<Point2<f64>> = world.iter().map(project).collect();
        // Spread enough to be a pose problem, not a single point (≥ 20 px across).
        let extent = image.iter().map(|p| (p - image[0]).norm()).fold(0.0, f64::max);
        prop_assume!(extent > 20.0);
        match solve_epnp(&world, &image, &k) {
            Ok(solution) => {
                prop_assert!(angle_between_deg(&solution.rotation, &rotation) < 1e-3, "rotation off by {}", angle_between_deg(&solution.rotation, &rotation));
                prop_assert!((solution.translation - translation).norm() < 1e-5 * distance);
            }
            Err(error) => {
                // Only a cloud that is (nearly) collinear may be refused.
                prop_assert!(matches!(error, mocap_annotator::geometry::epnp::PnpError::Degenerate), "{error}");
            }
        }
        let noisy: Vec<Point2<f64>> = image.iter().enumerate().map(|(i, p)| Point2::new(p.x + noise[2 * i], p.y + noise[2 * i + 1])).collect();
        if let Ok(raw) = solve_epnp(&world, &noisy, &k) {
            let refined = refine_pose(&raw, &world, &noisy, None, &k);
            prop_assert!(refined.reprojection_rms_px <= raw.reprojection_rms_px + 1e-9);
            let full = solve_pnp(&world, &noisy, &k).unwrap();
            prop_assert!(full.reprojection_rms_px <= raw.reprojection_rms_px + 1e-9);
        }
    }
}

/// A static camera seen in 25 key-frames with 1 px noise: the calibration is efficient (its
/// median focal error within 15 % of what the Cramér–Rao bound allows on the same scenes) and
/// keeps the accuracy the README reports.
#[test]
fn static_camera_with_noise_reaches_the_bound() {
    let summary = static_camera(60, 25, 1.0, 11);
    let bound = summary.focal_bound_median_pct.unwrap();
    println!("{summary:?}");
    assert_eq!(summary.failures, 0);
    assert!(
        summary.focal_median_pct <= 1.15 * bound,
        "{} vs bound {bound}",
        summary.focal_median_pct
    );
    assert!(
        summary.focal_median_pct <= 0.65,
        "{}",
        summary.focal_median_pct
    );
    assert!(
        summary.rotation_median_deg <= 0.1,
        "{}",
        summary.rotation_median_deg
    );
}

/// A panning and zooming camera calibrated per key-frame with the smoothness priors: median
/// focal error ≤ 1 % and rotation ≤ 0.3°, and far better than the plain closed form.
#[test]
fn moving_camera_with_noise_is_smoothed() {
    let (with_priors, plain) = moving_camera(30, 25, 1.0, &MovingCameraPriors::default(), 12);
    println!("{with_priors:?}\n{plain:?}");
    assert_eq!(with_priors.failures, 0);
    assert!(
        with_priors.focal_median_pct <= 1.0,
        "{}",
        with_priors.focal_median_pct
    );
    assert!(
        with_priors.rotation_median_deg <= 0.3,
        "{}",
        with_priors.rotation_median_deg
    );
    assert!(with_priors.focal_median_pct < 0.5 * plain.focal_median_pct);
    assert!(with_priors.focal_max_pct < 0.2 * plain.focal_max_pct);
}
