//! The key-frame fit (Goenetxea et al.): from the joints clicked on an actor's key-frames and
//! the calibrated cameras, a 3D pose per key-frame and one set of bone lengths.
//!
//! 1. Bone lengths start from the stature prior and the default proportions.
//! 2. Each key-frame, in time order: the trunk (pelvis, hips, neck, shoulders, head) is placed
//!    rigidly by EPnP with refinement ([`crate::geometry::epnp`]), and so is its planar
//!    alternative (the trunk leaning the other way); each limb bone is then placed on the ray
//!    of its child joint at its length from its parent: the two intersections of ray and
//!    sphere are the mirror ambiguity, settled by the user's depth hint, then by the joint
//!    limits, then by continuity with the previous key-frame, then by the lower error. A
//!    bone settled without a hint and with both sides plausible is recorded as guessed.
//! 3. Bundle adjustment: Levenberg–Marquardt over every key-frame's pose and the shared bone
//!    lengths together (Schur complement on the lengths), on the reprojection error with
//!    priors (left/right symmetry and proportions of the lengths, the stature; the spine
//!    little bent, the clavicles near rest, the ankle near 90°), the joint limits
//!    ([`super::limits`], one-sided blocks), the floor (no joint below it, the lowest foot
//!    point near it — robustly, so that jumps may leave it) and the depth hints.
//! 4. The trunk is tried leaning the other way in depth and with its hip line on the other
//!    side (kept when the key-frame's cost drops by a margin), then each bone is flipped to
//!    its mirror and kept flipped if the key-frame's cost drops; then a last bundle
//!    adjustment.

use nalgebra::{Point2, Point3, Rotation3, Vector3};
use thiserror::Error;

use super::joint::Joint;
use super::limits::{
    LIMIT_RESIDUALS, Side, angle_deg, arm_limit_residuals, head_limit_residual,
    leg_limit_residuals, limit_residuals, trunk_limit_residuals,
};
use super::skeleton::{ANKLE_HEIGHT_FRACTION, Bone, BoneLengths, Pose};
use crate::geometry::PinholeCamera;
use crate::geometry::epnp::{PnpIntrinsics, solve_pnp};
use crate::geometry::least_squares::{GroupLayout, LeastSquaresProblem, SolverOptions};
use crate::geometry::rotation::{angle_between_deg, rotation_from_vector, rotation_to_vector};
use crate::parallel::map_on_cores;

/// Which side of its parent joint a joint is on, along the camera's line of sight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DepthOrder {
    Nearer,
    Farther,
}

/// One clicked joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointObservation {
    pub point_in_image: Point2<f64>,
    /// The click's uncertainty in pixels (larger for an occluded, guessed joint).
    pub sigma_px: f64,
    pub depth: Option<DepthOrder>,
}

/// Everything known of one actor in one key-frame.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyframeObservations {
    pub frame: u64,
    pub camera: PinholeCamera,
    /// Indexed by [`Joint::index`]; `None` where not marked.
    pub joints: [Option<JointObservation>; Joint::COUNT],
}

/// Priors of the fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitSettings {
    /// The actor's known stature, if any.
    pub stature_m: Option<f64>,
    /// Iterations of each bundle adjustment.
    pub max_iterations: usize,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            stature_m: None,
            max_iterations: 30,
        }
    }
}

/// The fitted pose of one key-frame.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyframeFit {
    pub frame: u64,
    pub pose: Pose,
    /// Bones whose mirror side was settled without a hint, both sides being plausible.
    pub guessed: Vec<Bone>,
    /// Image distance between each projected joint and its click (None where unmarked).
    pub reprojection_px: [Option<f64>; Joint::COUNT],
}

/// The fit of one actor over all its key-frames.
#[derive(Debug, Clone, PartialEq)]
pub struct ActorFit {
    pub lengths: BoneLengths,
    pub stature_m: f64,
    pub keyframes: Vec<KeyframeFit>,
}

/// Why an actor could not be fitted.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FitError {
    #[error("no key-frame has joints of this actor")]
    NoKeyframes,
    #[error(
        "key-frame {frame}: too few trunk joints to place the body ({found} of pelvis, hips, shoulders, neck, head; at least 4 are needed, or a neighbouring key-frame)"
    )]
    TooFewTrunkJoints { frame: u64, found: usize },
    #[error("key-frame {frame}: the fit did not give a finite pose")]
    NotFinite { frame: u64 },
}

const DEFAULT_STATURE_M: f64 = 1.70;
const POSE_PARAMETERS: usize = 9 + 3 * 15;
/// Global parameters: ln of each bone length, then ln stature.
const GLOBAL_PARAMETERS: usize = Bone::COUNT + 1;

/// Writes a pose as parameters: pelvis position, pelvis and chest rotation vectors, then the
/// 15 free directions (not normalized in the solver; a gauge residual keeps them unit).
fn pose_to_parameters(pose: &Pose, out: &mut [f64]) {
    out[0..3].copy_from_slice(pose.pelvis_position.coords.as_slice());
    out[3..6].copy_from_slice(rotation_to_vector(&pose.pelvis).as_slice());
    out[6..9].copy_from_slice(rotation_to_vector(&pose.chest).as_slice());
    for (i, d) in pose.free_directions.iter().enumerate() {
        out[9 + 3 * i..12 + 3 * i].copy_from_slice(d.as_slice());
    }
}

fn pose_from_parameters(p: &[f64]) -> Pose {
    let v = |i: usize| Vector3::new(p[i], p[i + 1], p[i + 2]);
    let free_directions = std::array::from_fn(|i| {
        let d = v(9 + 3 * i);
        d.try_normalize(1e-12).unwrap_or_else(|| -Vector3::z())
    });
    Pose {
        pelvis_position: Point3::from(v(0)),
        pelvis: rotation_from_vector(&v(3)),
        chest: rotation_from_vector(&v(6)),
        free_directions,
    }
}

fn lengths_from_parameters(global: &[f64]) -> BoneLengths {
    BoneLengths(std::array::from_fn(|i| global[i].exp()))
}

/// Residuals of one key-frame that depend on the pose and the lengths: reprojection (in
/// σ units), depth hints, the floor and the foot contact.
const fn observation_residual_count() -> usize {
    2 * Joint::COUNT + Joint::COUNT + Joint::COUNT + 1
}

