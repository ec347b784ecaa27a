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

pub use crate::image::{GrayFrames, GrayImage};

/// Tracking was cancelled (the progress callback said stop).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("tracking was cancelled")]
pub struct Cancelled;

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

    /// The bilinear samples at `(x + dx, y + dy)` for dx, dy in −radius..=radius, row by row,
    /// when all of them lie inside the level (then they share one set of weights, and no
    /// sample needs clamping); None near the border, where [`Level::sample`] clamps.
    fn grid(&self, x: f64, y: f64, radius: i32) -> Option<Vec<f32>> {
        let r = f64::from(radius);
        if !(x - r >= 0.0
            && y - r >= 0.0
            && x + r + 1.0 <= (self.width - 1) as f64
            && y + r + 1.0 <= (self.height - 1) as f64)
        {
            return None;
        }
        let (xf, yf) = (x.floor(), y.floor());
        let (fx, fy) = ((x - xf) as f32, (y - yf) as f32);
        let side = (2 * radius + 1) as usize;
        let (x0, y0) = ((xf - r) as usize, (yf - r) as usize);
        let mut out = Vec::with_capacity(side * side);
        for row in 0..side {
            let top = &self.values[(y0 + row) * self.width + x0..][..side + 1];
            let bottom = &self.values[(y0 + row + 1) * self.width + x0..][..side + 1];
            out.extend(top.windows(2).zip(bottom.windows(2)).map(|(t, b)| {
                let upper = t[0] * (1.0 - fx) + t[1] * fx;
                let lower = b[0] * (1.0 - fx) + b[1] * fx;
                upper * (1.0 - fy) + lower * fy
            }));
        }
        Some(out)
    }

    /// The bilinear samples at `(x + dx, y + dy)` for dx, dy in −radius..=radius, row by row:
    /// [`Level::grid`] where it applies, else one by one, clamped at the border.
    fn patch(&self, x: f64, y: f64, radius: i32) -> Vec<f32> {
        self.grid(x, y, radius).unwrap_or_else(|| {
            let side = (2 * radius + 1) as usize;
            let mut samples = Vec::with_capacity(side * side);
            for dy in -radius..=radius {
                for dx in -radius..=radius {
                    samples.push(self.sample(x + f64::from(dx), y + f64::from(dy)));
                }
            }
            samples
        })
    }

    /// The next level: a [1 2 1]/4 blur in each direction, then every second pixel.
    fn halved(&self) -> Level {
        let (width, height, values) =
            halve(&self.values, self.width, (0, 0), (self.width, self.height));
        Level {
            width,
            height,
            origin_x: self.origin_x / 2.0,
            origin_y: self.origin_y / 2.0,
            values,
        }
    }
}

/// The [1 2 1]/4 blur in each direction of the `size` window at `origin` of an image with
/// rows of `stride` values, kept at every second pixel (the border repeated), separably: each
/// row's horizontal sums at every second column first, then their vertical sums (the same
/// sums in the same order as the 3×3 kernel at each pixel, so the same values, 4 times faster).
fn halve<T: Copy>(
    source: &[T],
    stride: usize,
    origin: (usize, usize),
    size: (usize, usize),
) -> (usize, usize, Vec<f32>)
where
    f32: From<T>,
{
    let ((x0, y0), (width, height)) = (origin, size);
    let (w, h) = (width.div_ceil(2), height.div_ceil(2));
    let mut horizontal = vec![0.0f32; w * height];
    for y in 0..height {
        let start = (y0 + y) * stride + x0;
        let row = &source[start..start + width];
        let at = |x: usize| f32::from(row[x]);
        for (xo, out) in horizontal[y * w..(y + 1) * w].iter_mut().enumerate() {
            let sx = 2 * xo;
            *out = at(sx.saturating_sub(1)) + 2.0 * at(sx) + at((sx + 1).min(width - 1));
        }
    }
    let mut values = Vec::with_capacity(w * h);
    for yo in 0..h {
        let sy = 2 * yo;
        let above = &horizontal[sy.saturating_sub(1) * w..][..w];
        let centre = &horizontal[sy * w..][..w];
        let below = &horizontal[(sy + 1).min(height - 1) * w..][..w];
        values.extend(
            above
                .iter()
                .zip(centre)
                .zip(below)
                .map(|((a, c), b)| (a + 2.0 * c + b) / 16.0),
        );
    }
    (w, h, values)
}

/// An image pyramid of one frame (or of a window of it).
#[derive(Debug, Clone)]
pub struct Pyramid {
    levels: Vec<Level>,
    /// Levels finer than this keep their size but not their values.
    kept_from: usize,
}

impl Pyramid {
    /// The pyramid of `window` of `image` (the whole image when None), with at most `levels`
    /// levels (fewer when the window is small). None for an empty window.
    pub fn new(image: &GrayImage, window: Option<PixelWindow>, levels: usize) -> Option<Pyramid> {
        Self::from_level(image, window, levels, 0)
    }

