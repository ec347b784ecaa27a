//! Experiments that take the key-frame fit apart on a filmed take ([`super::body`]): where
//! the cost's minimum lies against where the fit stops, with the capture's own bone lengths
//! fixed or as a start, with the true cameras, and the error split along and across the
//! lines of sight. Ground truth enters only as starts and fixed values, never the cost.

use nalgebra::Point3;

use super::body::{BodyEvalSettings, BodyScenario, EvalError, body_scenario};
use mocap_annotator::body::fit::{
    ActorFit, FitExperiment, FitSettings, KeyframeObservations, cost_breakdown, fit_actor_with,
    total_cost,
};
use mocap_annotator::body::skeleton::{lengths_from_joints, pose_from_joints};
use mocap_annotator::body::{Bone, BoneLengths, Joint, Pose};
use mocap_annotator::bvh::BvhMotion;
use mocap_annotator::geometry::PinholeCamera;
use mocap_annotator::motion::actors::actor_observations;
use mocap_annotator::motion::cameras::solve_cameras;

/// The figures of one variant of the fit.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantReport {
    pub label: &'static str,
    pub mpjpe_mm: f64,
    pub root_relative_mm: f64,
    pub direction_deg: f64,
    /// Mean |error of the pelvis along its line of sight| and across it.
    pub pelvis_depth_mm: f64,
    pub pelvis_lateral_mm: f64,
    /// Mean signed error along the line of sight (+: farther).
    pub pelvis_signed_depth_mm: f64,
    /// Mean signed ratio of fitted to true bone length − 1, in %.
    pub length_bias_pct: f64,
    pub stature_m: f64,
    pub cost: f64,
    /// See [`cost_breakdown`].
    pub breakdown: [f64; 13],
    /// Per bone: mean direction error (°).
    pub per_bone_deg: [f64; Bone::COUNT],
    /// The share of (bone, key-frame) directions more than 45° off, and their share of the
    /// summed direction error.
    pub gross_share: f64,
    pub gross_deg_share: f64,
    /// Per bone: fitted over true length.
    pub length_ratio: [f64; Bone::COUNT],
}

/// Everything of one take needed to run variants.
#[derive(Debug, Clone)]
pub struct Diagnosis {
    pub scenario: BodyScenario,
    pub observations: Vec<KeyframeObservations>,
    pub observations_true_cameras: Vec<KeyframeObservations>,
    pub truth_poses: Vec<Pose>,
    pub truth_lengths: BoneLengths,
    pub settings: FitSettings,
}

