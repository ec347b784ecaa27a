//! The camera of a moving shot between its key-frames, from the floor corners tracked in the
//! video. A broadcast camera pans, tilts and zooms at the operator's pace, not linearly
//! between two key-frames: the interpolated camera ([`super::cameras`]) can be far off in the
//! middle of a span. Here every floor corner marked in both key-frames of a span is tracked
//! forward from the first and backward from the last ([`super::tracking::track_chain`]: the
//! same pyramidal Lucas–Kanade with forward–backward and correlation checks as the joints,
//! seeded by the interpolated camera's prediction), the two tracks are fused by their
//! confidence and the distance to their key-frame, and a frame with at least four fused
//! corners gets the camera of the homography they give (the key-frames' single-view
//! calibration, [`crate::geometry::calibration::calibrate_static`], in square pixels). A
//! tracked camera is kept only when it reprojects its corners within
//! [`MAX_TRACKED_REPROJECTION_PX`] and its focal length stays within a factor
//! [`MAX_FOCAL_CHANGE`] of the interpolated one; frames without one are interpolated between
//! the nearest key-frame or tracked cameras of the span. This is the per-frame homography of
//! Goenetxea et al., "Capturing the sporting heroes of our past…", fed by tracked points.
//! Static cameras and shots with fewer than four shared corners keep their cameras.

use std::collections::{HashMap, HashSet};

use nalgebra::{Point2, Point3};

use crate::geometry::PinholeCamera;
use crate::geometry::calibration::{FloorView, Intrinsics, calibrate_static, reprojection_rms_px};
use crate::project::{CameraMotion, ClipInfo, Project};

use super::cameras::{FrameCamera, floor_views, interpolate_camera};
use super::shots::Shots;
use super::tracking::{
    Cancelled, ChainedPoint, GrayFrames, GrayImage, PixelWindow, Pyramid, TrackStep,
    TrackerSettings, checked_step,
};

/// A tracked camera must reproject its fused corners within this (RMS, square pixels).
pub const MAX_TRACKED_REPROJECTION_PX: f64 = 2.0;
/// ... and have a focal length within this factor of the interpolated camera's.
pub const MAX_FOCAL_CHANGE: f64 = 1.5;
/// Pixels around a corner (and where it is searched for) that each step's pyramids cover:
/// the patch and the largest motion the pyramid follows.
const SEARCH_MARGIN_PX: f64 = 120.0;
/// The most a span's frames may take in memory to be tracked backward too (1080p: about 190
/// frames); a longer span is tracked forward only.
const MAX_STORED_BYTES: usize = 384 << 20;
/// Forward and backward tracks further apart than this are not averaged.
const MAX_DISAGREEMENT_PX: f64 = 3.0;
/// A fused corner needs at least this confidence.
const MIN_CONFIDENCE: f64 = 0.05;

/// What the floor tracking did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FloorTrackingStats {
    /// In-between frames of moving-camera spans whose camera comes from tracked corners.
    pub frames_tracked: u64,
    /// In-between frames of those spans left interpolated (too few corners tracked, or a
    /// camera that failed its checks).
    pub frames_interpolated: u64,
    pub frames_decoded: u64,
    /// Spans whose corner tracks came from the cache.
    pub spans_from_cache: u64,
    /// Spans whose frames could not be had: (first key-frame, last key-frame, why).
    pub untracked_spans: Vec<(u64, u64, String)>,
}

/// The corner tracks of one span: per shared corner, its floor point and its fused image
/// point in every frame strictly between the key-frames (None where neither track holds).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FloorSpanTracks {
    corners: Vec<(Point2<f64>, Vec<Option<FusedCorner>>)>,
}

/// A corner's image point in one frame and its weight.
type FusedCorner = (Point2<f64>, f64);

/// What a span's corner tracks depend on: the span and its end clicks.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub(crate) struct FloorSpanKey {
    span: (u64, u64),
    clicks: Vec<[u64; 6]>,
}

