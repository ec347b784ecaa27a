//! What the fit is told of each actor, frame by frame: the user's clicks on the key-frames
//! (their depth hints, occluded marks weighing less), and, where a pose network looked
//! ([`super::network`]), its 2D joints and its prior on the bones' directions: on a key-frame
//! for the joints the user did not click, and on the frames between as frames of their own
//! that weigh less (`Evidence::Detections`). Each joint keeps where its 2D target came from,
//! for the outputs' provenance.

use crate::body::pose_prior::PosePriorChoice;
use nalgebra::{Point2, Point3};

use crate::body::Joint;
use crate::body::fit::{DepthOrder, Evidence, JointObservation, KeyframeObservations};
use crate::project::{DepthHint, Project};

use super::FrameCamera;
use super::inbetween::{JointOrigin, JointTrace};
use super::network::{NetworkCalibration, NetworkEvidence, NetworkFrame};
use super::view_tracking::{TrackedFrame, TrackedJoints};

/// The click uncertainty of a joint the user marked as seen, in pixels, at least...
pub const CLICK_SIGMA_PX: f64 = 2.0;
/// ... and as a share of the clicked body's extent in the image: where a joint's centre is
/// within a limb is uncertain by about 1 % of the body (on the lab clip OpenPose's points
/// lie 8-26 px from the 4-camera triangulation's on a 1000 px body). Trusted to 2 px there,
/// the fit bends the body in depth to follow their noise where the network's frames pull it
/// elsewhere; 0.75 % rather than 1 % keeps the demo's fit on the same mirror side whether
/// its pixels are square or squeezed (the README has the measurements).
pub const CLICK_SIGMA_SHARE: f64 = 0.0075;
/// ... and of one marked occluded (placed by guessing).
pub const OCCLUDED_SIGMA_PX: f64 = 8.0;
/// The 2D uncertainty of a network's joint at full confidence, as a share of the side of
/// the region it looked in (MediaPipe's joints scatter by 1.5-2 % of the body's height
/// about OpenPose's on the lab clip, once their conventions are matched).
pub const NETWORK_SIGMA_SHARE: f64 = 0.015;
/// A network's joint less confident than this is left out.
pub const NETWORK_MIN_CONFIDENCE: f64 = 0.2;

/// One fitted frame's observations and where each joint's target came from.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameEvidence {
    pub observations: KeyframeObservations,
    /// Per joint: its origin, confidence and target (the reprojection is the fit's).
    pub traces: [JointTrace; Joint::COUNT],
}

/// What else than the clicks the fit may use.
#[derive(Debug, Clone, Copy, Default)]
pub struct ExtraEvidence<'a> {
    pub network: Option<&'a NetworkEvidence>,
    /// The pose prior learned from motion capture (the shipped one by default).
    pub pose_prior: PosePriorChoice,
    /// The joints tracked in every view's video, when there are several views
    /// ([`super::view_tracking`]).
    pub tracks: Option<&'a TrackedJoints>,
}

/// The frames of one actor the fit is told of, in the project's key-frame order, then the
/// frames between them that a program saw (detections, the network, `tracked`: the joints
/// tracked in this view's video, by frame, when several views are fitted together) in
/// frame order.
pub fn actor_evidence(
    project: &Project,
    actor_id: &str,
    cameras: &[FrameCamera],
    extra: ExtraEvidence<'_>,
    tracked: Option<&std::collections::BTreeMap<u64, TrackedFrame>>,
) -> Vec<FrameEvidence> {
    let mut evidence = actor_evidence_of_view(project, actor_id, cameras, extra, tracked);
    evidence.retain(is_placeable);
    evidence
}

/// Whether the fit can place a frame's trunk: always on a key-frame (the user asked for it);
/// between key-frames, where one view sees both hips and both shoulders, or each of them is
/// seen by two views (and can be triangulated). One view's frame that misses a hip or a
/// shoulder may still complete another view's of the same instant: with several views the
/// rule is applied once they are merged ([`super::views::merge_view_evidence`]).
pub fn is_placeable(evidence: &FrameEvidence) -> bool {
    const TRUNK: [Joint; 4] = [
        Joint::LeftHip,
        Joint::RightHip,
        Joint::LeftShoulder,
        Joint::RightShoulder,
    ];
    let observations = &evidence.observations;
    if observations.evidence == Evidence::Keyframe {
        return true;
    }
    let one_view_sees_all = observations
        .views()
        .any(|view| TRUNK.iter().all(|j| view.joints[j.index()].is_some()));
    let each_seen_twice = TRUNK.iter().all(|j| {
        observations
            .views()
            .filter(|view| view.joints[j.index()].is_some())
            .count()
            >= 2
    });
    one_view_sees_all || each_seen_twice
}

