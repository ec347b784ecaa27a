//! The first pose of each key-frame (Goenetxea et al.): the trunk placed rigidly by EPnP
//! with refinement ([`crate::geometry::epnp`]), and its planar alternative (the trunk
//! leaning the other way); then each limb bone on the ray of its child joint at its length
//! from its parent, the two intersections of ray and sphere being the mirror ambiguity,
//! settled by the user's depth hint, then by the joint limits, then by continuity with the
//! previous key-frame. A bone settled without a hint and with both sides plausible is
//! recorded as guessed.

use crate::body::pose_prior::PosePrior;
use nalgebra::{Point2, Point3, Rotation3, Vector3};

use super::adjustment::refine_keyframe;
use super::parameters::{LN_STATURE, lengths_from_parameters};
use super::{DepthOrder, FitError, KeyframeObservations, ViewObservations};
use crate::body::limits::limit_cost;
use crate::body::{Bone, BoneLengths, Joint, Pose};
use crate::geometry::PinholeCamera;
use crate::geometry::camera::RaySphere;
use crate::geometry::epnp::{PnpIntrinsics, solve_pnp};
use crate::geometry::rotation::angle_between_deg;
use crate::geometry::triangulation::{Sighting, triangulate};

/// Places a bone's child on its ray at the bone's length from `parent`: the two mirror
/// candidates (nearer first), or the single closest direction when the ray misses the sphere.
pub(super) fn ray_sphere_directions(
    camera: &PinholeCamera,
    parent: &Point3<f64>,
    length: f64,
    child_in_image: &Point2<f64>,
) -> (Vector3<f64>, Option<Vector3<f64>>) {
    let direction = |point: Point3<f64>| {
        (point - parent)
            .try_normalize(1e-12)
            .unwrap_or_else(|| -Vector3::z())
    };
    match camera.ray_meets_sphere(child_in_image, parent, length) {
        RaySphere::Meets { near, far } => (direction(near), Some(direction(far))),
        RaySphere::Miss { nearest } => (direction(nearest), None),
    }
}

/// The trunk joints and their positions in the trunk's own frame (pelvis and chest aligned).
pub(super) fn trunk_model(lengths: &BoneLengths) -> Vec<(Joint, Point3<f64>)> {
    let neck = Point3::new(0.0, 0.0, lengths.get(Bone::Trunk));
    vec![
        (Joint::Pelvis, Point3::origin()),
        (
            Joint::LeftHip,
            Point3::new(-lengths.get(Bone::LeftPelvis), 0.0, 0.0),
        ),
        (
            Joint::RightHip,
            Point3::new(lengths.get(Bone::RightPelvis), 0.0, 0.0),
        ),
        (Joint::Neck, neck),
        (
            Joint::LeftShoulder,
            neck + Vector3::new(-lengths.get(Bone::LeftClavicle), 0.0, 0.0),
        ),
        (
            Joint::RightShoulder,
            neck + Vector3::new(lengths.get(Bone::RightClavicle), 0.0, 0.0),
        ),
        (
            Joint::Head,
            neck + Vector3::new(0.0, 0.0, lengths.get(Bone::Head)),
        ),
    ]
}

