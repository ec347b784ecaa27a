//! Hard shot cuts of an edited clip, found in the luminance of consecutive frames.
//!
//! Each frame is summarised by a [`FrameSignature`]: a 32-bin luminance histogram and the mean
//! luminance of a 16 × 9 grid of blocks. Two frames differ by [`difference`], the geometric
//! mean of the histogram distance (half the L1 distance of the normalised histograms: what a
//! change of scene does) and of the blocks' mean absolute difference (what a change of
//! layout does); motion inside one shot moves the blocks but keeps the histogram, and a
//! change of exposure moves the histogram with little change of layout, so their product
//! stays low for both while a cut raises both. Frame `t` begins a new shot when its difference
//! to frame `t − 1` is at least [`CUT_DIFFERENCE`] and [`PEAK_RATIO`] times every other
//! difference within [`PEAK_WINDOW`] frames (a cut is a lone peak; fast motion raises a run
//! of them), and the frames after it do not return to the frame before it (a flash or an
//! object passing in front of the lens for a frame or two is not a cut). This is the
//! histogram-and-pixel family of detectors compared by Lienhart ("Comparison of automatic
//! shot boundary detection algorithms", SPIE 1999) with the adaptive local threshold of
//! Yeo & Liu (1995). Dissolves and fades are not detected: the user adds those cuts.

use crate::image::{GrayFrames, GrayImage};

/// Bins of the luminance histogram.
const HISTOGRAM_BINS: usize = 32;
/// Blocks of the layout grid, across and down.
const GRID: (usize, usize) = (16, 9);
/// The least difference of a cut.
pub const CUT_DIFFERENCE: f64 = 0.05;
/// A cut's difference is at least this many times every other within the window.
pub const PEAK_RATIO: f64 = 3.0;
/// Frames on each side of a candidate compared with it.
pub const PEAK_WINDOW: usize = 5;
/// The frames this far after a candidate that, closer than this fraction of its difference
/// to the frame before it, make it a flash rather than a cut.
const RETURN_FRAMES: usize = 2;
const RETURN_FRACTION: f64 = 0.4;

/// What [`difference`] compares of a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameSignature {
    /// Normalised luminance histogram (sums to 1).
    histogram: [f32; HISTOGRAM_BINS],
    /// Mean luminance of each block, row by row, 0–255.
    blocks: Vec<f32>,
}

/// The signature of one frame (sampled every other pixel: enough for a histogram and block
/// means, and cheap beside decoding).
pub fn signature(image: &GrayImage) -> FrameSignature {
    let (width, height) = (image.width as usize, image.height as usize);
    let mut histogram = [0f32; HISTOGRAM_BINS];
    let mut sums = vec![0f64; GRID.0 * GRID.1];
    let mut counts = vec![0u32; GRID.0 * GRID.1];
    let mut samples = 0u32;
    for y in (0..height).step_by(2) {
        let row = &image.pixels[y * width..(y + 1) * width];
        let by = y * GRID.1 / height.max(1);
        for x in (0..width).step_by(2) {
            let value = row[x];
            histogram[usize::from(value) * HISTOGRAM_BINS / 256] += 1.0;
            let block = by * GRID.0 + x * GRID.0 / width.max(1);
            sums[block] += f64::from(value);
            counts[block] += 1;
            samples += 1;
        }
    }
    let total = samples.max(1) as f32;
    for bin in &mut histogram {
        *bin /= total;
    }
    let blocks = sums
        .iter()
        .zip(&counts)
        .map(|(sum, &count)| (sum / f64::from(count.max(1))) as f32)
        .collect();
    FrameSignature { histogram, blocks }
}

