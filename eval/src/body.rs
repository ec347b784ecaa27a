//! The body experiment of the README (`mocap-annotator eval --bvh FILE`): a real motion
//! capture take is filmed by a synthetic camera — static, or panning and zooming after the
//! performer — at 30 fps; its joints on every k-th frame, with Gaussian pixel noise, become
//! the key-frames' clicks (and, optionally, the depth hints a user would give where a joint
//! is clearly nearer or farther than its parent), the floor rectangle's corners get their own
//! noise, and the project is solved by the same `solve_project` as the command line. The
//! key-frames' 3D joints are compared with the capture: MPJPE, Procrustes-aligned MPJPE,
//! root-relative MPJPE, per-segment direction error, and 3DSSPP-style vertical and
//! horizontal angle errors per segment in the form of Table 1 of Chu et al.

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Point2, Point3, Vector3};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use thiserror::Error;

use mocap_annotator::body::pose_prior::PosePriorChoice;
use mocap_annotator::body::{Bone, Joint};
use mocap_annotator::bvh::{BvhMotion, SkeletonMapping};
use mocap_annotator::geometry::PinholeCamera;
use mocap_annotator::motion::{ActorSolution, ExtraEvidence, Solution, solve_project_with};
use mocap_annotator::project::{
    Actor, ActorMarks, CameraMotion, ClipInfo, DepthHint, FloorMark, JointMark, Keyframe, Project,
    Reference,
};

/// How the synthetic camera moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraMode {
    Static,
    PanZoom,
}

/// The experiment's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyEvalSettings {
    pub camera: CameraMode,
    pub fps: f64,
    pub keyframe_step: usize,
    pub joint_noise_px: f64,
    pub corner_noise_px: f64,
    pub depth_hints: bool,
    /// A hint is given where the joint is this much nearer or farther than its parent.
    pub hint_threshold_m: f64,
    /// The performer's height in the image, pixels (drawn per take in this range).
    pub person_height_px: (f64, f64),
    /// At most this many key-frames (the first ones).
    pub max_keyframes: usize,
    pub seed: u64,
    /// Give the performer's true stature (`height_m`), as a user who measured it would.
    pub stature_given: bool,
    /// Solve without hints, then give the hints the fit asks for (its uncertain sides) and
    /// solve again, as a user answering the window's marks would.
    pub hints_where_uncertain: bool,
    /// The pose prior the fit uses (an experiment's is trained without the take's subject).
    pub pose_prior: PosePriorChoice,
}

impl Default for BodyEvalSettings {
    fn default() -> Self {
        Self {
            camera: CameraMode::Static,
            fps: 30.0,
            keyframe_step: 10,
            joint_noise_px: 2.0,
            corner_noise_px: 1.0,
            depth_hints: true,
            hint_threshold_m: 0.05,
            person_height_px: (220.0, 380.0),
            max_keyframes: 60,
            seed: 1,
            stature_given: false,
            hints_where_uncertain: false,
            pose_prior: PosePriorChoice::Shipped,
        }
    }
}

/// Why the experiment could not run.
#[derive(Debug, Error)]
pub enum EvalError {
    #[error("the BVH's skeleton is not one the evaluation knows: {0}")]
    Mapping(String),
    #[error("the take is too short for two key-frames")]
    TooShort,
    #[error("no camera keeps the performer and the floor rectangle in view")]
    NoCamera,
    #[error("solving failed: {0}")]
    Solve(String),
    #[error("the pixel noise must be a finite number ≥ 0, got {0}")]
    BadNoise(f64),
    #[error("the other solver: {0}")]
    External(String),
}