fn observation_residuals(
    pose: &Pose,
    lengths: &BoneLengths,
    stature: f64,
    observations: &KeyframeObservations,
    out: &mut [f64],
) {
    let joints = pose.joint_positions(lengths);
    let camera = &observations.camera;
    out.fill(0.0);
    for (i, observed) in observations.joints.iter().enumerate() {
        let Some(observed) = observed else { continue };
        let p = camera.point_in_camera(&joints[i]);
        let z = p.z.max(0.05);
        let u = camera.fx() * p.x / z + camera.principal_point.x;
        let v = camera.fy() * p.y / z + camera.principal_point.y;
        // In square pixels (x times the pixel aspect): the user clicks on the frame shown
        // at its true shape, so the click noise is the same across as down.
        out[2 * i] = (u - observed.point_in_image.x) * camera.pixel_aspect / observed.sigma_px;
        out[2 * i + 1] = (v - observed.point_in_image.y) / observed.sigma_px;
        // Depth hint against the parent joint, with a 2 cm margin.
        if let (Some(order), Some(bone)) = (observed.depth, Bone::ending_at(Joint::ALL[i])) {
            let parent = bone.joints().0;
            let parent_depth = camera.point_in_camera(&joints[parent.index()]).z;
            let difference = p.z - parent_depth;
            let violation = match order {
                DepthOrder::Nearer => difference + HINT_MARGIN_M,
                DepthOrder::Farther => HINT_MARGIN_M - difference,
            };
            out[2 * Joint::COUNT + i] = HINT_WEIGHT * smooth_hinge(violation / HINT_MARGIN_M);
        }
    }
    // No joint below the floor (1 cm scale).
    for (i, joint) in joints.iter().enumerate() {
        out[3 * Joint::COUNT + i] = smooth_hinge(-joint.z / FLOOR_SCALE_M);
    }
    // The lower ankle at its standing height above the floor: a soft minimum, robust (Huber beyond 3σ) so
    // that a jump, which the shared bone lengths place, may leave the floor.
    let ankle_height = ANKLE_HEIGHT_FRACTION * stature;
    // Ankles only: a toe's depth is ill-conditioned when the foot points at the camera, and
    // pulling it down to the floor along its ray stretched the feet (measured on the lab
    // clip: 422 -> 232 mm MPJPE); the toes are still kept above the floor.
    let heights = [
        joints[Joint::LeftAnkle.index()].z - ankle_height,
        joints[Joint::RightAnkle.index()].z - ankle_height,
    ];
    let low = heights.iter().copied().fold(f64::INFINITY, f64::min);
    let soft_min = low
        - CONTACT_TEMPERATURE
            * heights
                .iter()
                .map(|h| (-(h - low) / CONTACT_TEMPERATURE).exp())
                .sum::<f64>()
                .ln();
    out[4 * Joint::COUNT] = huber(soft_min / CONTACT_SIGMA);
}

/// A depth hint's margin (m): the joint at least this much nearer or farther than its parent.
const HINT_MARGIN_M: f64 = 0.02;
/// The weight of a depth hint's violation.
const HINT_WEIGHT: f64 = 10.0;
/// The scale of the below-the-floor penalty (m).
const FLOOR_SCALE_M: f64 = 0.01;
/// The soft minimum's temperature over the ankles' heights (m).
const CONTACT_TEMPERATURE: f64 = 0.002;
/// The contact residual's scale (m).
const CONTACT_SIGMA: f64 = 0.03;

/// Where the globals are in an observation block's local parameters: read from them
/// (the bundle adjustment: 19 globals, then the pose), or fixed (a key-frame alone: the pose).
#[derive(Debug, Clone, Copy)]
enum Globals {
    Free,
    Fixed(BoneLengths, f64),
}

/// [`observation_residuals`] and, when `jacobian` is not empty, their derivatives (row-major)
/// with respect to the block's local parameters, by the chain rule through the forward
/// kinematics (each joint is the pelvis plus a sum of bones, each `length × direction`; the
/// two rotation vectors' derivatives are taken by central differences of the rotation alone).
/// The numeric Jacobian of the whole block took 146 evaluations of the body.
fn observation_block(
    local: &[f64],
    globals: Globals,
    observations: &KeyframeObservations,
    out: &mut [f64],
    jacobian: &mut [f64],
) {
    let (lengths, stature, pose_at) = match globals {
        Globals::Free => (
            lengths_from_parameters(&local[..GLOBAL_PARAMETERS]),
            local[Bone::COUNT].exp(),
            GLOBAL_PARAMETERS,
        ),
        Globals::Fixed(lengths, stature) => (lengths, stature, 0),
    };
    let pose_parameters = &local[pose_at..pose_at + POSE_PARAMETERS];
    let pose = pose_from_parameters(pose_parameters);
    observation_residuals(&pose, &lengths, stature, observations, out);
    if jacobian.is_empty() {
        return;
    }
    let k = local.len();
    let m = observation_residual_count();
    jacobian[..m * k].fill(0.0);

    // d(joint)/d(parameter) for every joint: 3 rows of k.
    let mut d_joint = vec![[0.0f64; 3]; Joint::COUNT * k];
    let at = |joint: usize, parameter: usize| joint * k + parameter;
    for joint in 0..Joint::COUNT {
        for axis in 0..3 {
            d_joint[at(joint, pose_at + axis)][axis] = 1.0;
        }
    }
    // The derivatives of R(v)·a for the pelvis and chest rotation vectors.
    let rotation_derivatives = |first: usize| -> [nalgebra::Matrix3<f64>; 3] {
        let v = Vector3::new(
            pose_parameters[first],
            pose_parameters[first + 1],
            pose_parameters[first + 2],
        );
        std::array::from_fn(|i| {
            let h = 1e-6 * v[i].abs().max(1.0);
            let mut plus = v;
            plus[i] += h;
            let mut minus = v;
            minus[i] -= h;
            (rotation_from_vector(&plus).into_inner() - rotation_from_vector(&minus).into_inner())
                / (2.0 * h)
        })
    };
    let d_pelvis = rotation_derivatives(3);
    let d_chest = rotation_derivatives(6);
    for bone in Bone::ALL {
        let (parent, child) = bone.joints();
        let (parent, child) = (parent.index(), child.index());
        for parameter in 0..k {
            d_joint[at(child, parameter)] = d_joint[at(parent, parameter)];
        }
        let length = lengths.get(bone);
        let direction = pose.direction(bone);
        let mut add = |parameter: usize, d: Vector3<f64>| {
            let entry = &mut d_joint[at(child, parameter)];
            for axis in 0..3 {
                entry[axis] += d[axis];
            }
        };
        if matches!(globals, Globals::Free) {
            add(bone.index(), direction * length);
        }
        match bone {
            Bone::LeftPelvis | Bone::RightPelvis => {
                for (i, d) in d_pelvis.iter().enumerate() {
                    add(pose_at + 3 + i, d * bone.rest_direction() * length);
                }
            }
            Bone::Trunk => {
                for (i, d) in d_chest.iter().enumerate() {
                    add(pose_at + 6 + i, d * Vector3::z() * length);
                }
            }
            _ => {
                let offset = pose_at + direction_offset(bone);
                let raw = Vector3::new(local[offset], local[offset + 1], local[offset + 2]);
                let norm = raw.norm();
                if norm > 1e-12 {
                    // d(raw/|raw|) = (I − n·nᵀ)/|raw|.
                    let projector = (nalgebra::Matrix3::identity()
                        - direction * direction.transpose())
                        * (length / norm);
                    for i in 0..3 {
                        add(offset + i, projector.column(i).into_owned());
                    }
                }
            }
        }
    }
    let d_of = |joint: usize, parameter: usize| -> Vector3<f64> {
        let d = d_joint[at(joint, parameter)];
        Vector3::new(d[0], d[1], d[2])
    };

    let joints = pose.joint_positions(&lengths);
    let camera = &observations.camera;
    let rotation = camera.rotation.matrix();
    let row = |i: usize| -> Vector3<f64> { rotation.row(i).transpose() };
    let (row_x, row_y, row_z) = (row(0), row(1), row(2));
    for (i, observed) in observations.joints.iter().enumerate() {
        let Some(observed) = observed else { continue };
        let p = camera.point_in_camera(&joints[i]);
        let (z, z_free) = if p.z > 0.05 {
            (p.z, true)
        } else {
            (0.05, false)
        };
        // (Residuals in square pixels: fx times the pixel aspect is fy.)
        let (scale_u, scale_v) = (
            camera.fx() * camera.pixel_aspect / (z * observed.sigma_px),
            camera.fy() / (z * observed.sigma_px),
        );
        // du/dp_world and dv/dp_world.
        let (du, dv) = if z_free {
            (
                (row_x - row_z * (p.x / z)) * scale_u,
                (row_y - row_z * (p.y / z)) * scale_v,
            )
        } else {
            (row_x * scale_u, row_y * scale_v)
        };
        for parameter in 0..k {
            let d = d_of(i, parameter);
            jacobian[(2 * i) * k + parameter] = du.dot(&d);
            jacobian[(2 * i + 1) * k + parameter] = dv.dot(&d);
        }
        if let (Some(order), Some(bone)) = (observed.depth, Bone::ending_at(Joint::ALL[i])) {
            let parent = bone.joints().0.index();
            let parent_depth = camera.point_in_camera(&joints[parent]).z;
            let difference = p.z - parent_depth;
            let (violation, sign) = match order {
                DepthOrder::Nearer => (difference + HINT_MARGIN_M, 1.0),
                DepthOrder::Farther => (HINT_MARGIN_M - difference, -1.0),
            };
            let slope =
                HINT_WEIGHT * smooth_hinge_slope(violation / HINT_MARGIN_M) * sign / HINT_MARGIN_M;
            if slope != 0.0 {
                let r = 2 * Joint::COUNT + i;
                for parameter in 0..k {
                    let d = d_of(i, parameter) - d_of(parent, parameter);
                    jacobian[r * k + parameter] = slope * row_z.dot(&d);
                }
            }
        }
    }
    for (i, joint) in joints.iter().enumerate() {
        let slope = -smooth_hinge_slope(-joint.z / FLOOR_SCALE_M) / FLOOR_SCALE_M;
        if slope != 0.0 {
            let r = 3 * Joint::COUNT + i;
            for parameter in 0..k {
                jacobian[r * k + parameter] = slope * d_joint[at(i, parameter)][2];
            }
        }
    }
    // The ankle contact: a soft minimum of the two ankles' heights, Huber-robust.
    let ankle_height = ANKLE_HEIGHT_FRACTION * stature;
    let ankles = [Joint::LeftAnkle.index(), Joint::RightAnkle.index()];
    let heights = ankles.map(|a| joints[a].z - ankle_height);
    let low = heights[0].min(heights[1]);
    let weights = heights.map(|h| (-(h - low) / CONTACT_TEMPERATURE).exp());
    let total: f64 = weights.iter().sum();
    let soft_min = low - CONTACT_TEMPERATURE * total.ln();
    let slope = huber_slope(soft_min / CONTACT_SIGMA) / CONTACT_SIGMA;
    let r = 4 * Joint::COUNT;
    for parameter in 0..k {
        jacobian[r * k + parameter] = slope
            * ankles
                .iter()
                .zip(weights)
                .map(|(a, w)| w / total * d_joint[at(*a, parameter)][2])
                .sum::<f64>();
    }
    if matches!(globals, Globals::Free) {
        // d(ankle height)/d(ln stature) = ankle height.
        jacobian[r * k + Bone::COUNT] -= slope * ankle_height;
    }
}