/// The kept corner tracks of the moving-camera spans (part of [`super::TrackCache`]).
#[derive(Debug, Default)]
pub(crate) struct FloorTrackCache {
    spans: HashMap<FloorSpanKey, FloorSpanTracks>,
    used: HashSet<FloorSpanKey>,
}

impl FloorTrackCache {
    pub(crate) fn start(&mut self) {
        self.used.clear();
    }

    pub(crate) fn keep_only_used(&mut self) {
        let used = std::mem::take(&mut self.used);
        self.spans.retain(|key, _| used.contains(key));
    }
}

/// Replaces the interpolated cameras of a moving camera's in-between frames by the cameras of
/// the floor corners tracked in `frames` (see the module doc). `progress(done, total)` counts
/// frames and returns false to cancel.
pub(crate) fn track_floor_cameras(
    project: &Project,
    clip: &ClipInfo,
    cameras: &mut [FrameCamera],
    frames: &mut dyn GrayFrames,
    cache: &mut FloorTrackCache,
    progress: &mut dyn FnMut(u64, u64) -> bool,
) -> Result<FloorTrackingStats, Cancelled> {
    let mut stats = FloorTrackingStats::default();
    if project.camera.motion != CameraMotion::Moving {
        return Ok(stats);
    }
    let shots = Shots::of_project(project, clip.frame_count);
    let views = floor_views(project);
    let spans: Vec<(&FloorView, &FloorView)> = views
        .windows(2)
        .map(|w| (&w[0], &w[1]))
        .filter(|(a, b)| {
            b.frame > a.frame + 1
                && shots.same_shot(a.frame, b.frame)
                && (b.frame as usize) < cameras.len()
        })
        .collect();
    let total: u64 = spans.iter().map(|(a, b)| b.frame - a.frame - 1).sum();
    let mut done = 0;
    let tracker = TrackerSettings::default();
    let aspect = if clip.pixel_aspect.is_finite() && clip.pixel_aspect > 0.0 {
        clip.pixel_aspect
    } else {
        1.0
    };
    for (a, b) in spans {
        let (k0, k1) = (a.frame, b.frame);
        let inside = (k1 - k0 - 1) as usize;
        // The corners marked in both key-frames: (floor point, click at k0, click at k1).
        let shared: Vec<(Point2<f64>, Point2<f64>, Point2<f64>)> = a
            .points_on_floor
            .iter()
            .zip(&a.points_in_image)
            .filter_map(|(floor, start)| {
                let at = b.points_on_floor.iter().position(|f| f == floor)?;
                Some((*floor, *start, b.points_in_image[at]))
            })
            .collect();
        if shared.len() < 4 {
            stats.frames_interpolated += inside as u64;
            done += inside as u64;
            continue;
        }
        let key = FloorSpanKey {
            span: (k0, k1),
            clicks: shared
                .iter()
                .map(|(f, s, e)| [f.x, f.y, s.x, s.y, e.x, e.y].map(f64::to_bits))
                .collect(),
        };
        cache.used.insert(key.clone());
        let tracks = match cache.spans.get(&key) {
            Some(kept) => {
                stats.spans_from_cache += 1;
                kept.clone()
            }
            None => match track_span(&shared, k0, k1, cameras, frames, &tracker, &mut stats) {
                Ok(tracks) => {
                    cache.spans.insert(key, tracks.clone());
                    tracks
                }
                Err(why) => {
                    stats.untracked_spans.push((k0, k1, why));
                    stats.frames_interpolated += inside as u64;
                    done += inside as u64;
                    if !progress(done, total) {
                        return Err(Cancelled);
                    }
                    continue;
                }
            },
        };
        // A camera per in-between frame from its fused corners, where they give a good one.
        let principal = cameras[k0 as usize]
            .camera
            .in_square_pixels()
            .principal_point;
        let mut tracked: Vec<Option<PinholeCamera>> = vec![None; inside];
        for (step, slot) in tracked.iter_mut().enumerate() {
            let t = k0 + 1 + step as u64;
            let interpolated = cameras[t as usize].camera;
            let mut view = FloorView {
                frame: t,
                points_on_floor: Vec::new(),
                points_in_image: Vec::new(),
            };
            for (floor, path) in &tracks.corners {
                if let Some((point, _)) = path[step] {
                    view.points_on_floor.push(*floor);
                    view.points_in_image
                        .push(Point2::new(point.x * aspect, point.y));
                }
            }
            if view.points_on_floor.len() < 4 {
                continue;
            }
            let intrinsics = Intrinsics {
                principal_point: principal,
                known_focal_px: project.camera.focal_px,
            };
            let Ok(square) = calibrate_static(std::slice::from_ref(&view), &intrinsics) else {
                continue;
            };
            let focal_ratio = square.focal_px / interpolated.focal_px;
            let good = reprojection_rms_px(&square, &view) <= MAX_TRACKED_REPROJECTION_PX
                && focal_ratio < MAX_FOCAL_CHANGE
                && focal_ratio > 1.0 / MAX_FOCAL_CHANGE;
            if good {
                *slot = Some(PinholeCamera::from_square_pixels(&square, aspect));
            }
        }
        // Frames without one: between the nearest key-frame or tracked cameras.
        let mut known: Vec<(u64, PinholeCamera)> = vec![(k0, cameras[k0 as usize].camera)];
        known.extend(
            tracked
                .iter()
                .enumerate()
                .filter_map(|(step, c)| c.map(|c| (k0 + 1 + step as u64, c))),
        );
        known.push((k1, cameras[k1 as usize].camera));
        for pair in known.windows(2) {
            let ((f0, c0), (f1, c1)) = (pair[0], pair[1]);
            for t in f0 + 1..f1 {
                let s = (t - f0) as f64 / (f1 - f0) as f64;
                cameras[t as usize].camera = interpolate_camera(&c0, &c1, s);
            }
            if f1 < k1 {
                cameras[f1 as usize].camera = c1;
            }
        }
        let count = tracked.iter().flatten().count() as u64;
        stats.frames_tracked += count;
        stats.frames_interpolated += inside as u64 - count;
        done += inside as u64;
        if !progress(done, total) {
            return Err(Cancelled);
        }
    }
    Ok(stats)
}