    /// [`Pyramid::new`] without the values of the levels finer than `finest` (a tracker that
    /// starts there never reads them): level 1 is made straight from the 8-bit image, and
    /// nothing is kept below `finest` but the levels' sizes. The coarsest level is always
    /// kept.
    pub fn from_level(
        image: &GrayImage,
        window: Option<PixelWindow>,
        levels: usize,
        finest: usize,
    ) -> Option<Pyramid> {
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
        let has_next = |width: usize, height: usize, count: usize| {
            count < levels.max(1) && width >= 24 && height >= 24
        };
        let base = Level {
            width,
            height,
            origin_x: f64::from(w.x0),
            origin_y: f64::from(w.y0),
            values: Vec::new(),
        };
        let mut all = Vec::with_capacity(levels.max(1));
        if finest >= 1 && has_next(width, height, 1) {
            // Level 1 straight from the bytes; level 0 keeps its size only.
            let (w1, h1, values) = halve(
                &image.pixels,
                stride,
                (w.x0 as usize, w.y0 as usize),
                (width, height),
            );
            let level1 = Level {
                width: w1,
                height: h1,
                origin_x: base.origin_x / 2.0,
                origin_y: base.origin_y / 2.0,
                values,
            };
            all.push(base);
            all.push(level1);
        } else {
            let mut values = Vec::with_capacity(width * height);
            for y in w.y0 as usize..y1 as usize {
                let row = &image.pixels[y * stride + w.x0 as usize..y * stride + x1 as usize];
                values.extend(row.iter().map(|&v| f32::from(v)));
            }
            all.push(Level { values, ..base });
        }
        while let Some(last) = all.last() {
            if !has_next(last.width, last.height, all.len()) {
                break;
            }
            let next = last.halved();
            if all.len() - 1 < finest {
                // Not read by the tracker: only its size stays.
                if let Some(finer) = all.last_mut() {
                    finer.values = Vec::new();
                }
            }
            all.push(next);
        }
        let kept_from = all.iter().position(|l| !l.values.is_empty()).unwrap_or(0);
        Some(Pyramid {
            levels: all,
            kept_from,
        })
    }