/// The figures of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyEvalReport {
    pub keyframes: usize,
    pub mpjpe_mm: f64,
    pub pa_mpjpe_mm: f64,
    pub root_relative_mpjpe_mm: f64,
    /// Mean angle between fitted and true bone directions over all bones and key-frames.
    pub segment_direction_deg: f64,
    /// Per segment: mean vertical and horizontal angle errors (°).
    pub segment_angles: BTreeMap<&'static str, (f64, f64)>,
    /// Mean over segments of the vertical and horizontal errors together (Chu et al.'s mean).
    pub table1_mean_deg: f64,
    /// Mean over the angles CSV's columns of |exported angle − the same angle computed from
    /// the ground truth| on key-frames (°).
    pub exported_angles_mean_deg: f64,
    /// Share of (column, key-frame) values within 3° of the truth's.
    pub exported_angles_within_3deg: f64,
    pub stature_true_m: f64,
    pub stature_fitted_m: f64,
    /// Mean over the bones of |fitted length / the capture's length − 1|, per cent.
    pub bone_length_error_pct: f64,
    /// The bones the fit marks as of uncertain side, against the truth.
    pub uncertain_sides: UncertainSides,
    /// Depth hints in the project: given where the fit asked for them
    /// (`hints_where_uncertain`), else all the scenario gave.
    pub hints_given: usize,
    pub fit_seconds: f64,
}

/// The bones (over the key-frames) the fit marks as of uncertain side, and how often a bone
/// is more than 45° off the truth where marked and where not.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UncertainSides {
    pub bones: usize,
    pub marked: usize,
    pub wrong_when_marked: f64,
    pub wrong_when_unmarked: f64,
}

const IMAGE_WIDTH: f64 = 1920.0;
const IMAGE_HEIGHT: f64 = 1080.0;

/// One take filmed: the capture's joints on every frame (world, metres, the floor rectangle's
/// corner 0 at the origin), the key-frames, and the project a user would have made.
#[derive(Debug, Clone)]
pub struct BodyScenario {
    pub truth: Vec<[Point3<f64>; Joint::COUNT]>,
    pub keyframe_indices: Vec<usize>,
    pub stature_true_m: f64,
    /// The true camera of every frame.
    pub cameras: Vec<PinholeCamera>,
    pub project: Project,
    pub clip: ClipInfo,
}

/// Runs the experiment on one take.
pub fn evaluate_bvh(
    motion: &BvhMotion,
    settings: &BodyEvalSettings,
) -> Result<BodyEvalReport, EvalError> {
    let mut scenario = body_scenario(motion, settings)?;
    let started = std::time::Instant::now();
    let mut solution = solve_scenario(&scenario, settings.pose_prior)?;
    let mut hints_given = 0;
    if settings.hints_where_uncertain {
        hints_given = answer_uncertain_sides(&mut scenario, &solution, settings);
        solution = solve_scenario(&scenario, settings.pose_prior)?;
    }
    let fit_seconds = started.elapsed().as_secs_f64();
    let actor = first_actor(&solution)?;

    // Compare on key-frames.
    let mut errors = Errors::default();
    for &k in &scenario.keyframe_indices {
        let Some(fitted) = actor.joints(k) else {
            continue;
        };
        errors.add(&fitted, &scenario.truth[k]);
    }
    let mut report = errors.report(
        scenario.keyframe_indices.len(),
        scenario.stature_true_m,
        actor.fit.stature_m,
        fit_seconds,
    );
    report.bone_length_error_pct = bone_length_error_pct(&scenario, &actor.fit.lengths);
    report.uncertain_sides = uncertain_sides(&scenario, actor);
    report.hints_given = if settings.hints_where_uncertain {
        hints_given
    } else {
        scenario
            .project
            .keyframes
            .iter()
            .flat_map(|k| k.actors.values())
            .flat_map(|m| m.joints.values())
            .filter(|mark| mark.depth.is_some())
            .count()
    };
    Ok(report)
}

/// Gives a depth hint on the child joint of every bone the solution marks as of uncertain
/// side, where the truth has one (more than the hint threshold nearer or farther than its
/// parent); returns how many were given.
fn answer_uncertain_sides(
    scenario: &mut BodyScenario,
    solution: &Solution,
    settings: &BodyEvalSettings,
) -> usize {
    let mut given = 0;
    let Some(actor) = solution.actors.first() else {
        return 0;
    };
    for fit in &actor.fit.keyframes {
        let frame = fit.frame as usize;
        let (Some(camera), Some(truth)) = (scenario.cameras.get(frame), scenario.truth.get(frame))
        else {
            continue;
        };
        let Some(keyframe) = scenario
            .project
            .keyframes
            .iter_mut()
            .find(|k| k.frame == fit.frame)
        else {
            continue;
        };
        let Some(marks) = keyframe.actors.get_mut("performer") else {
            continue;
        };
        for bone in &fit.guessed {
            let child = bone.joints().1;
            let Some(mark) = marks.joints.get_mut(child.name()) else {
                continue;
            };
            if mark.depth.is_none() {
                mark.depth = depth_hint(camera, truth, child, settings.hint_threshold_m);
                given += usize::from(mark.depth.is_some());
            }
        }
    }
    given
}

