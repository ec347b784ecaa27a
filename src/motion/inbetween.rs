//! The frames between key-frames (Goenetxea et al., §3.4: 3D interpolation fused with 2D
//! texture tracking, weighted by occlusion).
//!
//! 1. **Prediction**: the key-frame poses interpolated ([`super::actors::interpolate_poses`]:
//!    linear pelvis position, slerp of the orientations and bone directions), projected into
//!    each frame's camera.
//! 2. **Tracks**: every joint's image patch is tracked forward from the span's first
//!    key-frame and backward from its last ([`super::tracking`]: pyramidal Lucas–Kanade,
//!    forward–backward check, NCC), from where the user clicked it; a joint marked occluded
//!    is not tracked from that key-frame, and a lost track weighs nothing from there on.
//! 3. **Fusion**: per joint and frame, the two tracks are blended by their confidence and by
//!    how near their key-frame is, and the result is fused with the prediction, whose
//!    uncertainty grows with the distance to the nearest key-frame; the fused targets are
//!    smoothed over time ([1 2 1] / 4).
//! 4. **Fit** ([`fit_span_to_targets`]): the key-frame fit's limb placement over the span:
//!    the trunk moves parallel to the image to its targets at the predicted depth, then each
//!    bone, parent before child, turns so that its child joint lies on the ray of its target
//!    at the bone's length. Of the two ray–sphere intersections (the depth ambiguity of one
//!    view), a Viterbi pass over the span picks the sequence that turns the bone least from
//!    frame to frame, from the first key-frame's direction to the last's, with a small pull
//!    to the prediction and a cost for missing the target (the prediction itself is a
//!    candidate too); an intersection that puts the joint under the floor or breaks the
//!    joint limits more than the prediction does is not a candidate. Where a joint has no
//!    track, its bone's direction is slerped between the nearest frames that placed it.
//!    (Choosing each frame's intersection nearer the predicted direction alone flipped a
//!    fast-swinging shin between its two sides from frame to frame on the demo. A per-frame
//!    bundle adjustment was tried first: it matched the tracks better in the image but
//!    drifted in depth, which a single view does not constrain, and was 3 % worse in 3D on
//!    the lab clip.)
//!
//! Every joint of every frame carries where its value came from ([`JointOrigin`]) and, where
//! it had a 2D target, its reprojection error.

use nalgebra::{Point2, Point3, Vector3};

use super::cameras::FrameCamera;
use super::floor_tracking::FloorTrackCache;
use super::shots::{Shots, tracking_spans};
use super::tracking::{
    Cancelled, GrayFrames, GrayImage, PixelWindow, Pyramid, TrackStep, TrackerSettings, track_chain,
};
use crate::body::fit::ActorFit;
use crate::body::limits::limit_cost;
use crate::body::skeleton::ANKLE_HEIGHT_FRACTION;
use crate::body::{Bone, BoneLengths, Joint, Pose};
use crate::geometry::PinholeCamera;
use crate::geometry::camera::RaySphere;
use crate::project::Project;

/// Where one joint's value on one frame came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JointOrigin {
    /// Clicked by the user on this key-frame.
    Clicked,
    /// Placed in 3D by the user on this key-frame (its `position_m`; its click, if any, stays
    /// its 2D target).
    Edited,
    /// On a key-frame, not clicked: estimated by the fit.
    Estimated,
    /// Between key-frames, fitted to a 2D track.
    Tracked,
    /// Fitted to the pose network's 2D joint (a proposal of the network, not the user's).
    Proposed,
    /// Fitted to a 2D detection imported from another program (the project's `detections`).
    Detected,
    /// Between key-frames, from the interpolation of the key-frames alone.
    Interpolated,
}

impl JointOrigin {
    pub const fn name(self) -> &'static str {
        match self {
            JointOrigin::Clicked => "clicked",
            JointOrigin::Edited => "edited",
            JointOrigin::Estimated => "estimated",
            JointOrigin::Tracked => "tracked",
            JointOrigin::Proposed => "proposed",
            JointOrigin::Detected => "detected",
            JointOrigin::Interpolated => "interpolated",
        }
    }
}