/// Tracks the `shared` corners through frames `k0..=k1`, forward from their clicks at `k0` and
/// backward from those at `k1`, and fuses the two tracks per frame.
fn track_span(
    shared: &[(Point2<f64>, Point2<f64>, Point2<f64>)],
    k0: u64,
    k1: u64,
    cameras: &[FrameCamera],
    frames: &mut dyn GrayFrames,
    tracker: &TrackerSettings,
    stats: &mut FloorTrackingStats,
) -> Result<FloorSpanTracks, String> {
    let length = (k1 - k0) as usize;
    // Each corner's predicted path: where the interpolated cameras see it.
    let predicted: Vec<Vec<Point2<f64>>> = shared
        .iter()
        .map(|(floor, _, _)| {
            let world = Point3::new(floor.x, floor.y, 0.0);
            (k0..=k1)
                .map(|t| {
                    cameras[t as usize]
                        .camera
                        .project(&world)
                        .unwrap_or(Point2::new(f64::NAN, f64::NAN))
                })
                .collect()
        })
        .collect();
    // The span's frames, kept for the backward tracks when they fit in
    // [`MAX_STORED_BYTES`]; a longer span is tracked forward only, frame by frame.
    let first = frames
        .gray_frame(k0)
        .map_err(|why| format!("frame {k0}: {why}"))?;
    stats.frames_decoded += 1;
    let store = (length + 1).saturating_mul(first.pixels.len().max(1)) <= MAX_STORED_BYTES;
    let mut followers: Vec<Follower> = shared
        .iter()
        .map(|(_, start, _)| Follower::new(*start))
        .collect();
    let mut forward: Vec<Vec<Option<TrackStep>>> = vec![Vec::with_capacity(length); shared.len()];
    let mut images: Vec<GrayImage> = Vec::with_capacity(if store { length + 1 } else { 0 });
    let mut previous = first;
    for (i, t) in (k0 + 1..=k1).enumerate() {
        let image = frames
            .gray_frame(t)
            .map_err(|why| format!("frame {t}: {why}"))?;
        stats.frames_decoded += 1;
        for (corner, follower) in followers.iter_mut().enumerate() {
            let path = &predicted[corner];
            forward[corner].push(follower.step(&previous, &image, path[i], path[i + 1], tracker));
        }
        let done = std::mem::replace(&mut previous, image);
        if store {
            images.push(done);
        }
    }
    if store {
        images.push(previous);
    }
    let corners = shared
        .iter()
        .enumerate()
        .map(|(corner, (floor, _, end))| {
            // forward[j]: frame k0 + 1 + j; backward[j]: frame k0 + j (tracked from k1 down).
            let mut backward: Vec<Option<TrackStep>> = vec![None; length];
            if store {
                let path = &predicted[corner];
                let mut follower = Follower::new(*end);
                for j in (0..length).rev() {
                    backward[j] =
                        follower.step(&images[j + 1], &images[j], path[j + 1], path[j], tracker);
                }
            }
            let fused = (1..length)
                .map(|step| {
                    fuse(
                        forward[corner].get(step - 1).copied().flatten(),
                        backward.get(step).copied().flatten(),
                        step as f64,
                        (length - step) as f64,
                    )
                })
                .collect();
            (*floor, fused)
        })
        .collect();
    Ok(FloorSpanTracks { corners })
}

