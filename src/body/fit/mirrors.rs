//! The mirror pass: after the first bundle adjustment, each key-frame's trunk is tried
//! leaning the other way in depth and with its hip line on the other side (kept when the
//! key-frame's cost drops by a margin), then every limb bone on the other intersection of
//! its child's ray with the sphere about its parent (kept when the cost drops), each
//! candidate refined with the lengths fixed.

use crate::body::pose_prior::PosePrior;
use nalgebra::Rotation3;

use super::KeyframeObservations;
use super::adjustment::refine_keyframe;
use super::placement::{LIMB_BONES, ray_sphere_directions};
use crate::body::{Bone, BoneLengths, Pose};
use crate::geometry::PinholeCamera;

/// The mirror of a bone's direction about its child's line of sight (the other intersection
/// of the child's ray with the sphere around the parent).
fn mirrored(
    pose: &Pose,
    lengths: &BoneLengths,
    camera: &PinholeCamera,
    bone: Bone,
) -> Option<Pose> {
    let joints = pose.joint_positions(lengths);
    let (parent, child) = bone.joints();
    let child_in_image = camera.project(&joints[child.index()])?;
    let (near, far) = ray_sphere_directions(
        camera,
        &joints[parent.index()],
        lengths.get(bone),
        &child_in_image,
    );
    let far = far?;
    let current = pose.direction(bone);
    let other = if current.dot(&near) > current.dot(&far) {
        far
    } else {
        near
    };
    let mut flipped = *pose;
    flipped.set_direction(bone, other);
    Some(flipped)
}

/// How much a trunk mirror must lower a key-frame's cost to be kept (a χ² margin: the
/// planar trunk's two sides often differ by less than the clicks' noise).
const TRUNK_FLIP_MARGIN: f64 = 16.0;

/// Whether a pose network that saw this frame (confidently) puts the trunk clearly nearer
/// `candidate`'s side than `current`'s: the two sides' costs are then compared without the
/// margin, which only stands against the clicks' noise where nothing else tells the sides
/// apart.
fn network_prefers_trunk(
    observation: &KeyframeObservations,
    candidate: &Pose,
    current: &Pose,
) -> bool {
    let Some((network, confidence)) = observation
        .prior
        .as_ref()
        .and_then(|prior| prior.bones[Bone::Trunk.index()])
    else {
        return false;
    };
    let angle = |pose: &Pose| {
        let d = pose.direction(Bone::Trunk);
        d.cross(&network).norm().atan2(d.dot(&network))
    };
    confidence >= 0.5 && angle(current) - angle(candidate) > 30f64.to_radians()
}

/// The trunk's mirror hypotheses: the neck on the other intersection of its ray with the
/// sphere about the pelvis (the trunk leaning the other way in depth) — the chest alone, with
/// the head and clavicles carried along, or with the pelvis too — and the hip line on its
/// other side (the pelvis turned the other way in depth).
fn mirrored_trunk(pose: &Pose, lengths: &BoneLengths, camera: &PinholeCamera) -> Vec<Pose> {
    let joints = pose.joint_positions(lengths);
    let other_side = |bone: Bone| -> Option<Rotation3<f64>> {
        let (parent, child) = bone.joints();
        let child_in_image = camera.project(&joints[child.index()])?;
        let (near, far) = ray_sphere_directions(
            camera,
            &joints[parent.index()],
            lengths.get(bone),
            &child_in_image,
        );
        let far = far?;
        let current = pose.direction(bone);
        let other = if current.dot(&near) > current.dot(&far) {
            far
        } else {
            near
        };
        if current.cross(&other).norm().atan2(current.dot(&other)) < 15f64.to_radians() {
            return None;
        }
        Rotation3::rotation_between(&current, &other)
    };
    let mut out = Vec::new();
    if let Some(q) = other_side(Bone::Trunk) {
        let mut chest = *pose;
        chest.chest = q * pose.chest;
        out.push(chest);
        let mut upper = chest;
        for bone in [Bone::Head, Bone::LeftClavicle, Bone::RightClavicle] {
            upper.set_direction(bone, q * pose.direction(bone));
        }
        out.push(upper);
        let mut both = chest;
        both.pelvis = q * pose.pelvis;
        out.push(both);
    }
    if let Some(q) = other_side(Bone::RightPelvis) {
        let mut pelvis = *pose;
        pelvis.pelvis = q * pose.pelvis;
        out.push(pelvis);
    }
    out
}

/// How close the cost of a bone's other side may come to its chosen side's for the side to
/// count as uncertain: a cost is a sum of squared residuals in σ, so 9 is a likelihood ratio
/// of e^4.5 ≈ 90 under the fit's model, which is over-confident: measured over the 11 takes
/// without hints, 9.9 % of the bones are marked and 13.2 % of those are more than 45° off
/// (2.9 % of the others), and hints given where marked (331) take the direction error from
/// 12.48° to 11.43°; at 4, 6.0 % marked, 9.9 % of them off, 191 hints 12.15°; at 16, 13.2 %
/// marked, 11.9 % off, 477 hints 11.13°.
pub const UNCERTAIN_SIDE_COST: f64 = 9.0;

