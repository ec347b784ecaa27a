//! The model's input: the ROI of an RGBA frame resampled into a 256 × 256 RGB crop, values in
//! [0, 1] (NHWC), as MediaPipe's `ImageToTensorCalculator` cuts it on the CPU (OpenCV's
//! `warpPerspective`, bilinear, the edge pixels repeated beyond the frame; `assets/pose/
//! MODEL.md`, "Cutting the crop"). Crop pixel (u, v) takes the image at
//! `image_from_crop · (u, v, 1)` in MediaPipe's pixel-index convention, half a pixel before
//! the project's frame (measured: shifting it by half a pixel moves the landmarks by about 5
//! image pixels against MediaPipe's).
//!
//! Hand-written rather than through `image`'s affine warps: those sample at pixel centres of
//! their own convention and clamp differently at the border, and the half-pixel matters here.

use crate::image::RgbaFrame;

use super::roi::{CROP_SIZE, Roi};

/// A crop as the model takes it: `CROP_SIZE² × 3` floats, RGB, rows top to bottom.
#[derive(Clone, PartialEq)]
pub struct Crop {
    pub roi: Roi,
    pub rgb: Vec<f32>,
}

impl std::fmt::Debug for Crop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Crop({:?})", self.roi)
    }
}

/// Cuts the ROI out of `frame`. The ROI may reach outside the frame (the edge is repeated);
/// a frame without pixels gives a black crop.
pub fn cut_crop(frame: &RgbaFrame, roi: &Roi) -> Crop {
    let mut rgb = vec![0.0f32; CROP_SIZE * CROP_SIZE * 3];
    let (w, h) = (frame.width as i64, frame.height as i64);
    if w == 0 || h == 0 || frame.pixels.len() < (4 * w * h) as usize {
        return Crop { roi: *roi, rgb };
    }
    let m = roi.image_from_crop();
    let pixels = &frame.pixels;
    let at = |x: i64, y: i64| 4 * (y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize;
    for v in 0..CROP_SIZE {
        // The project's frame to MediaPipe's pixel indices: half a pixel.
        let vf = v as f64;
        let (row_x, row_y) = (
            m[(0, 1)] * vf + m[(0, 2)] - 0.5,
            m[(1, 1)] * vf + m[(1, 2)] - 0.5,
        );
        for u in 0..CROP_SIZE {
            let uf = u as f64;
            let (x, y) = (m[(0, 0)] * uf + row_x, m[(1, 0)] * uf + row_y);
            let (x0, y0) = (x.floor(), y.floor());
            let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
            let (x0, y0) = (x0 as i64, y0 as i64);
            let (a, b, c, d) = if x0 >= 0 && y0 >= 0 && x0 + 1 < w && y0 + 1 < h {
                let a = 4 * (y0 * w + x0) as usize;
                let below = a + 4 * w as usize;
                (a, a + 4, below, below + 4)
            } else {
                (
                    at(x0, y0),
                    at(x0 + 1, y0),
                    at(x0, y0 + 1),
                    at(x0 + 1, y0 + 1),
                )
            };
            let out = 3 * (v * CROP_SIZE + u);
            for k in 0..3 {
                let (pa, pb) = (f32::from(pixels[a + k]), f32::from(pixels[b + k]));
                let (pc, pd) = (f32::from(pixels[c + k]), f32::from(pixels[d + k]));
                let top = pa + (pb - pa) * fx;
                let bottom = pc + (pd - pc) * fx;
                // OpenCV rounds the 8-bit result before the tensor conversion divides it.
                rgb[out + k] = (top + (bottom - top) * fy).round() / 255.0;
            }
        }
    }
    Crop { roi: *roi, rgb }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    fn gradient(width: u32, height: u32) -> RgbaFrame {
        let mut pixels = Vec::with_capacity((4 * width * height) as usize);
        for y in 0..height {
            for x in 0..width {
                pixels.extend([(x % 256) as u8, (y % 256) as u8, 77, 255]);
            }
        }
        RgbaFrame {
            width,
            height,
            pixels,
        }
    }

    #[test]
    fn an_unrotated_crop_at_one_pixel_per_pixel_copies_the_frame() {
        let frame = gradient(400, 300);
        // Crop pixel (u, v) at image pixel index (u + 10, v + 20): the project's frame is
        // half a pixel further.
        let roi = Roi {
            centre: Point2::new(10.0 + 128.0 + 0.5, 20.0 + 128.0 + 0.5),
            side_px: 256.0,
            rotation_rad: 0.0,
        };
        let crop = cut_crop(&frame, &roi);
        for (u, v) in [(0usize, 0usize), (17, 3), (255, 255)] {
            let p = &crop.rgb[3 * (v * CROP_SIZE + u)..];
            assert_eq!(p[0] * 255.0, ((u + 10) % 256) as f32, "({u}, {v})");
            assert_eq!(p[1] * 255.0, ((v + 20) % 256) as f32, "({u}, {v})");
            assert!((p[2] * 255.0 - 77.0).abs() < 1e-3);
        }
    }

    #[test]
    fn outside_the_frame_the_edge_is_repeated_and_nothing_panics() {
        let frame = gradient(50, 40);
        let roi = Roi {
            centre: Point2::new(-500.0, 900.0),
            side_px: 300.0,
            rotation_rad: 1.0,
        };
        let crop = cut_crop(&frame, &roi);
        assert!(crop.rgb.iter().all(|v| (0.0..=1.0).contains(v)));
        let empty = RgbaFrame {
            width: 0,
            height: 0,
            pixels: Vec::new(),
        };
        assert!(cut_crop(&empty, &roi).rgb.iter().all(|v| *v == 0.0));
    }
}
