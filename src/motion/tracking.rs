//! 2D point tracking between video frames: pyramidal Lucas–Kanade (J.-Y. Bouguet, *Pyramidal
//! implementation of the Lucas Kanade feature tracker*, Intel, 2000) with a forward–backward
//! check (Z. Kalal, K. Mikolajczyk, J. Matas, *Forward-backward error: automatic detection of
//! tracking failures*, ICPR 2010) and the zero-mean normalised cross-correlation of the patch
//! as a second test of the match.
//!
//! Images are 8-bit luminance ([`GrayImage`]); coordinates are the project's image frame
//! (pixels, the centre of the top-left pixel at (0.5, 0.5)). A [`Pyramid`] may cover only a
//! window of the frame (where the actor is), which keeps 1080p tracking cheap; points are
//! still given in whole-frame coordinates.
//!
//! [`track_chain`] follows a point through a run of frames, frame to frame, each step checked
//! forward and backward; its confidence per frame is in [0, 1] and, once a step fails, the
//! track is lost for the rest of the run (confidence 0): a lost or occluded track weighs
//! nothing.

use nalgebra::{Matrix2, Point2, Vector2};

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

/// A rectangle of the frame in whole pixels: `x0..x1`, `y0..y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelWindow {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl PixelWindow {
    /// The smallest window holding `points` grown by `margin` pixels, within a
    /// `width`×`height` frame; None when no point is finite or nothing is left.
    pub fn around(
        points: impl IntoIterator<Item = Point2<f64>>,
        margin: f64,
        width: u32,
        height: u32,
    ) -> Option<PixelWindow> {
        let mut low = Vector2::repeat(f64::INFINITY);
        let mut high = Vector2::repeat(f64::NEG_INFINITY);
        for p in points {
            if p.x.is_finite() && p.y.is_finite() {
                low = low.inf(&p.coords);
                high = high.sup(&p.coords);
            }
        }
        if !(low.x.is_finite() && high.x.is_finite()) {
            return None;
        }
        let clamp = |v: f64, size: u32| v.clamp(0.0, f64::from(size)) as u32;
        let window = PixelWindow {
            x0: clamp((low.x - margin).floor(), width),
            y0: clamp((low.y - margin).floor(), height),
            x1: clamp((high.x + margin).ceil(), width),
            y1: clamp((high.y + margin).ceil(), height),
        };
        (window.x1 > window.x0 + 1 && window.y1 > window.y0 + 1).then_some(window)
    }
}

/// One level of a pyramid: luminance as f32, with where its pixel (0, 0) is in the level's
/// whole-frame pixel grid.
#[derive(Debug, Clone)]
struct Level {
    width: usize,
    height: usize,
    origin_x: f64,
    origin_y: f64,
    values: Vec<f32>,
}

