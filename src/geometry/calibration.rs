//! Camera calibration from a floor rectangle of known size (Goenetxea et al.; Zhang 2000,
//! §3.1 for the constraints of one plane).
//!
//! One view: the Hartley-normalized DLT homography H from floor points (metres, world X, Y)
//! to pixels; with the principal point fixed and square pixels, H centred on the principal
//! point gives two constraints on ω = K⁻ᵀK⁻¹ = diag(1/f², 1/f², 1): h1ᵀωh2 = 0 and
//! h1ᵀωh1 = h2ᵀωh2, solved together in least squares for u = 1/f²; u ≤ 0 or a nearly
//! fronto-parallel view (where f is not observable) is reported, never returned. R and t come
//! from K⁻¹H (scale 2/(‖b1‖+‖b2‖), r3 = r1 × r2, SVD orthonormalization, the sign that puts
//! the floor in front of the camera). Levenberg–Marquardt then refines (f, R, C) on the
//! corners' reprojection error.
//!
//! A static camera is one camera fitted to every key-frame's floor points together. A moving
//! (broadcast) camera gets its own (f, R, C) per key-frame, refined jointly with priors that
//! its centre and its log focal length change smoothly in time (second differences), so that
//! one noisy key-frame cannot take a wild value: the single-view closed form trades focal
//! length against distance, and the shared smooth centre removes that trade.

use nalgebra::{Matrix3, Point2, Point3, Rotation3, Vector3};
use thiserror::Error;

use super::camera::PinholeCamera;
use super::homography::{HomographyError, estimate_homography};
use super::least_squares::{LeastSquaresProblem, SolverOptions};
use super::rotation::{nearest_rotation, rotation_from_vector, rotation_to_vector};

/// Below this angle between the optical axis and the floor's normal the focal length is not
/// observable from a floor rectangle.
pub const MIN_TILT_DEG: f64 = 4.0;

/// The floor points seen in one frame: points on the floor (world X, Y in metres, Z = 0) and
/// where they are in the image (pixels).
#[derive(Debug, Clone, PartialEq)]
pub struct FloorView {
    /// The frame, for messages and for the smoothness priors of a moving camera.
    pub frame: u64,
    pub points_on_floor: Vec<Point2<f64>>,
    pub points_in_image: Vec<Point2<f64>>,
}

/// What is known of the intrinsics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub principal_point: Point2<f64>,
    /// A known focal length in pixels, or `None` to estimate it.
    pub known_focal_px: Option<f64>,
}

/// Why a camera could not be calibrated.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CalibrationError {
    #[error("key-frame {frame}: the floor corners give no homography")]
    Homography {
        frame: u64,
        #[source]
        source: HomographyError,
    },
    #[error(
        "key-frame {frame}: the floor rectangle gives no real focal length (1/f² = {inverse_focal_squared:.3e} ≤ 0): its corners are probably misplaced or in the wrong order"
    )]
    NoRealFocal {
        frame: u64,
        inverse_focal_squared: f64,
    },
    #[error(
        "key-frame {frame}: the view of the floor is nearly fronto-parallel (tilt {tilt_deg:.1}° < {MIN_TILT_DEG}°), so the focal length cannot be measured; give camera.focal_px"
    )]
    FrontoParallel { frame: u64, tilt_deg: f64 },
    #[error(
        "key-frame {frame}: the camera comes out under the floor: the corners must go around the rectangle counter-clockwise seen from above (corner 0→1 is +X, corner 0→3 is +Y)"
    )]
    CameraBelowFloor { frame: u64 },
    #[error("no key-frame has floor corners to calibrate the camera with")]
    NoViews,
    #[error("key-frame {frame}: the calibration did not converge to a finite camera")]
    NotFinite { frame: u64 },
    #[error(
        "key-frame {frame}: the view of the floor is nearly fronto-parallel (its corners show no perspective: the camera looks straight at the floor), so the focal length cannot be measured; give camera.focal_px"
    )]
    NoPerspective { frame: u64 },
    #[error(
        "key-frame {frame}: the calibrated camera does not see the floor rectangle in front of it (reprojection error {reprojection_px:.1} px)"
    )]
    FloorNotSeen { frame: u64, reprojection_px: f64 },
}

impl CalibrationError {
    /// The key-frame at fault, if one is.
    pub fn frame(&self) -> Option<u64> {
        match self {
            CalibrationError::Homography { frame, .. }
            | CalibrationError::NoRealFocal { frame, .. }
            | CalibrationError::FrontoParallel { frame, .. }
            | CalibrationError::CameraBelowFloor { frame }
            | CalibrationError::NotFinite { frame }
            | CalibrationError::NoPerspective { frame }
            | CalibrationError::FloorNotSeen { frame, .. } => Some(*frame),
            CalibrationError::NoViews => None,
        }
    }
}

