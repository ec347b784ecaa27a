//! Images as the program passes them between its layers: decoded RGBA frames (the video's,
//! the window's, the pose network's input), 8-bit luminance frames (tracking and shot-cut
//! detection) and a source of luminance frames. The bottom layer: it knows no video, no
//! solving and no window.
//!
//! Rows run top to bottom without padding. Pixel coordinates elsewhere in the program are the
//! project's image frame: the centre of the top-left pixel is (0.5, 0.5).

/// One decoded image, 8-bit RGBA, rows top to bottom without padding.
#[derive(Clone, PartialEq, Eq)]
pub struct RgbaFrame {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

impl std::fmt::Debug for RgbaFrame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "RgbaFrame({}x{})", self.width, self.height)
    }
}

impl RgbaFrame {
    /// Bytes held.
    pub fn byte_size(&self) -> usize {
        self.pixels.len()
    }

    /// The image turned counter-clockwise by a multiple of 90° (others are ignored).
    pub fn rotated_ccw(self, degrees: i32) -> RgbaFrame {
        let (width, height, pixels) = rotate_ccw(self.width, self.height, 4, self.pixels, degrees);
        RgbaFrame {
            width,
            height,
            pixels,
        }
    }

    /// The luminance of the image (Rec. 601 weights), for tracking.
    pub fn to_gray(&self) -> GrayImage {
        let pixels = self
            .pixels
            .chunks_exact(4)
            .map(|p| {
                let y = 0.299 * f32::from(p[0]) + 0.587 * f32::from(p[1]) + 0.114 * f32::from(p[2]);
                y.round().clamp(0.0, 255.0) as u8
            })
            .collect();
        GrayImage {
            width: self.width,
            height: self.height,
            pixels,
        }
    }
}

/// `pixels` (`width`×`height`, `channels` bytes each, no padding) turned counter-clockwise by
/// a multiple of 90° (others are ignored): the new width, height and pixels.
pub fn rotate_ccw(
    width: u32,
    height: u32,
    channels: usize,
    pixels: Vec<u8>,
    degrees: i32,
) -> (u32, u32, Vec<u8>) {
    let turns = degrees.rem_euclid(360) / 90;
    if degrees.rem_euclid(90) != 0 || turns == 0 {
        return (width, height, pixels);
    }
    let (w, h) = (width as usize, height as usize);
    let (out_w, out_h) = if turns == 2 { (w, h) } else { (h, w) };
    let mut out = vec![0u8; pixels.len()];
    for y in 0..h {
        for x in 0..w {
            let (nx, ny) = match turns {
                1 => (y, w - 1 - x),
                2 => (w - 1 - x, h - 1 - y),
                _ => (h - 1 - y, x),
            };
            let src = channels * (y * w + x);
            let dst = channels * (ny * out_w + nx);
            out[dst..dst + channels].copy_from_slice(&pixels[src..src + channels]);
        }
    }
    (out_w as u32, out_h as u32, out)
}

/// One 8-bit luminance image, rows top to bottom without padding.
#[derive(Clone, PartialEq, Eq)]
pub struct GrayImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

impl std::fmt::Debug for GrayImage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "GrayImage({}x{})", self.width, self.height)
    }
}

/// A source of luminance frames for tracking, in presentation order (a video file, a folder
/// of images, or frames made by a test). Sequential requests should be cheap.
pub trait GrayFrames {
    /// Frame `index`, or why it cannot be had.
    fn gray_frame(&mut self, index: u64) -> Result<GrayImage, String>;
}

/// A source of RGBA frames in presentation order (a video file, a folder of images, or
/// frames made by a test), for the pose network. Sequential requests should be cheap.
pub trait RgbaFrames {
    /// Frame `index`, or why it cannot be had.
    fn rgba_frame(&mut self, index: u64) -> Result<std::sync::Arc<RgbaFrame>, String>;
}
