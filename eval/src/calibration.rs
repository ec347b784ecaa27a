//! The calibration experiment of the README: random cameras (distance 5–30 m, elevation
//! 10–60°, any azimuth, f 800–4000 px, 1920×1080) look at a 4 m × 3 m floor rectangle; the
//! corners are projected, Gaussian pixel noise is added, and the calibration's focal length
//! and rotation are compared with the truth. Three set-ups: exact corners in one view; a
//! static camera seen in 25 key-frames; a moving camera panning and zooming smoothly,
//! calibrated per key-frame (and, for comparison, the plain closed form per key-frame).

use nalgebra::{Point2, Point3};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

use mocap_annotator::geometry::PinholeCamera;
use mocap_annotator::geometry::calibration::{
    FloorView, Intrinsics, MovingCameraPriors, calibrate_moving, calibrate_single_view,
    calibrate_static, closed_form_camera, focal_cramer_rao_std,
};
use mocap_annotator::geometry::rotation::angle_between_deg;

pub const IMAGE_WIDTH: f64 = 1920.0;
pub const IMAGE_HEIGHT: f64 = 1080.0;
pub const RECTANGLE_WIDTH_M: f64 = 4.0;
pub const RECTANGLE_LENGTH_M: f64 = 3.0;

/// The rectangle's corners on the floor, in corner order.
pub fn rectangle_corners() -> Vec<Point2<f64>> {
    vec![
        Point2::new(0.0, 0.0),
        Point2::new(RECTANGLE_WIDTH_M, 0.0),
        Point2::new(RECTANGLE_WIDTH_M, RECTANGLE_LENGTH_M),
        Point2::new(0.0, RECTANGLE_LENGTH_M),
    ]
}

fn principal_point() -> Point2<f64> {
    Point2::new(IMAGE_WIDTH / 2.0, IMAGE_HEIGHT / 2.0)
}

/// A random camera of the experiment's distribution whose image holds the whole rectangle
/// with a margin; `zoom_headroom` ≥ 1 leaves room to zoom in by that factor.
pub fn random_camera(rng: &mut SmallRng, zoom_headroom: f64) -> PinholeCamera {
    let centre = Point3::new(RECTANGLE_WIDTH_M / 2.0, RECTANGLE_LENGTH_M / 2.0, 0.0);
    loop {
        let distance = rng.random_range(5.0..30.0);
        let elevation = rng.random_range(10.0_f64..60.0).to_radians();
        let azimuth = rng.random_range(0.0..std::f64::consts::TAU);
        let focal_px = rng.random_range(800.0..4000.0);
        let position = centre
            + nalgebra::Vector3::new(
                distance * elevation.cos() * azimuth.cos(),
                distance * elevation.cos() * azimuth.sin(),
                distance * elevation.sin(),
            );
        let target = centre
            + nalgebra::Vector3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                0.0,
            );
        let Some(camera) = PinholeCamera::looking_at(focal_px, principal_point(), position, target)
        else {
            continue;
        };
        let zoomed = PinholeCamera {
            focal_px: focal_px * zoom_headroom,
            ..camera
        };
        if corners_in_image(&zoomed, 20.0).is_some() && corners_in_image(&camera, 20.0).is_some() {
            return camera;
        }
    }
}

/// The projected corners, if all are in front and at least `margin` px inside the image.
pub fn corners_in_image(camera: &PinholeCamera, margin: f64) -> Option<Vec<Point2<f64>>> {
    rectangle_corners()
        .iter()
        .map(|c| camera.project(&Point3::new(c.x, c.y, 0.0)))
        .map(|p| {
            p.filter(|p| {
                p.x > margin
                    && p.y > margin
                    && p.x < IMAGE_WIDTH - margin
                    && p.y < IMAGE_HEIGHT - margin
            })
        })
        .collect()
}

fn noisy_view(camera: &PinholeCamera, frame: u64, noise_px: f64, rng: &mut SmallRng) -> FloorView {
    let normal = Normal::new(0.0, noise_px.max(1e-300)).ok();
    let mut points_in_image = corners_in_image(camera, -1e9).unwrap_or_default();
    if noise_px > 0.0
        && let Some(normal) = normal
    {
        for p in &mut points_in_image {
            p.x += normal.sample(rng);
            p.y += normal.sample(rng);
        }
    }
    FloorView {
        frame,
        points_on_floor: rectangle_corners(),
        points_in_image,
    }
}

fn errors(estimate: &PinholeCamera, truth: &PinholeCamera) -> (f64, f64) {
    (
        100.0 * (estimate.focal_px - truth.focal_px).abs() / truth.focal_px,
        angle_between_deg(&estimate.rotation, &truth.rotation),
    )
}