/// The fit's uncertain sides against the truth: how many of the bones that have a side
/// (the free ones: not the pelvis halves and the trunk, which the trunk's placement carries)
/// it marks uncertain, and how often such a bone is more than 45° off, marked or not.
fn uncertain_sides(scenario: &BodyScenario, actor: &ActorSolution) -> UncertainSides {
    let mut counts = UncertainSides::default();
    let (mut wrong_marked, mut wrong_unmarked, mut unmarked) = (0usize, 0usize, 0usize);
    for k in &actor.fit.keyframes {
        let frame = k.frame as usize;
        let (Some(fitted), Some(truth)) = (actor.joints(frame), scenario.truth.get(frame)) else {
            continue;
        };
        for bone in Bone::FREE {
            let (a, b) = bone.joints();
            let df = (fitted[b.index()] - fitted[a.index()]).normalize();
            let dt = (truth[b.index()] - truth[a.index()]).normalize();
            let wrong = df.dot(&dt) < std::f64::consts::FRAC_1_SQRT_2;
            counts.bones += 1;
            if k.guessed.contains(&bone) {
                counts.marked += 1;
                wrong_marked += usize::from(wrong);
            } else {
                unmarked += 1;
                wrong_unmarked += usize::from(wrong);
            }
        }
    }
    counts.wrong_when_marked = wrong_marked as f64 / counts.marked.max(1) as f64;
    counts.wrong_when_unmarked = wrong_unmarked as f64 / unmarked.max(1) as f64;
    counts
}

/// Mean over the bones of |fitted / true − 1| (per cent), the true lengths being the
/// capture's mean over the key-frames.
fn bone_length_error_pct(
    scenario: &BodyScenario,
    fitted: &mocap_annotator::body::BoneLengths,
) -> f64 {
    let frames: Vec<[Point3<f64>; Joint::COUNT]> = scenario
        .keyframe_indices
        .iter()
        .map(|&k| scenario.truth[k])
        .collect();
    let truth = mocap_annotator::body::skeleton::lengths_from_joints(&frames);
    let errors: Vec<f64> = Bone::ALL
        .iter()
        .map(|&bone| (fitted.get(bone) / truth.get(bone) - 1.0).abs())
        .filter(|e| e.is_finite())
        .collect();
    100.0 * errors.iter().sum::<f64>() / errors.len().max(1) as f64
}

/// One take scored twice on the same draws: the fit and an external solver, each over the
/// joints the external solver wrote (the joints CSV of the plain baseline has the 14 posing
/// features but not the neck, the toes or the hands, so the bones it cannot give are left out
/// of both).
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub fit: BodyEvalReport,
    pub external: BodyEvalReport,
}

/// Runs the fit and `solver` on the same draws of one take ([`Comparison`]).
pub fn compare_with_external(
    motion: &BvhMotion,
    settings: &BodyEvalSettings,
    solver: &crate::external::ExternalSolver,
) -> Result<Comparison, EvalError> {
    let scenario = body_scenario(motion, settings)?;
    let started = std::time::Instant::now();
    let solution = solve_scenario(&scenario, settings.pose_prior)?;
    let fit_seconds = started.elapsed().as_secs_f64();
    let actor = first_actor(&solution)?;
    let external = crate::external::solve_external(solver, &scenario.project)?;
    let mut fit_errors = Errors::default();
    let mut external_errors = Errors::default();
    for &k in &scenario.keyframe_indices {
        let (Some(fitted), Some(theirs)) = (actor.joints(k), external.frames.get(&(k as u64)))
        else {
            continue;
        };
        let fitted_there: [Option<Point3<f64>>; Joint::COUNT] =
            std::array::from_fn(|i| theirs[i].map(|_| fitted[i]));
        fit_errors.add_partial(&fitted_there, &scenario.truth[k]);
        external_errors.add_partial(theirs, &scenario.truth[k]);
    }
    if external_errors.joint_mm.is_empty() {
        return Err(EvalError::External(format!(
            "{} wrote no joint of a key-frame",
            solver.label()
        )));
    }
    let keyframes = scenario.keyframe_indices.len();
    Ok(Comparison {
        fit: fit_errors.report(
            keyframes,
            scenario.stature_true_m,
            actor.fit.stature_m,
            fit_seconds,
        ),
        external: external_errors.report(
            keyframes,
            scenario.stature_true_m,
            f64::NAN,
            external.seconds,
        ),
    })
}