/// [`actor_evidence`] of one view, before the frames whose trunk cannot be placed are left
/// out (with several views, that is decided once the views are merged).
pub fn actor_evidence_of_view(
    project: &Project,
    actor_id: &str,
    cameras: &[FrameCamera],
    extra: ExtraEvidence<'_>,
    tracked: Option<&std::collections::BTreeMap<u64, TrackedFrame>>,
) -> Vec<FrameEvidence> {
    let network_frame = |frame: u64| -> Option<&NetworkFrame> {
        extra
            .network?
            .actors
            .get(actor_id)?
            .get(&frame)
            .filter(|f| f.is_usable())
    };
    let detected = imported_detections(project, actor_id);
    let calibration = calibration_of(project, actor_id, &network_frame);
    let network_frame = |frame: u64| network_frame(frame).map(|f| calibration.apply(f));
    let mut out = Vec::new();
    let mut keyed = std::collections::BTreeSet::new();
    for keyframe in &project.keyframes {
        let Some(marks) = keyframe.actors.get(actor_id) else {
            continue;
        };
        let Some(camera) = cameras.get(keyframe.frame as usize) else {
            continue;
        };
        let mut joints = [None; Joint::COUNT];
        let mut placed = [None; Joint::COUNT];
        let mut traces = [JointTrace::ESTIMATED; Joint::COUNT];
        let clicked: Vec<Point2<f64>> = marks
            .clicked_joints()
            .map(|(_, _, px)| Point2::new(px[0], px[1]))
            .collect();
        let extent = extent_in_square_pixels(&clicked, camera.camera.pixel_aspect);
        let click_sigma = CLICK_SIGMA_PX.max(CLICK_SIGMA_SHARE * extent);
        for (joint, mark) in marks.marked_joints() {
            traces[joint.index()] = JointTrace {
                origin: if mark.position_m.is_some() {
                    JointOrigin::Edited
                } else {
                    JointOrigin::Clicked
                },
                confidence: 1.0,
                reprojection_px: None,
                target_px: mark.px,
            };
            placed[joint.index()] = mark.position_m.map(Point3::from);
            let Some(px) = mark.px else { continue };
            joints[joint.index()] = Some(JointObservation {
                point_in_image: Point2::new(px[0], px[1]),
                sigma_px: if mark.occluded {
                    OCCLUDED_SIGMA_PX.max(4.0 * click_sigma)
                } else {
                    click_sigma
                },
                depth: mark.depth.map(|d| match d {
                    DepthHint::Nearer => DepthOrder::Nearer,
                    DepthHint::Farther => DepthOrder::Farther,
                }),
            });
        }
        if joints.iter().all(Option::is_none) && placed.iter().all(Option::is_none) {
            continue;
        }
        let mut observations = KeyframeObservations::clicked(keyframe.frame, camera.camera, joints);
        observations.placed = placed;
        if let Some(joints) = detected.get(&keyframe.frame) {
            add_seen_joints(joints, SeenBy::DETECTIONS, &mut observations, &mut traces);
        }
        if let Some(network) = network_frame(keyframe.frame) {
            observations.prior = Some(network.direction_prior(&camera.camera));
            add_network_joints(&network, &mut observations, &mut traces);
        }
        keyed.insert(keyframe.frame);
        out.push(FrameEvidence {
            observations,
            traces,
        });
    }
    // The frames between key-frames that a program saw: imported detections, the network.
    let mut frames: std::collections::BTreeSet<u64> = detected.keys().copied().collect();
    if let Some(network) = extra.network {
        frames.extend(network.usable(actor_id).map(|(frame, _)| frame));
    }
    if let Some(tracked) = tracked {
        frames.extend(tracked.keys().copied());
    }
    for frame in frames {
        if keyed.contains(&frame) {
            continue;
        }
        let Some(camera) = cameras.get(frame as usize) else {
            continue;
        };
        let mut observations =
            KeyframeObservations::clicked(frame, camera.camera, [None; Joint::COUNT]);
        observations.evidence = Evidence::Detections;
        let mut traces = [JointTrace::ESTIMATED; Joint::COUNT];
        if let Some(joints) = detected.get(&frame) {
            add_seen_joints(joints, SeenBy::DETECTIONS, &mut observations, &mut traces);
        }
        if let Some(network) = network_frame(frame) {
            observations.prior = Some(network.direction_prior(&camera.camera));
            add_network_joints(&network, &mut observations, &mut traces);
        }
        if let Some(joints) = tracked.and_then(|t| t.get(&frame)) {
            add_seen_joints(joints, SeenBy::TRACKS, &mut observations, &mut traces);
        }
        out.push(FrameEvidence {
            observations,
            traces,
        });
    }
    out
}

/// The 2D uncertainty of an imported detection at full confidence, as a share of the
/// detected body's extent in the image.
pub const DETECTION_SIGMA_SHARE: f64 = 0.01;

/// The largest distance between two of `points`, in square pixels (the fit's residuals
/// are, so that a click's uncertainty is the same across as down).
fn extent_in_square_pixels(points: &[Point2<f64>], pixel_aspect: f64) -> f64 {
    points
        .iter()
        .flat_map(|a| {
            points
                .iter()
                .map(move |b| ((a.x - b.x) * pixel_aspect).hypot(a.y - b.y))
        })
        .fold(0.0, f64::max)
}

/// One frame's imported detections of an actor: per joint its position and confidence.
type DetectedJoints = [Option<(Point2<f64>, f64)>; Joint::COUNT];