impl Diagnosis {
    pub fn new(motion: &BvhMotion, settings: &BodyEvalSettings) -> Result<Self, EvalError> {
        let scenario = body_scenario(motion, settings)?;
        let cameras = solve_cameras(&scenario.project, &scenario.clip)
            .map_err(|e| EvalError::Solve(e.to_string()))?;
        let observations = actor_observations(&scenario.project, "performer", &cameras);
        let observations_true_cameras = observations
            .iter()
            .map(|o| KeyframeObservations {
                camera: scenario.cameras[o.frame as usize],
                ..o.clone()
            })
            .collect();
        let frames: Vec<[Point3<f64>; Joint::COUNT]> = scenario
            .keyframe_indices
            .iter()
            .map(|&k| scenario.truth[k])
            .collect();
        let truth_poses = frames
            .iter()
            .map(|j| pose_from_joints(j).ok_or(EvalError::NoCamera))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            truth_lengths: lengths_from_joints(&frames),
            truth_poses,
            observations,
            observations_true_cameras,
            scenario,
            settings: FitSettings::default(),
        })
    }

    /// The cost of the truth itself (capture lengths, stature and poses).
    pub fn truth_cost(&self, true_cameras: bool) -> f64 {
        total_cost(
            self.observations(true_cameras),
            &self.settings,
            &self.truth_lengths,
            self.scenario.stature_true_m,
            &self.truth_poses,
        )
    }

    fn observations(&self, true_cameras: bool) -> &[KeyframeObservations] {
        if true_cameras {
            &self.observations_true_cameras
        } else {
            &self.observations
        }
    }

    /// The truth scored as a variant (its cost on the given cameras).
    pub fn truth_report(&self, true_cameras: bool) -> VariantReport {
        self.report(
            "truth",
            &self.truth_lengths,
            self.scenario.stature_true_m,
            &self.truth_poses,
            true_cameras,
        )
    }

    /// Runs one variant of the fit.
    pub fn run(
        &self,
        label: &'static str,
        experiment: &FitExperiment,
        true_cameras: bool,
    ) -> Option<VariantReport> {
        let fit: ActorFit =
            fit_actor_with(self.observations(true_cameras), &self.settings, experiment).ok()?;
        let poses: Vec<Pose> = fit.keyframes.iter().map(|k| k.pose).collect();
        Some(self.report(label, &fit.lengths, fit.stature_m, &poses, true_cameras))
    }

    /// The experiment that starts from the truth.
    pub fn from_truth(&self, fixed_lengths: bool) -> FitExperiment {
        FitExperiment {
            start_lengths: Some((self.truth_lengths, self.scenario.stature_true_m)),
            fixed_lengths,
            start_poses: Some(self.truth_poses.clone()),
            no_flips: false,
        }
    }

    /// The experiment with the capture's lengths, poses placed by the fit.
    pub fn true_lengths(&self, fixed_lengths: bool) -> FitExperiment {
        FitExperiment {
            start_lengths: Some((self.truth_lengths, self.scenario.stature_true_m)),
            fixed_lengths,
            start_poses: None,
            no_flips: false,
        }
    }

    fn report(
        &self,
        label: &'static str,
        lengths: &BoneLengths,
        stature: f64,
        poses: &[Pose],
        true_cameras: bool,
    ) -> VariantReport {
        let observations = self.observations(true_cameras);
        let cost = total_cost(observations, &self.settings, lengths, stature, poses);
        let (mut joint, mut relative, mut direction) = (0.0, 0.0, 0.0);
        let (mut depth, mut lateral, mut signed) = (0.0, 0.0, 0.0);
        let mut per_bone = [0.0; Bone::COUNT];
        let (mut gross, mut gross_sum) = (0.0, 0.0);
        let (mut joints_counted, mut bones_counted) = (0.0, 0.0);
        let n = poses.len().min(self.truth_poses.len());
        for k in 0..n {
            let fitted = poses[k].joint_positions(lengths);
            let truth = self.scenario.truth[self.scenario.keyframe_indices[k]];
            let camera: &PinholeCamera = &self.scenario.cameras[observations[k].frame as usize];
            let root_f = fitted[Joint::Pelvis.index()];
            let root_t = truth[Joint::Pelvis.index()];
            for j in Joint::POSING_FEATURES {
                let i = j.index();
                joint += (fitted[i] - truth[i]).norm();
                relative += ((fitted[i] - root_f) - (truth[i] - root_t)).norm();
                joints_counted += 1.0;
            }
            let ray = (root_t - camera.centre_in_world()).normalize();
            let error = root_f - root_t;
            let along = error.dot(&ray);
            depth += along.abs();
            signed += along;
            lateral += (error - ray * along).norm();
            for bone in Bone::ALL {
                let (a, b) = bone.joints();
                let df = (fitted[b.index()] - fitted[a.index()]).normalize();
                let dt = (truth[b.index()] - truth[a.index()]).normalize();
                let angle = df.cross(&dt).norm().atan2(df.dot(&dt)).to_degrees();
                direction += angle;
                per_bone[bone.index()] += angle / n as f64;
                if angle > 45.0 {
                    gross += 1.0;
                    gross_sum += angle;
                }
                bones_counted += 1.0;
            }
        }
        let length_bias = Bone::ALL
            .iter()
            .map(|b| lengths.get(*b) / self.truth_lengths.get(*b) - 1.0)
            .sum::<f64>()
            / Bone::COUNT as f64;
        VariantReport {
            label,
            mpjpe_mm: 1000.0 * joint / joints_counted,
            root_relative_mm: 1000.0 * relative / joints_counted,
            direction_deg: direction / bones_counted,
            pelvis_depth_mm: 1000.0 * depth / n as f64,
            pelvis_lateral_mm: 1000.0 * lateral / n as f64,
            pelvis_signed_depth_mm: 1000.0 * signed / n as f64,
            length_bias_pct: 100.0 * length_bias,
            stature_m: stature,
            cost,
            breakdown: cost_breakdown(observations, &self.settings, lengths, stature, poses),
            per_bone_deg: per_bone,
            gross_share: gross / bones_counted,
            gross_deg_share: gross_sum / direction.max(1e-9),
            length_ratio: Bone::ALL.map(|b| lengths.get(b) / self.truth_lengths.get(b)),
        }
    }
}