/// Films one take: the truth, the key-frames and the project (see [`BodyScenario`]).
pub fn body_scenario(
    motion: &BvhMotion,
    settings: &BodyEvalSettings,
) -> Result<BodyScenario, EvalError> {
    for noise in [settings.joint_noise_px, settings.corner_noise_px] {
        if !(noise.is_finite() && noise >= 0.0) {
            return Err(EvalError::BadNoise(noise));
        }
    }
    let mapping = SkeletonMapping::detect(motion).map_err(|e| EvalError::Mapping(e.to_string()))?;
    let mut rng = SmallRng::seed_from_u64(settings.seed);
    // Resample to the experiment's frame rate, skipping the T-pose line of CMU files.
    let step = ((1.0 / settings.fps) / motion.frame_time).round().max(1.0) as usize;
    let mut truth: Vec<[Point3<f64>; Joint::COUNT]> = (motion.first_captured_frame()
        ..motion.frame_count())
        .step_by(step)
        .filter_map(|f| mapping.positions(motion, f))
        .collect();
    if truth.len() < settings.keyframe_step + 1 {
        return Err(EvalError::TooShort);
    }
    // The floor: the lowest foot point over the take (10th percentile of each frame's lowest).
    let stature_true = stature_of(&truth[0]);
    let mut lows: Vec<f64> = truth
        .iter()
        .map(|j| {
            let ankle = 0.039 * stature_true;
            [
                j[Joint::LeftAnkle.index()].z - ankle,
                j[Joint::RightAnkle.index()].z - ankle,
                j[Joint::LeftToe.index()].z,
                j[Joint::RightToe.index()].z,
            ]
            .into_iter()
            .fold(f64::INFINITY, f64::min)
        })
        .collect();
    lows.sort_by(f64::total_cmp);
    let floor = lows[lows.len() / 10];
    for joints in &mut truth {
        for p in joints.iter_mut() {
            p.z -= floor;
        }
    }
    let keyframe_indices: Vec<usize> = (0..truth.len())
        .step_by(settings.keyframe_step)
        .take(settings.max_keyframes)
        .collect();
    let frame_count = keyframe_indices.last().copied().unwrap_or(0) + 1;
    let truth = &truth[..frame_count];

    // The floor rectangle (4 m × 3 m) centred under the performer's mean position.
    let mean = truth
        .iter()
        .map(|j| j[Joint::Pelvis.index()].coords)
        .sum::<Vector3<f64>>()
        / truth.len() as f64;
    // The rectangle's corner 0 is the project's origin: move the capture there.
    let shift = Vector3::new(mean.x - 2.0, mean.y - 1.5, 0.0);
    let truth: Vec<[Point3<f64>; Joint::COUNT]> = truth
        .iter()
        .map(|joints| joints.map(|p| p - shift))
        .collect();
    let truth = &truth[..];
    let corners_world = [
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(4.0, 0.0, 0.0),
        Point3::new(4.0, 3.0, 0.0),
        Point3::new(0.0, 3.0, 0.0),
    ];
    let cameras = film(
        truth,
        &corners_world,
        &keyframe_indices,
        settings,
        stature_true,
        &mut rng,
    )
    .ok_or(EvalError::NoCamera)?;

    // The project a user would have made.
    let joint_noise = Normal::new(0.0, settings.joint_noise_px.max(1e-12))
        .map_err(|_| EvalError::BadNoise(settings.joint_noise_px))?;
    let corner_noise = Normal::new(0.0, settings.corner_noise_px.max(1e-12))
        .map_err(|_| EvalError::BadNoise(settings.corner_noise_px))?;
    let mut project = Project::new_for_clip(
        IMAGE_WIDTH as u32,
        IMAGE_HEIGHT as u32,
        settings.fps,
        frame_count as u64,
    );
    project.camera.motion = match settings.camera {
        CameraMode::Static => CameraMotion::Static,
        CameraMode::PanZoom => CameraMotion::Moving,
    };
    project.references.push(Reference {
        id: "floor".into(),
        width_m: 4.0,
        length_m: 3.0,
        origin_m: None,
        yaw_deg: None,
        extra: Default::default(),
    });
    project.actors.push(Actor {
        id: "performer".into(),
        name: None,
        color: None,
        height_m: settings.stature_given.then_some(stature_true),
        skeleton: None,
        bone_lengths_m: Default::default(),
        extra: Default::default(),
    });
    for &k in &keyframe_indices {
        let camera = &cameras[k];
        let mut keyframe = Keyframe::new(k as u64);
        let corners: Option<Vec<[f64; 2]>> = corners_world
            .iter()
            .map(|c| {
                camera.project(c).map(|p| {
                    [
                        p.x + sample(&corner_noise, settings.corner_noise_px, &mut rng),
                        p.y + sample(&corner_noise, settings.corner_noise_px, &mut rng),
                    ]
                })
            })
            .collect();
        let corners = corners.ok_or(EvalError::NoCamera)?;
        keyframe.floor.push(FloorMark {
            reference: "floor".into(),
            corners_px: corners,
            extra: Default::default(),
        });
        let mut marks = ActorMarks::default();
        for joint in Joint::ALL {
            let Some(p) = camera.project(&truth[k][joint.index()]) else {
                continue;
            };
            let mut mark = JointMark::at([
                p.x + sample(&joint_noise, settings.joint_noise_px, &mut rng),
                p.y + sample(&joint_noise, settings.joint_noise_px, &mut rng),
            ]);
            if settings.depth_hints {
                mark.depth = depth_hint(camera, &truth[k], joint, settings.hint_threshold_m);
            }
            marks.joints.insert(joint.name().to_string(), mark);
        }
        keyframe.actors.insert("performer".into(), marks);
        project.keyframes.push(keyframe);
    }
    let clip = project
        .clip()
        .map_err(|e| EvalError::Solve(e.to_string()))?;
    Ok(BodyScenario {
        truth: truth.to_vec(),
        keyframe_indices,
        stature_true_m: stature_true,
        cameras,
        project,
        clip,
    })
}