/// One joint on one frame: where it came from, how much its 2D evidence was trusted, and the
/// image distance between the projected joint and its 2D target (click or track).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointTrace {
    pub origin: JointOrigin,
    /// In [0, 1]: 1 for a click, the track's confidence for a tracked joint, the network's
    /// or the detector's for a proposed or detected one, 0 otherwise.
    pub confidence: f64,
    pub reprojection_px: Option<f64>,
    /// The 2D target the joint was fitted to on this frame (a click, a track, a detection),
    /// in image pixels.
    pub target_px: Option<[f64; 2]>,
}

impl JointTrace {
    /// A joint of a fitted frame without a 2D target of its own.
    pub const ESTIMATED: JointTrace = JointTrace {
        origin: JointOrigin::Estimated,
        confidence: 0.0,
        reprojection_px: None,
        target_px: None,
    };
    pub const INTERPOLATED: JointTrace = JointTrace {
        origin: JointOrigin::Interpolated,
        confidence: 0.0,
        reprojection_px: None,
        target_px: None,
    };
}

/// The in-between settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InbetweenSettings {
    pub tracker: TrackerSettings,
    /// A track's uncertainty at full confidence, pixels, and how much it grows per frame
    /// tracked (drift).
    pub track_sigma_px: f64,
    pub track_drift_px_per_frame: f64,
    /// The prediction's uncertainty next to a key-frame, and its growth per frame away.
    pub prediction_sigma_px: f64,
    pub prediction_growth_px_per_frame: f64,
    /// Pixels around the actor's joints kept in each frame's pyramid.
    pub window_margin_px: f64,
}

impl Default for InbetweenSettings {
    fn default() -> Self {
        Self {
            tracker: TrackerSettings::default(),
            track_sigma_px: 2.5,
            track_drift_px_per_frame: 0.3,
            prediction_sigma_px: 2.0,
            prediction_growth_px_per_frame: 1.5,
            window_margin_px: 96.0,
        }
    }
}

/// The traces of a frame without tracking: key-frames from the fit, in-betweens interpolated.
pub fn untracked_traces(
    fit: &ActorFit,
    project: &Project,
    actor_id: &str,
    frame_count: u64,
) -> Vec<[JointTrace; Joint::COUNT]> {
    let mut traces = vec![[JointTrace::INTERPOLATED; Joint::COUNT]; frame_count as usize];
    for keyframe in &fit.keyframes {
        let Some(slot) = traces.get_mut(keyframe.frame as usize) else {
            continue;
        };
        *slot = keyframe_traces(project, actor_id, keyframe.frame, &keyframe.reprojection_px);
    }
    traces
}

fn keyframe_traces(
    project: &Project,
    actor_id: &str,
    frame: u64,
    reprojection_px: &[Option<f64>; Joint::COUNT],
) -> [JointTrace; Joint::COUNT] {
    let marks = project.keyframe(frame).and_then(|k| k.actors.get(actor_id));
    std::array::from_fn(|i| {
        let click = marks.and_then(|m| m.joints.get(Joint::ALL[i].name()));
        JointTrace {
            origin: match click {
                Some(mark) if mark.position_m.is_some() => JointOrigin::Edited,
                Some(_) => JointOrigin::Clicked,
                None => JointOrigin::Estimated,
            },
            confidence: if click.is_some() { 1.0 } else { 0.0 },
            reprojection_px: reprojection_px[i],
            target_px: click.and_then(|mark| mark.px),
        }
    })
}

/// A clicked joint on a key-frame: where, and whether it was marked occluded.
#[derive(Debug, Clone, Copy)]
struct Anchor {
    point_in_image: Point2<f64>,
    trackable: bool,
}

fn anchors(
    project: &Project,
    actor_id: &str,
    frame: u64,
    fitted_in_image: &[Option<Point2<f64>>; Joint::COUNT],
) -> [Option<Anchor>; Joint::COUNT] {
    let marks = project.keyframe(frame).and_then(|k| k.actors.get(actor_id));
    std::array::from_fn(|i| {
        match marks
            .and_then(|m| m.joints.get(Joint::ALL[i].name()))
            .and_then(|m| Some((m, m.px?)))
        {
            Some((mark, px)) => Some(Anchor {
                point_in_image: Point2::new(px[0], px[1]),
                trackable: !mark.occluded,
            }),
            // Not clicked: the fitted joint is a start, but not one to trust the texture of.
            None => fitted_in_image[i].map(|p| Anchor {
                point_in_image: p,
                trackable: false,
            }),
        }
    })
}

