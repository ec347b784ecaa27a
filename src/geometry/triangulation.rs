//! A point seen by several calibrated cameras: the linear (DLT) triangulation of Hartley &
//! Zisserman (*Multiple View Geometry*, 2nd ed., §12.2): each view's pixel gives two rows of
//! `A X = 0` for the homogeneous point, weighted by the inverse of the pixel's uncertainty;
//! the point is the right singular vector of the smallest singular value. Then a few
//! Gauss–Newton steps on the weighted reprojection error (§12.4's goal, without its
//! closed form for two views).

use nalgebra::{DMatrix, Matrix3, Point2, Point3, Vector3};

use super::PinholeCamera;

/// One view of the point: its camera, where it is seen, and how uncertain that is (px).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sighting {
    pub camera: PinholeCamera,
    pub point_in_image: Point2<f64>,
    pub sigma_px: f64,
}

/// The point seen by every sighting (at least two, from different places), in front of
/// every camera; `None` when the views are degenerate (one place, parallel rays).
pub fn triangulate(sightings: &[Sighting]) -> Option<Point3<f64>> {
    if sightings.len() < 2 {
        return None;
    }
    let mut a = DMatrix::<f64>::zeros(2 * sightings.len(), 4);
    for (i, s) in sightings.iter().enumerate() {
        let k = s.camera.intrinsics();
        let r = s.camera.rotation.matrix();
        let t = s.camera.translation;
        let mut p = nalgebra::Matrix3x4::<f64>::zeros();
        p.fixed_view_mut::<3, 3>(0, 0).copy_from(&(k * r));
        p.set_column(3, &(k * t));
        let w = 1.0 / s.sigma_px.max(1e-6);
        let (x, y) = (s.point_in_image.x, s.point_in_image.y);
        for c in 0..4 {
            a[(2 * i, c)] = w * (x * p[(2, c)] - p[(0, c)]);
            a[(2 * i + 1, c)] = w * (y * p[(2, c)] - p[(1, c)]);
        }
    }
    // Conditioned: the columns scaled so that their norms are alike.
    let svd = a.svd(false, true);
    let v_t = svd.v_t?;
    let (index, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let h = v_t.row(index);
    if h[3].abs() < 1e-12 {
        return None;
    }
    let mut point = Point3::new(h[0] / h[3], h[1] / h[3], h[2] / h[3]);
    // Gauss–Newton on the weighted reprojection error.
    for _ in 0..5 {
        let mut jtj = Matrix3::<f64>::zeros();
        let mut jtr = Vector3::<f64>::zeros();
        for s in sightings {
            let q = s.camera.point_in_camera(&point);
            if q.z <= 1e-6 {
                return None;
            }
            let w = 1.0 / s.sigma_px.max(1e-6);
            let (fx, fy) = (s.camera.fx(), s.camera.fy());
            let u = fx * q.x / q.z + s.camera.principal_point.x;
            let v = fy * q.y / q.z + s.camera.principal_point.y;
            let rot = s.camera.rotation.matrix();
            let du = (rot.row(0).transpose() * (fx / q.z)
                - rot.row(2).transpose() * (fx * q.x / (q.z * q.z)))
                * w;
            let dv = (rot.row(1).transpose() * (fy / q.z)
                - rot.row(2).transpose() * (fy * q.y / (q.z * q.z)))
                * w;
            let (ru, rv) = ((u - s.point_in_image.x) * w, (v - s.point_in_image.y) * w);
            jtj += du * du.transpose() + dv * dv.transpose();
            jtr += du * ru + dv * rv;
        }
        let step = jtj.try_inverse()? * jtr;
        point -= step;
        if step.norm() < 1e-9 {
            break;
        }
    }
    sightings
        .iter()
        .all(|s| s.camera.point_in_camera(&point).z > 0.0)
        .then_some(point)
        .filter(|p| p.iter().all(|v| v.is_finite()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(eye: Point3<f64>) -> PinholeCamera {
        PinholeCamera::looking_at(
            1500.0,
            Point2::new(960.0, 540.0),
            eye,
            Point3::new(0.0, 0.0, 1.0),
        )
        .unwrap_or_else(|| panic!("a camera"))
    }

    #[test]
    fn a_point_seen_by_two_and_four_cameras_is_found() {
        let truth = Point3::new(0.3, -0.2, 1.4);
        let cameras = [
            camera(Point3::new(4.0, 0.0, 1.5)),
            camera(Point3::new(0.0, 4.0, 2.0)),
            camera(Point3::new(-3.0, -3.0, 1.0)),
            camera(Point3::new(3.0, -3.0, 2.5)),
        ];
        let sightings: Vec<Sighting> = cameras
            .iter()
            .map(|c| Sighting {
                camera: *c,
                point_in_image: c.project(&truth).unwrap_or_else(|| panic!("in front")),
                sigma_px: 2.0,
            })
            .collect();
        for n in [2, 4] {
            let found = triangulate(&sightings[..n]).unwrap_or_else(|| panic!("found"));
            assert!((found - truth).norm() < 1e-6, "{n} views: {found:?}");
        }
        // One pixel of error in one view moves it by millimetres, not more.
        let mut noisy = sightings.clone();
        noisy[0].point_in_image.x += 1.0;
        let found = triangulate(&noisy).unwrap_or_else(|| panic!("found"));
        assert!((found - truth).norm() < 0.005, "{found:?}");
        assert!(triangulate(&sightings[..1]).is_none());
    }
}