/// The scenario's project solved as the command line solves it.
pub fn solve_scenario(
    scenario: &BodyScenario,
    pose_prior: PosePriorChoice,
) -> Result<Solution, EvalError> {
    let extra = ExtraEvidence {
        pose_prior,
        ..ExtraEvidence::default()
    };
    solve_project_with(&scenario.project, &scenario.clip, extra)
        .map_err(|e| EvalError::Solve(format!("{e}: {}", source_chain(&e))))
}

fn first_actor(solution: &Solution) -> Result<&ActorSolution, EvalError> {
    solution
        .actors
        .first()
        .ok_or_else(|| EvalError::Solve("no actor solved".into()))
}

fn source_chain(error: &dyn std::error::Error) -> String {
    let mut parts = Vec::new();
    let mut source = error.source();
    while let Some(s) = source {
        parts.push(s.to_string());
        source = s.source();
    }
    parts.join(": ")
}

fn sample(normal: &Normal<f64>, sigma: f64, rng: &mut SmallRng) -> f64 {
    if sigma > 0.0 { normal.sample(rng) } else { 0.0 }
}

fn stature_of(joints: &[Point3<f64>; Joint::COUNT]) -> f64 {
    // Rest-pose stature estimate from the bone chain: ankle height + shank + thigh + trunk +
    // head + the top of the head above its centre.
    let length = |a: Joint, b: Joint| (joints[a.index()] - joints[b.index()]).norm();
    let leg = length(Joint::LeftHip, Joint::LeftKnee) + length(Joint::LeftKnee, Joint::LeftAnkle);
    let upper = length(Joint::Pelvis, Joint::Neck) + length(Joint::Neck, Joint::Head);
    (leg + upper) / (1.0 - 0.039 - 0.07)
}

