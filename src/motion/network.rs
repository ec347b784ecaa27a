//! The pose network's evidence for a clip ([`crate::pose`]): for every actor the solution
//! places in a frame, the network is run on the region about the actor (from the user's
//! clicks on a key-frame, else from the solution's joints projected into the frame, and then
//! again on the region its own result suggests, see [`run_network`]), on every core, each result kept in the [`PoseCache`] so that a re-solve never runs it twice.
//!
//! Each result is checked against what is known of the frame's left and right (the clicks,
//! else the solution's prediction): a frame where the network's left limbs lie where the
//! actor's right ones are is a left/right swap, and is refused. What remains becomes 2D
//! evidence (the network's joints, trusted by their visibility) and a prior on the bones'
//! directions in the world ([`DirectionPrior`]: the network's metric points, in the camera's
//! axes, turned into the world by the frame's camera).

use std::collections::BTreeMap;
use std::sync::{Arc, mpsc};

use nalgebra::Point2;

use crate::body::fit::DirectionPrior;
use crate::body::{Bone, Joint};
use crate::geometry::PinholeCamera;
use crate::image::{RgbaFrame, RgbaFrames};
use crate::pose::cache::PoseCache;
use crate::pose::{
    LandmarkModel, MIN_PRESENCE, NetworkJoint, PoseError, PoseEstimator, PoseLandmarks, Roi,
};
use crate::project::Project;

use super::tracking::Cancelled;
use super::{FrameCamera, Solution};

/// How the network is run.
#[derive(Debug, Clone)]
pub struct NetworkSettings {
    pub model: LandmarkModel,
    /// Every how many frames it looks at the in-betweens (1: every frame); key-frames are
    /// always looked at.
    pub step: u64,
}

/// What the network found of one actor in one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct NetworkFrame {
    pub joints: [NetworkJoint; Joint::COUNT],
    pub presence: f32,
    /// The network's left and right were the wrong way round (against the clicks, or the
    /// solution's prediction): the frame is not used.
    pub swapped: bool,
    /// The region it looked in.
    pub roi: Roi,
}

impl NetworkFrame {
    /// Whether the frame is used: a person found, the sides the right way round.
    pub fn is_usable(&self) -> bool {
        !self.swapped && self.presence >= MIN_PRESENCE
    }

    /// The prior on the bones' directions in the world, seen through `camera`: each bone
    /// from its parent joint's network point to its child's, turned from the camera's axes
    /// into the world; trusted as the less confident of its two joints.
    pub fn direction_prior(&self, camera: &PinholeCamera) -> DirectionPrior {
        let camera_to_world = camera.rotation.inverse();
        DirectionPrior {
            bones: std::array::from_fn(|b| {
                let (parent, child) = Bone::ALL[b].joints();
                let (p, c) = (self.joints[parent.index()], self.joints[child.index()]);
                let d = (camera_to_world * (c.world_in_camera - p.world_in_camera))
                    .try_normalize(1e-9)?;
                Some((d, p.confidence.min(c.confidence)))
            }),
        }
    }
}

/// The network's frames of each actor.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NetworkEvidence {
    pub actors: BTreeMap<String, BTreeMap<u64, NetworkFrame>>,
}

impl NetworkEvidence {
    /// The usable frames of an actor.
    pub fn usable(&self, actor_id: &str) -> impl Iterator<Item = (u64, &NetworkFrame)> {
        self.actors
            .get(actor_id)
            .into_iter()
            .flatten()
            .filter(|(_, f)| f.is_usable())
            .map(|(frame, f)| (*frame, f))
    }
}

/// What running the network did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NetworkStats {
    /// Crops run through the network now.
    pub crops_run: u64,
    /// Crops whose result came from the cache.
    pub crops_cached: u64,
    /// Results refused as left/right swaps.
    pub swaps: u64,
    /// Results without a person (presence below MediaPipe's threshold).
    pub absent: u64,
    /// Frames that could not be had, or regions outside the frame, with why.
    pub skipped: Vec<(u64, String)>,
}

/// One crop to run: the actor, the frame, where to look, and the 2D reference of its sides.
#[derive(Debug, Clone)]
struct Job {
    actor: String,
    frame: u64,
    roi: Roi,
    reference: [Option<Point2<f64>>; Joint::COUNT],
    /// Its region comes from the user's clicks.
    clicked: bool,
}