/// The derivative of [`smooth_hinge`].
fn smooth_hinge_slope(x: f64) -> f64 {
    x.clamp(0.0, 1.0)
}

/// The derivative of [`huber`].
fn huber_slope(r: f64) -> f64 {
    if r.abs() <= HUBER_K {
        1.0
    } else {
        HUBER_K / (2.0 * HUBER_K * r.abs() - HUBER_K * HUBER_K).sqrt()
    }
}

/// max(0, x) with its corner rounded (quadratic over 0..1, then linear): 0 inside the
/// constraint, and smooth, so that Levenberg–Marquardt's linear model sees a constraint
/// tighten as a step approaches it instead of meeting a corner.
pub(crate) fn smooth_hinge(x: f64) -> f64 {
    const WIDTH: f64 = 1.0;
    if x <= 0.0 {
        0.0
    } else if x < WIDTH {
        x * x / (2.0 * WIDTH)
    } else {
        x - WIDTH / 2.0
    }
}

/// Quadratic cost up to 3σ, linear beyond.
fn huber(r: f64) -> f64 {
    if r.abs() <= HUBER_K {
        r
    } else {
        r.signum() * (2.0 * HUBER_K * r.abs() - HUBER_K * HUBER_K).sqrt()
    }
}

const HUBER_K: f64 = 3.0;

/// Standard deviation of ln(bone length) around the default proportions of the stature.
const PROPORTION_SIGMA: f64 = 0.15;

/// Priors on the lengths and the stature (globals only).
fn length_prior_residuals(global: &[f64], settings: &FitSettings, out: &mut [f64]) {
    let ln_stature = global[Bone::COUNT];
    let mut k = 0;
    for bone in Bone::ALL {
        out[k] =
            (global[bone.index()] - (bone.stature_fraction().ln() + ln_stature)) / PROPORTION_SIGMA;
        k += 1;
    }
    for bone in Bone::ALL {
        let mirror = bone.mirror();
        if mirror.index() > bone.index() {
            out[k] = (global[bone.index()] - global[mirror.index()]) / 0.03;
            k += 1;
        }
    }
    out[k] = match settings.stature_m {
        Some(h) => (ln_stature - h.ln()) / 0.02,
        None => (ln_stature - DEFAULT_STATURE_M.ln()) / 0.12,
    };
}

const LENGTH_PRIOR_RESIDUALS: usize = Bone::COUNT + 8 + 1;

/// Limits, the unit-direction gauge and the pose priors (pose only), in one piece: the cost
/// breakdown's reference; the solver evaluates the same residuals split by
/// [`add_pose_only_blocks`]. Laid out as the limits, the 15 gauges, the spine, the two
/// clavicles, the two ankles.
fn pose_only_residuals(p: &[f64], out: &mut [f64]) {
    let pose = pose_from_parameters(p);
    limit_residuals(&pose, &mut out[..LIMIT_RESIDUALS]);
    for i in 0..15 {
        let d = Vector3::new(p[9 + 3 * i], p[10 + 3 * i], p[11 + 3 * i]);
        out[LIMIT_RESIDUALS + i] = (d.norm() - 1.0) * 10.0;
    }
    let priors = &mut out[LIMIT_RESIDUALS + 15..];
    // A weak prior that the spine is not bent or twisted (the trunk's length is otherwise
    // free to slide the neck along its line of sight).
    priors[0] = angle_between_deg(&pose.pelvis, &pose.chest) / SPINE_SIGMA_DEG;
    // The clavicles stay near their rest direction in the chest (they move ±20° or so).
    for (slot, bone) in [(1, Bone::LeftClavicle), (2, Bone::RightClavicle)] {
        let angle = clavicle_angle_deg(&pose.chest, &pose.direction(bone), bone);
        priors[slot] = angle / CLAVICLE_SIGMA_DEG;
    }
    for (slot, side) in [(3, Side::Left), (4, Side::Right)] {
        let [_, shank, foot] = side.leg();
        priors[slot] = ankle_prior_residual(&pose.direction(shank), &pose.direction(foot));
    }
}

const POSE_ONLY_RESIDUALS: usize = LIMIT_RESIDUALS + 15 + 5;
const CLAVICLE_SIGMA_DEG: f64 = 20.0;
const SPINE_SIGMA_DEG: f64 = 30.0;

/// The ankle's prior: the angle between the shank and the foot (ankle to the ball of the
/// foot) near 90° (σ 15°). The foot is the shortest clicked segment after the hand and its
/// depth is the least observed: without the prior its direction was 25° off on the 11 BVH
/// takes, with it 20° (mean segment direction 17.39° -> 16.46°, the lab's 4 cameras 206.9
/// -> 201.8 mm). The centre was chosen among 70°, 80°, 90° and 100° on both (the angle in
/// the CMU takes has a median of 87-100°; 70° is the rest pose's, lab 217.6 mm).
const ANKLE_NEUTRAL_DEG: f64 = 90.0;
const ANKLE_SIGMA_DEG: f64 = 15.0;

