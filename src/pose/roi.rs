//! The region of the frame the landmark model looks at: a square of side `side_px`, centred
//! on the body and turned by `rotation_rad` so that the body stands upright in the crop, as
//! MediaPipe's `PoseLandmarksToRoi` / `PoseDetectionToRoi` graphs make it (`assets/pose/
//! MODEL.md`, "Crop"): the centre at the hips' centre, the side 2.5 times the distance from
//! the hips' centre to the body's size-and-rotation point (above the head), the rotation that
//! takes that point straight above the centre.
//!
//! Here the ROI is in the project's image frame (the centre of the top-left pixel at (0.5,
//! 0.5)); MediaPipe's pixel-index convention (that centre at (0, 0)) is used only where the
//! crop is sampled ([`super::crop`]).

use nalgebra::{Matrix2x3, Point2, Vector2};

/// The side of the model's square input, in crop pixels.
pub const CROP_SIZE: usize = 256;

/// A square region of the frame, rotated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Roi {
    /// The centre, in image pixels.
    pub centre: Point2<f64>,
    /// The side of the square, in image pixels.
    pub side_px: f64,
    /// The square's rotation on screen (clockwise positive, y down): 0 for an upright body.
    pub rotation_rad: f64,
}

/// MediaPipe's scale of the ROI about the body (`RectTransformationCalculator scale 1.25`).
const ROI_SCALE: f64 = 1.25;
/// The hips' centre to MediaPipe's size-and-rotation point, in trunk lengths.
const TRUNKS_TO_SIZE_POINT: f64 = 1.71;

impl Roi {
    /// The ROI MediaPipe makes from the hips' centre and the body's size-and-rotation point
    /// (landmarks 33 and 34 of the previous frame, or the detector's keypoints 0 and 1).
    pub fn from_alignment_points(centre: Point2<f64>, scale_point: Point2<f64>) -> Roi {
        let d = scale_point - centre;
        Roi {
            centre,
            side_px: 2.0 * ROI_SCALE * d.norm(),
            rotation_rad: normalize_radians(std::f64::consts::FRAC_PI_2 - (-d.y).atan2(d.x)),
        }
    }

    /// A ROI from joints of the body (clicked, projected or detected; in image pixels): the
    /// hips' centre and the neck (or shoulders' centre) give the axis of the trunk, and the
    /// body's extent along that axis the size, so that a crouching or lying body is framed
    /// too. `None` without two hips and a neck or two shoulders.
    pub fn from_body_points(
        hips: [Point2<f64>; 2],
        neck: Point2<f64>,
        all_points: &[Point2<f64>],
    ) -> Option<Roi> {
        let centre = Point2::from((hips[0].coords + hips[1].coords) / 2.0);
        let up = neck - centre;
        let trunk = up.norm();
        if !trunk.is_finite() || trunk <= 1.0 {
            return None;
        }
        let axis = up / trunk;
        // MediaPipe's size point lies along the trunk, 1.71 trunk lengths from the hips'
        // centre, about as far as the body's farthest landmark (frame 10 of the demo: 423 px
        // against a 247 px trunk and 415 px to the farthest landmark); a point farther out
        // (a raised arm, the feet of a crouching body) widens it.
        let reach = all_points
            .iter()
            .map(|p| (p - centre).norm())
            .fold(TRUNKS_TO_SIZE_POINT * trunk, f64::max);
        let scale_point = centre + axis * reach;
        Some(Roi::from_alignment_points(centre, scale_point))
    }

    /// `[u, v, 1]` crop pixels (0..256) to image pixels (the project's frame).
    pub fn image_from_crop(&self) -> Matrix2x3<f64> {
        let (s, c) = self.rotation_rad.sin_cos();
        let k = self.side_px / CROP_SIZE as f64;
        let half = self.side_px / 2.0;
        Matrix2x3::new(
            c * k,
            -s * k,
            self.centre.x - half * (c - s),
            s * k,
            c * k,
            self.centre.y - half * (s + c),
        )
    }

    /// A crop point (crop pixels) in the image.
    pub fn point_in_image(&self, point_in_crop: Vector2<f64>) -> Point2<f64> {
        let m = self.image_from_crop();
        Point2::from(m.fixed_view::<2, 2>(0, 0) * point_in_crop + m.column(2))
    }

    /// Whether the ROI is usable: finite, and at least 16 pixels across.
    pub fn is_valid(&self) -> bool {
        self.centre.x.is_finite()
            && self.centre.y.is_finite()
            && self.side_px.is_finite()
            && self.rotation_rad.is_finite()
            && self.side_px >= 16.0
    }
}

/// An angle in [-π, π).
pub fn normalize_radians(angle: f64) -> f64 {
    use std::f64::consts::PI;
    angle - 2.0 * PI * ((angle + PI) / (2.0 * PI)).floor()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_upright_body_gives_an_unrotated_square_about_its_hips() {
        let roi = Roi::from_alignment_points(Point2::new(500.0, 800.0), Point2::new(500.0, 700.0));
        assert!(roi.rotation_rad.abs() < 1e-12);
        assert!((roi.side_px - 250.0).abs() < 1e-9);
        // The crop's centre is the ROI's centre; its top-left corner is up and to the left.
        let centre = roi.point_in_image(Vector2::new(128.0, 128.0));
        assert!((centre - roi.centre).norm() < 1e-9);
        let corner = roi.point_in_image(Vector2::new(0.0, 0.0));
        assert!((corner - Point2::new(375.0, 675.0)).norm() < 1e-9);
    }

    #[test]
    fn a_body_leaning_right_turns_the_crop_clockwise() {
        // The size point to the right of the centre: the body lies along +x, so the crop
        // turns by +90° (clockwise on screen) to stand it up.
        let roi = Roi::from_alignment_points(Point2::new(0.0, 0.0), Point2::new(10.0, 0.0));
        assert!((roi.rotation_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // The crop's "up" (v decreasing from the centre) points along +x in the image.
        let up = roi.point_in_image(Vector2::new(128.0, 0.0)) - roi.centre;
        assert!(up.x > 0.0 && up.y.abs() < 1e-9, "{up:?}");
    }

    #[test]
    fn the_affine_matches_the_published_reference_roi() {
        // tests/data/pose/crop_cam01_reference.json: MediaPipe's ROI of frame 10 of the demo
        // and the matrix OpenCV made of it (in MediaPipe's pixel-index convention, so the
        // project's frame is half a pixel further).
        let roi = Roi {
            centre: Point2::new(431.2849509716034 + 0.5, 750.7299613952637 + 0.5),
            side_px: 1054.2525959014893,
            rotation_rad: 0.25564324855804443,
        };
        let m = roi.image_from_crop();
        assert!((m[(0, 0)] - 3.9843369963404696).abs() < 1e-6);
        assert!((m[(0, 1)] + 1.0413535841079058).abs() < 1e-6);
        assert!((m[(0, 2)] - 0.5 - 54.58307420583526).abs() < 1e-3);
    }
}