/// Candidate trunk placements (`world_from_trunk`, pelvis position) for a key-frame, from
/// the view that sees most of its trunk (the first on a tie).
fn trunk_candidates(
    observations: &KeyframeObservations,
    lengths: &BoneLengths,
) -> Vec<(Rotation3<f64>, Point3<f64>)> {
    let view = placement_view(observations);
    let camera = &view.camera;
    let (mut model, mut image) = (Vec::new(), Vec::new());
    for (joint, point) in trunk_model(lengths) {
        if let Some(observed) = &view.joints[joint.index()] {
            model.push(point);
            // EPnP works in square pixels.
            let mut in_square_pixels = observed.point_in_image;
            in_square_pixels.x *= camera.pixel_aspect;
            image.push(in_square_pixels);
        }
    }
    let square = camera.in_square_pixels();
    let intrinsics = PnpIntrinsics {
        focal_px: square.focal_px,
        principal_point: square.principal_point,
    };
    let Ok(solution) = solve_pnp(&model, &image, &intrinsics) else {
        return Vec::new();
    };
    let camera_to_world = camera.rotation.inverse();
    let to_world = |rotation: Rotation3<f64>, translation: Vector3<f64>| {
        let world_from_trunk = camera_to_world * rotation;
        let pelvis = Point3::from(camera_to_world * (translation - camera.translation));
        (world_from_trunk, pelvis)
    };
    let first = to_world(solution.rotation, solution.translation);
    // The planar ambiguity: the trunk plane tilted the other way about the line of sight.
    let line_of_sight = (first.1 - camera.centre_in_world()).normalize();
    let normal = first.0 * Vector3::y();
    let mirrored_normal = normal - 2.0 * normal.dot(&line_of_sight) * line_of_sight;
    let up = first.0 * Vector3::z();
    let mirrored_up = up - 2.0 * up.dot(&line_of_sight) * line_of_sight;
    let mut candidates = vec![first];
    let right = mirrored_normal.cross(&mirrored_up);
    if let Some(right) = right.try_normalize(1e-9) {
        let forward = mirrored_up.cross(&right).normalize();
        let up = right.cross(&forward);
        let world_from_trunk =
            Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[
                right, forward, up,
            ]));
        // Keep the image of the trunk: re-solve the pose from that start by refinement.
        let start = crate::geometry::epnp::PnpSolution {
            rotation: camera.rotation * world_from_trunk,
            translation: camera.rotation * first.1.coords + camera.translation,
            reprojection_rms_px: f64::INFINITY,
        };
        let refined = crate::geometry::epnp::refine_pose(&start, &model, &image, None, &intrinsics);
        let alternative = to_world(refined.rotation, refined.translation);
        if angle_between_deg(&alternative.0, &first.0) > 5.0 {
            candidates.push(alternative);
        }
    }
    candidates
}

/// The chains hanging from the trunk, parent bones first.
pub(super) const LIMB_BONES: [Bone; 15] = [
    Bone::Head,
    Bone::LeftClavicle,
    Bone::RightClavicle,
    Bone::LeftUpperArm,
    Bone::LeftForearm,
    Bone::LeftHand,
    Bone::RightUpperArm,
    Bone::RightForearm,
    Bone::RightHand,
    Bone::LeftThigh,
    Bone::LeftShank,
    Bone::LeftFoot,
    Bone::RightThigh,
    Bone::RightShank,
    Bone::RightFoot,
];

/// The initial pose of one key-frame from a trunk placement: every free bone on its ray,
/// mirror sides chosen by hint, limits, continuity; returns the pose and the guessed bones.
fn place_limbs(
    observations: &KeyframeObservations,
    lengths: &BoneLengths,
    trunk: (Rotation3<f64>, Point3<f64>),
    previous: Option<&Pose>,
) -> (Pose, Vec<Bone>) {
    let view = placement_view(observations);
    let mut pose = Pose::rest(trunk.1, trunk.0);
    // Unmarked bones start from the previous key-frame's directions, relative to the trunk.
    if let Some(previous) = previous {
        let change = trunk.0 * previous.pelvis.inverse();
        for (d, p) in pose
            .free_directions
            .iter_mut()
            .zip(&previous.free_directions)
        {
            *d = change * p;
        }
    }
    let camera = &view.camera;
    let mut guessed = Vec::new();
    for bone in LIMB_BONES {
        let (parent, child) = bone.joints();
        let Some(observed) = &view.joints[child.index()] else {
            continue;
        };
        let joints = pose.joint_positions(lengths);
        let (near, far) = ray_sphere_directions(
            camera,
            &joints[parent.index()],
            lengths.get(bone),
            &observed.point_in_image,
        );
        let Some(far) = far else {
            pose.set_direction(bone, near);
            continue;
        };
        let chosen = match observed.depth {
            Some(DepthOrder::Nearer) => near,
            Some(DepthOrder::Farther) => far,
            None => {
                let mut with_near = pose;
                with_near.set_direction(bone, near);
                let mut with_far = pose;
                with_far.set_direction(bone, far);
                let (limit_near, limit_far) = (limit_cost(&with_near), limit_cost(&with_far));
                let network = observations
                    .prior
                    .as_ref()
                    .and_then(|prior| prior.bones[bone.index()]);
                if (limit_near - limit_far).abs() > 0.25 {
                    if limit_near < limit_far { near } else { far }
                } else if let Some((towards, _)) = network {
                    // The network's direction settles what the limits leave open.
                    if near.dot(&towards) >= far.dot(&towards) {
                        near
                    } else {
                        far
                    }
                } else {
                    guessed.push(bone);
                    match previous {
                        Some(previous) => {
                            let change = trunk.0 * previous.pelvis.inverse();
                            let before = change * previous.direction(bone);
                            if near.dot(&before) >= far.dot(&before) {
                                near
                            } else {
                                far
                            }
                        }
                        None => near,
                    }
                }
            }
        };
        pose.set_direction(bone, chosen);
    }
    (pose, guessed)
}