fn ankle_prior_residual(shank: &Vector3<f64>, foot: &Vector3<f64>) -> f64 {
    (angle_deg(shank, foot) - ANKLE_NEUTRAL_DEG) / ANKLE_SIGMA_DEG
}

/// Where a bone's free direction sits in a pose's parameters.
fn direction_offset(bone: Bone) -> usize {
    9 + 3 * Bone::FREE.iter().position(|b| *b == bone).unwrap_or(0)
}

/// A free direction read from local parameters, normalized as [`pose_from_parameters`] does.
fn unit_direction(p: &[f64]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
        .try_normalize(1e-12)
        .unwrap_or_else(|| -Vector3::z())
}

/// The residuals of [`pose_only_residuals`] as separate blocks, each reading only the bones
/// it judges: the trunk (pelvis and chest), the head, each clavicle, each arm, each leg.
/// The same sum of squares, but each block's numeric Jacobian perturbs 6 to 12 parameters
/// instead of the pose's 54 (measured: the single block was 38 % of the fit's time).
fn add_pose_only_blocks(problem: &mut LeastSquaresProblem<'_>, offset: usize) {
    let rotation = |p: &[f64]| rotation_from_vector(&Vector3::new(p[0], p[1], p[2]));
    let with_directions = |first: Vec<usize>, bones: &[Bone]| {
        let mut indices: Vec<usize> = first.iter().map(|i| offset + i).collect();
        for bone in bones {
            let d = offset + direction_offset(*bone);
            indices.extend(d..d + 3);
        }
        indices
    };
    // Each free direction's unit gauge, with its derivative 10·d/|d|.
    for bone in Bone::FREE {
        problem.add_block_with_jacobian(with_directions(Vec::new(), &[bone]), 1, |p, r, j| {
            let d = Vector3::new(p[0], p[1], p[2]);
            let norm = d.norm();
            r[0] = (norm - 1.0) * 10.0;
            if !j.is_empty() {
                let slope = if norm > 1e-12 {
                    d * (10.0 / norm)
                } else {
                    Vector3::zeros()
                };
                j[..3].copy_from_slice(slope.as_slice());
            }
        });
    }
    problem.add_hinge_block(with_directions((3..9).collect(), &[]), 3, move |p, r| {
        let (pelvis, chest) = (rotation(&p[0..3]), rotation(&p[3..6]));
        r.copy_from_slice(&trunk_limit_residuals(&pelvis, &chest));
    });
    // A weak prior that the spine is not bent or twisted (the trunk's length is otherwise
    // free to slide the neck along its line of sight).
    problem.add_block(with_directions((3..9).collect(), &[]), 1, move |p, r| {
        r[0] = angle_between_deg(&rotation(&p[0..3]), &rotation(&p[3..6])) / SPINE_SIGMA_DEG;
    });
    problem.add_hinge_block(
        with_directions((6..9).collect(), &[Bone::Head]),
        1,
        move |p, r| {
            let head = unit_direction(&p[3..6]);
            r[0] = head_limit_residual(&rotation(&p[0..3]), &head);
        },
    );
    // The clavicles stay near their rest direction in the chest (they move ±20° or so).
    for bone in [Bone::LeftClavicle, Bone::RightClavicle] {
        problem.add_block(
            with_directions((6..9).collect(), &[bone]),
            1,
            move |p, r| {
                let clavicle = unit_direction(&p[3..6]);
                r[0] =
                    clavicle_angle_deg(&rotation(&p[0..3]), &clavicle, bone) / CLAVICLE_SIGMA_DEG;
            },
        );
    }
    for side in [Side::Left, Side::Right] {
        let three = |p: &[f64]| [3, 6, 9].map(|at| unit_direction(&p[at..at + 3]));
        let arm = side.arm();
        problem.add_hinge_block(with_directions((6..9).collect(), &arm), 3, move |p, r| {
            let [upper, fore, hand] = three(p);
            r.copy_from_slice(&arm_limit_residuals(
                &rotation(&p[0..3]),
                &upper,
                &fore,
                &hand,
            ));
        });
        let leg = side.leg();
        problem.add_hinge_block(with_directions((3..6).collect(), &leg), 5, move |p, r| {
            let [thigh, shank, foot] = three(p);
            r.copy_from_slice(&leg_limit_residuals(
                side,
                &rotation(&p[0..3]),
                &thigh,
                &shank,
                &foot,
            ));
        });
        let [_, shank, foot] = leg;
        problem.add_block(
            with_directions(Vec::new(), &[shank, foot]),
            1,
            move |p, r| {
                let shank = unit_direction(&p[0..3]);
                let foot = unit_direction(&p[3..6]);
                r[0] = ankle_prior_residual(&shank, &foot);
            },
        );
    }
}

/// The angle between a clavicle's direction in the chest frame and its rest direction.
fn clavicle_angle_deg(chest: &Rotation3<f64>, clavicle: &Vector3<f64>, bone: Bone) -> f64 {
    angle_deg(&(chest.inverse() * clavicle), &bone.rest_direction())
}

/// Adds one key-frame's residual blocks; its pose parameters start at `offset`, the globals
/// at 0 (or are fixed to `fixed_global` when that is given).
fn add_keyframe_blocks<'a>(
    problem: &mut LeastSquaresProblem<'a>,
    observations: &'a KeyframeObservations,
    offset: usize,
    fixed_global: Option<&'a [f64]>,
) {
    let pose_indices: Vec<usize> = (offset..offset + POSE_PARAMETERS).collect();
    let (indices, globals) = match fixed_global {
        None => {
            let mut indices: Vec<usize> = (0..GLOBAL_PARAMETERS).collect();
            indices.extend(&pose_indices);
            (indices, Globals::Free)
        }
        Some(global) => (
            pose_indices,
            Globals::Fixed(lengths_from_parameters(global), global[Bone::COUNT].exp()),
        ),
    };
    problem.add_block_with_jacobian(
        indices,
        observation_residual_count(),
        move |p, r, jacobian| observation_block(p, globals, observations, r, jacobian),
    );
    add_pose_only_blocks(problem, offset);
}

/// Places a bone's child on its ray at the bone's length from `parent`: the two mirror
/// candidates (nearer first), or the single closest direction when the ray misses the sphere.
fn ray_sphere_directions(
    camera: &PinholeCamera,
    parent: &Point3<f64>,
    length: f64,
    child_in_image: &Point2<f64>,
) -> (Vector3<f64>, Option<Vector3<f64>>) {
    let centre = camera.centre_in_world();
    let ray = camera.ray_in_world(child_in_image);
    let to_parent = parent - centre;
    let along = ray.dot(&to_parent);
    let discriminant = along * along - (to_parent.norm_squared() - length * length);
    let direction = |depth: f64| {
        let point = centre + ray * depth;
        (point - parent)
            .try_normalize(1e-12)
            .unwrap_or_else(|| -Vector3::z())
    };
    if discriminant <= 0.0 {
        return (direction(along), None);
    }
    let root = discriminant.sqrt();
    (direction(along - root), Some(direction(along + root)))
}

fn limit_cost(pose: &Pose) -> f64 {
    let mut r = [0.0; LIMIT_RESIDUALS];
    limit_residuals(pose, &mut r);
    r.iter().map(|v| v * v).sum()
}