/// What tracking the in-betweens did, for progress reports and the README's figures.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrackingStats {
    pub frames_decoded: u64,
    pub frames_fitted: u64,
    /// Joint-frames with a usable track, of all in-between joint-frames.
    pub tracked_joint_frames: u64,
    /// Spans whose tracks came from the [`TrackCache`].
    pub spans_from_cache: u64,
    pub inbetween_joint_frames: u64,
    /// Spans between key-frames left to the interpolation because a frame could not be
    /// had: (first key-frame, last key-frame, why).
    pub untracked_spans: Vec<(u64, u64, String)>,
    /// A moving camera's in-between frames whose camera comes from tracked floor corners,
    /// and those left interpolated ([`super::floor_tracking`]).
    pub camera_frames_tracked: u64,
    pub camera_frames_interpolated: u64,
}

/// The 2D tracks of one span, per joint: forward from its first key-frame, backward from its
/// last (one step per frame after the first / before the last).
type SpanTracks = [(Vec<Option<TrackStep>>, Vec<Option<TrackStep>>); Joint::COUNT];

/// What a span's tracks depend on: the actor, the span, and the clicks they start from.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct SpanKey {
    actor: String,
    span: (u64, u64, bool, bool),
    /// Per end and joint: the clicked point's bits where it is trackable.
    anchors: Vec<Option<[u64; 2]>>,
}

impl SpanKey {
    fn new(
        actor: &str,
        span: (u64, u64, bool, bool),
        start: &[Option<Anchor>; Joint::COUNT],
        end: &[Option<Anchor>; Joint::COUNT],
    ) -> SpanKey {
        let anchors = start
            .iter()
            .chain(end)
            .map(|a| {
                a.filter(|a| a.trackable)
                    .map(|a| [a.point_in_image.x.to_bits(), a.point_in_image.y.to_bits()])
            })
            .collect();
        SpanKey {
            actor: actor.to_string(),
            span,
            anchors,
        }
    }
}

/// The 2D tracks of the spans tracked so far, kept from one solve to the next (the window's
/// solver thread keeps one per video): after an edit only the spans whose end clicks changed
/// are tracked again, the others are fitted again from their kept tracks. The tracks are of
/// the image alone (the prediction only seeds each search), so they stay valid when the 3D
/// solution changes.
#[derive(Debug, Default)]
pub struct TrackCache {
    spans: std::collections::HashMap<SpanKey, SpanTracks>,
    /// The spans asked for since [`TrackCache::start`].
    used: std::collections::HashSet<SpanKey>,
    /// The floor corners' tracks of a moving camera's spans.
    pub(crate) floor: FloorTrackCache,
}

impl TrackCache {
    /// Before a solve's tracking: no span asked for yet.
    pub(crate) fn start(&mut self) {
        self.used.clear();
        self.floor.start();
    }

    /// After a solve's tracking ran to its end: the spans it did not ask for (their clicks
    /// changed) are dropped, so that the cache holds one solve's tracks at most.
    pub(crate) fn keep_only_used(&mut self) {
        let used = std::mem::take(&mut self.used);
        self.spans.retain(|key, _| used.contains(key));
        self.floor.keep_only_used();
    }

    /// How many spans are kept.
    pub fn len(&self) -> usize {
        self.spans.len()
    }

    pub fn is_empty(&self) -> bool {
        self.spans.is_empty()
    }
}