/// The focal length (pixels) from a floor homography, with the principal point fixed.
pub fn focal_from_homography(
    homography: &Matrix3<f64>,
    principal_point: &Point2<f64>,
    frame: u64,
) -> Result<f64, CalibrationError> {
    let centring = Matrix3::new(
        1.0,
        0.0,
        -principal_point.x,
        0.0,
        1.0,
        -principal_point.y,
        0.0,
        0.0,
        1.0,
    );
    let h = centring * homography;
    let h = h / h.norm();
    let (h11, h21, h31) = (h[(0, 0)], h[(1, 0)], h[(2, 0)]);
    let (h12, h22, h32) = (h[(0, 1)], h[(1, 1)], h[(2, 1)]);
    // u·a + b = 0 for both constraints.
    let a1 = h11 * h12 + h21 * h22;
    let b1 = h31 * h32;
    let a2 = h11 * h11 + h21 * h21 - h12 * h12 - h22 * h22;
    let b2 = h31 * h31 - h32 * h32;
    let denominator = a1 * a1 + a2 * a2;
    let u = -(a1 * b1 + a2 * b2) / denominator;
    if !(u.is_finite() && u > 0.0) {
        return Err(CalibrationError::NoRealFocal {
            frame,
            inverse_focal_squared: u,
        });
    }
    Ok(1.0 / u.sqrt())
}

/// R and t of `camera_from_world` from a floor homography and known intrinsics.
pub fn pose_from_homography(
    homography: &Matrix3<f64>,
    focal_px: f64,
    principal_point: &Point2<f64>,
    frame: u64,
) -> Result<(Rotation3<f64>, Vector3<f64>), CalibrationError> {
    let k_inv = Matrix3::new(
        1.0 / focal_px,
        0.0,
        -principal_point.x / focal_px,
        0.0,
        1.0 / focal_px,
        -principal_point.y / focal_px,
        0.0,
        0.0,
        1.0,
    );
    let b = k_inv * homography;
    let (b1, b2, b3) = (
        b.column(0).into_owned(),
        b.column(1).into_owned(),
        b.column(2).into_owned(),
    );
    let mut lambda = 2.0 / (b1.norm() + b2.norm());
    if (lambda * b3).z < 0.0 {
        lambda = -lambda;
    }
    let (r1, r2, t) = (lambda * b1, lambda * b2, lambda * b3);
    let r3 = r1.cross(&r2);
    let rotation = nearest_rotation(&Matrix3::from_columns(&[r1, r2, r3]))
        .ok_or(CalibrationError::NotFinite { frame })?;
    let centre = -(rotation.inverse() * t);
    if !centre.iter().all(|v| v.is_finite()) {
        return Err(CalibrationError::NotFinite { frame });
    }
    if centre.z <= 0.0 {
        return Err(CalibrationError::CameraBelowFloor { frame });
    }
    Ok((rotation, t))
}

/// The angle between the optical axis and the floor's normal, in degrees (0 = looking
/// straight down).
pub fn tilt_from_floor_normal_deg(rotation: &Rotation3<f64>) -> f64 {
    let axis = rotation.inverse() * Vector3::z();
    axis.z.abs().clamp(0.0, 1.0).acos().to_degrees()
}

/// Below this relative spread of the homography's projective depth over the floor points,
/// the view shows too little perspective to measure a focal length (about 3° of tilt for a
/// 4 m rectangle seen from 10 m).
pub const MIN_DEPTH_SPREAD: f64 = 0.02;

/// (max w − min w) / mean |w| of the homogeneous depth w = h₃ᵀ(x, y, 1) over the floor points:
/// 0 when all are at the same depth (a fronto-parallel view), about tilt × extent / distance.
pub fn perspective_depth_spread(homography: &Matrix3<f64>, points_on_floor: &[Point2<f64>]) -> f64 {
    let depths: Vec<f64> = points_on_floor
        .iter()
        .map(|p| homography[(2, 0)] * p.x + homography[(2, 1)] * p.y + homography[(2, 2)])
        .collect();
    let mean = depths.iter().map(|w| w.abs()).sum::<f64>() / depths.len().max(1) as f64;
    let (low, high) = depths
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &w| {
            (l.min(w), h.max(w))
        });
    let spread = (high - low) / mean;
    if spread.is_finite() { spread } else { 0.0 }
}