/// The view that sees most of the trunk (the first on a tie).
fn placement_view(observations: &KeyframeObservations) -> ViewObservations {
    let mut best = observations.main_view();
    for view in &observations.others {
        if view.trunk_joints() > best.trunk_joints() {
            best = *view;
        }
    }
    best
}

/// Each joint that two views or more see, triangulated ([`triangulate`]).
fn triangulated_joints(observations: &KeyframeObservations) -> [Option<Point3<f64>>; Joint::COUNT] {
    std::array::from_fn(|i| {
        let sightings: Vec<Sighting> = observations
            .views()
            .filter_map(|view| {
                let observed = view.joints[i]?;
                Some(Sighting {
                    camera: view.camera,
                    point_in_image: observed.point_in_image,
                    sigma_px: observed.sigma_px,
                })
            })
            .collect();
        triangulate(&sightings)
    })
}

/// A pose through the triangulated joints of a key-frame seen by several views: the pelvis
/// frame from the hips and the trunk, the chest frame from the shoulders and the trunk, each
/// free bone along its two triangulated joints (else as `previous` had it, else at rest).
/// `None` without the hips and the neck (or the shoulders) triangulated.
fn triangulated_pose(observations: &KeyframeObservations, previous: Option<&Pose>) -> Option<Pose> {
    if observations.others.is_empty() {
        return None;
    }
    let joints = triangulated_joints(observations);
    let at = |j: Joint| joints[j.index()];
    let (left_hip, right_hip) = (at(Joint::LeftHip)?, at(Joint::RightHip)?);
    let pelvis = at(Joint::Pelvis).unwrap_or(nalgebra::center(&left_hip, &right_hip));
    let shoulders = at(Joint::LeftShoulder).zip(at(Joint::RightShoulder));
    let neck = at(Joint::Neck).or_else(|| shoulders.map(|(l, r)| nalgebra::center(&l, &r)))?;
    let frame = |right: Vector3<f64>, up: Vector3<f64>| -> Option<Rotation3<f64>> {
        let up = up.try_normalize(1e-9)?;
        let right = (right - up * right.dot(&up)).try_normalize(1e-9)?;
        let forward = up.cross(&right);
        Some(Rotation3::from_matrix_unchecked(
            nalgebra::Matrix3::from_columns(&[right, forward, up]),
        ))
    };
    let pelvis_frame = frame(right_hip - left_hip, neck - pelvis)?;
    let chest_frame = match shoulders {
        Some((l, r)) => frame(r - l, neck - pelvis)?,
        None => pelvis_frame,
    };
    let mut pose = Pose::rest(pelvis, pelvis_frame);
    pose.chest = chest_frame;
    if let Some(previous) = previous {
        let change = pelvis_frame * previous.pelvis.inverse();
        for (d, p) in pose
            .free_directions
            .iter_mut()
            .zip(&previous.free_directions)
        {
            *d = change * p;
        }
    }
    for bone in LIMB_BONES {
        let (parent, child) = bone.joints();
        let parent_point = if parent == Joint::Neck {
            Some(neck)
        } else {
            at(parent)
        };
        if let (Some(a), Some(b)) = (parent_point, at(child))
            && let Some(d) = (b - a).try_normalize(1e-9)
        {
            pose.set_direction(bone, d);
        }
    }
    Some(pose)
}