/// The in-betweens of one actor with tracking: `poses` (one per frame, the prediction) are
/// replaced between key-frames by poses fitted to the fused tracks, and the traces say where
/// each joint came from. `progress(done, total)` returns false to cancel.
#[allow(clippy::too_many_arguments)]
pub fn track_inbetweens(
    fit: &ActorFit,
    project: &Project,
    actor_id: &str,
    cameras: &[FrameCamera],
    image_size: (u32, u32),
    poses: &mut [Pose],
    frames: &mut dyn GrayFrames,
    settings: &InbetweenSettings,
    cache: &mut TrackCache,
    progress: &mut dyn FnMut(u64, u64) -> bool,
) -> Result<(Vec<[JointTrace; Joint::COUNT]>, TrackingStats), Cancelled> {
    let frame_count = poses.len() as u64;
    let mut traces = untracked_traces(fit, project, actor_id, frame_count);
    let mut stats = TrackingStats::default();
    // The spans, none across a shot cut: before a shot's first key-frame (tracked backward
    // only), between key-frames, and after its last (forward only): (first frame, last frame,
    // starts on a key-frame, ends on one).
    let keyframes: Vec<u64> = fit
        .keyframes
        .iter()
        .map(|k| k.frame)
        .filter(|&f| f < frame_count)
        .collect();
    let spans = tracking_spans(&keyframes, &Shots::of_project(project, frame_count));
    let total: u64 = spans.iter().map(|s| s.1 - s.0).sum();
    let mut done = 0u64;
    // The last frame decoded, kept: the next span starts on it.
    let mut last_gray: Option<(u64, GrayImage)> = None;
    'spans: for &(k0, k1, start_key, end_key) in &spans {
        let length = (k1 - k0) as usize;
        let (first_step, last_step) = (usize::from(start_key), length - usize::from(end_key));
        if first_step > last_step {
            done += k1 - k0;
            continue;
        }
        // The prediction in the image, frame by frame.
        let projected: Vec<[Option<Point2<f64>>; Joint::COUNT]> = (k0..=k1)
            .map(|t| {
                let camera = &cameras[t as usize].camera;
                let joints = poses[t as usize].joint_positions(&fit.lengths);
                std::array::from_fn(|i| camera.project(&joints[i]))
            })
            .collect();
        let no_anchors = [None; Joint::COUNT];
        let start_anchors = if start_key {
            anchors(project, actor_id, k0, &projected[0])
        } else {
            no_anchors
        };
        let end_anchors = if end_key {
            anchors(project, actor_id, k1, &projected[length])
        } else {
            no_anchors
        };
        // One window for the whole span: around every predicted joint and every click.
        let window_points = projected
            .iter()
            .flat_map(|joints| joints.iter().flatten().copied())
            .chain(start_anchors.iter().flatten().map(|a| a.point_in_image))
            .chain(end_anchors.iter().flatten().map(|a| a.point_in_image));
        let window = PixelWindow::around(
            window_points,
            settings.window_margin_px,
            image_size.0,
            image_size.1,
        );
        // The subject's height in the image sets the tracker's scale.
        let subject_height_px = projected
            .iter()
            .filter_map(|joints| {
                let ys: Vec<f64> = joints.iter().flatten().map(|p| p.y).collect();
                let low = ys.iter().copied().fold(f64::INFINITY, f64::min);
                let high = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                (high > low).then_some(high - low)
            })
            .fold(0.0, f64::max);
        let tracker = settings.tracker.for_subject_height(subject_height_px);
        // The 2D tracks of every joint, forward from k0 and backward from k1: from the cache
        // when the span's ends carry the same clicks as when it was last tracked.
        let key = SpanKey::new(
            actor_id,
            (k0, k1, start_key, end_key),
            &start_anchors,
            &end_anchors,
        );
        cache.used.insert(key.clone());
        // Each joint's predicted path in the image over the span.
        let predicted: [Vec<Point2<f64>>; Joint::COUNT] = std::array::from_fn(|i| {
            projected
                .iter()
                .map(|p| p[i].unwrap_or(Point2::new(f64::NAN, f64::NAN)))
                .collect()
        });
        let tracks: &SpanTracks = match cache.spans.entry(key) {
            std::collections::hash_map::Entry::Occupied(kept) => {
                stats.spans_from_cache += 1;
                kept.into_mut()
            }
            std::collections::hash_map::Entry::Vacant(slot) => {
                let mut pyramids = Vec::with_capacity(length + 1);
                for t in k0..=k1 {
                    let gray = match last_gray.take() {
                        Some((f, image)) if f == t => Ok(image),
                        _ => {
                            stats.frames_decoded += 1;
                            frames.gray_frame(t)
                        }
                    };
                    let made = gray.and_then(|gray| {
                        let pyramid = Pyramid::from_level(
                            &gray,
                            window,
                            tracker.pyramid_levels(),
                            tracker.finest_level,
                        )
                        .ok_or_else(|| {
                            format!(
                                "the frame ({}x{}) does not hold the actor's part of the image",
                                gray.width, gray.height
                            )
                        })?;
                        Ok((gray, pyramid))
                    });
                    let (gray, pyramid) = match made {
                        Ok(made) => made,
                        Err(why) => {
                            // The span keeps the interpolation; the others are still tracked.
                            stats
                                .untracked_spans
                                .push((k0, k1, format!("frame {t}: {why}")));
                            done += k1 - k0;
                            if !progress(done, total) {
                                return Err(Cancelled);
                            }
                            continue 'spans;
                        }
                    };
                    pyramids.push(pyramid);
                    if t == k1 {
                        last_gray = Some((t, gray));
                    }
                }
                let refs: Vec<&Pyramid> = pyramids.iter().collect();
                let reversed: Vec<&Pyramid> = refs.iter().rev().copied().collect();
                let tracks: SpanTracks = std::array::from_fn(|i| {
                    let predicted = &predicted[i];
                    let forward = match start_anchors[i] {
                        Some(a) if a.trackable => {
                            track_chain(&refs, &a.point_in_image, predicted, &tracker)
                        }
                        _ => vec![None; length],
                    };
                    let backward = match end_anchors[i] {
                        Some(a) if a.trackable => {
                            let predicted_back: Vec<Point2<f64>> =
                                predicted.iter().rev().copied().collect();
                            let mut steps = track_chain(
                                &reversed,
                                &a.point_in_image,
                                &predicted_back,
                                &tracker,
                            );
                            steps.reverse();
                            steps
                        }
                        _ => vec![None; length],
                    };
                    (forward, backward)
                });
                slot.insert(tracks)
            }
        };
        let mut targets: Vec<FrameTargets> = vec![[None; Joint::COUNT]; length + 1];
        for joint in Joint::ALL {
            let i = joint.index();
            let predicted = &predicted[i];
            let (forward, backward) = &tracks[i];
            for step in first_step..=last_step {
                let from_start = if start_key {
                    step as f64
                } else {
                    f64::INFINITY
                };
                let from_end = if end_key {
                    (length - step) as f64
                } else {
                    f64::INFINITY
                };
                // forward[j] is frame k0 + j + 1; backward (reversed) [j] is frame k0 + j.
                let f = step
                    .checked_sub(1)
                    .and_then(|j| forward.get(j))
                    .copied()
                    .flatten();
                let b = backward.get(step).copied().flatten();
                let mut weight_sum = 0.0;
                let mut point = nalgebra::Vector2::zeros();
                let mut best_confidence: f64 = 0.0;
                for (track, distance) in [(f, from_start), (b, from_end)] {
                    let Some(track) = track else { continue };
                    if track.confidence <= 0.0 {
                        continue;
                    }
                    let sigma = (settings.track_sigma_px
                        + settings.track_drift_px_per_frame * distance)
                        / track.confidence.sqrt();
                    let w = 1.0 / (sigma * sigma);
                    point += track.point_in_image.coords * w;
                    weight_sum += w;
                    best_confidence = best_confidence.max(track.confidence);
                }
                stats.inbetween_joint_frames += 1;
                let prediction = predicted[step];
                let near = from_start.min(from_end);
                let prediction_sigma =
                    settings.prediction_sigma_px + settings.prediction_growth_px_per_frame * near;
                let prediction_weight = 1.0 / (prediction_sigma * prediction_sigma);
                if weight_sum > 0.0 && prediction.x.is_finite() {
                    stats.tracked_joint_frames += 1;
                    let fused = (point + prediction.coords * prediction_weight)
                        / (weight_sum + prediction_weight);
                    targets[step][i] = Some(FusedTarget {
                        point_in_image: Point2::from(fused),
                        confidence: best_confidence,
                    });
                }
            }
        }
        // Smooth each joint's targets over time, within the span.
        let smoothed: Vec<FrameTargets> = (0..=length)
            .map(|step| {
                std::array::from_fn(|i| {
                    let target = targets[step][i]?;
                    let p = target.point_in_image;
                    let neighbour =
                        |s: usize| targets.get(s).and_then(|t| t[i]).map(|t| t.point_in_image);
                    let before = step.checked_sub(1).and_then(neighbour);
                    let after = neighbour(step + 1);
                    let smoothed = match (before, after) {
                        (Some(a), Some(b)) => {
                            Point2::from((a.coords + 2.0 * p.coords + b.coords) / 4.0)
                        }
                        _ => p,
                    };
                    Some(FusedTarget {
                        point_in_image: smoothed,
                        ..target
                    })
                })
            })
            .collect();
        // Fit the span's in-between frames to their targets, every bone over the whole span.
        let span_targets: Vec<[Option<Point2<f64>>; Joint::COUNT]> = smoothed
            .iter()
            .map(|frame| std::array::from_fn(|i| frame[i].map(|t| t.point_in_image)))
            .collect();
        let span_cameras: Vec<&PinholeCamera> =
            (k0..=k1).map(|t| &cameras[t as usize].camera).collect();
        let span_range = k0 as usize..=k1 as usize;
        let fitted = fit_span_to_targets(
            &poses[span_range],
            (start_key, end_key),
            &fit.lengths,
            fit.stature_m,
            &span_cameras,
            &span_targets,
        );
        for (step, pose) in fitted.into_iter().enumerate() {
            let Some(pose) = pose else { continue };
            let t = k0 as usize + step;
            let camera = span_cameras[step];
            let joints = pose.joint_positions(&fit.lengths);
            let reprojection_px: [Option<f64>; Joint::COUNT] = std::array::from_fn(|i| {
                let target = span_targets[step][i]?;
                camera.project(&joints[i]).map(|p| (p - target).norm())
            });
            stats.frames_fitted += 1;
            poses[t] = pose;
            traces[t] = std::array::from_fn(|i| match smoothed[step][i] {
                Some(target) => JointTrace {
                    origin: JointOrigin::Tracked,
                    confidence: target.confidence,
                    reprojection_px: reprojection_px[i],
                    target_px: Some([target.point_in_image.x, target.point_in_image.y]),
                },
                None => JointTrace::INTERPOLATED,
            });
        }
        done += k1 - k0;
        if !progress(done, total) {
            return Err(Cancelled);
        }
    }
    Ok((traces, stats))
}