impl Level {
    /// Bilinear sample at level pixel-index coordinates (pixel centres at integers), clamped
    /// at the border.
    #[inline]
    fn sample(&self, x: f64, y: f64) -> f32 {
        let max_x = (self.width - 1) as f64;
        let max_y = (self.height - 1) as f64;
        let x = x.clamp(0.0, max_x);
        let y = y.clamp(0.0, max_y);
        let (xi, yi) = (x.floor() as usize, y.floor() as usize);
        let (fx, fy) = ((x - xi as f64) as f32, (y - yi as f64) as f32);
        let xj = (xi + 1).min(self.width - 1);
        let yj = (yi + 1).min(self.height - 1);
        let row0 = yi * self.width;
        let row1 = yj * self.width;
        let top = self.values[row0 + xi] * (1.0 - fx) + self.values[row0 + xj] * fx;
        let bottom = self.values[row1 + xi] * (1.0 - fx) + self.values[row1 + xj] * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// The next level: a [1 2 1]/4 blur in each direction, then every second pixel.
    fn halved(&self) -> Level {
        let (w, h) = (self.width.div_ceil(2), self.height.div_ceil(2));
        let at = |x: isize, y: isize| {
            let x = x.clamp(0, self.width as isize - 1) as usize;
            let y = y.clamp(0, self.height as isize - 1) as usize;
            self.values[y * self.width + x]
        };
        let mut values = Vec::with_capacity(w * h);
        for y in 0..h as isize {
            for x in 0..w as isize {
                let (sx, sy) = (2 * x, 2 * y);
                let row = |yy: isize| at(sx - 1, yy) + 2.0 * at(sx, yy) + at(sx + 1, yy);
                values.push((row(sy - 1) + 2.0 * row(sy) + row(sy + 1)) / 16.0);
            }
        }
        Level {
            width: w,
            height: h,
            origin_x: self.origin_x / 2.0,
            origin_y: self.origin_y / 2.0,
            values,
        }
    }
}

/// An image pyramid of one frame (or of a window of it).
#[derive(Debug, Clone)]
pub struct Pyramid {
    levels: Vec<Level>,
}

impl Pyramid {
    /// The pyramid of `window` of `image` (the whole image when None), with at most `levels`
    /// levels (fewer when the window is small). None for an empty window.
    pub fn new(image: &GrayImage, window: Option<PixelWindow>, levels: usize) -> Option<Pyramid> {
        let full = PixelWindow {
            x0: 0,
            y0: 0,
            x1: image.width,
            y1: image.height,
        };
        let w = window.unwrap_or(full);
        let x1 = w.x1.min(image.width);
        let y1 = w.y1.min(image.height);
        if w.x0 + 1 >= x1 || w.y0 + 1 >= y1 {
            return None;
        }
        let (width, height) = ((x1 - w.x0) as usize, (y1 - w.y0) as usize);
        let stride = image.width as usize;
        if image.pixels.len() < stride * image.height as usize {
            return None;
        }
        let mut values = Vec::with_capacity(width * height);
        for y in w.y0 as usize..y1 as usize {
            let row = &image.pixels[y * stride + w.x0 as usize..y * stride + x1 as usize];
            values.extend(row.iter().map(|&v| f32::from(v)));
        }
        let mut all = vec![Level {
            width,
            height,
            origin_x: f64::from(w.x0),
            origin_y: f64::from(w.y0),
            values,
        }];
        while all.len() < levels.max(1) {
            let Some(last) = all.last() else { break };
            if last.width < 24 || last.height < 24 {
                break;
            }
            let next = last.halved();
            all.push(next);
        }
        Some(Pyramid { levels: all })
    }

    /// Whether an image point (whole-frame coordinates) lies inside the pyramid's window,
    /// `margin` pixels in.
    pub fn contains(&self, point: &Point2<f64>, margin: f64) -> bool {
        let base = &self.levels[0];
        let (x, y) = (point.x - 0.5 - base.origin_x, point.y - 0.5 - base.origin_y);
        x >= margin
            && y >= margin
            && x <= base.width as f64 - 1.0 - margin
            && y <= base.height as f64 - 1.0 - margin
    }
}

/// The tracker's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerSettings {
    /// The patch is (2·radius + 1)² pixels.
    pub window_radius: i32,
    pub levels: usize,
    pub max_iterations: usize,
    /// Stop iterating when the update is below this, in level pixels.
    pub epsilon_px: f64,
    /// A step whose forward–backward error is above this is a failure.
    pub max_forward_backward_px: f64,
    /// A step whose patches correlate less than this is a failure.
    pub min_correlation: f64,
    /// The finest level tracked on (0 = full resolution): for a large subject, a coarser
    /// level gives the patch more of the body for the same cost. Pyramids must then have
    /// `levels + finest_level` levels.
    pub finest_level: usize,
}

impl TrackerSettings {
    /// The settings for a subject `height_px` tall in the image: the finest level is chosen
    /// so that the subject is at most about 500 pixels tall there, and the forward–backward
    /// threshold is in full-resolution pixels.
    pub fn for_subject_height(self, height_px: f64) -> TrackerSettings {
        let finest_level = if height_px.is_finite() && height_px > 500.0 {
            ((height_px / 500.0).log2().ceil() as usize).min(3)
        } else {
            0
        };
        TrackerSettings {
            finest_level,
            max_forward_backward_px: self.max_forward_backward_px * f64::from(1u32 << finest_level),
            ..self
        }
    }