/// The trunk joints and their positions in the trunk's own frame (pelvis and chest aligned).
fn trunk_model(lengths: &BoneLengths) -> Vec<(Joint, Point3<f64>)> {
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

/// Candidate trunk placements (`world_from_trunk`, pelvis position) for a key-frame.
fn trunk_candidates(
    observations: &KeyframeObservations,
    lengths: &BoneLengths,
) -> Vec<(Rotation3<f64>, Point3<f64>)> {
    let camera = &observations.camera;
    let (mut model, mut image) = (Vec::new(), Vec::new());
    for (joint, point) in trunk_model(lengths) {
        if let Some(observed) = &observations.joints[joint.index()] {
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
const LIMB_BONES: [Bone; 15] = [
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
    let camera = &observations.camera;
    let mut guessed = Vec::new();
    for bone in LIMB_BONES {
        let (parent, child) = bone.joints();
        let Some(observed) = &observations.joints[child.index()] else {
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
                if (limit_near - limit_far).abs() > 0.25 {
                    if limit_near < limit_far { near } else { far }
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

fn global_parameters(lengths: &BoneLengths, stature: f64) -> Vec<f64> {
    let mut global: Vec<f64> = lengths.0.iter().map(|l| l.ln()).collect();
    global.push(stature.ln());
    global
}

/// Refines one key-frame's pose with the lengths fixed; returns the pose and its cost.
fn refine_keyframe(
    observations: &KeyframeObservations,
    global: &[f64],
    pose: &Pose,
    iterations: usize,
) -> (Pose, f64) {
    let mut x = vec![0.0; POSE_PARAMETERS];
    pose_to_parameters(pose, &mut x);
    let mut problem = LeastSquaresProblem::new(POSE_PARAMETERS);
    add_keyframe_blocks(&mut problem, observations, 0, Some(global));
    let report = problem.solve(
        &mut x,
        &SolverOptions {
            max_iterations: iterations,
            ..SolverOptions::default()
        },
    );
    (pose_from_parameters(&x), report.final_cost)
}

/// The best initial pose of a key-frame over its trunk candidates.
fn initial_pose(
    observations: &KeyframeObservations,
    global: &[f64],
    previous: Option<&Pose>,
) -> Option<(Pose, Vec<Bone>)> {
    let lengths = lengths_from_parameters(global);
    let mut candidates = trunk_candidates(observations, &lengths);
    if candidates.is_empty() {
        let previous = previous?;
        candidates.push((previous.pelvis, previous.pelvis_position));
    }
    candidates
        .into_iter()
        .map(|trunk| {
            let (pose, guessed) = place_limbs(observations, &lengths, trunk, previous);
            let (refined, cost) = refine_keyframe(observations, global, &pose, 8);
            (refined, guessed, cost)
        })
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .map(|(pose, guessed, _)| (pose, guessed))
}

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

/// Bundle adjustment of every key-frame's pose and the globals.
fn bundle_adjust(
    observations: &[KeyframeObservations],
    global: &mut [f64],
    poses: &mut [Pose],
    settings: &FitSettings,
) {
    let n = observations.len();
    let mut x = global.to_vec();
    x.resize(GLOBAL_PARAMETERS + n * POSE_PARAMETERS, 0.0);
    for (k, pose) in poses.iter().enumerate() {
        let offset = GLOBAL_PARAMETERS + k * POSE_PARAMETERS;
        pose_to_parameters(pose, &mut x[offset..offset + POSE_PARAMETERS]);
    }
    let mut problem = LeastSquaresProblem::new(x.len());
    let settings_copy = *settings;
    problem.add_block(
        (0..GLOBAL_PARAMETERS).collect(),
        LENGTH_PRIOR_RESIDUALS,
        move |p, r| length_prior_residuals(p, &settings_copy, r),
    );
    let mut groups = Vec::with_capacity(n);
    for (k, observation) in observations.iter().enumerate() {
        let offset = GLOBAL_PARAMETERS + k * POSE_PARAMETERS;
        add_keyframe_blocks(&mut problem, observation, offset, None);
        groups.push(offset..offset + POSE_PARAMETERS);
    }
    let layout = GroupLayout {
        global: GLOBAL_PARAMETERS,
        groups,
    };
    problem.solve_grouped(
        &mut x,
        &layout,
        &SolverOptions {
            max_iterations: settings.max_iterations,
            ..SolverOptions::default()
        },
    );
    global.copy_from_slice(&x[..GLOBAL_PARAMETERS]);
    for (k, pose) in poses.iter_mut().enumerate() {
        let offset = GLOBAL_PARAMETERS + k * POSE_PARAMETERS;
        *pose = pose_from_parameters(&x[offset..offset + POSE_PARAMETERS]);
    }
}

fn reprojection_errors(
    pose: &Pose,
    lengths: &BoneLengths,
    observations: &KeyframeObservations,
) -> [Option<f64>; Joint::COUNT] {
    let joints = pose.joint_positions(lengths);
    std::array::from_fn(|i| {
        let observed = observations.joints[i].as_ref()?;
        let projected = observations.camera.project(&joints[i])?;
        Some((projected - observed.point_in_image).norm())
    })
}

/// Fits one actor over its key-frames (any order; they are fitted in time order).
pub fn fit_actor(
    observations: &[KeyframeObservations],
    settings: &FitSettings,
) -> Result<ActorFit, FitError> {
    fit_actor_with(observations, settings, &FitExperiment::default())
}

/// Departures from the normal fit, for experiments that take the fit apart (e.g. starting
/// from a capture's own lengths and poses to see whether the cost's minimum is right).
#[derive(Debug, Clone, Default)]
pub struct FitExperiment {
    /// Start from these bone lengths and stature instead of the default proportions.
    pub start_lengths: Option<(BoneLengths, f64)>,
    /// Keep the lengths (and stature) where they start.
    pub fixed_lengths: bool,
    /// Start from these poses (one per key-frame, in time order) instead of placing them.
    pub start_poses: Option<Vec<Pose>>,
    /// Skip the pass that tries every bone on its other side.
    pub no_flips: bool,
}

/// The bundle adjustment's total cost at the given lengths, stature and poses (one per
/// key-frame, in time order).
pub fn total_cost(
    observations: &[KeyframeObservations],
    settings: &FitSettings,
    lengths: &BoneLengths,
    stature: f64,
    poses: &[Pose],
) -> f64 {
    let mut ordered: Vec<&KeyframeObservations> = observations.iter().collect();
    ordered.sort_by_key(|o| o.frame);
    let global = global_parameters(lengths, stature);
    let mut priors = [0.0; LENGTH_PRIOR_RESIDUALS];
    length_prior_residuals(&global, settings, &mut priors);
    let mut total: f64 = priors.iter().map(|r| r * r).sum();
    for (observation, pose) in ordered.into_iter().zip(poses) {
        let mut problem = LeastSquaresProblem::new(POSE_PARAMETERS);
        add_keyframe_blocks(&mut problem, observation, 0, Some(&global));
        let mut x = vec![0.0; POSE_PARAMETERS];
        pose_to_parameters(pose, &mut x);
        total += problem.cost(&x);
    }
    total
}

/// The bundle adjustment's cost split by kind: reprojection, depth hints, below the floor,
/// ankle contact, joint limits, spine, clavicles, the direction gauge, the length priors,
/// the ankles' prior.
pub fn cost_breakdown(
    observations: &[KeyframeObservations],
    settings: &FitSettings,
    lengths: &BoneLengths,
    stature: f64,
    poses: &[Pose],
) -> [f64; 10] {
    let mut ordered: Vec<&KeyframeObservations> = observations.iter().collect();
    ordered.sort_by_key(|o| o.frame);
    let global = global_parameters(lengths, stature);
    let mut out = [0.0; 10];
    let mut priors = [0.0; LENGTH_PRIOR_RESIDUALS];
    length_prior_residuals(&global, settings, &mut priors);
    out[8] = priors.iter().map(|r| r * r).sum();
    for (observation, pose) in ordered.into_iter().zip(poses) {
        let mut r = vec![0.0; observation_residual_count()];
        observation_residuals(pose, lengths, stature, observation, &mut r);
        let sq = |s: &[f64]| s.iter().map(|v| v * v).sum::<f64>();
        out[0] += sq(&r[..2 * Joint::COUNT]);
        out[1] += sq(&r[2 * Joint::COUNT..3 * Joint::COUNT]);
        out[2] += sq(&r[3 * Joint::COUNT..4 * Joint::COUNT]);
        out[3] += sq(&r[4 * Joint::COUNT..]);
        let mut x = vec![0.0; POSE_PARAMETERS];
        pose_to_parameters(pose, &mut x);
        let mut q = vec![0.0; POSE_ONLY_RESIDUALS];
        pose_only_residuals(&x, &mut q);
        out[4] += sq(&q[..LIMIT_RESIDUALS]);
        let first_prior = LIMIT_RESIDUALS + 15;
        out[5] += sq(&q[first_prior..first_prior + 1]);
        out[6] += sq(&q[first_prior + 1..first_prior + 3]);
        out[7] += sq(&q[LIMIT_RESIDUALS..first_prior]);
        out[9] += sq(&q[first_prior + 3..]);
    }
    out
}

/// Bundle adjustment, or with the lengths fixed each key-frame's refinement alone.
fn adjust(
    observations: &[KeyframeObservations],
    global: &mut [f64],
    poses: &mut [Pose],
    settings: &FitSettings,
    fixed_lengths: bool,
) {
    if fixed_lengths {
        for (observation, pose) in observations.iter().zip(poses.iter_mut()) {
            *pose = refine_keyframe(observation, global, pose, settings.max_iterations).0;
        }
    } else {
        bundle_adjust(observations, global, poses, settings);
    }
}

/// Tries the mirror side of the trunk and of every limb bone of one key-frame's pose, each
/// refined with the lengths fixed, and keeps what lowers the cost; whether anything changed.
fn try_mirrors(
    observation: &KeyframeObservations,
    global: &[f64],
    lengths: &BoneLengths,
    pose: &mut Pose,
) -> bool {
    let mut changed = false;
    let (_, mut best_cost) = refine_keyframe(observation, global, pose, 0);
    // The trunk's mirrors first (the trunk is nearly planar, so its lean in depth is
    // the weakest part of the EPnP placement), kept only when they lower the cost by a
    // clear margin: measured on the 11 BVH takes 274 -> 257 mm MPJPE, 18.1° -> 17.4°;
    // without the margin 260 mm, but camera 2 of the lab clip went 174 -> 196 mm.
    for flipped in mirrored_trunk(pose, lengths, &observation.camera) {
        let (candidate, cost) = refine_keyframe(observation, global, &flipped, 10);
        if cost < best_cost - TRUNK_FLIP_MARGIN {
            *pose = candidate;
            best_cost = cost;
            changed = true;
        }
    }
    // Every bone, not only the guessed ones: after the bundle adjustment has moved the
    // lengths, a side chosen by the limits or by continuity can be the wrong one too
    // (measured: 173 -> 140 mm MPJPE on three CMU takes, at twice the time).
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
        let (candidate, cost) = refine_keyframe(observation, global, &flipped, 10);
        if cost < best_cost {
            *pose = candidate;
            best_cost = cost;
            changed = true;
        }
    }
    changed
}

/// [`fit_actor`] with the departures of `experiment`.
pub fn fit_actor_with(
    observations: &[KeyframeObservations],
    settings: &FitSettings,
    experiment: &FitExperiment,
) -> Result<ActorFit, FitError> {
    if observations.is_empty() {
        return Err(FitError::NoKeyframes);
    }
    let mut ordered: Vec<&KeyframeObservations> = observations.iter().collect();
    ordered.sort_by_key(|o| o.frame);
    let observations: Vec<KeyframeObservations> = ordered.into_iter().cloned().collect();
    let stature = settings.stature_m.unwrap_or(DEFAULT_STATURE_M);
    let mut global = match &experiment.start_lengths {
        Some((lengths, stature)) => global_parameters(lengths, *stature),
        None => global_parameters(&BoneLengths::for_stature(stature), stature),
    };

    let (mut fitted, guessed) = match &experiment.start_poses {
        Some(poses) if poses.len() == observations.len() => {
            (poses.clone(), vec![Vec::new(); poses.len()])
        }
        _ => initial_poses(&observations, &global)?,
    };

    adjust(
        &observations,
        &mut global,
        &mut fitted,
        settings,
        experiment.fixed_lengths,
    );

    // Try the other side of every bone, key-frame by key-frame: each is independent (the
    // lengths are fixed here), so the key-frames are shared among the cores (the same
    // result as one by one).
    let lengths = lengths_from_parameters(&global);
    let changed = !experiment.no_flips && {
        let tried = map_on_cores(observations.len(), |k| {
            let mut pose = fitted[k];
            let changed = try_mirrors(&observations[k], &global, &lengths, &mut pose);
            (pose, changed)
        });
        let mut any = false;
        for (pose, (tried_pose, changed)) in fitted.iter_mut().zip(tried) {
            *pose = tried_pose;
            any |= changed;
        }
        any
    };
    if changed {
        adjust(
            &observations,
            &mut global,
            &mut fitted,
            settings,
            experiment.fixed_lengths,
        );
    }

    let lengths = lengths_from_parameters(&global);
    let keyframes = observations
        .iter()
        .zip(fitted)
        .zip(guessed)
        .map(|((observation, pose), guessed)| {
            if !(pose.pelvis_position.iter().all(|v| v.is_finite())) {
                return Err(FitError::NotFinite {
                    frame: observation.frame,
                });
            }
            Ok(KeyframeFit {
                frame: observation.frame,
                reprojection_px: reprojection_errors(&pose, &lengths, observation),
                pose,
                guessed,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ActorFit {
        lengths,
        stature_m: global[Bone::COUNT].exp(),
        keyframes,
    })
}

/// Initial poses in time order; a key-frame without enough trunk joints borrows its
/// placement from the previous one (or, for the first, from the next one found).
fn initial_poses(
    observations: &[KeyframeObservations],
    global: &[f64],
) -> Result<(Vec<Pose>, Vec<Vec<Bone>>), FitError> {
    let mut poses: Vec<Option<(Pose, Vec<Bone>)>> = Vec::with_capacity(observations.len());
    let mut previous: Option<Pose> = None;
    for observation in observations {
        let placed = initial_pose(observation, global, previous.as_ref());
        if let Some((pose, _)) = &placed {
            previous = Some(*pose);
        }
        poses.push(placed);
    }
    if let Some(first_found) = poses.iter().position(Option::is_some) {
        for k in (0..first_found).rev() {
            let next = poses[k + 1].as_ref().map(|p| p.0);
            poses[k] = initial_pose(&observations[k], global, next.as_ref());
        }
    }
    let stature = global[Bone::COUNT].exp();
    let mut guessed = Vec::with_capacity(poses.len());
    let mut fitted = Vec::with_capacity(poses.len());
    for (observation, placed) in observations.iter().zip(poses) {
        let Some((pose, bones)) = placed else {
            let found = trunk_model(&BoneLengths::for_stature(stature))
                .iter()
                .filter(|(j, _)| observation.joints[j.index()].is_some())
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

/// Re-fits one key-frame with the actor's lengths fixed (after an edit), starting from its
/// previous pose when there is one.
pub fn refit_keyframe(
    fit: &ActorFit,
    observations: &KeyframeObservations,
    previous: Option<&Pose>,
) -> Option<KeyframeFit> {
    let global = global_parameters(&fit.lengths, fit.stature_m);
    let (pose, guessed) = match previous {
        Some(pose) => (*pose, Vec::new()),
        None => initial_pose(observations, &global, None)?,
    };
    let (pose, _) = refine_keyframe(observations, &global, &pose, 20);
    Some(KeyframeFit {
        frame: observations.frame,
        reprojection_px: reprojection_errors(&pose, &fit.lengths, observations),
        pose,
        guessed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_split_pose_blocks_cost_what_the_single_block_costs() {
        use rand::rngs::SmallRng;
        use rand::{Rng, SeedableRng};
        let mut rng = SmallRng::seed_from_u64(7);
        for _ in 0..200 {
            let mut p = [0.0; POSE_PARAMETERS];
            for (i, v) in p.iter_mut().enumerate() {
                // Rotation vectors up to ~2 rad; directions not quite unit (the gauge).
                *v = if i < 9 {
                    rng.random_range(-1.2..1.2)
                } else {
                    rng.random_range(-1.0..1.0)
                };
            }
            let mut whole = [0.0; POSE_ONLY_RESIDUALS];
            pose_only_residuals(&p, &mut whole);
            let expected: f64 = whole.iter().map(|r| r * r).sum();
            let mut problem = LeastSquaresProblem::new(POSE_PARAMETERS);
            add_pose_only_blocks(&mut problem, 0);
            let split = problem.cost(&p);
            assert!(
                (split - expected).abs() <= 1e-9 * expected.max(1.0),
                "{split} against {expected}"
            );
        }
    }

    #[test]
    fn the_observation_jacobian_matches_central_differences() {
        use rand::rngs::SmallRng;
        use rand::{Rng, SeedableRng};
        let mut rng = SmallRng::seed_from_u64(11);
        let lengths = BoneLengths::for_stature(1.75);
        let mut checked_rows = 0;
        for (k, truth) in synthetic_poses(&lengths).iter().enumerate() {
            let observations = observe(truth, &lengths, k as u64, true);
            // Away from the truth: the hints, the floor and the contact all active somewhere.
            let mut pose_parameters = [0.0; POSE_PARAMETERS];
            pose_to_parameters(truth, &mut pose_parameters);
            for v in pose_parameters.iter_mut() {
                *v += rng.random_range(-0.15..0.15);
            }
            pose_parameters[2] -= 0.05 * k as f64;
            let global: Vec<f64> = global_parameters(&lengths, 1.75)
                .iter()
                .map(|g| g + rng.random_range(-0.1..0.1))
                .collect();
            for globals in [
                Globals::Free,
                Globals::Fixed(lengths_from_parameters(&global), global[Bone::COUNT].exp()),
            ] {
                let mut local: Vec<f64> = match globals {
                    Globals::Free => global.clone(),
                    Globals::Fixed(..) => Vec::new(),
                };
                local.extend_from_slice(&pose_parameters);
                let (m, n) = (observation_residual_count(), local.len());
                let mut residuals = vec![0.0; m];
                let mut analytic = vec![0.0; m * n];
                observation_block(
                    &local,
                    globals,
                    &observations,
                    &mut residuals,
                    &mut analytic,
                );
                let mut plus = vec![0.0; m];
                let mut minus = vec![0.0; m];
                let mut numeric = vec![0.0; m * n];
                for j in 0..n {
                    let h = 1e-6 * local[j].abs().max(1.0);
                    let mut x = local.clone();
                    x[j] += h;
                    observation_block(&x, globals, &observations, &mut plus, &mut []);
                    x[j] -= 2.0 * h;
                    observation_block(&x, globals, &observations, &mut minus, &mut []);
                    for i in 0..m {
                        numeric[i * n + j] = (plus[i] - minus[i]) / (2.0 * h);
                    }
                }
                for i in 0..m {
                    let row = |v: &[f64]| v[i * n..(i + 1) * n].to_vec();
                    let (a, b) = (row(&analytic), row(&numeric));
                    let scale = b.iter().fold(1e-3_f64, |s, v| s.max(v.abs()));
                    for j in 0..n {
                        assert!(
                            (a[j] - b[j]).abs() <= 1e-4 * scale,
                            "pose {k}, {globals:?}, residual {i}, parameter {j}: {} against {}",
                            a[j],
                            b[j]
                        );
                    }
                    if b.iter().any(|v| *v != 0.0) {
                        checked_rows += 1;
                    }
                }
            }
        }
        // Reprojections, and some hints, floor and contact rows among them.
        assert!(checked_rows > 16 * 38, "{checked_rows}");
    }

    /// A camera 8 m away, 15° above, looking at the origin.
    fn camera() -> PinholeCamera {
        PinholeCamera::looking_at(
            1800.0,
            Point2::new(960.0, 540.0),
            Point3::new(1.0, -8.0, 2.5),
            Point3::new(0.0, 0.0, 0.9),
        )
        .unwrap()
    }

    /// Key-frames of a pose made by the skeleton itself: legs and arms swinging, a turn.
    fn synthetic_poses(lengths: &BoneLengths) -> Vec<Pose> {
        (0..8)
            .map(|k| {
                let t = k as f64 * 0.7;
                let heading = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3 * t.sin());
                let mut pose = Pose::rest(Point3::origin(), heading);
                let swing = |angle: f64| heading * Vector3::new(0.0, angle.sin(), -angle.cos());
                pose.set_direction(Bone::LeftThigh, swing(0.5 * t.sin()));
                pose.set_direction(Bone::RightThigh, swing(-0.5 * t.sin()));
                pose.set_direction(Bone::LeftShank, swing(0.5 * t.sin() - 0.4));
                pose.set_direction(Bone::RightShank, swing(-0.5 * t.sin() - 0.6));
                pose.set_direction(Bone::LeftUpperArm, swing(-0.6 * t.sin()));
                pose.set_direction(Bone::RightUpperArm, swing(0.6 * t.sin() + 0.3));
                pose.set_direction(Bone::LeftForearm, swing(-0.6 * t.sin() + 0.8));
                pose.set_direction(Bone::RightForearm, swing(0.6 * t.sin() + 1.2));
                pose.set_direction(Bone::LeftHand, swing(-0.6 * t.sin() + 1.0));
                pose.set_direction(Bone::RightHand, swing(0.6 * t.sin() + 1.4));
                // Stand on the lower foot.
                let joints = pose.joint_positions(lengths);
                let lowest = [Joint::LeftToe, Joint::RightToe]
                    .iter()
                    .map(|j| joints[j.index()].z)
                    .fold(f64::INFINITY, f64::min);
                pose.pelvis_position = Point3::new(0.1 * t, 0.05 * t, -lowest);
                pose
            })
            .collect()
    }

    fn observe(
        pose: &Pose,
        lengths: &BoneLengths,
        frame: u64,
        hints: bool,
    ) -> KeyframeObservations {
        let camera = camera();
        let joints = pose.joint_positions(lengths);
        let marks = std::array::from_fn(|i| {
            let point_in_image = camera.project(&joints[i])?;
            let depth = Bone::ending_at(Joint::ALL[i])
                .filter(|_| hints)
                .and_then(|bone| {
                    let parent = bone.joints().0;
                    let d = camera.point_in_camera(&joints[i]).z
                        - camera.point_in_camera(&joints[parent.index()]).z;
                    if d < -0.03 {
                        Some(DepthOrder::Nearer)
                    } else if d > 0.03 {
                        Some(DepthOrder::Farther)
                    } else {
                        None
                    }
                });
            Some(JointObservation {
                point_in_image,
                sigma_px: 2.0,
                depth,
            })
        });
        KeyframeObservations {
            frame,
            camera,
            joints: marks,
        }
    }

    fn mpjpe_mm(fit: &ActorFit, truth: &[Pose], lengths: &BoneLengths) -> f64 {
        let mut total = 0.0;
        let mut count = 0.0;
        for (k, pose) in fit.keyframes.iter().zip(truth) {
            let a = k.pose.joint_positions(&fit.lengths);
            let b = pose.joint_positions(lengths);
            for i in 0..Joint::COUNT {
                total += (a[i] - b[i]).norm();
                count += 1.0;
            }
        }
        1000.0 * total / count
    }

    #[test]
    fn exact_clicks_of_the_skeletons_own_poses_are_recovered() {
        let lengths = BoneLengths::for_stature(1.75);
        let truth = synthetic_poses(&lengths);
        let observations: Vec<_> = truth
            .iter()
            .enumerate()
            .map(|(k, p)| observe(p, &lengths, 10 * k as u64, true))
            .collect();
        let fit = fit_actor(&observations, &FitSettings::default()).unwrap();
        let error = mpjpe_mm(&fit, &truth, &lengths);
        // A regression guard at today's figure (79 mm): with exact clicks the truth still
        // has a lower cost than where the bundle adjustment stops (local minima; the
        // figure moves between 36 and 93 mm with small changes of the priors — see the
        // README), so this guards against breakage, not for accuracy.
        assert!(error < 90.0, "MPJPE {error} mm, stature {}", fit.stature_m);
        assert!(
            (fit.stature_m - 1.75).abs() < 0.05,
            "stature {}",
            fit.stature_m
        );
        for k in &fit.keyframes {
            for e in k.reprojection_px.iter().flatten() {
                assert!(*e < 3.0, "reprojection {e} px");
            }
        }
    }

    #[test]
    fn half_the_joints_unmarked_still_fits_and_estimates_the_rest() {
        let lengths = BoneLengths::for_stature(1.75);
        let truth = synthetic_poses(&lengths);
        let observations: Vec<_> = truth
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let mut o = observe(p, &lengths, 10 * k as u64, true);
                if k == 3 {
                    for joint in [
                        Joint::LeftElbow,
                        Joint::LeftWrist,
                        Joint::RightKnee,
                        Joint::RightAnkle,
                        Joint::LeftToe,
                        Joint::RightToe,
                        Joint::LeftHand,
                        Joint::RightHand,
                        Joint::Neck,
                    ] {
                        o.joints[joint.index()] = None;
                    }
                }
                o
            })
            .collect();
        let fit = fit_actor(&observations, &FitSettings::default()).unwrap();
        let joints = fit.keyframes[3].pose.joint_positions(&fit.lengths);
        assert!(joints.iter().all(|p| p.iter().all(|v| v.is_finite())));
        assert!(fit.keyframes[3].reprojection_px[Joint::LeftElbow.index()].is_none());
    }

    #[test]
    fn too_few_trunk_joints_everywhere_is_an_error_naming_the_keyframe() {
        let lengths = BoneLengths::for_stature(1.75);
        let truth = synthetic_poses(&lengths);
        let mut o = observe(&truth[0], &lengths, 40, false);
        for joint in [
            Joint::Pelvis,
            Joint::LeftHip,
            Joint::RightHip,
            Joint::Neck,
            Joint::LeftShoulder,
        ] {
            o.joints[joint.index()] = None;
        }
        let error = fit_actor(&[o], &FitSettings::default()).unwrap_err();
        assert!(
            matches!(error, FitError::TooFewTrunkJoints { frame: 40, .. }),
            "{error}"
        );
    }

    #[test]
    fn a_bent_knee_without_a_hint_lands_on_the_plausible_side() {
        // The knees bend a lot (backwards); no depth hints at all. The mirror of a bent knee
        // bends it forwards, which the joint limits rule out.
        let lengths = BoneLengths::for_stature(1.75);
        let mut truth = synthetic_poses(&lengths);
        for pose in &mut truth {
            let heading = pose.pelvis;
            let back = heading * Vector3::new(0.0, -0.8, -0.6).normalize();
            pose.set_direction(Bone::LeftShank, back);
            pose.set_direction(Bone::RightShank, back);
        }
        let observations: Vec<_> = truth
            .iter()
            .enumerate()
            .map(|(k, p)| observe(p, &lengths, 10 * k as u64, false))
            .collect();
        let fit = fit_actor(&observations, &FitSettings::default()).unwrap();
        // Plausible: no knee bends forwards of its thigh beyond the limit (the mirror of a
        // strongly bent knee would, by ~50°). Which of the plausible leg configurations is
        // chosen without hints is not asserted: thigh and shank mirrored together can also
        // be plausible.
        for k in &fit.keyframes {
            for (thigh, shank) in [
                (Bone::LeftThigh, Bone::LeftShank),
                (Bone::RightThigh, Bone::RightShank),
            ] {
                let thigh_in_pelvis = k.pose.pelvis.inverse() * k.pose.direction(thigh);
                let frame =
                    k.pose.pelvis * crate::body::limits::swing(&-Vector3::z(), &thigh_in_pelvis);
                let shank_in_thigh = frame.inverse() * k.pose.direction(shank);
                let forward_deg = shank_in_thigh.y.clamp(-1.0, 1.0).asin().to_degrees();
                assert!(
                    forward_deg < 15.0,
                    "key-frame {}: {shank:?} bends {forward_deg:.0}° forwards",
                    k.frame
                );
            }
        }
    }

    #[test]
    fn a_fully_stretched_arm_is_fitted_without_a_swivel() {
        // Elbow angle 180°: the swivel of the elbow about the shoulder–wrist axis is undefined.
        let lengths = BoneLengths::for_stature(1.75);
        let mut truth = synthetic_poses(&lengths);
        for pose in &mut truth {
            let out = pose.pelvis * Vector3::new(1.0, 0.3, 0.0).normalize();
            pose.set_direction(Bone::RightUpperArm, out);
            pose.set_direction(Bone::RightForearm, out);
            pose.set_direction(Bone::RightHand, out);
        }
        let observations: Vec<_> = truth
            .iter()
            .enumerate()
            .map(|(k, p)| observe(p, &lengths, 10 * k as u64, true))
            .collect();
        let fit = fit_actor(&observations, &FitSettings::default()).unwrap();
        for (k, pose) in fit.keyframes.iter().zip(&truth) {
            let fitted = k.pose.joint_positions(&fit.lengths);
            let expected = pose.joint_positions(&lengths);
            assert!(fitted.iter().all(|p| p.iter().all(|v| v.is_finite())));
            let wrist =
                (fitted[Joint::RightWrist.index()] - expected[Joint::RightWrist.index()]).norm();
            assert!(wrist < 0.25, "key-frame {}: wrist {wrist} m off", k.frame);
        }
    }

    #[test]
    fn a_joint_exactly_on_the_floor_is_allowed() {
        let lengths = BoneLengths::for_stature(1.75);
        let truth = synthetic_poses(&lengths);
        let observations: Vec<_> = truth
            .iter()
            .enumerate()
            .map(|(k, p)| observe(p, &lengths, 10 * k as u64, true))
            .collect();
        let fit = fit_actor(&observations, &FitSettings::default()).unwrap();
        for k in &fit.keyframes {
            let joints = k.pose.joint_positions(&fit.lengths);
            let lowest = joints.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
            assert!(lowest > -0.02, "a joint {lowest} m below the floor");
        }
    }
}