/// One joint's 2D target on one frame: the tracks fused with the prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
struct FusedTarget {
    point_in_image: Point2<f64>,
    /// The better of the two tracks' confidences.
    confidence: f64,
}

/// Every joint's target on one frame (none where no track survived).
type FrameTargets = [Option<FusedTarget>; Joint::COUNT];

/// The direction from `parent` of length `length` whose end lies on the ray through
/// `target` nearest to `predicted` (a unit vector); the direction to the ray's nearest point
/// where the ray misses the sphere.
fn ray_sphere_direction(
    camera: &PinholeCamera,
    target: &Point2<f64>,
    parent: &Point3<f64>,
    length: f64,
    predicted: &Vector3<f64>,
) -> Option<[Vector3<f64>; 2]> {
    let candidates = match camera.ray_meets_sphere(target, parent, length) {
        RaySphere::Miss { nearest } => {
            let d = (nearest - parent).try_normalize(1e-12)?;
            [d, d]
        }
        RaySphere::Meets { near, far } => {
            let near = (near - parent).try_normalize(1e-12)?;
            let far = (far - parent).try_normalize(1e-12)?;
            if near.dot(predicted) >= far.dot(predicted) {
                [near, far]
            } else {
                [far, near]
            }
        }
    };
    Some(candidates)
}