    /// How many levels a pyramid needs for these settings.
    pub fn pyramid_levels(&self) -> usize {
        self.levels + self.finest_level
    }
}

impl Default for TrackerSettings {
    fn default() -> Self {
        Self {
            window_radius: 7,
            levels: 4,
            max_iterations: 12,
            epsilon_px: 0.02,
            max_forward_backward_px: 1.5,
            min_correlation: 0.75,
            finest_level: 0,
        }
    }
}

/// One step of a track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackStep {
    pub point_in_image: Point2<f64>,
    /// In [0, 1]: 1 for a clean match, 0 for a failure.
    pub confidence: f64,
    pub forward_backward_px: f64,
    pub correlation: f64,
}

/// Where `point` (in the frame of `from`) is in the frame of `to`, by pyramidal
/// Lucas–Kanade from `guess` (the point itself when None). None when the patch has no
/// texture to track or leaves the window.
pub fn track_point(
    from: &Pyramid,
    to: &Pyramid,
    point: &Point2<f64>,
    guess: Option<&Point2<f64>>,
    settings: &TrackerSettings,
) -> Option<Point2<f64>> {
    let levels = from.levels.len().min(to.levels.len());
    if levels == 0 || !point.x.is_finite() || !point.y.is_finite() {
        return None;
    }
    let guess = guess.copied().unwrap_or(*point);
    if !guess.x.is_finite() || !guess.y.is_finite() {
        return None;
    }
    // Whole-frame pixel-index coordinates at level 0.
    let p0 = Vector2::new(point.x - 0.5, point.y - 0.5);
    let q0 = Vector2::new(guess.x - 0.5, guess.y - 0.5);
    let finest = settings.finest_level.min(levels - 1);
    let top = levels - 1;
    let scale_top = f64::from(1u32 << top);
    let mut q = q0 / scale_top;
    for level in (finest..levels).rev() {
        let scale = f64::from(1u32 << level);
        let p = p0 / scale;
        q = lucas_kanade_level(&from.levels[level], &to.levels[level], p, q, settings)?;
        if level > finest {
            q *= 2.0;
        }
    }
    q *= f64::from(1u32 << finest);
    let result = Point2::new(q.x + 0.5, q.y + 0.5);
    to.contains(&result, 0.0).then_some(result)
}

/// Lucas–Kanade on one level: `p` in `from` and the estimate `q` in `to`, both in the level's
/// whole-frame pixel-index coordinates. Returns the refined `q`.
fn lucas_kanade_level(
    from: &Level,
    to: &Level,
    p: Vector2<f64>,
    q: Vector2<f64>,
    settings: &TrackerSettings,
) -> Option<Vector2<f64>> {
    let r = settings.window_radius;
    let n = ((2 * r + 1) * (2 * r + 1)) as usize;
    let (px, py) = (p.x - from.origin_x, p.y - from.origin_y);
    let mut template = Vec::with_capacity(n);
    let mut gradients = Vec::with_capacity(n);
    let mut g = Matrix2::<f64>::zeros();
    for dy in -r..=r {
        for dx in -r..=r {
            let (x, y) = (px + f64::from(dx), py + f64::from(dy));
            let ix = 0.5 * (from.sample(x + 1.0, y) - from.sample(x - 1.0, y));
            let iy = 0.5 * (from.sample(x, y + 1.0) - from.sample(x, y - 1.0));
            template.push(from.sample(x, y));
            gradients.push((ix, iy));
            let (ix, iy) = (f64::from(ix), f64::from(iy));
            g[(0, 0)] += ix * ix;
            g[(0, 1)] += ix * iy;
            g[(1, 1)] += iy * iy;
        }
    }
    g[(1, 0)] = g[(0, 1)];
    // The smaller eigenvalue per pixel: a flat or edge-only patch cannot be tracked.
    let trace = g[(0, 0)] + g[(1, 1)];
    let det = g.determinant();
    let min_eigen = 0.5 * (trace - (trace * trace - 4.0 * det).max(0.0).sqrt());
    if min_eigen / (n as f64) < 1e-2 {
        return None;
    }
    let g_inv = g.try_inverse()?;
    let mut q = q;
    for _ in 0..settings.max_iterations {
        let (qx, qy) = (q.x - to.origin_x, q.y - to.origin_y);
        let mut b = Vector2::zeros();
        let mut k = 0;
        for dy in -r..=r {
            for dx in -r..=r {
                let diff =
                    f64::from(template[k] - to.sample(qx + f64::from(dx), qy + f64::from(dy)));
                let (ix, iy) = gradients[k];
                b.x += diff * f64::from(ix);
                b.y += diff * f64::from(iy);
                k += 1;
            }
        }
        let step = g_inv * b;
        if !step.x.is_finite() || !step.y.is_finite() {
            return None;
        }
        q += step;
        if step.norm() < settings.epsilon_px {
            break;
        }
    }
    let inside = q.x >= to.origin_x - 1.0
        && q.y >= to.origin_y - 1.0
        && q.x <= to.origin_x + to.width as f64
        && q.y <= to.origin_y + to.height as f64;
    inside.then_some(q)
}