/// What the mirror pass did to one key-frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct MirrorTrials {
    /// Whether any side changed.
    pub changed: bool,
    /// The limb bones without a depth hint whose other side costs less than
    /// [`UNCERTAIN_SIDE_COST`] more than the side kept.
    pub uncertain: Vec<Bone>,
}

/// Tries the mirror side of the trunk and of every limb bone of one key-frame's pose, each
/// refined with the lengths fixed, and keeps what lowers the cost.
pub(super) fn try_mirrors(
    observation: &KeyframeObservations,
    global: &[f64],
    lengths: &BoneLengths,
    pose: &mut Pose,
    pose_prior: Option<&PosePrior>,
) -> MirrorTrials {
    let mut uncertain = Vec::new();
    let mut changed = false;
    let (_, mut best_cost) = refine_keyframe(observation, global, pose, 0, pose_prior);
    // The trunk's mirrors first (the trunk is nearly planar, so its lean in depth is
    // the weakest part of the EPnP placement), kept only when they lower the cost by a
    // clear margin: without it a flip that the noise favours by a hair is taken.
    for flipped in mirrored_trunk(pose, lengths, &observation.camera) {
        let (candidate, cost) = refine_keyframe(observation, global, &flipped, 10, pose_prior);
        let margin = if network_prefers_trunk(observation, &candidate, pose) {
            0.0
        } else {
            TRUNK_FLIP_MARGIN
        };
        if cost < best_cost - margin {
            *pose = candidate;
            best_cost = cost;
            changed = true;
        }
    }
    // Every bone, not only the guessed ones: after the bundle adjustment has moved the
    // lengths, a side chosen by the limits or by continuity can be the wrong one too.
    for &bone in &LIMB_BONES {
        let Some(flipped) = mirrored(pose, lengths, &observation.camera, bone) else {
            continue;
        };
        // A mirror within 15° of the current side is the same basin: the bundle
        // adjustment already settled it, and refining it again only costs time.
        let (a, b) = (pose.direction(bone), flipped.direction(bone));
        if a.cross(&b).norm().atan2(a.dot(&b)) < 15f64.to_radians() {
            continue;
        }
        let (candidate, cost) = refine_keyframe(observation, global, &flipped, 10, pose_prior);
        let hinted = observation
            .views()
            .any(|view| view.joints[bone.joints().1.index()].is_some_and(|o| o.depth.is_some()));
        // A candidate that the refinement brought back near the side kept is no other side
        // (with the learned pose prior it often is: measured, half the bones were marked,
        // and those marked were no more often wrong than the others).
        let c = candidate.direction(bone);
        let other_side = a.cross(&c).norm().atan2(a.dot(&c)) >= 15f64.to_radians();
        if !hinted && other_side && (cost - best_cost).abs() < UNCERTAIN_SIDE_COST {
            uncertain.push(bone);
        }
        if cost < best_cost {
            *pose = candidate;
            best_cost = cost;
            changed = true;
        }
    }
    MirrorTrials { changed, uncertain }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Joint;
    use crate::body::fit::DirectionPrior;
    use nalgebra::{Point2, Point3, Vector3};

    fn observation_with_trunk_prior(prior: Option<(Vector3<f64>, f64)>) -> KeyframeObservations {
        let camera = PinholeCamera::looking_at(
            1500.0,
            Point2::new(960.0, 540.0),
            Point3::new(0.0, -5.0, 1.5),
            Point3::new(0.0, 0.0, 1.0),
        )
        .expect("a camera");
        let mut observation = KeyframeObservations::clicked(0, camera, [None; Joint::COUNT]);
        if let Some(trunk) = prior {
            let mut bones = [None; Bone::COUNT];
            bones[Bone::Trunk.index()] = Some(trunk);
            observation.prior = Some(DirectionPrior { bones });
        }
        observation
    }

    fn leaning(toward_camera: f64) -> Pose {
        let mut pose = Pose::rest(Point3::new(0.0, 0.0, 1.0), Rotation3::identity());
        let upright = pose.direction(Bone::Trunk);
        let lean = Vector3::new(0.0, -toward_camera, 1.0).normalize();
        if let Some(turn) = Rotation3::rotation_between(&upright, &lean) {
            pose.chest = turn * pose.chest;
        }
        pose
    }

    /// The trunk's flip margin gives way only to a confident network that puts the trunk
    /// clearly on the candidate's side.
    #[test]
    fn only_a_confident_network_on_the_other_side_lifts_the_trunk_margin() {
        let away = Vector3::new(0.0, 0.8, 0.6).normalize();
        let (toward, other) = (leaning(0.8), leaning(-0.8));
        let confident = observation_with_trunk_prior(Some((away, 0.9)));
        assert!(network_prefers_trunk(&confident, &other, &toward));
        assert!(!network_prefers_trunk(&confident, &toward, &other));
        let unsure = observation_with_trunk_prior(Some((away, 0.3)));
        assert!(!network_prefers_trunk(&unsure, &other, &toward));
        let none = observation_with_trunk_prior(None);
        assert!(!network_prefers_trunk(&none, &other, &toward));
        // Two sides the network sees about as near: the margin stands.
        let sideways =
            observation_with_trunk_prior(Some((Vector3::new(1.0, 0.0, 1.0).normalize(), 0.9)));
        assert!(!network_prefers_trunk(&sideways, &other, &toward));
    }
}