/// A user's depth hint for a joint: given where it is clearly nearer or farther than its
/// parent along the camera's line of sight.
fn depth_hint(
    camera: &PinholeCamera,
    joints: &[Point3<f64>; Joint::COUNT],
    joint: Joint,
    threshold_m: f64,
) -> Option<DepthHint> {
    let neck_marked = true;
    let parent = joint.depth_parent(neck_marked)?;
    let depth = |j: Joint| camera.point_in_camera(&joints[j.index()]).z;
    let difference = depth(joint) - depth(parent);
    if difference < -threshold_m {
        Some(DepthHint::Nearer)
    } else if difference > threshold_m {
        Some(DepthHint::Farther)
    } else {
        None
    }
}

/// The camera of every frame: static, or at a fixed centre panning after the performer and
/// zooming smoothly; all key-frames must see the performer and the rectangle.
fn film(
    truth: &[[Point3<f64>; Joint::COUNT]],
    corners: &[Point3<f64>; 4],
    keyframes: &[usize],
    settings: &BodyEvalSettings,
    stature: f64,
    rng: &mut SmallRng,
) -> Option<Vec<PinholeCamera>> {
    let pp = Point2::new(IMAGE_WIDTH / 2.0, IMAGE_HEIGHT / 2.0);
    let centre_of_action = corners.iter().map(|c| c.coords).sum::<Vector3<f64>>() / 4.0;
    for _attempt in 0..200 {
        let height_px = rng.random_range(settings.person_height_px.0..settings.person_height_px.1);
        let focal = rng.random_range(1000.0..3000.0);
        let distance = focal * stature / height_px;
        let elevation = rng.random_range(8.0_f64..25.0).to_radians();
        let azimuth = rng.random_range(0.0..std::f64::consts::TAU);
        let centre = Point3::from(centre_of_action)
            + Vector3::new(
                distance * elevation.cos() * azimuth.cos(),
                distance * elevation.cos() * azimuth.sin(),
                distance * elevation.sin() + 1.0,
            );
        let zoom_amplitude = rng.random_range(0.15..0.3);
        let cameras: Option<Vec<PinholeCamera>> = (0..truth.len())
            .map(|f| {
                let (aim, focal_px) = match settings.camera {
                    CameraMode::Static => (Point3::from(centre_of_action) + Vector3::z(), focal),
                    CameraMode::PanZoom => {
                        let s = f as f64 / truth.len().max(2) as f64;
                        let pelvis = truth[f][Joint::Pelvis.index()];
                        let aim = Point3::from(
                            (pelvis.coords + centre_of_action) * 0.5 + Vector3::new(0.0, 0.0, 0.5),
                        );
                        let zoom = 1.0 + zoom_amplitude * (std::f64::consts::TAU * s).sin();
                        (aim, focal * zoom)
                    }
                };
                PinholeCamera::looking_at(focal_px, pp, centre, aim)
            })
            .collect();
        let cameras = cameras?;
        let in_view = |camera: &PinholeCamera, p: &Point3<f64>| {
            camera.project(p).is_some_and(|q| {
                q.x > 10.0 && q.y > 10.0 && q.x < IMAGE_WIDTH - 10.0 && q.y < IMAGE_HEIGHT - 10.0
            })
        };
        let all_seen = keyframes.iter().all(|&k| {
            let camera = &cameras[k];
            corners.iter().all(|c| in_view(camera, c))
                && truth[k].iter().all(|p| in_view(camera, p))
        });
        if all_seen {
            return Some(cameras);
        }
    }
    None
}

/// The 3DSSPP-style segments of Table 1 (Chu et al.).
const TABLE1_SEGMENTS: [(&str, Bone); 14] = [
    ("left upper arm", Bone::LeftUpperArm),
    ("right upper arm", Bone::RightUpperArm),
    ("left lower arm", Bone::LeftForearm),
    ("right lower arm", Bone::RightForearm),
    ("left hand", Bone::LeftHand),
    ("right hand", Bone::RightHand),
    ("left upper leg", Bone::LeftThigh),
    ("right upper leg", Bone::RightThigh),
    ("left lower leg", Bone::LeftShank),
    ("right lower leg", Bone::RightShank),
    ("left foot", Bone::LeftFoot),
    ("right foot", Bone::RightFoot),
    ("left clavicle", Bone::LeftClavicle),
    ("right clavicle", Bone::RightClavicle),
];

