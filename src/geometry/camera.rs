//! The pinhole camera of the spec's conventions (OpenCV): `x_cam = R · X_world + t`, the
//! camera looks along +z_cam with x_cam right and y_cam down, and a point projects to
//! `(f·x/z + cx, f·y/z + cy)` pixels. Square pixels, no skew, no lens distortion (version 1).

use nalgebra::{Matrix3, Point2, Point3, Rotation3, Vector3};

/// Intrinsics and pose of one camera in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinholeCamera {
    /// Focal length in pixels (fx = fy).
    pub focal_px: f64,
    /// Principal point in pixels.
    pub principal_point: Point2<f64>,
    /// Rotation `camera_from_world`.
    pub rotation: Rotation3<f64>,
    /// Translation of `camera_from_world`, in metres: the world origin in camera coordinates.
    pub translation: Vector3<f64>,
}

impl PinholeCamera {
    /// A camera at `centre_in_world` looking at `target_in_world`, with the world's +Z up
    /// appearing upwards in the image (negative image y).
    pub fn looking_at(
        focal_px: f64,
        principal_point: Point2<f64>,
        centre_in_world: Point3<f64>,
        target_in_world: Point3<f64>,
    ) -> Option<Self> {
        let forward = (target_in_world - centre_in_world).try_normalize(1e-12)?;
        let world_up = Vector3::z();
        let right = forward.cross(&world_up).try_normalize(1e-9)?;
        let down = forward.cross(&right);
        // Rows of camera_from_world are the camera axes expressed in the world frame.
        let matrix =
            Matrix3::from_rows(&[right.transpose(), down.transpose(), forward.transpose()]);
        let rotation = Rotation3::from_matrix_unchecked(matrix);
        let translation = -(rotation * centre_in_world.coords);
        Some(Self {
            focal_px,
            principal_point,
            rotation,
            translation,
        })
    }

    /// The intrinsic matrix K.
    pub fn intrinsics(&self) -> Matrix3<f64> {
        intrinsics_matrix(self.focal_px, self.principal_point)
    }

    /// A world point in camera coordinates.
    pub fn point_in_camera(&self, point_in_world: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.rotation * point_in_world.coords + self.translation)
    }

    /// The camera centre in world coordinates, `−Rᵀ t`.
    pub fn centre_in_world(&self) -> Point3<f64> {
        Point3::from(-(self.rotation.inverse() * self.translation))
    }

    /// The viewing direction (+z_cam) in world coordinates.
    pub fn optical_axis_in_world(&self) -> Vector3<f64> {
        self.rotation.inverse() * Vector3::z()
    }

    /// Projects a world point to pixels; `None` when it is not in front of the camera.
    pub fn project(&self, point_in_world: &Point3<f64>) -> Option<Point2<f64>> {
        let p = self.point_in_camera(point_in_world);
        if p.z <= 1e-9 {
            return None;
        }
        Some(self.project_camera_point(&p))
    }

    /// Projects a point given in camera coordinates (no depth check).
    pub fn project_camera_point(&self, point_in_camera: &Point3<f64>) -> Point2<f64> {
        let p = point_in_camera;
        Point2::new(
            self.focal_px * p.x / p.z + self.principal_point.x,
            self.focal_px * p.y / p.z + self.principal_point.y,
        )
    }

    /// The ray through a pixel, as a unit direction in world coordinates.
    pub fn ray_in_world(&self, point_in_image: &Point2<f64>) -> Vector3<f64> {
        let direction_in_camera = Vector3::new(
            (point_in_image.x - self.principal_point.x) / self.focal_px,
            (point_in_image.y - self.principal_point.y) / self.focal_px,
            1.0,
        );
        (self.rotation.inverse() * direction_in_camera).normalize()
    }

    /// Whether every number of the camera is finite.
    pub fn is_finite(&self) -> bool {
        self.focal_px.is_finite()
            && self.principal_point.iter().all(|v| v.is_finite())
            && self.rotation.matrix().iter().all(|v| v.is_finite())
            && self.translation.iter().all(|v| v.is_finite())
    }
}

/// K for a square-pixel, zero-skew camera.
pub fn intrinsics_matrix(focal_px: f64, principal_point: Point2<f64>) -> Matrix3<f64> {
    Matrix3::new(
        focal_px,
        0.0,
        principal_point.x,
        0.0,
        focal_px,
        principal_point.y,
        0.0,
        0.0,
        1.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn looking_at_puts_the_target_on_the_principal_point_and_up_upwards() {
        let camera = PinholeCamera::looking_at(
            1000.0,
            Point2::new(960.0, 540.0),
            Point3::new(10.0, -5.0, 4.0),
            Point3::new(0.0, 0.0, 1.0),
        )
        .unwrap();
        let target = camera.project(&Point3::new(0.0, 0.0, 1.0)).unwrap();
        assert!((target - Point2::new(960.0, 540.0)).norm() < 1e-9);
        let above = camera.project(&Point3::new(0.0, 0.0, 2.0)).unwrap();
        assert!(above.y < target.y, "world up must go up in the image");
        assert!((camera.centre_in_world() - Point3::new(10.0, -5.0, 4.0)).norm() < 1e-12);
        assert!((camera.rotation.matrix().determinant() - 1.0).abs() < 1e-12);
        let ray = camera.ray_in_world(&target);
        let expected = (Point3::new(0.0, 0.0, 1.0) - camera.centre_in_world()).normalize();
        assert!((ray - expected).norm() < 1e-12);
    }

    #[test]
    fn points_behind_the_camera_do_not_project() {
        let camera = PinholeCamera::looking_at(
            1000.0,
            Point2::new(960.0, 540.0),
            Point3::new(0.0, -10.0, 2.0),
            Point3::new(0.0, 0.0, 1.0),
        )
        .unwrap();
        assert!(camera.project(&Point3::new(0.0, -20.0, 1.0)).is_none());
    }
}