/// Summary of one set-up: focal errors (%) and rotation errors (°) over all estimates.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorSummary {
    pub label: &'static str,
    pub estimates: usize,
    pub failures: usize,
    pub focal_median_pct: f64,
    pub focal_max_pct: f64,
    pub rotation_median_deg: f64,
    pub rotation_max_deg: f64,
    /// The median focal error (%) of an efficient unbiased estimator on the same scenes
    /// (from the Cramér–Rao bound), where computed.
    pub focal_bound_median_pct: Option<f64>,
    /// Share of estimates with a focal error above 4 %.
    pub share_above_4_pct: f64,
}

fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn summarize(label: &'static str, errors: &[(f64, f64)], failures: usize) -> ErrorSummary {
    let mut focal: Vec<f64> = errors.iter().map(|e| e.0).collect();
    let mut rotation: Vec<f64> = errors.iter().map(|e| e.1).collect();
    ErrorSummary {
        label,
        estimates: errors.len(),
        failures,
        focal_median_pct: median(&mut focal),
        focal_max_pct: focal.iter().copied().fold(0.0, f64::max),
        rotation_median_deg: median(&mut rotation),
        rotation_max_deg: rotation.iter().copied().fold(0.0, f64::max),
        focal_bound_median_pct: None,
        share_above_4_pct: errors.iter().filter(|e| e.0 > 4.0).count() as f64
            / errors.len().max(1) as f64,
    }
}

/// The median of |e| when each scene's error e is Gaussian with its own standard deviation
/// (`stds`, in %): the median error an estimator reaching the Cramér–Rao bound would have.
fn median_of_gaussian_mixture(stds: &[f64]) -> Option<f64> {
    if stds.is_empty() {
        return None;
    }
    let share_below = |m: f64| {
        stds.iter()
            .map(|s| erf(m / (s * std::f64::consts::SQRT_2)))
            .sum::<f64>()
            / stds.len() as f64
    };
    let (mut low, mut high) = (0.0, stds.iter().copied().fold(0.0, f64::max) * 10.0);
    for _ in 0..100 {
        let mid = 0.5 * (low + high);
        if share_below(mid) < 0.5 {
            low = mid
        } else {
            high = mid
        }
    }
    Some(0.5 * (low + high))
}

/// The error function (Abramowitz & Stegun 7.1.26, absolute error below 1.5e-7).
fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.3275911 * x.abs());
    let poly = t
        * (0.254829592
            + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))));
    let value = 1.0 - poly * (-x * x).exp();
    if x < 0.0 { -value } else { value }
}

fn intrinsics() -> Intrinsics {
    Intrinsics {
        principal_point: principal_point(),
        known_focal_px: None,
    }
}

/// Exact corners, one view per random camera, closed form plus refinement.
pub fn exact_single_view(trials: usize, seed: u64) -> ErrorSummary {
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut all = Vec::new();
    let mut failures = 0;
    for _ in 0..trials {
        let truth = random_camera(&mut rng, 1.0);
        let view = noisy_view(&truth, 0, 0.0, &mut rng);
        match calibrate_single_view(&view, &intrinsics()) {
            Ok(estimate) => all.push(errors(&estimate, &truth)),
            Err(_) => failures += 1,
        }
    }
    summarize("exact corners, one view", &all, failures)
}

/// One view per random camera with `noise_px` noise: `(closed form, closed form + LM)`.
pub fn noisy_single_view(trials: usize, noise_px: f64, seed: u64) -> (ErrorSummary, ErrorSummary) {
    let mut rng = SmallRng::seed_from_u64(seed);
    let (mut closed, mut refined) = (Vec::new(), Vec::new());
    let (mut closed_failures, mut refined_failures) = (0, 0);
    let mut bounds = Vec::new();
    for _ in 0..trials {
        let truth = random_camera(&mut rng, 1.0);
        bounds.extend(
            focal_cramer_rao_std(&truth, &rectangle_corners(), noise_px, 1).map(|s| 100.0 * s),
        );
        let view = noisy_view(&truth, 0, noise_px, &mut rng);
        match closed_form_camera(&view, &intrinsics()) {
            Ok(estimate) => closed.push(errors(&estimate, &truth)),
            Err(_) => closed_failures += 1,
        }
        match calibrate_single_view(&view, &intrinsics()) {
            Ok(estimate) => refined.push(errors(&estimate, &truth)),
            Err(_) => refined_failures += 1,
        }
    }
    let bound = median_of_gaussian_mixture(&bounds);
    (
        ErrorSummary {
            focal_bound_median_pct: bound,
            ..summarize("one view, 1 px, closed form", &closed, closed_failures)
        },
        ErrorSummary {
            focal_bound_median_pct: bound,
            ..summarize(
                "one view, 1 px, closed form + LM",
                &refined,
                refined_failures,
            )
        },
    )
}