/// How many times a frame is looked at again on the region its own result suggests.
pub const REFINEMENTS: usize = 2;
// Every region a frame was run on stays in the cache, so that a re-solve finds them all.
const _: () = assert!(REFINEMENTS < crate::pose::cache::PER_FRAME);

/// Runs the network on every actor of `solution` in the frames it looks at: key-frames and
/// every `settings.step`-th frame between (with `cache` results reused and new ones added).
/// Each region comes first from the clicks or the solution's joints; then, as MediaPipe
/// frames a body from its previous result, each frame between key-frames is looked at again,
/// up to [`REFINEMENTS`] times, on the region its own result suggests (its alignment points)
/// where that is not the region it was run on (within the cache's tolerance): the solution's
/// joints far from a key-frame frame the body loosely (tracked from the first and the last
/// frame alone, the network's own metric points on the lab clip came 139–188 mm from the
/// truth, root-relative, per camera; refined twice 120–128 mm, as MediaPipe's own tracking).
/// A refined region that loses the person keeps the result before it. `progress(done,
/// total)` returns false to cancel.
pub fn run_network(
    project: &Project,
    solution: &Solution,
    frames: &mut dyn RgbaFrames,
    settings: &NetworkSettings,
    cache: &mut PoseCache,
    progress: &mut dyn FnMut(u64, u64) -> bool,
) -> Result<(NetworkEvidence, NetworkStats), Cancelled> {
    let mut stats = NetworkStats::default();
    let mut jobs = jobs(project, solution, settings.step.max(1));
    // Each pass takes an equal share of the progress.
    let passes = REFINEMENTS as u64 + 1;
    let overall =
        |pass: u64, done: u64, total: u64| (pass * total.max(1) + done, passes * total.max(1));
    let mut found = estimate_jobs(&jobs, frames, settings, cache, &mut stats, &mut |d, t| {
        let (d, t) = overall(0, d, t);
        progress(d, t)
    })?;
    for pass in 1..passes {
        let again: Vec<(usize, Job)> = jobs
            .iter()
            .zip(&found)
            .enumerate()
            .filter_map(|(i, (job, found))| {
                let found = found.as_ref()?;
                // The clicks frame a key-frame's body better than the network's guess
                // (refined too, the lab's key-frames: 1.3 mm worse on the mean of the four
                // cameras, 10.7 mm on camera 2).
                if job.clicked {
                    return None;
                }
                let suggested = Roi::from_alignment_points(found.alignment[0], found.alignment[1]);
                (suggested.is_valid()
                    && found.presence >= MIN_PRESENCE
                    && !crate::pose::cache::rois_match(&job.roi, &suggested))
                .then(|| {
                    (
                        i,
                        Job {
                            roi: suggested,
                            ..job.clone()
                        },
                    )
                })
            })
            .collect();
        if again.is_empty() {
            break;
        }
        let (indices, refined_jobs): (Vec<usize>, Vec<Job>) = again.into_iter().unzip();
        let mut refined_stats = NetworkStats::default();
        let refined = estimate_jobs(
            &refined_jobs,
            frames,
            settings,
            cache,
            &mut refined_stats,
            &mut |d, t| {
                let (d, t) = overall(pass, d, t);
                progress(d, t)
            },
        )?;
        stats.crops_run += refined_stats.crops_run;
        stats.crops_cached += refined_stats.crops_cached;
        for ((i, job), result) in indices.into_iter().zip(refined_jobs).zip(refined) {
            // A region that lost the person keeps the result before it.
            if let Some(result) = result.filter(|r| r.presence >= MIN_PRESENCE) {
                jobs[i] = job;
                found[i] = Some(result);
            }
        }
    }
    let mut evidence = NetworkEvidence::default();
    for (job, found) in jobs.into_iter().zip(found) {
        let Some(found) = found else { continue };
        let frame = checked(&found, &job.reference, &mut stats);
        evidence
            .actors
            .entry(job.actor)
            .or_default()
            .insert(job.frame, frame);
    }
    Ok((evidence, stats))
}