/// The actor's imported detections of the first view, by frame (the project's
/// `detections`; a frame detected twice keeps the more confident of each joint).
fn imported_detections(
    project: &Project,
    actor_id: &str,
) -> std::collections::BTreeMap<u64, DetectedJoints> {
    let mut frames: std::collections::BTreeMap<u64, DetectedJoints> = Default::default();
    for detections in &project.detections {
        if detections.actor != actor_id || detections.view_id() != crate::project::types::MAIN_VIEW
        {
            continue;
        }
        for (frame, joints) in detections.frames() {
            let slot = frames.entry(frame).or_insert([None; Joint::COUNT]);
            for (joint, [x, y, confidence]) in joints {
                let better = slot[joint.index()].is_none_or(|(_, c)| confidence > c);
                if confidence > 0.0 && better {
                    slot[joint.index()] = Some((Point2::new(x, y), confidence));
                }
            }
        }
    }
    frames
}

/// The 2D uncertainty of a joint tracked in the video at full confidence, as a share of the
/// tracked body's extent in the image (as an imported detection's).
pub const TRACK_SIGMA_SHARE: f64 = 0.01;

/// How a program's joints are trusted: their uncertainty at full confidence as a share of the
/// body's extent in the image, the least confidence used, and the origin they are given.
#[derive(Debug, Clone, Copy)]
struct SeenBy {
    sigma_share: f64,
    min_confidence: f64,
    origin: JointOrigin,
}

impl SeenBy {
    /// Imported detections (a click wins).
    const DETECTIONS: SeenBy = SeenBy {
        sigma_share: DETECTION_SIGMA_SHARE,
        min_confidence: NETWORK_MIN_CONFIDENCE,
        origin: JointOrigin::Detected,
    };
    /// Joints tracked in the video (a click, a detection and the network's joint win).
    const TRACKS: SeenBy = SeenBy {
        sigma_share: TRACK_SIGMA_SHARE,
        min_confidence: f64::MIN_POSITIVE,
        origin: JointOrigin::Tracked,
    };
}

/// A program's joints (position and confidence) for the joints `observations` does not have
/// yet, each as uncertain as `seen` says over the square root of its confidence.
fn add_seen_joints(
    joints: &[Option<(Point2<f64>, f64)>; Joint::COUNT],
    seen: SeenBy,
    observations: &mut KeyframeObservations,
    traces: &mut [JointTrace; Joint::COUNT],
) {
    let points: Vec<Point2<f64>> = joints.iter().flatten().map(|(p, _)| *p).collect();
    let extent = extent_in_square_pixels(&points, observations.camera.pixel_aspect);
    let sigma = (seen.sigma_share * extent).max(CLICK_SIGMA_PX);
    for (i, joint) in joints.iter().enumerate() {
        let Some((point, confidence)) = joint else {
            continue;
        };
        if observations.joints[i].is_some() || *confidence < seen.min_confidence {
            continue;
        }
        observations.joints[i] = Some(JointObservation {
            point_in_image: *point,
            sigma_px: sigma / confidence.sqrt(),
            depth: None,
        });
        traces[i] = JointTrace {
            origin: seen.origin,
            confidence: *confidence,
            reprojection_px: None,
            target_px: Some([point.x, point.y]),
        };
    }
}

/// How the actor's clicks differ from the network's joints, from the key-frames with both.
fn calibration_of<'a>(
    project: &Project,
    actor_id: &str,
    network_frame: &dyn Fn(u64) -> Option<&'a NetworkFrame>,
) -> NetworkCalibration {
    let pairs: Vec<([Option<Point2<f64>>; Joint::COUNT], &NetworkFrame)> = project
        .keyframes
        .iter()
        .filter_map(|keyframe| {
            let marks = keyframe.actors.get(actor_id)?;
            let network = network_frame(keyframe.frame)?;
            let mut clicks = [None; Joint::COUNT];
            for (joint, mark, px) in marks.clicked_joints() {
                if !mark.occluded {
                    clicks[joint.index()] = Some(Point2::new(px[0], px[1]));
                }
            }
            Some((clicks, network))
        })
        .collect();
    NetworkCalibration::measure(pairs.iter().map(|(clicks, network)| (clicks, *network)))
}

/// The network's joints for the joints `observations` does not have yet.
fn add_network_joints(
    network: &NetworkFrame,
    observations: &mut KeyframeObservations,
    traces: &mut [JointTrace; Joint::COUNT],
) {
    let sigma = NETWORK_SIGMA_SHARE * network.roi.side_px;
    for (i, joint) in network.joints.iter().enumerate() {
        if observations.joints[i].is_some() || joint.confidence < NETWORK_MIN_CONFIDENCE {
            continue;
        }
        observations.joints[i] = Some(JointObservation {
            point_in_image: joint.point_in_image,
            sigma_px: sigma / joint.confidence.sqrt(),
            depth: None,
        });
        traces[i] = JointTrace {
            origin: JointOrigin::Proposed,
            confidence: joint.confidence,
            reprojection_px: None,
            target_px: Some([joint.point_in_image.x, joint.point_in_image.y]),
        };
    }
}