impl Diagnosis {
    /// A floor no fit can pass with these clicks: each clicked joint put on its click's ray
    /// (through the true camera) at the truth's own depth, so that only the clicks' noise
    /// across the line of sight is left. Mean direction error over all bones and key-frames,
    /// and per bone (°).
    pub fn oracle_depth_direction_deg(&self) -> (f64, [f64; Bone::COUNT]) {
        let mut per_bone = [0.0; Bone::COUNT];
        let n = self.observations_true_cameras.len();
        for (k, observation) in self.observations_true_cameras.iter().enumerate() {
            let truth = self.scenario.truth[self.scenario.keyframe_indices[k]];
            let camera = &observation.camera;
            let placed: [Point3<f64>; Joint::COUNT] = std::array::from_fn(|i| {
                let Some(click) = observation.joints[i] else {
                    return truth[i];
                };
                let depth = camera.point_in_camera(&truth[i]).z;
                let ray = camera.ray_in_world(&click.point_in_image);
                let along = ray.dot(&camera.optical_axis_in_world());
                camera.centre_in_world() + ray * (depth / along)
            });
            for bone in Bone::ALL {
                let (a, b) = bone.joints();
                let df = (placed[b.index()] - placed[a.index()]).normalize();
                let dt = (truth[b.index()] - truth[a.index()]).normalize();
                per_bone[bone.index()] +=
                    df.cross(&dt).norm().atan2(df.dot(&dt)).to_degrees() / n as f64;
            }
        }
        (per_bone.iter().sum::<f64>() / Bone::COUNT as f64, per_bone)
    }
}

/// Per key-frame of the truth: the lower ankle's height above the floor minus the standing
/// ankle height (0.039 of the stature), and the lowest toe's height.
pub fn contact_heights(d: &Diagnosis) -> Vec<(f64, f64)> {
    let h = 0.039 * d.scenario.stature_true_m;
    d.scenario
        .keyframe_indices
        .iter()
        .map(|&k| {
            let j = &d.scenario.truth[k];
            let ankle = j[Joint::LeftAnkle.index()]
                .z
                .min(j[Joint::RightAnkle.index()].z)
                - h;
            let toe = j[Joint::LeftToe.index()]
                .z
                .min(j[Joint::RightToe.index()].z);
            (ankle, toe)
        })
        .collect()
}

/// Angles between consecutive bones of the truth (degrees): per key-frame, (parent, child).
pub fn truth_angles(d: &Diagnosis, parent: Bone, child: Bone) -> Vec<f64> {
    d.truth_poses
        .iter()
        .map(|p| {
            let (a, b) = (p.direction(parent), p.direction(child));
            a.cross(&b).norm().atan2(a.dot(&b)).to_degrees()
        })
        .collect()
}