/// Zero-mean normalised cross-correlation of the patches around `p` in `a` and `q` in `b`
/// (image coordinates), on pyramid level `level`; in [−1, 1], 0 for a flat patch.
pub fn patch_correlation(
    a: &Pyramid,
    b: &Pyramid,
    p: &Point2<f64>,
    q: &Point2<f64>,
    radius: i32,
    level: usize,
) -> f64 {
    let level = level.min(a.levels.len() - 1).min(b.levels.len() - 1);
    let (la, lb) = (&a.levels[level], &b.levels[level]);
    let scale = f64::from(1u32 << level);
    let (ax, ay) = (
        (p.x - 0.5) / scale - la.origin_x,
        (p.y - 0.5) / scale - la.origin_y,
    );
    let (bx, by) = (
        (q.x - 0.5) / scale - lb.origin_x,
        (q.y - 0.5) / scale - lb.origin_y,
    );
    let mut values = Vec::with_capacity(((2 * radius + 1) * (2 * radius + 1)) as usize);
    for dy in -radius..=radius {
        for dx in -radius..=radius {
            let (dx, dy) = (f64::from(dx), f64::from(dy));
            values.push((
                f64::from(la.sample(ax + dx, ay + dy)),
                f64::from(lb.sample(bx + dx, by + dy)),
            ));
        }
    }
    let n = values.len() as f64;
    let mean_a = values.iter().map(|v| v.0).sum::<f64>() / n;
    let mean_b = values.iter().map(|v| v.1).sum::<f64>() / n;
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for (va, vb) in &values {
        let (da, db) = (va - mean_a, vb - mean_b);
        ab += da * db;
        aa += da * da;
        bb += db * db;
    }
    if aa <= 1e-9 || bb <= 1e-9 {
        return 0.0;
    }
    ab / (aa * bb).sqrt()
}

/// One checked step: `point` in `from` tracked to `to` (from `guess`), tracked back, and the
/// patches compared. None when either direction fails.
pub fn checked_step(
    from: &Pyramid,
    to: &Pyramid,
    point: &Point2<f64>,
    guess: Option<&Point2<f64>>,
    settings: &TrackerSettings,
) -> Option<TrackStep> {
    let forward = track_point(from, to, point, guess, settings)?;
    let backward = track_point(to, from, &forward, Some(point), settings)?;
    let forward_backward_px = (backward - point).norm();
    let correlation = patch_correlation(
        from,
        to,
        point,
        &forward,
        settings.window_radius,
        settings.finest_level,
    );
    let fb_term = (-(forward_backward_px / settings.max_forward_backward_px).powi(2)).exp();
    let ncc_term = ((correlation - settings.min_correlation) / (1.0 - settings.min_correlation))
        .clamp(0.0, 1.0);
    let failed = forward_backward_px > settings.max_forward_backward_px
        || correlation < settings.min_correlation;
    Some(TrackStep {
        point_in_image: forward,
        confidence: if failed { 0.0 } else { fb_term * ncc_term },
        forward_backward_px,
        correlation,
    })
}