/// Closed-form camera of one view (no refinement).
pub fn closed_form_camera(
    view: &FloorView,
    intrinsics: &Intrinsics,
) -> Result<PinholeCamera, CalibrationError> {
    let frame = view.frame;
    let homography = estimate_homography(&view.points_on_floor, &view.points_in_image)
        .map_err(|source| CalibrationError::Homography { frame, source })?;
    let pp = intrinsics.principal_point;
    let focal_px = match intrinsics.known_focal_px {
        Some(f) => f,
        None => {
            if perspective_depth_spread(&homography, &view.points_on_floor) < MIN_DEPTH_SPREAD {
                return Err(CalibrationError::NoPerspective { frame });
            }
            focal_from_homography(&homography, &pp, frame)?
        }
    };
    let (rotation, translation) = pose_from_homography(&homography, focal_px, &pp, frame)?;
    if intrinsics.known_focal_px.is_none() {
        let tilt_deg = tilt_from_floor_normal_deg(&rotation);
        if tilt_deg < MIN_TILT_DEG {
            return Err(CalibrationError::FrontoParallel { frame, tilt_deg });
        }
    }
    Ok(PinholeCamera {
        focal_px,
        principal_point: pp,
        rotation,
        translation,
        pixel_aspect: 1.0,
    })
}

/// Parameters of one camera in the solvers: [ln f?, rotation vector (3), centre (3)].
#[derive(Debug, Clone, Copy)]
struct CameraParameters {
    with_focal: bool,
}

impl CameraParameters {
    fn len(self) -> usize {
        if self.with_focal { 7 } else { 6 }
    }

    fn write(self, camera: &PinholeCamera, out: &mut Vec<f64>) {
        if self.with_focal {
            out.push(camera.focal_px.ln());
        }
        out.extend(rotation_to_vector(&camera.rotation).iter());
        out.extend(camera.centre_in_world().coords.iter());
    }

    fn read(self, p: &[f64], fixed: &Intrinsics) -> PinholeCamera {
        let (focal_px, rest) = if self.with_focal {
            (p[0].exp(), &p[1..])
        } else {
            (fixed.known_focal_px.unwrap_or(1.0), p)
        };
        let rotation = rotation_from_vector(&Vector3::new(rest[0], rest[1], rest[2]));
        let centre = Vector3::new(rest[3], rest[4], rest[5]);
        PinholeCamera {
            focal_px,
            principal_point: fixed.principal_point,
            rotation,
            translation: -(rotation * centre),
            pixel_aspect: 1.0,
        }
    }
}

/// Writes the reprojection residuals (pixels) of a view's points for `camera`.
fn reprojection_residuals(camera: &PinholeCamera, view: &FloorView, residuals: &mut [f64]) {
    for (i, (floor, image)) in view
        .points_on_floor
        .iter()
        .zip(&view.points_in_image)
        .enumerate()
    {
        let p = camera.point_in_camera(&Point3::new(floor.x, floor.y, 0.0));
        // A point behind the camera gets a large but finite, continuous penalty.
        let z = p.z.max(1e-3);
        let u = camera.focal_px * p.x / z + camera.principal_point.x;
        let v = camera.focal_px * p.y / z + camera.principal_point.y;
        residuals[2 * i] = u - image.x;
        residuals[2 * i + 1] = v - image.y;
    }
}

/// Root-mean-square reprojection error of a view's floor points, in pixels.
pub fn reprojection_rms_px(camera: &PinholeCamera, view: &FloorView) -> f64 {
    let mut residuals = vec![0.0; 2 * view.points_on_floor.len()];
    reprojection_residuals(camera, view, &mut residuals);
    let n = view.points_on_floor.len().max(1) as f64;
    (residuals.iter().map(|r| r * r).sum::<f64>() / n).sqrt()
}

/// The camera must be finite, see every floor point in front of it and reproject them to
/// within a sane error (a solver that wandered off must not be taken for an answer).
fn check_camera(
    camera: PinholeCamera,
    views: &[&FloorView],
    frame: u64,
) -> Result<PinholeCamera, CalibrationError> {
    if !(camera.is_finite() && camera.focal_px > 0.0) {
        return Err(CalibrationError::NotFinite { frame });
    }
    for view in views {
        let in_front = view
            .points_on_floor
            .iter()
            .all(|p| camera.point_in_camera(&Point3::new(p.x, p.y, 0.0)).z > 0.0);
        let reprojection_px = reprojection_rms_px(&camera, view);
        if !in_front || reprojection_px.is_nan() || reprojection_px >= MAX_REPROJECTION_PX {
            return Err(CalibrationError::FloorNotSeen {
                frame: view.frame,
                reprojection_px,
            });
        }
    }
    Ok(camera)
}