/// The network's result for each of `jobs` (None where the frame could not be had or the
/// network failed, with why in `stats.skipped`): from `cache`, else run on every core and
/// added to it.
fn estimate_jobs(
    jobs: &[Job],
    frames: &mut dyn RgbaFrames,
    settings: &NetworkSettings,
    cache: &mut PoseCache,
    stats: &mut NetworkStats,
    progress: &mut dyn FnMut(u64, u64) -> bool,
) -> Result<Vec<Option<PoseLandmarks>>, Cancelled> {
    let mut found: Vec<Option<PoseLandmarks>> = vec![None; jobs.len()];
    let mut pending: Vec<usize> = Vec::new();
    for (i, job) in jobs.iter().enumerate() {
        match cache.get(job.frame, &job.roi) {
            Some(cached) => {
                stats.crops_cached += 1;
                found[i] = Some(cached.clone());
            }
            None => pending.push(i),
        }
    }
    let total = pending.len() as u64;
    if total == 0 {
        return Ok(found);
    }
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(pending.len());
    let mut estimators = Vec::with_capacity(workers);
    for _ in 0..workers {
        match PoseEstimator::new(&settings.model) {
            Ok(estimator) => estimators.push(estimator),
            Err(error) => {
                stats.skipped.push((0, error.to_string()));
                return Ok(found);
            }
        }
    }
    // The frames are decoded here, in order, and estimated on the workers, each with its
    // own runner; the results come back in any order and are put in place by frame.
    type Work = (usize, Arc<RgbaFrame>, Roi);
    let (job_tx, job_rx) = mpsc::sync_channel::<Work>(workers);
    let job_rx = std::sync::Mutex::new(job_rx);
    let (result_tx, result_rx) = mpsc::channel::<(usize, Result<PoseLandmarks, PoseError>)>();
    let results = std::thread::scope(|scope| {
        for mut estimator in estimators {
            let (job_rx, result_tx) = (&job_rx, result_tx.clone());
            scope.spawn(move || {
                loop {
                    let next = match job_rx.lock() {
                        Ok(rx) => rx.recv(),
                        Err(_) => break,
                    };
                    let Ok((index, image, roi)) = next else { break };
                    let result = estimator.estimate(&image, &roi);
                    if result_tx.send((index, result)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(result_tx);
        let mut results: Vec<Option<Result<PoseLandmarks, String>>> = vec![None; pending.len()];
        let mut done = 0u64;
        let mut cancelled = false;
        let mut decoded: Option<(u64, Arc<RgbaFrame>)> = None;
        let receive =
            |results: &mut Vec<Option<Result<PoseLandmarks, String>>>, block: bool| -> u64 {
                let mut got = 0;
                loop {
                    let next = if block {
                        result_rx.recv().ok()
                    } else {
                        result_rx.try_recv().ok()
                    };
                    let Some((index, result)) = next else { break };
                    results[index] = Some(result.map_err(|e| e.to_string()));
                    got += 1;
                    if block {
                        break;
                    }
                }
                got
            };
        for (index, job) in pending.iter().map(|&i| &jobs[i]).enumerate() {
            let image = match &decoded {
                Some((frame, image)) if *frame == job.frame => Ok(Arc::clone(image)),
                _ => frames.rgba_frame(job.frame),
            };
            match image {
                Ok(image) => {
                    decoded = Some((job.frame, Arc::clone(&image)));
                    if job_tx.send((index, image, job.roi)).is_err() {
                        break;
                    }
                }
                Err(why) => {
                    results[index] = Some(Err(format!("frame {}: {why}", job.frame)));
                    done += 1;
                }
            }
            done += receive(&mut results, false);
            if !progress(done, total) {
                cancelled = true;
                break;
            }
        }
        drop(job_tx);
        while !cancelled && results.iter().any(Option::is_none) {
            let got = receive(&mut results, true);
            if got == 0 {
                break;
            }
            done += got;
            if !progress(done, total) {
                cancelled = true;
            }
        }
        (results, cancelled)
    });
    let (results, cancelled) = results;
    if cancelled {
        return Err(Cancelled);
    }
    for (i, result) in pending.into_iter().zip(results) {
        match result {
            Some(Ok(landmarks)) => {
                stats.crops_run += 1;
                found[i] = Some(cache.insert(jobs[i].frame, landmarks));
            }
            Some(Err(why)) => stats.skipped.push((jobs[i].frame, why)),
            None => {}
        }
    }
    Ok(found)
}

/// The crops to run: for every actor of the solution, its key-frames and every `step`-th
/// frame, in frame order.
fn jobs(project: &Project, solution: &Solution, step: u64) -> Vec<Job> {
    let mut jobs = Vec::new();
    for actor in &solution.actors {
        let keyframes: Vec<u64> = actor.fit.keyframes.iter().map(|k| k.frame).collect();
        for (frame, (pose, _)) in actor.poses.iter().enumerate() {
            let frame = frame as u64;
            if !frame.is_multiple_of(step) && !keyframes.contains(&frame) {
                continue;
            }
            let Some(camera) = solution.cameras.get(frame as usize) else {
                continue;
            };
            let clicked = clicked_points(project, &actor.actor_id, frame);
            let projected = projected_points(camera, &pose.joint_positions(&actor.fit.lengths));
            // The clicks where there are, the solution elsewhere.
            let reference: [Option<Point2<f64>>; Joint::COUNT] =
                std::array::from_fn(|i| clicked[i].or(projected[i]));
            let Some(roi) = roi_of(&reference) else {
                continue;
            };
            jobs.push(Job {
                actor: actor.actor_id.clone(),
                frame,
                roi,
                reference,
                clicked: clicked.iter().any(Option::is_some),
            });
        }
    }
    jobs.sort_by_key(|job| job.frame);
    jobs
}

fn clicked_points(
    project: &Project,
    actor_id: &str,
    frame: u64,
) -> [Option<Point2<f64>>; Joint::COUNT] {
    let mut points = [None; Joint::COUNT];
    if let Some(marks) = project.keyframe(frame).and_then(|k| k.actors.get(actor_id)) {
        for (joint, _, px) in marks.clicked_joints() {
            points[joint.index()] = Some(Point2::new(px[0], px[1]));
        }
    }
    points
}

fn projected_points(
    camera: &FrameCamera,
    joints: &[nalgebra::Point3<f64>; Joint::COUNT],
) -> [Option<Point2<f64>>; Joint::COUNT] {
    std::array::from_fn(|i| camera.camera.project(&joints[i]))
}

/// The region about a body from its joints in the image: the hips' centre and the neck (or
/// the shoulders' centre) give the trunk's axis.
pub fn roi_of(points: &[Option<Point2<f64>>; Joint::COUNT]) -> Option<Roi> {
    let at = |j: Joint| points[j.index()];
    let hips = [at(Joint::LeftHip)?, at(Joint::RightHip)?];
    let neck = at(Joint::Neck).or_else(|| {
        let (l, r) = (at(Joint::LeftShoulder)?, at(Joint::RightShoulder)?);
        Some(Point2::from((l.coords + r.coords) / 2.0))
    })?;
    let all: Vec<Point2<f64>> = points.iter().flatten().copied().collect();
    Roi::from_body_points(hips, neck, &all)
}

/// The limb joints whose sides the swap check compares.
const SIDED: [(Joint, Joint); 6] = [
    (Joint::LeftShoulder, Joint::RightShoulder),
    (Joint::LeftElbow, Joint::RightElbow),
    (Joint::LeftWrist, Joint::RightWrist),
    (Joint::LeftHip, Joint::RightHip),
    (Joint::LeftKnee, Joint::RightKnee),
    (Joint::LeftAnkle, Joint::RightAnkle),
];

/// A result as evidence, checked for a left/right swap against `reference` (the clicks or
/// the solution's prediction): swapped when the network's joints lie nearer the other side's
/// reference than their own, by more than half.
fn checked(
    found: &PoseLandmarks,
    reference: &[Option<Point2<f64>>; Joint::COUNT],
    stats: &mut NetworkStats,
) -> NetworkFrame {
    let joints = found.joints();
    let (mut same, mut crossed, mut pairs) = (0.0, 0.0, 0);
    for (left, right) in SIDED {
        let (Some(l), Some(r)) = (reference[left.index()], reference[right.index()]) else {
            continue;
        };
        let (nl, nr) = (
            joints[left.index()].point_in_image,
            joints[right.index()].point_in_image,
        );
        same += (nl - l).norm_squared() + (nr - r).norm_squared();
        crossed += (nl - r).norm_squared() + (nr - l).norm_squared();
        pairs += 1;
    }
    let swapped = pairs >= 3 && crossed < 0.5 * same;
    if swapped {
        stats.swaps += 1;
    }
    if found.presence < MIN_PRESENCE {
        stats.absent += 1;
    }
    NetworkFrame {
        joints,
        presence: found.presence,
        swapped,
        roi: found.roi,
    }
}

/// How one actor's clicks differ from the network's joints, joint by joint: the user's clicks
/// define where a joint is (the top of the head or its centre, the base of the neck or the
/// shoulders' midpoint…), the network has its own convention, and the difference is
/// systematic. Measured on the key-frames that have both, in the network's crop (rotated
/// with it and in units of its side, so that it carries over to frames where the body is
/// nearer, farther or leaning); the median over the key-frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NetworkCalibration {
    /// Per joint: the click minus the network's point, in crop units (x right, y down of the
    /// upright crop), where it could be measured.
    pub offsets: [Option<nalgebra::Vector2<f64>>; Joint::COUNT],
}

impl NetworkCalibration {
    /// No correction.
    pub const NONE: NetworkCalibration = NetworkCalibration {
        offsets: [None; Joint::COUNT],
    };

    /// The calibration from pairs of (clicks, network frame) of the same frames.
    pub fn measure<'a>(
        pairs: impl Iterator<Item = (&'a [Option<Point2<f64>>; Joint::COUNT], &'a NetworkFrame)>,
    ) -> NetworkCalibration {
        let mut samples: [Vec<nalgebra::Vector2<f64>>; Joint::COUNT] = Default::default();
        for (clicks, network) in pairs {
            let (sin, cos) = network.roi.rotation_rad.sin_cos();
            for (i, click) in clicks.iter().enumerate() {
                let (Some(click), joint) = (click, &network.joints[i]) else {
                    continue;
                };
                if joint.confidence < 0.5 {
                    continue;
                }
                // Into the upright crop: the inverse of the crop's rotation, per its side.
                let d = (click - joint.point_in_image) / network.roi.side_px;
                samples[i].push(nalgebra::Vector2::new(
                    cos * d.x + sin * d.y,
                    -sin * d.x + cos * d.y,
                ));
            }
        }
        let median = |values: &mut Vec<f64>| {
            values.sort_by(f64::total_cmp);
            values[values.len() / 2]
        };
        NetworkCalibration {
            offsets: std::array::from_fn(|i| {
                let list = &samples[i];
                if list.is_empty() {
                    return None;
                }
                let mut xs: Vec<f64> = list.iter().map(|v| v.x).collect();
                let mut ys: Vec<f64> = list.iter().map(|v| v.y).collect();
                Some(nalgebra::Vector2::new(median(&mut xs), median(&mut ys)))
            }),
        }
    }

    /// `network` with its joints moved to the user's convention: in the image by the
    /// measured offsets, and in 3D by the same offsets in metres across the line of sight
    /// (the crop's pixels to metres by the network's own trunk, image over world).
    pub fn apply(&self, network: &NetworkFrame) -> NetworkFrame {
        let mut out = network.clone();
        let (sin, cos) = network.roi.rotation_rad.sin_cos();
        let trunk = |a: Joint, b: Joint| {
            let (pa, pb) = (network.joints[a.index()], network.joints[b.index()]);
            (
                (pa.point_in_image - pb.point_in_image).norm(),
                (pa.world_in_camera - pb.world_in_camera).norm(),
            )
        };
        let (trunk_px, trunk_m) = trunk(Joint::Pelvis, Joint::Neck);
        let metres_per_px = if trunk_px > 1.0 {
            trunk_m / trunk_px
        } else {
            0.0
        };
        for (i, offset) in self.offsets.iter().enumerate() {
            let Some(offset) = offset else { continue };
            let d = offset * network.roi.side_px;
            let in_image = nalgebra::Vector2::new(cos * d.x - sin * d.y, sin * d.x + cos * d.y);
            out.joints[i].point_in_image += in_image;
            out.joints[i].world_in_camera +=
                nalgebra::Vector3::new(in_image.x, in_image.y, 0.0) * metres_per_px;
        }
        out
    }
}