/// Vertical (elevation above the horizontal, −90 straight down) and horizontal angle (in the
/// body's heading frame: 0 lateral outward, 90 forward) of a segment, degrees.
pub fn segment_angles(joints: &[Point3<f64>; Joint::COUNT], bone: Bone) -> (f64, Option<f64>) {
    let (a, b) = bone.joints();
    let d = (joints[b.index()] - joints[a.index()]).normalize();
    let vertical = d.z.clamp(-1.0, 1.0).asin().to_degrees();
    // Heading: forward = up × (right hip − left hip), projected on the floor.
    let right = joints[Joint::RightHip.index()] - joints[Joint::LeftHip.index()];
    let forward = Vector3::z().cross(&right);
    let forward = Vector3::new(forward.x, forward.y, 0.0).try_normalize(1e-9);
    let horizontal = forward.and_then(|forward| {
        let right = forward.cross(&Vector3::z());
        let horizontal_part = Vector3::new(d.x, d.y, 0.0);
        if horizontal_part.norm() < (10f64).to_radians().sin() {
            return None; // within 10° of vertical: the horizontal angle is not defined
        }
        let is_left = matches!(
            bone,
            Bone::LeftUpperArm
                | Bone::LeftForearm
                | Bone::LeftHand
                | Bone::LeftThigh
                | Bone::LeftShank
                | Bone::LeftFoot
                | Bone::LeftClavicle
        );
        let lateral = if is_left { -right } else { right };
        Some(
            horizontal_part
                .dot(&forward)
                .atan2(horizontal_part.dot(&lateral))
                .to_degrees(),
        )
    });
    (vertical, horizontal)
}

#[derive(Default)]
pub(crate) struct Errors {
    joint_mm: Vec<f64>,
    aligned_mm: Vec<f64>,
    root_relative_mm: Vec<f64>,
    direction_deg: Vec<f64>,
    vertical: BTreeMap<&'static str, Vec<f64>>,
    horizontal: BTreeMap<&'static str, Vec<f64>>,
    /// Per column of the angles CSV: |exported − same angle from the truth|.
    exported_angles: BTreeMap<String, Vec<f64>>,
}

impl Errors {
    pub(crate) fn add(
        &mut self,
        fitted: &[Point3<f64>; Joint::COUNT],
        truth: &[Point3<f64>; Joint::COUNT],
    ) {
        self.add_partial(&fitted.map(Some), truth);
        if let (Some(af), Some(at)) = (
            mocap_annotator::body::posture::posture_angles(fitted),
            mocap_annotator::body::posture::posture_angles(truth),
        ) {
            for ((name, f), (_, t)) in af.columns().into_iter().zip(at.columns()) {
                if let (Some(f), Some(t)) = (f, t) {
                    let d = mocap_annotator::body::posture::angle_difference_deg(f, t).abs();
                    self.exported_angles.entry(name).or_default().push(d);
                }
            }
        }
    }