/// A calibrated view whose floor corners reproject worse than this (RMS, pixels) is refused.
pub const MAX_REPROJECTION_PX: f64 = 50.0;

/// One camera fitted to all `views` (the same camera sees them all): closed form on every
/// point together, then Levenberg–Marquardt on the reprojection error.
pub fn calibrate_static(
    views: &[FloorView],
    intrinsics: &Intrinsics,
) -> Result<PinholeCamera, CalibrationError> {
    let first = views.first().ok_or(CalibrationError::NoViews)?;
    let all = FloorView {
        frame: first.frame,
        points_on_floor: views
            .iter()
            .flat_map(|v| v.points_on_floor.iter().copied())
            .collect(),
        points_in_image: views
            .iter()
            .flat_map(|v| v.points_in_image.iter().copied())
            .collect(),
    };
    let initial = closed_form_camera(&all, intrinsics)?;
    let layout = CameraParameters {
        with_focal: intrinsics.known_focal_px.is_none(),
    };
    let mut x = Vec::with_capacity(layout.len());
    layout.write(&initial, &mut x);
    let mut problem = LeastSquaresProblem::new(layout.len());
    let parameters: Vec<usize> = (0..layout.len()).collect();
    for view in views {
        let fixed = *intrinsics;
        problem.add_block(
            parameters.clone(),
            2 * view.points_on_floor.len(),
            move |p, r| reprojection_residuals(&layout.read(p, &fixed), view, r),
        );
    }
    problem.solve(&mut x, &SolverOptions::default());
    check_camera(
        layout.read(&x, intrinsics),
        &views.iter().collect::<Vec<_>>(),
        first.frame,
    )
}

/// Smoothness priors of a moving camera, as standard deviations of the second difference per
/// (median key-frame spacing)².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovingCameraPriors {
    /// Of the natural log of the focal length.
    pub log_focal: f64,
    /// Of the camera centre, in metres.
    pub centre_m: f64,
}

impl Default for MovingCameraPriors {
    fn default() -> Self {
        Self {
            log_focal: 0.02,
            centre_m: 0.01,
        }
    }
}

/// A camera per view of a moving camera (views sorted by frame), refined jointly with
/// smoothness priors on the centre and the focal length. A view whose closed form fails is
/// reported, because the user must fix its corners.
pub fn calibrate_moving(
    views: &[FloorView],
    intrinsics: &Intrinsics,
    priors: &MovingCameraPriors,
) -> Result<Vec<PinholeCamera>, CalibrationError> {
    if views.is_empty() {
        return Err(CalibrationError::NoViews);
    }
    let layout = CameraParameters {
        with_focal: intrinsics.known_focal_px.is_none(),
    };
    let stride = layout.len();
    let mut x = Vec::with_capacity(stride * views.len());
    for view in views {
        let closed = closed_form_camera(view, intrinsics)?;
        let refined = refine_single_view(&closed, view, intrinsics)?;
        layout.write(&refined, &mut x);
    }
    if views.len() >= 3 {
        let mut problem = LeastSquaresProblem::new(x.len());
        for (k, view) in views.iter().enumerate() {
            let fixed = *intrinsics;
            let parameters: Vec<usize> = (k * stride..(k + 1) * stride).collect();
            problem.add_block(parameters, 2 * view.points_on_floor.len(), move |p, r| {
                reprojection_residuals(&layout.read(p, &fixed), view, r)
            });
        }
        let mut spacings: Vec<f64> = views
            .windows(2)
            .map(|w| (w[1].frame as f64 - w[0].frame as f64).max(1.0))
            .collect();
        spacings.sort_by(f64::total_cmp);
        let typical_spacing = spacings[spacings.len() / 2];
        for k in 1..views.len() - 1 {
            let t0 = views[k - 1].frame as f64;
            let t1 = views[k].frame as f64;
            let t2 = views[k + 1].frame as f64;
            // Divided second difference, scaled to the typical spacing: equal spacing gives
            // (x0 − 2·x1 + x2).
            let (d0, d1) = ((t1 - t0).max(1.0), (t2 - t1).max(1.0));
            let scale = typical_spacing * typical_spacing * 2.0 / (d0 + d1);
            let (w0, w1, w2) = (scale / d0, -scale * (1.0 / d0 + 1.0 / d1), scale / d1);
            let offset = if layout.with_focal { 1 } else { 0 };
            let mut parameters = Vec::new();
            for j in [k - 1, k, k + 1] {
                for c in 0..3 {
                    parameters.push(j * stride + offset + 3 + c);
                }
            }
            let sigma_c = priors.centre_m;
            problem.add_block(parameters, 3, move |p, r| {
                for c in 0..3 {
                    r[c] = huber((w0 * p[c] + w1 * p[3 + c] + w2 * p[6 + c]) / sigma_c);
                }
            });
            if layout.with_focal {
                let sigma_f = priors.log_focal;
                let parameters = vec![(k - 1) * stride, k * stride, (k + 1) * stride];
                problem.add_block(parameters, 1, move |p, r| {
                    r[0] = huber((w0 * p[0] + w1 * p[1] + w2 * p[2]) / sigma_f);
                });
            }
        }
        problem.solve(
            &mut x,
            &SolverOptions {
                max_iterations: 50,
                ..SolverOptions::default()
            },
        );
    }
    views
        .iter()
        .enumerate()
        .map(|(k, view)| {
            check_camera(
                layout.read(&x[k * stride..(k + 1) * stride], intrinsics),
                &[view],
                view.frame,
            )
        })
        .collect()
}