/// How different two frames look, 0 (the same) to 1: see the module doc.
pub fn difference(a: &FrameSignature, b: &FrameSignature) -> f64 {
    let histogram: f64 = a
        .histogram
        .iter()
        .zip(&b.histogram)
        .map(|(x, y)| f64::from((x - y).abs()))
        .sum::<f64>()
        / 2.0;
    let blocks = if a.blocks.len() == b.blocks.len() && !a.blocks.is_empty() {
        a.blocks
            .iter()
            .zip(&b.blocks)
            .map(|(x, y)| f64::from((x - y).abs()))
            .sum::<f64>()
            / (255.0 * a.blocks.len() as f64)
    } else {
        1.0
    };
    (histogram * blocks).sqrt()
}

/// The cuts among consecutive frames' signatures: the indices of the frames that begin a
/// new shot, increasing.
pub fn cuts_in(signatures: &[FrameSignature]) -> Vec<u64> {
    // differences[t] compares frame t with frame t − 1 (differences[0] = 0).
    let mut differences = vec![0.0; signatures.len()];
    for t in 1..signatures.len() {
        differences[t] = difference(&signatures[t - 1], &signatures[t]);
    }
    let mut cuts = Vec::new();
    for t in 1..signatures.len() {
        let d = differences[t];
        if d < CUT_DIFFERENCE {
            continue;
        }
        let window =
            t.saturating_sub(PEAK_WINDOW).max(1)..(t + PEAK_WINDOW + 1).min(signatures.len());
        let lone_peak = window
            .filter(|&u| u != t)
            .all(|u| differences[u] * PEAK_RATIO <= d);
        if !lone_peak {
            continue;
        }
        let returns = (t + 1..(t + 1 + RETURN_FRAMES).min(signatures.len()))
            .any(|u| difference(&signatures[t - 1], &signatures[u]) < RETURN_FRACTION * d);
        if !returns {
            cuts.push(t as u64);
        }
    }
    cuts
}

/// The cuts of a clip of `frame_count` frames read in order from `frames`;
/// `progress(done, total)` returns false to stop (then `None`). A frame that cannot be
/// decoded is left out (its neighbours are compared across it).
pub fn detect_cuts(
    frames: &mut dyn GrayFrames,
    frame_count: u64,
    progress: &mut dyn FnMut(u64, u64) -> bool,
) -> Option<Vec<u64>> {
    let mut signatures = Vec::with_capacity(frame_count as usize);
    let mut indices = Vec::with_capacity(frame_count as usize);
    for frame in 0..frame_count {
        if let Ok(image) = frames.gray_frame(frame) {
            signatures.push(signature(&image));
            indices.push(frame);
        }
        if !progress(frame + 1, frame_count) {
            return None;
        }
    }
    Some(
        cuts_in(&signatures)
            .into_iter()
            .map(|i| indices[i as usize])
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(width: u32, height: u32, pixel: impl Fn(u32, u32) -> u8) -> GrayImage {
        GrayImage {
            width,
            height,
            pixels: (0..height)
                .flat_map(|y| (0..width).map(move |x| (x, y)))
                .map(|(x, y)| pixel(x, y))
                .collect(),
        }
    }

    /// A scene: a gradient with a bright square at `x`.
    fn scene(kind: u32, x: u32) -> GrayImage {
        image(320, 180, |px, py| {
            let base = match kind {
                0 => (px / 2) as u8,
                _ => 255 - (py + px / 4) as u8,
            };
            if (x..x + 40).contains(&px) && (60..100).contains(&py) {
                250
            } else {
                base
            }
        })
    }

    #[test]
    fn a_cut_between_two_scenes_is_found_and_motion_is_not_one() {
        let mut frames: Vec<FrameSignature> =
            (0..20).map(|t| signature(&scene(0, 10 + 4 * t))).collect();
        frames.extend((0..20).map(|t| signature(&scene(1, 200 - 4 * t))));
        assert_eq!(cuts_in(&frames), vec![20]);
    }

    #[test]
    fn a_flash_is_not_a_cut() {
        let mut frames: Vec<FrameSignature> =
            (0..20).map(|t| signature(&scene(0, 10 + 2 * t))).collect();
        frames[10] = signature(&image(320, 180, |_, _| 255));
        assert_eq!(cuts_in(&frames), Vec::<u64>::new());
    }
}