/// Follows `start` through `pyramids` (consecutive frames, in the order to track: forward or
/// backward in time), frame to frame. `predicted[i]` is where a prediction puts the point in
/// `pyramids[i]`: each search starts from the last tracked position moved as the prediction
/// moves (`predicted` may be empty). The result has one step per pyramid after the first; the confidence
/// of a step is the least of the confidences so far (lost stays lost).
pub fn track_chain(
    pyramids: &[&Pyramid],
    start: &Point2<f64>,
    predicted: &[Point2<f64>],
    settings: &TrackerSettings,
) -> Vec<Option<TrackStep>> {
    let mut out = Vec::with_capacity(pyramids.len().saturating_sub(1));
    let mut current = *start;
    let mut confidence: f64 = 1.0;
    for i in 1..pyramids.len() {
        if confidence <= 0.0 {
            out.push(None);
            continue;
        }
        // Search from where the prediction moved the point since the last frame.
        let guess = match (predicted.get(i - 1), predicted.get(i)) {
            (Some(a), Some(b)) if (b - a).norm().is_finite() => current + (b - a),
            _ => current,
        };
        match checked_step(
            pyramids[i - 1],
            pyramids[i],
            &current,
            Some(&guess),
            settings,
        ) {
            Some(step) if step.confidence > 0.0 => {
                confidence = confidence.min(step.confidence);
                current = step.point_in_image;
                out.push(Some(TrackStep { confidence, ..step }));
            }
            _ => {
                confidence = 0.0;
                out.push(None);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth random texture (sum of sinusoids), shifted by (dx, dy).
    fn texture(width: u32, height: u32, dx: f64, dy: f64) -> GrayImage {
        let mut pixels = Vec::with_capacity((width * height) as usize);
        for y in 0..height {
            for x in 0..width {
                let (u, v) = (f64::from(x) - dx, f64::from(y) - dy);
                let value = 128.0
                    + 40.0 * (0.21 * u + 0.05 * v).sin()
                    + 35.0 * (0.13 * v - 0.07 * u + 1.0).sin()
                    + 25.0 * (0.31 * u * 0.5 + 0.27 * v).cos()
                    + 15.0 * (0.45 * u - 0.38 * v + 2.0).sin();
                pixels.push(value.clamp(0.0, 255.0) as u8);
            }
        }
        GrayImage {
            width,
            height,
            pixels,
        }
    }

    fn flat(width: u32, height: u32) -> GrayImage {
        GrayImage {
            width,
            height,
            pixels: vec![100; (width * height) as usize],
        }
    }

    #[test]
    fn recovers_a_subpixel_shift() {
        let settings = TrackerSettings::default();
        let a = Pyramid::new(&texture(320, 240, 0.0, 0.0), None, 4).unwrap();
        for (dx, dy) in [(0.3, -0.4), (2.6, 1.2), (-7.5, 4.25), (18.0, -11.0)] {
            let b = Pyramid::new(&texture(320, 240, dx, dy), None, 4).unwrap();
            let p = Point2::new(160.5, 120.5);
            let q = track_point(&a, &b, &p, None, &settings).unwrap();
            let error = (q - Point2::new(p.x + dx, p.y + dy)).norm();
            assert!(error < 0.15, "shift ({dx}, {dy}): error {error}");
            let step = checked_step(&a, &b, &p, None, &settings).unwrap();
            assert!(step.confidence > 0.5, "{step:?}");
            assert!(step.forward_backward_px < 0.2, "{step:?}");
        }
    }

    #[test]
    fn a_window_of_the_frame_tracks_like_the_whole_frame() {
        let settings = TrackerSettings::default();
        let (ia, ib) = (texture(400, 300, 0.0, 0.0), texture(400, 300, 3.3, -2.1));
        let window = PixelWindow::around([Point2::new(200.0, 150.0)], 60.0, 400, 300);
        let a = Pyramid::new(&ia, window, 4).unwrap();
        let b = Pyramid::new(&ib, window, 4).unwrap();
        let p = Point2::new(200.5, 150.5);
        let q = track_point(&a, &b, &p, None, &settings).unwrap();
        assert!((q - Point2::new(203.8, 148.4)).norm() < 0.15, "{q}");
    }

    #[test]
    fn a_flat_patch_is_not_tracked() {
        let settings = TrackerSettings::default();
        let a = Pyramid::new(&flat(200, 200), None, 3).unwrap();
        let b = Pyramid::new(&flat(200, 200), None, 3).unwrap();
        assert!(track_point(&a, &b, &Point2::new(100.0, 100.0), None, &settings).is_none());
    }

    #[test]
    fn an_occluded_point_loses_its_track() {
        let settings = TrackerSettings::default();
        let a_image = texture(240, 240, 0.0, 0.0);
        // The next frame: the same scene with a different object over the point (blocks of
        // 4 px of pseudo-random grey, unlike the scene's smooth texture).
        let mut b_image = texture(240, 240, 1.0, 0.0);
        for y in 95..145usize {
            for x in 95..145usize {
                let block = ((y / 4) * 64 + x / 4) as u64;
                let hash = block.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 56;
                b_image.pixels[y * 240 + x] = hash as u8;
            }
        }
        let a = Pyramid::new(&a_image, None, 3).unwrap();
        let b = Pyramid::new(&b_image, None, 3).unwrap();
        let c = Pyramid::new(&texture(240, 240, 2.0, 0.0), None, 3).unwrap();
        let p = Point2::new(120.5, 120.5);
        let steps = track_chain(&[&a, &b, &c], &p, &[], &settings);
        assert_eq!(steps.len(), 2);
        assert!(
            steps[0].is_none_or(|s| s.confidence == 0.0),
            "occluded step kept: {:?}",
            steps[0]
        );
        assert!(steps[1].is_none(), "a lost track stays lost");
    }

    #[test]
    fn a_chain_follows_steady_motion_with_the_prediction() {
        let settings = TrackerSettings::default();
        let frames: Vec<GrayImage> = (0..8)
            .map(|i| texture(320, 240, 4.0 * f64::from(i), 1.5 * f64::from(i)))
            .collect();
        let pyramids: Vec<Pyramid> = frames
            .iter()
            .map(|f| Pyramid::new(f, None, 4).unwrap())
            .collect();
        let refs: Vec<&Pyramid> = pyramids.iter().collect();
        let start = Point2::new(100.5, 100.5);
        let predicted: Vec<Point2<f64>> = (0..8)
            .map(|i| Point2::new(100.5 + 4.0 * f64::from(i), 100.5 + 1.5 * f64::from(i)))
            .collect();
        let steps = track_chain(&refs, &start, &predicted, &settings);
        for (i, step) in steps.iter().enumerate() {
            let step = step.unwrap();
            let error = (step.point_in_image - predicted[i + 1]).norm();
            assert!(error < 0.3, "frame {}: error {error}", i + 1);
            assert!(step.confidence > 0.5);
        }
    }

    #[test]
    fn windows_are_clamped_to_the_frame() {
        let w = PixelWindow::around(
            [Point2::new(5.0, 5.0), Point2::new(50.0, 30.0)],
            10.0,
            40,
            40,
        )
        .unwrap();
        assert_eq!(
            w,
            PixelWindow {
                x0: 0,
                y0: 0,
                x1: 40,
                y1: 40
            }
        );
        assert!(PixelWindow::around([Point2::new(f64::NAN, 1.0)], 10.0, 40, 40).is_none());
    }
}