    /// The errors of the joints given (`None`: not scored): the posing features given, the
    /// bones whose two ends are given; not the exported angles, which need every joint.
    pub(crate) fn add_partial(
        &mut self,
        fitted: &[Option<Point3<f64>>; Joint::COUNT],
        truth: &[Point3<f64>; Joint::COUNT],
    ) {
        let (Some(root_f), root_t) = (fitted[Joint::Pelvis.index()], truth[Joint::Pelvis.index()])
        else {
            return;
        };
        let (f, t): (Vec<Point3<f64>>, Vec<Point3<f64>>) = Joint::POSING_FEATURES
            .iter()
            .filter_map(|j| Some((fitted[j.index()]?, truth[j.index()])))
            .unzip();
        let aligned = procrustes(&f, &t);
        for i in 0..f.len() {
            self.joint_mm.push(1000.0 * (f[i] - t[i]).norm());
            self.root_relative_mm
                .push(1000.0 * ((f[i] - root_f) - (t[i] - root_t)).norm());
            self.aligned_mm.push(1000.0 * (aligned[i] - t[i]).norm());
        }
        let both = |bone: Bone| {
            let (a, b) = bone.joints();
            Some((fitted[a.index()]?, fitted[b.index()]?))
        };
        for bone in Bone::ALL {
            let Some((fa, fb)) = both(bone) else {
                continue;
            };
            let (a, b) = bone.joints();
            let df = (fb - fa).normalize();
            let dt = (truth[b.index()] - truth[a.index()]).normalize();
            self.direction_deg
                .push(df.cross(&dt).norm().atan2(df.dot(&dt)).to_degrees());
        }
        let hips = [Joint::LeftHip, Joint::RightHip].map(|j| fitted[j.index()]);
        let [Some(left_hip), Some(right_hip)] = hips else {
            return;
        };
        for (name, bone) in TABLE1_SEGMENTS {
            let Some((fa, fb)) = both(bone) else {
                continue;
            };
            // The segment's angles read its two ends and the hips only.
            let mut present = *truth;
            let (a, b) = bone.joints();
            present[a.index()] = fa;
            present[b.index()] = fb;
            present[Joint::LeftHip.index()] = left_hip;
            present[Joint::RightHip.index()] = right_hip;
            let (vf, hf) = segment_angles(&present, bone);
            let (vt, ht) = segment_angles(truth, bone);
            self.vertical.entry(name).or_default().push((vf - vt).abs());
            if let (Some(hf), Some(ht)) = (hf, ht) {
                let d = (hf - ht + 540.0).rem_euclid(360.0) - 180.0;
                self.horizontal.entry(name).or_default().push(d.abs());
            }
        }
    }

    pub(crate) fn report(
        &self,
        keyframes: usize,
        stature_true: f64,
        stature_fitted: f64,
        fit_seconds: f64,
    ) -> BodyEvalReport {
        let mean = |v: &[f64]| {
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        let mut segment_angles = BTreeMap::new();
        let mut all = Vec::new();
        for (name, _) in TABLE1_SEGMENTS {
            let v = mean(self.vertical.get(name).map_or(&[][..], |v| v));
            let h = mean(self.horizontal.get(name).map_or(&[][..], |v| v));
            segment_angles.insert(name, (v, h));
            all.push(v);
            if h.is_finite() {
                all.push(h);
            }
        }
        let per_column: Vec<f64> = self.exported_angles.values().map(|v| mean(v)).collect();
        let all_exported: Vec<f64> = self.exported_angles.values().flatten().copied().collect();
        let within_3 = all_exported.iter().filter(|d| **d <= 3.0).count() as f64
            / all_exported.len().max(1) as f64;
        BodyEvalReport {
            exported_angles_mean_deg: mean(&per_column),
            exported_angles_within_3deg: within_3,
            keyframes,
            mpjpe_mm: mean(&self.joint_mm),
            pa_mpjpe_mm: mean(&self.aligned_mm),
            root_relative_mpjpe_mm: mean(&self.root_relative_mm),
            segment_direction_deg: mean(&self.direction_deg),
            segment_angles,
            table1_mean_deg: mean(&all),
            stature_true_m: stature_true,
            stature_fitted_m: stature_fitted,
            bone_length_error_pct: f64::NAN,
            uncertain_sides: UncertainSides::default(),
            hints_given: 0,
            fit_seconds,
        }
    }
}

/// `a` aligned to `b` by the best similarity transform (Umeyama 1991).
pub fn procrustes(a: &[Point3<f64>], b: &[Point3<f64>]) -> Vec<Point3<f64>> {
    let n = a.len() as f64;
    let ca = a.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
    let cb = b.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
    let mut cross = Matrix3::zeros();
    let mut variance = 0.0;
    for (p, q) in a.iter().zip(b) {
        cross += (q.coords - cb) * (p.coords - ca).transpose();
        variance += (p.coords - ca).norm_squared();
    }
    let svd = cross.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return a.to_vec();
    };
    let mut d = Matrix3::identity();
    if (u * v_t).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let rotation = u * d * v_t;
    let scale = (svd
        .singular_values
        .component_mul(&Vector3::new(d[(0, 0)], d[(1, 1)], d[(2, 2)])))
    .sum()
        / variance.max(1e-300);
    a.iter()
        .map(|p| Point3::from(cb + scale * rotation * (p.coords - ca)))
        .collect()
}