    /// The finest level whose values are kept.
    fn finest_kept(&self) -> usize {
        self.kept_from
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
    let finest = settings
        .finest_level
        .max(from.finest_kept())
        .max(to.finest_kept())
        .min(levels - 1);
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
    // The patch and a border of one pixel for the central differences.
    let grid = from.patch(px, py, r + 1);
    let side = (2 * r + 3) as usize;
    let at = |x: usize, y: usize| grid[y * side + x];
    for y in 1..side - 1 {
        for x in 1..side - 1 {
            template.push(at(x, y));
            gradients.push((
                0.5 * (at(x + 1, y) - at(x - 1, y)),
                0.5 * (at(x, y + 1) - at(x, y - 1)),
            ));
        }
    }
    let mut g = Matrix2::<f64>::zeros();
    for &(ix, iy) in &gradients {
        let (ix, iy) = (f64::from(ix), f64::from(iy));
        g[(0, 0)] += ix * ix;
        g[(0, 1)] += ix * iy;
        g[(1, 1)] += iy * iy;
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
        let target = to.patch(qx, qy, r);
        let mut b = Vector2::zeros();
        for ((t, sample), (ix, iy)) in template.iter().zip(&target).zip(&gradients) {
            let diff = f64::from(t - sample);
            b.x += diff * f64::from(*ix);
            b.y += diff * f64::from(*iy);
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
    let level = level
        .max(a.finest_kept())
        .max(b.finest_kept())
        .min(a.levels.len() - 1)
        .min(b.levels.len() - 1);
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

    let values: Vec<(f64, f64)> = la
        .patch(ax, ay, radius)
        .into_iter()
        .zip(lb.patch(bx, by, radius))
        .map(|(a, b)| (f64::from(a), f64::from(b)))
        .collect();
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
    let mut point = ChainedPoint::new(*start);
    for i in 1..pyramids.len() {
        if point.is_lost() {
            out.push(None);
            continue;
        }
        let guess = point.guess(predicted.get(i - 1), predicted.get(i));
        let step = checked_step(
            pyramids[i - 1],
            pyramids[i],
            &point.current,
            Some(&guess),
            settings,
        );
        out.push(point.advance(step));
    }
    out
}

/// A point followed frame to frame, as [`track_chain`] follows it: where it is now, and the
/// least confidence of its steps so far (once a step fails, it is lost for good).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainedPoint {
    pub current: Point2<f64>,
    confidence: f64,
}

impl ChainedPoint {
    pub fn new(start: Point2<f64>) -> ChainedPoint {
        ChainedPoint {
            current: start,
            confidence: 1.0,
        }
    }

    pub fn is_lost(&self) -> bool {
        self.confidence <= 0.0
    }

    /// Where to search in the next frame: the point moved as the prediction moves from
    /// `predicted_from` to `predicted_to` (not moved where either is missing or not finite).
    pub fn guess(
        &self,
        predicted_from: Option<&Point2<f64>>,
        predicted_to: Option<&Point2<f64>>,
    ) -> Point2<f64> {
        match (predicted_from, predicted_to) {
            (Some(a), Some(b)) if (b - a).norm().is_finite() => self.current + (b - a),
            _ => self.current,
        }
    }

    /// Takes one checked step ([`checked_step`]): the step as the track records it (its
    /// confidence the least so far), or None when it failed (the point is then lost).
    pub fn advance(&mut self, step: Option<TrackStep>) -> Option<TrackStep> {
        match step {
            Some(step) if step.confidence > 0.0 && !self.is_lost() => {
                self.confidence = self.confidence.min(step.confidence);
                self.current = step.point_in_image;
                Some(TrackStep {
                    confidence: self.confidence,
                    ..step
                })
            }
            _ => {
                self.confidence = 0.0;
                None
            }
        }
    }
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

    /// Level 0 of a whole image.
    fn level_of(image: &GrayImage) -> Level {
        Level {
            width: image.width as usize,
            height: image.height as usize,
            origin_x: 0.0,
            origin_y: 0.0,
            values: image.pixels.iter().map(|&v| f32::from(v)).collect(),
        }
    }

    #[test]
    fn a_grid_of_samples_is_the_samples_one_by_one() {
        let image = texture(60, 50, 0.0, 0.0);
        let level = level_of(&image);
        for (x, y) in [(20.3, 30.7), (7.0, 8.0), (50.99, 40.5), (9.5, 9.25)] {
            let grid = level.grid(x, y, 7).unwrap();
            let mut k = 0;
            for dy in -7..=7 {
                for dx in -7..=7 {
                    let one = level.sample(x + f64::from(dx), y + f64::from(dy));
                    assert!((grid[k] - one).abs() < 1e-3, "({x}, {y}) + ({dx}, {dy})");
                    k += 1;
                }
            }
        }
        // Too near the border: the caller samples one by one (clamped).
        assert!(level.grid(6.5, 20.0, 7).is_none());
        assert!(level.grid(52.5, 20.0, 7).is_none());
    }

    #[test]
    fn the_separable_halving_is_the_three_by_three_kernel() {
        let image = texture(101, 77, 0.3, 0.0);
        let level = level_of(&image);
        let halved = level.halved();
        assert_eq!((halved.width, halved.height), (51, 39));
        let at = |x: isize, y: isize| {
            let x = x.clamp(0, 100) as usize;
            let y = y.clamp(0, 76) as usize;
            level.values[y * 101 + x]
        };
        for y in 0..39isize {
            for x in 0..51isize {
                let (sx, sy) = (2 * x, 2 * y);
                let row = |yy: isize| at(sx - 1, yy) + 2.0 * at(sx, yy) + at(sx + 1, yy);
                let expected = (row(sy - 1) + 2.0 * row(sy) + row(sy + 1)) / 16.0;
                assert_eq!(halved.values[y as usize * 51 + x as usize], expected);
            }
        }
        // Straight from the bytes of a window: the same as from level 0.
        let window = PixelWindow {
            x0: 10,
            y0: 6,
            x1: 90,
            y1: 70,
        };
        let full = Pyramid::new(&image, Some(window), 3).unwrap();
        let lean = Pyramid::from_level(&image, Some(window), 3, 2).unwrap();
        assert_eq!(lean.finest_kept(), 2);
        assert!(lean.levels[0].values.is_empty() && lean.levels[1].values.is_empty());
        assert_eq!(lean.levels[2].values, full.levels[2].values);
        assert_eq!(
            (lean.levels[0].width, lean.levels[0].height),
            (full.levels[0].width, full.levels[0].height)
        );
    }

    #[test]
    fn a_pyramid_without_its_fine_levels_tracks_like_the_whole_one() {
        let settings = TrackerSettings {
            finest_level: 1,
            ..TrackerSettings::default()
        };
        let a = texture(320, 240, 0.0, 0.0);
        let b = texture(320, 240, 3.4, -2.2);
        let (fa, fb) = (
            Pyramid::new(&a, None, settings.pyramid_levels()).unwrap(),
            Pyramid::new(&b, None, settings.pyramid_levels()).unwrap(),
        );
        let (la, lb) = (
            Pyramid::from_level(&a, None, settings.pyramid_levels(), 1).unwrap(),
            Pyramid::from_level(&b, None, settings.pyramid_levels(), 1).unwrap(),
        );
        let p = Point2::new(160.5, 120.5);
        let full = checked_step(&fa, &fb, &p, None, &settings).unwrap();
        let lean = checked_step(&la, &lb, &p, None, &settings).unwrap();
        assert_eq!(full.point_in_image, lean.point_in_image);
        assert_eq!(full.confidence, lean.confidence);
        // A tracker asking for level 0 of a lean pyramid works from its finest kept level.
        let fine = TrackerSettings::default();
        assert!(track_point(&la, &lb, &p, None, &fine).is_some());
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