/// A residual in standard deviations, made robust: quadratic cost up to 3σ, linear beyond
/// (Huber), so that a real jump of the camera (a cut the user has not marked, a zoom that
/// snaps) yields to the corners instead of dragging the key-frame off them.
fn huber(r: f64) -> f64 {
    const K: f64 = 3.0;
    if r.abs() <= K {
        r
    } else {
        r.signum() * (2.0 * K * r.abs() - K * K).sqrt()
    }
}

/// Levenberg–Marquardt refinement of one view's camera on its floor points.
pub fn refine_single_view(
    camera: &PinholeCamera,
    view: &FloorView,
    intrinsics: &Intrinsics,
) -> Result<PinholeCamera, CalibrationError> {
    let layout = CameraParameters {
        with_focal: intrinsics.known_focal_px.is_none(),
    };
    let mut x = Vec::with_capacity(layout.len());
    layout.write(camera, &mut x);
    let mut problem = LeastSquaresProblem::new(layout.len());
    let fixed = *intrinsics;
    problem.add_block(
        (0..layout.len()).collect(),
        2 * view.points_on_floor.len(),
        move |p, r| reprojection_residuals(&layout.read(p, &fixed), view, r),
    );
    problem.solve(&mut x, &SolverOptions::default());
    check_camera(layout.read(&x, intrinsics), &[view], view.frame)
}

/// Closed form then refinement, for one view alone.
pub fn calibrate_single_view(
    view: &FloorView,
    intrinsics: &Intrinsics,
) -> Result<PinholeCamera, CalibrationError> {
    let closed = closed_form_camera(view, intrinsics)?;
    refine_single_view(&closed, view, intrinsics)
}

/// The Cramér–Rao bound on the standard deviation of ln f (≈ the relative focal error) for
/// `views` independent views of `points_on_floor` by `camera`, each image coordinate with
/// Gaussian noise of `noise_px`: no unbiased calibration from these points can do better.
/// `None` when the Fisher information is singular (f unobservable).
pub fn focal_cramer_rao_std(
    camera: &PinholeCamera,
    points_on_floor: &[Point2<f64>],
    noise_px: f64,
    views: usize,
) -> Option<f64> {
    let layout = CameraParameters { with_focal: true };
    let fixed = Intrinsics {
        principal_point: camera.principal_point,
        known_focal_px: None,
    };
    let view = FloorView {
        frame: 0,
        points_on_floor: points_on_floor.to_vec(),
        points_in_image: vec![Point2::origin(); points_on_floor.len()],
    };
    let mut x = Vec::with_capacity(7);
    layout.write(camera, &mut x);
    let m = 2 * points_on_floor.len();
    let mut jacobian = nalgebra::DMatrix::<f64>::zeros(m, 7);
    let mut plus = vec![0.0; m];
    let mut minus = vec![0.0; m];
    for j in 0..7 {
        let h = 1e-6 * x[j].abs().max(1.0);
        let mut p = x.clone();
        p[j] += h;
        reprojection_residuals(&layout.read(&p, &fixed), &view, &mut plus);
        p[j] -= 2.0 * h;
        reprojection_residuals(&layout.read(&p, &fixed), &view, &mut minus);
        for i in 0..m {
            jacobian[(i, j)] = (plus[i] - minus[i]) / (2.0 * h);
        }
    }
    let information = jacobian.transpose() * &jacobian * (views as f64 / (noise_px * noise_px));
    let covariance = information.try_inverse()?;
    let variance = covariance[(0, 0)];
    (variance.is_finite() && variance > 0.0).then(|| variance.sqrt())
}