/// A static camera seen in `keyframes` key-frames with `noise_px` Gaussian noise each.
pub fn static_camera(trials: usize, keyframes: usize, noise_px: f64, seed: u64) -> ErrorSummary {
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut all = Vec::new();
    let mut failures = 0;
    let mut bounds = Vec::new();
    for _ in 0..trials {
        let truth = random_camera(&mut rng, 1.0);
        bounds.extend(
            focal_cramer_rao_std(&truth, &rectangle_corners(), noise_px, keyframes)
                .map(|s| 100.0 * s),
        );
        let views: Vec<FloorView> = (0..keyframes)
            .map(|k| noisy_view(&truth, 10 * k as u64, noise_px, &mut rng))
            .collect();
        match calibrate_static(&views, &intrinsics()) {
            Ok(estimate) => all.push(errors(&estimate, &truth)),
            Err(_) => failures += 1,
        }
    }
    ErrorSummary {
        focal_bound_median_pct: median_of_gaussian_mixture(&bounds),
        ..summarize("static camera, 25 key-frames, 1 px", &all, failures)
    }
}

/// The true cameras of a moving shot: a fixed centre, a smooth pan of the aim across the
/// rectangle and a smooth zoom by up to 1.5×, sampled at `keyframes` key-frames 10 frames
/// apart.
pub fn moving_shot(rng: &mut SmallRng, keyframes: usize) -> Vec<PinholeCamera> {
    let zoom = rng.random_range(1.2..1.5);
    let base = random_camera(rng, zoom);
    let centre = base.centre_in_world();
    let aim = Point3::new(RECTANGLE_WIDTH_M / 2.0, RECTANGLE_LENGTH_M / 2.0, 0.0);
    let pan_amplitude = nalgebra::Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        0.0,
    );
    let last = (keyframes.max(2) - 1) as f64;
    let mut shot = Vec::with_capacity(keyframes);
    for k in 0..keyframes {
        let s = k as f64 / last;
        let ease = 0.5 - 0.5 * (std::f64::consts::PI * s).cos();
        let focal_px = base.focal_px * (1.0 + (zoom - 1.0) * ease);
        let target = aim + pan_amplitude * (2.0 * ease - 1.0);
        let camera = PinholeCamera::looking_at(focal_px, principal_point(), centre, target)
            .filter(|c| corners_in_image(c, 5.0).is_some())
            .unwrap_or(PinholeCamera { focal_px, ..base });
        shot.push(camera);
    }
    shot
}

/// A moving camera calibrated per key-frame with smoothness priors, and the plain closed
/// form per key-frame for comparison: `(priors, closed form)`.
pub fn moving_camera(
    trials: usize,
    keyframes: usize,
    noise_px: f64,
    priors: &MovingCameraPriors,
    seed: u64,
) -> (ErrorSummary, ErrorSummary) {
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut joint = Vec::new();
    let mut plain = Vec::new();
    let (mut joint_failures, mut plain_failures) = (0, 0);
    for _ in 0..trials {
        let truth = moving_shot(&mut rng, keyframes);
        let views: Vec<FloorView> = truth
            .iter()
            .enumerate()
            .map(|(k, c)| noisy_view(c, 10 * k as u64, noise_px, &mut rng))
            .collect();
        for (view, camera) in views.iter().zip(&truth) {
            match closed_form_camera(view, &intrinsics()) {
                Ok(estimate) => plain.push(errors(&estimate, camera)),
                Err(_) => plain_failures += 1,
            }
        }
        match calibrate_moving(&views, &intrinsics(), priors) {
            Ok(estimates) => {
                joint.extend(estimates.iter().zip(&truth).map(|(e, t)| errors(e, t)));
            }
            Err(_) => joint_failures += keyframes,
        }
    }
    (
        summarize(
            "moving camera, per key-frame with priors, 1 px",
            &joint,
            joint_failures,
        ),
        summarize(
            "moving camera, plain closed form per key-frame, 1 px",
            &plain,
            plain_failures,
        ),
    )
}

/// Every set-up of the README's table.
pub fn calibration_report(trials: usize, seed: u64) -> Vec<ErrorSummary> {
    let (moving, plain) = moving_camera(trials, 25, 1.0, &MovingCameraPriors::default(), seed + 2);
    let (one_closed, one_refined) = noisy_single_view(trials * 10, 1.0, seed + 3);
    vec![
        exact_single_view(trials * 10, seed),
        one_closed,
        one_refined,
        static_camera(trials, 25, 1.0, seed + 1),
        moving,
        plain,
    ]
}