/// Weight of the angle to the predicted direction against the angle turned from frame to
/// frame, in the choice of a bone's side ([`fit_span_to_targets`]).
const PREDICTION_WEIGHT: f64 = 0.1;

/// The image distance at which a candidate direction's miss of its target costs as much as
/// turning the bone by one radian between two frames ([`fit_span_to_targets`]).
const CHOICE_SIGMA_PX: f64 = 50.0;

/// The pose moved parallel to the image so that its trunk joints' mean image position
/// matches their targets' (at the trunk's predicted depth).
fn shift_trunk_to_targets(
    pose: &mut Pose,
    lengths: &BoneLengths,
    camera: &PinholeCamera,
    targets: &[Option<Point2<f64>>; Joint::COUNT],
) {
    let joints = pose.joint_positions(lengths);
    let trunk = [
        Joint::Pelvis,
        Joint::LeftHip,
        Joint::RightHip,
        Joint::Neck,
        Joint::LeftShoulder,
        Joint::RightShoulder,
    ];
    let mut shift = Vector3::zeros();
    let mut count = 0.0;
    for joint in trunk {
        let (Some(target), Some(now)) = (
            targets[joint.index()],
            camera.project(&joints[joint.index()]),
        ) else {
            continue;
        };
        let depth = camera.point_in_camera(&joints[joint.index()]).z;
        let delta = target - now;
        let (dx, dy) = (delta.x * depth / camera.fx(), delta.y * depth / camera.fy());
        shift += camera.rotation.inverse() * Vector3::new(dx, dy, 0.0);
        count += 1.0;
    }
    if count > 0.0 {
        pose.pelvis_position += shift / count;
    }
}