/// The median length of each bone over the key-frames where several views triangulate both
/// its joints (at least three of them), for the fit's first lengths.
pub(super) fn triangulated_lengths(
    observations: &[KeyframeObservations],
) -> [Option<f64>; Bone::COUNT] {
    let triangulated: Vec<[Option<Point3<f64>>; Joint::COUNT]> = observations
        .iter()
        .filter(|o| !o.others.is_empty())
        .map(triangulated_joints)
        .collect();
    std::array::from_fn(|b| {
        let (parent, child) = Bone::ALL[b].joints();
        let mut lengths: Vec<f64> = triangulated
            .iter()
            .filter_map(|joints| Some((joints[child.index()]? - joints[parent.index()]?).norm()))
            .collect();
        if lengths.len() < 3 {
            return None;
        }
        lengths.sort_by(f64::total_cmp);
        Some(lengths[lengths.len() / 2])
    })
}

/// The best initial pose of a key-frame over its trunk candidates (and, seen by several
/// views, its triangulated pose).
pub(super) fn initial_pose(
    observations: &KeyframeObservations,
    global: &[f64],
    previous: Option<&Pose>,
    pose_prior: Option<&PosePrior>,
) -> Option<(Pose, Vec<Bone>)> {
    let lengths = lengths_from_parameters(global);
    if let Some(pose) = triangulated_pose(observations, previous) {
        let (refined, _) = refine_keyframe(observations, global, &pose, 8, pose_prior);
        return Some((refined, Vec::new()));
    }
    let mut candidates = trunk_candidates(observations, &lengths);
    if candidates.is_empty() {
        let previous = previous?;
        candidates.push((previous.pelvis, previous.pelvis_position));
    }
    candidates
        .into_iter()
        .map(|trunk| {
            let (pose, guessed) = place_limbs(observations, &lengths, trunk, previous);
            let (refined, cost) = refine_keyframe(observations, global, &pose, 8, pose_prior);
            (refined, guessed, cost)
        })
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .map(|(pose, guessed, _)| (pose, guessed))
}

/// Initial poses in time order; a key-frame without enough trunk joints borrows its
/// placement from the previous one (or, for the first, from the next one found).
pub(super) fn initial_poses(
    observations: &[KeyframeObservations],
    global: &[f64],
    pose_prior: Option<&PosePrior>,
) -> Result<(Vec<Pose>, Vec<Vec<Bone>>), FitError> {
    let mut poses: Vec<Option<(Pose, Vec<Bone>)>> = Vec::with_capacity(observations.len());
    let mut previous: Option<Pose> = None;
    for observation in observations {
        let placed = initial_pose(observation, global, previous.as_ref(), pose_prior);
        if let Some((pose, _)) = &placed {
            previous = Some(*pose);
        }
        poses.push(placed);
    }
    if let Some(first_found) = poses.iter().position(Option::is_some) {
        for k in (0..first_found).rev() {
            let next = poses[k + 1].as_ref().map(|p| p.0);
            poses[k] = initial_pose(&observations[k], global, next.as_ref(), pose_prior);
        }
    }
    let stature = global[LN_STATURE].exp();
    let mut guessed = Vec::with_capacity(poses.len());
    let mut fitted = Vec::with_capacity(poses.len());
    for (observation, placed) in observations.iter().zip(poses) {
        let Some((pose, bones)) = placed else {
            let view = placement_view(observation);
            let found = trunk_model(&BoneLengths::for_stature(stature))
                .iter()
                .filter(|(j, _)| view.joints[j.index()].is_some())
                .count();
            return Err(FitError::TooFewTrunkJoints {
                frame: observation.frame,
                found,
            });
        };
        fitted.push(pose);
        guessed.push(bones);
    }
    Ok((fitted, guessed))
}