/// One corner followed frame to frame ([`ChainedPoint`], as the joints are), but with the
/// pyramids of each step made over a window around the point where it is now: the camera's
/// true motion may take a corner far from where the interpolated camera predicts it.
struct Follower(ChainedPoint);

impl Follower {
    fn new(start: Point2<f64>) -> Follower {
        Follower(ChainedPoint::new(start))
    }

    /// The point in `to`, from where it is in `from`; the search starts where the prediction
    /// (`predicted_from` → `predicted_to`) moves it.
    fn step(
        &mut self,
        from: &GrayImage,
        to: &GrayImage,
        predicted_from: Point2<f64>,
        predicted_to: Point2<f64>,
        tracker: &TrackerSettings,
    ) -> Option<TrackStep> {
        if self.0.is_lost() {
            return None;
        }
        let current = self.0.current;
        let guess = self.0.guess(Some(&predicted_from), Some(&predicted_to));
        let window = PixelWindow::around([current, guess], SEARCH_MARGIN_PX, to.width, to.height);
        let step = Pyramid::new(from, window, tracker.pyramid_levels())
            .zip(Pyramid::new(to, window, tracker.pyramid_levels()))
            .and_then(|(a, b)| checked_step(&a, &b, &current, Some(&guess), tracker));
        self.0.advance(step)
    }
}

/// One frame's corner from its forward track (`from_start` frames after the first key-frame)
/// and its backward track (`from_end` frames before the last): each weighs its confidence
/// times the nearness of its key-frame.
fn fuse(
    forward: Option<TrackStep>,
    backward: Option<TrackStep>,
    from_start: f64,
    from_end: f64,
) -> Option<FusedCorner> {
    let weight = |step: Option<TrackStep>, distance: f64| {
        step.filter(|s| s.confidence >= MIN_CONFIDENCE)
            .map(|s| (s.point_in_image, s.confidence / distance.max(1.0)))
    };
    match (weight(forward, from_start), weight(backward, from_end)) {
        // Tracks that disagree: one has drifted; the surer one is taken.
        (Some((p, wp)), Some((q, wq))) if (p - q).norm() > MAX_DISAGREEMENT_PX => {
            Some(if wp >= wq { (p, wp) } else { (q, wq) })
        }
        (Some((p, wp)), Some((q, wq))) => {
            let point = Point2::from((p.coords * wp + q.coords * wq) / (wp + wq));
            Some((point, (wp + wq).min(1.0)))
        }
        (Some(one), None) | (None, Some(one)) => Some(one),
        (None, None) => None,
    }
}