/// The in-between frames of one span fitted to their 2D targets (image points, None where a
/// joint has none), from the predicted poses; see the module doc. `predicted[0]` and
/// `predicted[last]` are the span's key-frames where `keyed.0` and `keyed.1` say so: they are
/// not changed but anchor the bones' paths. Returns, per frame, the fitted pose, or None for
/// an anchor or a result that is not finite.
///
/// Each bone (parents first) is placed on every frame at once: its child joint on the ray of
/// its target at the bone's length gives two candidate directions per frame (the ray–sphere
/// intersections, or the direction to the ray's nearest point where it misses; none that
/// would put the joint under the floor or break the joint limits more than the prediction
/// does), and the predicted direction is a third; a Viterbi pass picks the sequence that
/// turns the bone least from frame to frame (from the first key-frame's direction to the
/// last's), plus a small pull to the predicted direction and the candidate's miss of its
/// target in the image (1 rad² per [`CHOICE_SIGMA_PX`]²). The depth ambiguity of a single view is
/// thereby settled by continuity, and the bone changes side only where the two
/// intersections meet. Frames where the bone has no candidate take the directions slerped
/// between their neighbours' (held from the nearer one at a span's open end).
pub fn fit_span_to_targets(
    predicted: &[Pose],
    keyed: (bool, bool),
    lengths: &BoneLengths,
    stature_m: f64,
    cameras: &[&PinholeCamera],
    targets: &[[Option<Point2<f64>>; Joint::COUNT]],
) -> Vec<Option<Pose>> {
    let frames = predicted.len().min(cameras.len()).min(targets.len());
    if frames == 0 {
        return Vec::new();
    }
    let last = frames - 1;
    let free = |step: usize| !((keyed.0 && step == 0) || (keyed.1 && step == last));
    let mut poses: Vec<Pose> = predicted[..frames].to_vec();
    for (step, pose) in poses.iter_mut().enumerate() {
        if free(step) {
            shift_trunk_to_targets(pose, lengths, cameras[step], &targets[step]);
        }
    }
    let ankle_height = ANKLE_HEIGHT_FRACTION * stature_m;
    for bone in Bone::FREE {
        let (parent, child) = bone.joints();
        let floor = match child {
            Joint::LeftAnkle | Joint::RightAnkle => 0.5 * ankle_height,
            _ => -0.02,
        };
        // Candidates per frame: (direction, unary cost).
        let candidates: Vec<Vec<(Vector3<f64>, f64)>> = (0..frames)
            .map(|step| {
                if !free(step) {
                    return vec![(poses[step].direction(bone), 0.0)];
                }
                let Some(target) = targets[step][child.index()] else {
                    return Vec::new();
                };
                let pose = &poses[step];
                let predicted_direction = pose.direction(bone);
                let parent_position = pose.joint_positions(lengths)[parent.index()];
                let Some(pair) = ray_sphere_direction(
                    cameras[step],
                    &target,
                    &parent_position,
                    lengths.get(bone),
                    &predicted_direction,
                ) else {
                    return Vec::new();
                };
                let base_cost = limit_cost(pose);
                let count = if pair[0] == pair[1] { 1 } else { 2 };
                let unary = |direction: &Vector3<f64>| {
                    let angle = direction.angle(&predicted_direction);
                    let end = parent_position + direction * lengths.get(bone);
                    let miss_px = cameras[step]
                        .project(&end)
                        .map_or(f64::INFINITY, |p| (p - target).norm());
                    let miss = miss_px / CHOICE_SIGMA_PX;
                    PREDICTION_WEIGHT * angle * angle + miss * miss
                };
                pair[..count]
                    .iter()
                    .filter(|direction| {
                        let end = parent_position + *direction * lengths.get(bone);
                        let mut trial = *pose;
                        trial.set_direction(bone, **direction);
                        end.z >= floor && limit_cost(&trial) <= base_cost + 0.25
                    })
                    .chain(std::iter::once(&predicted_direction))
                    .map(|direction| (*direction, unary(direction)))
                    .filter(|(_, cost)| cost.is_finite())
                    .collect()
            })
            .collect();
        // Viterbi over the frames that have candidates; a transition over a gap of n frames
        // costs angle² / n (a random walk's log-likelihood).
        let decided: Vec<usize> = (0..frames).filter(|&s| !candidates[s].is_empty()).collect();
        if decided.is_empty() {
            continue;
        }
        let mut cost: Vec<Vec<f64>> = Vec::with_capacity(decided.len());
        let mut back: Vec<Vec<usize>> = Vec::with_capacity(decided.len());
        for (k, &step) in decided.iter().enumerate() {
            let here = &candidates[step];
            if k == 0 {
                cost.push(here.iter().map(|c| c.1).collect());
                back.push(vec![0; here.len()]);
                continue;
            }
            let previous_step = decided[k - 1];
            let gap = (step - previous_step) as f64;
            let previous = &candidates[previous_step];
            let mut row = Vec::with_capacity(here.len());
            let mut from = Vec::with_capacity(here.len());
            for c in here {
                let (best, index) = previous
                    .iter()
                    .enumerate()
                    .map(|(j, p)| {
                        let angle = p.0.angle(&c.0);
                        (cost[k - 1][j] + angle * angle / gap, j)
                    })
                    .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
                row.push(best + c.1);
                from.push(index);
            }
            cost.push(row);
            back.push(from);
        }
        let mut choice = vec![0usize; decided.len()];
        if let Some(last_costs) = cost.last() {
            choice[decided.len() - 1] = last_costs
                .iter()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |a, (i, &c)| if c < a.1 { (i, c) } else { a },
                )
                .0;
        }
        for k in (1..decided.len()).rev() {
            choice[k - 1] = back[k][choice[k]];
        }
        let chosen: Vec<(usize, Vector3<f64>)> = decided
            .iter()
            .zip(&choice)
            .map(|(&step, &i)| (step, candidates[step][i].0))
            .collect();
        // Every free frame: its chosen direction, or one slerped between its neighbours'.
        for step in (0..frames).filter(|&s| free(s)) {
            let after = chosen.partition_point(|(s, _)| *s < step);
            let direction = match (after.checked_sub(1).map(|i| chosen[i]), chosen.get(after)) {
                (_, Some(&(s, d))) if s == step => d,
                (Some((s0, d0)), Some(&(s1, d1))) => {
                    let u = (step - s0) as f64 / (s1 - s0) as f64;
                    slerp_direction(&d0, &d1, u)
                }
                (Some((_, d)), None) | (None, Some(&(_, d))) => d,
                (None, None) => continue,
            };
            poses[step].set_direction(bone, direction);
        }
    }
    poses
        .into_iter()
        .enumerate()
        .map(|(step, pose)| {
            let finite = pose.pelvis_position.coords.iter().all(|v| v.is_finite())
                && pose
                    .free_directions
                    .iter()
                    .all(|d| d.iter().all(|v| v.is_finite()));
            (free(step) && finite).then_some(pose)
        })
        .collect()
}

/// The unit direction a fraction `u` of the way from `a` to `b` on the great circle.
fn slerp_direction(a: &Vector3<f64>, b: &Vector3<f64>, u: f64) -> Vector3<f64> {
    let angle = a.angle(b);
    if angle < 1e-9 {
        return *a;
    }
    let sin = angle.sin();
    if sin.abs() < 1e-9 {
        // Opposite: no single great circle; hold the nearer end.
        return if u < 0.5 { *a } else { *b };
    }
    (a * ((1.0 - u) * angle).sin() / sin + b * (u * angle).sin() / sin)
        .try_normalize(1e-12)
        .unwrap_or(*a)
}
