//! The pinhole camera of the spec's conventions (OpenCV): `x_cam = R · X_world + t`, the
//! camera looks along +z_cam with x_cam right and y_cam down, and a point projects to
//! `(fx·x/z + cx, fy·y/z + cy)` pixels. No skew, no lens distortion (version 1). Pixels are
//! square unless the video's sample aspect ratio says otherwise (SD broadcast: 720 × 576
//! stored for a 4:3 or 16:9 picture): a pixel `pixel_aspect` times as wide as it is high has
//! `fy = focal_px` and `fx = focal_px / pixel_aspect`. [`PinholeCamera::in_square_pixels`]
//! and [`PinholeCamera::from_square_pixels`] move a camera between the stored pixels and the
//! square pixels (x scaled by the aspect) that the square-pixel solvers (calibration, EPnP)
//! work in.

use nalgebra::{Matrix3, Point2, Point3, Rotation3, Vector3};

/// Intrinsics and pose of one camera in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinholeCamera {
    /// Focal length in pixels of the image's height: fy (fx = fy / pixel_aspect).
    pub focal_px: f64,
    /// Principal point in pixels.
    pub principal_point: Point2<f64>,
    /// Rotation `camera_from_world`.
    pub rotation: Rotation3<f64>,
    /// Translation of `camera_from_world`, in metres: the world origin in camera coordinates.
    pub translation: Vector3<f64>,
    /// Width / height of one pixel: 1 for square pixels.
    pub pixel_aspect: f64,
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
            pixel_aspect: 1.0,
        })
    }

    /// The horizontal focal length in pixels.
    pub fn fx(&self) -> f64 {
        self.focal_px / self.pixel_aspect
    }

    /// The vertical focal length in pixels.
    pub fn fy(&self) -> f64 {
        self.focal_px
    }

    /// The same camera seen in square pixels (image x multiplied by the pixel aspect).
    pub fn in_square_pixels(&self) -> PinholeCamera {
        PinholeCamera {
            principal_point: Point2::new(
                self.principal_point.x * self.pixel_aspect,
                self.principal_point.y,
            ),
            pixel_aspect: 1.0,
            ..*self
        }
    }

    /// A camera found in square pixels, for an image whose pixels are `pixel_aspect` times
    /// as wide as high.
    pub fn from_square_pixels(square: &PinholeCamera, pixel_aspect: f64) -> PinholeCamera {
        PinholeCamera {
            principal_point: Point2::new(
                square.principal_point.x / pixel_aspect,
                square.principal_point.y,
            ),
            pixel_aspect,
            ..*square
        }
    }

    /// The intrinsic matrix K.
    pub fn intrinsics(&self) -> Matrix3<f64> {
        let mut k = intrinsics_matrix(self.focal_px, self.principal_point);
        k[(0, 0)] = self.fx();
        k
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
            self.fx() * p.x / p.z + self.principal_point.x,
            self.fy() * p.y / p.z + self.principal_point.y,
        )
    }

    /// The ray through a pixel, as a unit direction in world coordinates.
    pub fn ray_in_world(&self, point_in_image: &Point2<f64>) -> Vector3<f64> {
        let direction_in_camera = Vector3::new(
            (point_in_image.x - self.principal_point.x) / self.fx(),
            (point_in_image.y - self.principal_point.y) / self.fy(),
            1.0,
        );
        (self.rotation.inverse() * direction_in_camera).normalize()
    }

    /// Where the ray through a pixel meets the sphere of `radius` about `centre` (world
    /// coordinates): the two points (nearer first), or, where the ray misses it, the ray's
    /// point nearest the sphere's centre. A limb bone seen in one view lies on its child's
    /// ray at its length from its parent: the two points are its mirror ambiguity.
    pub fn ray_meets_sphere(
        &self,
        point_in_image: &Point2<f64>,
        centre: &Point3<f64>,
        radius: f64,
    ) -> RaySphere {
        let origin = self.centre_in_world();
        let ray = self.ray_in_world(point_in_image);
        let to_centre = centre - origin;
        let along = ray.dot(&to_centre);
        let discriminant = along * along - (to_centre.norm_squared() - radius * radius);
        if discriminant <= 0.0 {
            return RaySphere::Miss {
                nearest: origin + ray * along,
            };
        }
        let root = discriminant.sqrt();
        RaySphere::Meets {
            near: origin + ray * (along - root),
            far: origin + ray * (along + root),
        }
    }

    /// Whether every number of the camera is finite.
    pub fn is_finite(&self) -> bool {
        self.focal_px.is_finite()
            && self.pixel_aspect.is_finite()
            && self.pixel_aspect > 0.0
            && self.principal_point.iter().all(|v| v.is_finite())
            && self.rotation.matrix().iter().all(|v| v.is_finite())
            && self.translation.iter().all(|v| v.is_finite())
    }
}

/// Where a camera ray meets a sphere ([`PinholeCamera::ray_meets_sphere`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RaySphere {
    /// The two points where the ray crosses the sphere, nearer the camera first.
    Meets { near: Point3<f64>, far: Point3<f64> },
    /// The ray passes the sphere by: its point nearest the sphere's centre.
    Miss { nearest: Point3<f64> },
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
    fn non_square_pixels_scale_image_x_and_convert_both_ways() {
        let square = PinholeCamera::looking_at(
            1200.0,
            Point2::new(512.0, 288.0),
            Point3::new(-3.0, -6.0, 5.0),
            Point3::new(2.0, 1.5, 0.0),
        )
        .unwrap();
        let aspect = 64.0 / 45.0;
        let stored = PinholeCamera::from_square_pixels(&square, aspect);
        assert_eq!(stored.pixel_aspect, aspect);
        assert!((stored.fx() - 1200.0 / aspect).abs() < 1e-9 && stored.fy() == 1200.0);
        for point in [Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 2.0, 1.5)] {
            let in_square = square.project(&point).unwrap();
            let in_stored = stored.project(&point).unwrap();
            assert!((in_stored.x * aspect - in_square.x).abs() < 1e-9);
            assert!((in_stored.y - in_square.y).abs() < 1e-9);
            // The ray through the stored pixel goes back through the point.
            let ray = stored.ray_in_world(&in_stored);
            let towards = (point - stored.centre_in_world()).normalize();
            assert!((ray - towards).norm() < 1e-9);
            let k = stored.intrinsics();
            let p = k * stored.point_in_camera(&point).coords;
            assert!((p.x / p.z - in_stored.x).abs() < 1e-9);
        }
        let back = stored.in_square_pixels();
        assert!((back.principal_point - square.principal_point).norm() < 1e-9);
        assert_eq!(back.pixel_aspect, 1.0);
    }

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
