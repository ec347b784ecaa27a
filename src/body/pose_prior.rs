//! A pose prior learned from motion capture: per body part, a mixture of Gaussians over the
//! part's bone directions in its trunk frame, as SMPLify's over CMU (Bogo et al., "Keep it
//! SMPL", ECCV 2016), so that where one view leaves a bone's side in depth open, the fit
//! prefers the configurations people take.
//!
//! - The parts ([`PriorPart`]): each arm (upper arm, forearm, hand in the chest's frame), each
//!   leg (thigh, shank, foot in the pelvis's frame) and the trunk (the chest's axes in the
//!   pelvis's frame and the head in the chest's). Parts rather than the whole body: a few
//!   thousand frames of a handful of subjects fill 9 dimensions, not 45.
//! - The fit's cost is SMPLify's max-mixture approximation: the best component's squared
//!   Mahalanobis distance plus its offset −2 ln(wₖ / √det Σₖ) (minus the best offset), a sum of
//!   squares ([`PosePrior::part_residuals`]), continuous where the best component changes.
//! - Training ([`train`]) is expectation–maximization from a deterministic farthest-point
//!   start, each covariance widened by [`COVARIANCE_FLOOR`]; every pose is also taken mirrored
//!   (left for right), so that the prior is symmetric. Hand-written on nalgebra: at 9
//!   dimensions it is 150 lines, where a mixture crate (linfa) would bring ndarray and its
//!   kin to a 2-core build.
//!
//! The shipped prior (`assets/pose/pose_prior.json`, its provenance in `assets/pose/SOURCE.md`)
//! is made by `mocap-eval train-prior`; `mocap-eval --bvh` scores each take with one trained
//! without that take's subject.

use std::sync::OnceLock;

use nalgebra::{DMatrix, DVector, Rotation3, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::skeleton::{Bone, Pose};

/// The body parts the prior judges, each over its own bones.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PriorPart {
    LeftArm,
    RightArm,
    LeftLeg,
    RightLeg,
    Trunk,
}

impl PriorPart {
    pub const ALL: [PriorPart; 5] = [
        PriorPart::LeftArm,
        PriorPart::RightArm,
        PriorPart::LeftLeg,
        PriorPart::RightLeg,
        PriorPart::Trunk,
    ];

    /// The free bones whose directions the part reads, in order.
    pub fn bones(self) -> &'static [Bone] {
        match self {
            PriorPart::LeftArm => &[Bone::LeftUpperArm, Bone::LeftForearm, Bone::LeftHand],
            PriorPart::RightArm => &[Bone::RightUpperArm, Bone::RightForearm, Bone::RightHand],
            PriorPart::LeftLeg => &[Bone::LeftThigh, Bone::LeftShank, Bone::LeftFoot],
            PriorPart::RightLeg => &[Bone::RightThigh, Bone::RightShank, Bone::RightFoot],
            PriorPart::Trunk => &[Bone::Head],
        }
    }

    /// Whether the part reads the pelvis's rotation, and the chest's.
    pub fn reads_rotations(self) -> (bool, bool) {
        match self {
            PriorPart::LeftArm | PriorPart::RightArm => (false, true),
            PriorPart::LeftLeg | PriorPart::RightLeg => (true, false),
            PriorPart::Trunk => (true, true),
        }
    }

    /// The part's features: its bones' directions in its frame (the trunk: the chest's x and
    /// z axes in the pelvis's frame, then the head in the chest's). `directions` are the
    /// world directions of [`Self::bones`].
    pub fn features(
        self,
        pelvis: &Rotation3<f64>,
        chest: &Rotation3<f64>,
        directions: &[Vector3<f64>],
    ) -> [f64; FEATURES] {
        let mut out = [0.0; FEATURES];
        let mut put =
            |k: usize, v: Vector3<f64>| out[3 * k..3 * k + 3].copy_from_slice(v.as_slice());
        match self {
            PriorPart::LeftArm | PriorPart::RightArm => {
                for (k, d) in directions.iter().enumerate().take(3) {
                    put(k, chest.inverse() * d);
                }
            }
            PriorPart::LeftLeg | PriorPart::RightLeg => {
                for (k, d) in directions.iter().enumerate().take(3) {
                    put(k, pelvis.inverse() * d);
                }
            }
            PriorPart::Trunk => {
                let relative = pelvis.inverse() * chest;
                put(0, relative * Vector3::x());
                put(1, relative * Vector3::z());
                if let Some(head) = directions.first() {
                    put(2, chest.inverse() * head);
                }
            }
        }
        out
    }

    /// The features of a pose.
    pub fn pose_features(self, pose: &Pose) -> [f64; FEATURES] {
        let directions: Vec<Vector3<f64>> =
            self.bones().iter().map(|b| pose.direction(*b)).collect();
        self.features(&pose.pelvis, &pose.chest, &directions)
    }

    /// The features of the pose mirrored left for right, read by this part: the other
    /// side's features reflected (x negated in the trunk frames; for the trunk's own, the
    /// mirrored chest's x axis is (x, −y, −z) of the original).
    pub fn mirrored_pose_features(self, pose: &Pose) -> [f64; FEATURES] {
        let reflect = |f: [f64; FEATURES]| {
            let mut f = f;
            for k in 0..3 {
                f[3 * k] = -f[3 * k];
            }
            f
        };
        match self {
            PriorPart::LeftArm => reflect(PriorPart::RightArm.pose_features(pose)),
            PriorPart::RightArm => reflect(PriorPart::LeftArm.pose_features(pose)),
            PriorPart::LeftLeg => reflect(PriorPart::RightLeg.pose_features(pose)),
            PriorPart::RightLeg => reflect(PriorPart::LeftLeg.pose_features(pose)),
            PriorPart::Trunk => {
                let f = self.pose_features(pose);
                [f[0], -f[1], -f[2], -f[3], f[4], f[5], -f[6], f[7], f[8]]
            }
        }
    }
}

/// Every part's feature count (three directions).
pub const FEATURES: usize = 9;

/// Added to each component's covariance (per feature): a direction's spread below
/// √0.005 ≈ 0.07 (4°) is not trusted from a few subjects.
pub const COVARIANCE_FLOOR: f64 = 0.005;

/// One Gaussian of a part's mixture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Component {
    pub weight: f64,
    pub mean: Vec<f64>,
    /// L⁻¹ row by row, where Σ = L·Lᵀ: its product with (x − mean) has the squared norm of
    /// the Mahalanobis distance.
    pub whitening: Vec<f64>,
    /// −2 ln(weight) + ln det Σ: the component's share of the cost beside the distance.
    pub cost_offset: f64,
}

/// One part's mixture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartMixture {
    pub part: PriorPart,
    pub components: Vec<Component>,
}

/// The prior: a mixture per part, and where it was learned.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PosePrior {
    pub format: String,
    /// The takes (file names) it was trained on.
    pub trained_on: Vec<String>,
    pub parts: Vec<PartMixture>,
}

/// What the file's `format` says.
pub const FORMAT: &str = "mocap-annotator pose prior 1";

#[derive(Debug, Error)]
pub enum PosePriorError {
    #[error("the pose prior does not parse: {0}")]
    Parse(#[from] serde_json::Error),
    #[error("the pose prior's format is {found:?}, not {FORMAT:?}")]
    Format { found: String },
    #[error("the pose prior's part {part:?}, component {component}: {what}")]
    Component {
        part: PriorPart,
        component: usize,
        what: &'static str,
    },
    #[error("too few poses to train the prior ({found}; at least {needed})")]
    TooFewPoses { found: usize, needed: usize },
}

/// Which pose prior a fit uses.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum PosePriorChoice {
    /// [`PosePrior::shipped`].
    #[default]
    Shipped,
    /// None (the fit's other priors alone).
    Without,
    /// Another (an experiment's, trained without the take it scores).
    Given(&'static PosePrior),
}

impl PosePriorChoice {
    pub fn prior(self) -> Option<&'static PosePrior> {
        match self {
            PosePriorChoice::Shipped => PosePrior::shipped(),
            PosePriorChoice::Without => None,
            PosePriorChoice::Given(prior) => Some(prior),
        }
    }
}

static SHIPPED: OnceLock<Option<PosePrior>> = OnceLock::new();

impl PosePrior {
    /// The prior in `assets/pose/pose_prior.json`, built into the program (None only if that
    /// file were broken, which a test rules out).
    pub fn shipped() -> Option<&'static PosePrior> {
        SHIPPED
            .get_or_init(|| {
                PosePrior::from_json(include_str!("../../assets/pose/pose_prior.json")).ok()
            })
            .as_ref()
    }

    /// Reads and checks a prior.
    pub fn from_json(text: &str) -> Result<PosePrior, PosePriorError> {
        let prior: PosePrior = serde_json::from_str(text)?;
        if prior.format != FORMAT {
            return Err(PosePriorError::Format {
                found: prior.format,
            });
        }
        for mixture in &prior.parts {
            for (k, c) in mixture.components.iter().enumerate() {
                let bad = |what| PosePriorError::Component {
                    part: mixture.part,
                    component: k,
                    what,
                };
                if c.mean.len() != FEATURES || c.whitening.len() != FEATURES * FEATURES {
                    return Err(bad("wrong size"));
                }
                let finite = c.mean.iter().chain(&c.whitening).all(|v| v.is_finite());
                if !finite || !c.cost_offset.is_finite() || c.weight.is_nan() || c.weight <= 0.0 {
                    return Err(bad("not a finite component with a positive weight"));
                }
            }
        }
        Ok(prior)
    }

    /// The prior as the file holds it (refused where a value is not finite, which the file
    /// could not give back).
    pub fn to_json(&self) -> Result<String, PosePriorError> {
        let text = serde_json::to_string_pretty(self)?;
        PosePrior::from_json(&text)?;
        Ok(text)
    }

    /// A part's mixture, if the prior has one.
    pub fn mixture(&self, part: PriorPart) -> Option<&PartMixture> {
        self.parts
            .iter()
            .find(|m| m.part == part && !m.components.is_empty())
    }

    /// The prior's residuals of a part's features (FEATURES + 1 values, in `out`): the best
    /// component's whitened distance and the square root of its offset above the part's
    /// least. Zero where the prior has no such part.
    pub fn part_residuals(&self, part: PriorPart, features: &[f64; FEATURES], out: &mut [f64]) {
        out.fill(0.0);
        if let Some(mixture) = self.mixture(part) {
            mixture.component_residuals(mixture.best_component(features), features, out);
        }
    }

    /// A whole pose's prior cost (the sum of squares of every part's residuals).
    pub fn pose_cost(&self, pose: &Pose) -> f64 {
        let mut r = [0.0; FEATURES + 1];
        PriorPart::ALL
            .iter()
            .map(|part| {
                self.part_residuals(*part, &part.pose_features(pose), &mut r);
                r.iter().map(|v| v * v).sum::<f64>()
            })
            .sum()
    }
}

impl PartMixture {
    /// The component of least cost at `features` (its distance plus offset). Each distance
    /// is summed row by row and left as soon as it passes the best so far: most components
    /// are far, and this is the fit's innermost loop.
    pub fn best_component(&self, features: &[f64; FEATURES]) -> usize {
        let mut best = (0, f64::INFINITY);
        for (k, c) in self.components.iter().enumerate() {
            let mut cost = c.cost_offset;
            for i in 0..FEATURES {
                let row = &c.whitening[i * FEATURES..i * FEATURES + i + 1];
                let w: f64 = row
                    .iter()
                    .zip(features.iter().zip(&c.mean))
                    .map(|(a, (f, m))| a * (f - m))
                    .sum();
                cost += w * w;
                if cost >= best.1 {
                    break;
                }
            }
            if cost < best.1 {
                best = (k, cost);
            }
        }
        best.0
    }

    /// Component `k`'s residuals at `features` (FEATURES + 1 values): its whitened distance,
    /// and the square root of its offset above the part's least.
    pub fn component_residuals(&self, k: usize, features: &[f64; FEATURES], out: &mut [f64]) {
        out.fill(0.0);
        let Some(c) = self.components.get(k) else {
            return;
        };
        for (i, w) in out.iter_mut().enumerate().take(FEATURES) {
            let row = &c.whitening[i * FEATURES..i * FEATURES + i + 1];
            *w = row
                .iter()
                .zip(features.iter().zip(&c.mean))
                .map(|(a, (f, m))| a * (f - m))
                .sum();
        }
        let least = self
            .components
            .iter()
            .map(|c| c.cost_offset)
            .fold(f64::INFINITY, f64::min);
        out[FEATURES] = (c.cost_offset - least).max(0.0).sqrt();
    }

    /// Component `k`'s whitening entry (row `i`, column `j`; zero above the diagonal).
    pub fn whitening(&self, k: usize, i: usize, j: usize) -> f64 {
        match self.components.get(k) {
            Some(c) if j <= i => c.whitening[i * FEATURES + j],
            _ => 0.0,
        }
    }
}

/// How the prior is trained.
#[derive(Debug, Clone, Copy)]
pub struct TrainSettings {
    pub components: usize,
    pub iterations: usize,
}

impl Default for TrainSettings {
    fn default() -> Self {
        Self {
            components: 8,
            iterations: 60,
        }
    }
}

/// Trains a prior on poses (each also taken mirrored).
pub fn train(
    poses: &[Pose],
    trained_on: Vec<String>,
    settings: &TrainSettings,
) -> Result<PosePrior, PosePriorError> {
    let needed = 20 * settings.components.max(1);
    if 2 * poses.len() < needed {
        return Err(PosePriorError::TooFewPoses {
            found: poses.len(),
            needed: needed.div_ceil(2),
        });
    }
    let parts = PriorPart::ALL
        .iter()
        .map(|&part| {
            let samples: Vec<DVector<f64>> = poses
                .iter()
                .flat_map(|p| [part.pose_features(p), part.mirrored_pose_features(p)])
                .filter(|f| f.iter().all(|v| v.is_finite()))
                .map(|f| DVector::from_row_slice(&f))
                .collect();
            PartMixture {
                part,
                components: fit_mixture(&samples, settings),
            }
        })
        .collect();
    Ok(PosePrior {
        format: FORMAT.to_owned(),
        trained_on,
        parts,
    })
}

/// Expectation–maximization of a full-covariance mixture, from farthest-point centres.
fn fit_mixture(samples: &[DVector<f64>], settings: &TrainSettings) -> Vec<Component> {
    let n = samples.len();
    let k = settings.components.clamp(1, n.max(1));
    let floor = DMatrix::<f64>::identity(FEATURES, FEATURES) * COVARIANCE_FLOOR;
    // Start: the sample nearest the mean, then each next the farthest from those chosen.
    let mean = samples.iter().sum::<DVector<f64>>() / n as f64;
    let mut centres = vec![nearest(samples, &mean)];
    let mut nearest_distance: Vec<f64> = samples
        .iter()
        .map(|s| (s - &samples[centres[0]]).norm_squared())
        .collect();
    while centres.len() < k {
        let far = (0..n)
            .max_by(|a, b| nearest_distance[*a].total_cmp(&nearest_distance[*b]))
            .unwrap_or(0);
        centres.push(far);
        for (d, s) in nearest_distance.iter_mut().zip(samples) {
            *d = d.min((s - &samples[far]).norm_squared());
        }
    }
    let mut gaussians: Vec<(f64, DVector<f64>, DMatrix<f64>)> = centres
        .iter()
        .map(|&c| (1.0 / k as f64, samples[c].clone(), floor.clone() * 4.0))
        .collect();
    let mut responsibilities = vec![vec![0.0; k]; n];
    for _ in 0..settings.iterations {
        // E: each sample's share of each component.
        let factors: Vec<Option<(DMatrix<f64>, f64)>> = gaussians
            .iter()
            .map(|(w, _, cov)| {
                let chol = cov.clone().cholesky()?;
                let l = chol.l();
                let log_det = 2.0 * l.diagonal().iter().map(|d| d.ln()).sum::<f64>();
                Some((l, w.ln() - 0.5 * log_det))
            })
            .collect();
        for (s, row) in samples.iter().zip(responsibilities.iter_mut()) {
            let mut logs = vec![f64::NEG_INFINITY; k];
            for (j, ((_, mu, _), factor)) in gaussians.iter().zip(&factors).enumerate() {
                if let Some((l, constant)) = factor {
                    let z = l
                        .solve_lower_triangular(&(s - mu))
                        .unwrap_or_else(|| s - mu);
                    logs[j] = constant - 0.5 * z.norm_squared();
                }
            }
            let top = logs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let total: f64 = logs.iter().map(|l| (l - top).exp()).sum();
            for (r, l) in row.iter_mut().zip(&logs) {
                *r = (l - top).exp() / total;
            }
        }
        // M: weights, means, covariances.
        for (j, (w, mu, cov)) in gaussians.iter_mut().enumerate() {
            let mass: f64 = responsibilities.iter().map(|r| r[j]).sum();
            if mass < 1e-6 {
                continue;
            }
            *w = mass / n as f64;
            *mu = samples
                .iter()
                .zip(&responsibilities)
                .map(|(s, r)| s * r[j])
                .sum::<DVector<f64>>()
                / mass;
            let mut c = DMatrix::<f64>::zeros(FEATURES, FEATURES);
            for (s, r) in samples.iter().zip(&responsibilities) {
                let d = s - &*mu;
                c += &d * d.transpose() * r[j];
            }
            *cov = c / mass + &floor;
        }
    }
    gaussians
        .into_iter()
        .filter_map(|(weight, mean, cov)| {
            let l = cov.cholesky()?.l();
            let log_det = 2.0 * l.diagonal().iter().map(|d| d.ln()).sum::<f64>();
            let inverse = l.try_inverse()?;
            Some(Component {
                weight,
                mean: mean.iter().copied().collect(),
                whitening: inverse.transpose().iter().copied().collect(),
                cost_offset: -2.0 * weight.ln() + log_det,
            })
        })
        .collect()
}

fn nearest(samples: &[DVector<f64>], to: &DVector<f64>) -> usize {
    (0..samples.len())
        .min_by(|a, b| {
            (&samples[*a] - to)
                .norm_squared()
                .total_cmp(&(&samples[*b] - to).norm_squared())
        })
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;

    /// Rest poses with the arms and legs swung forward by varied angles (as walking does).
    fn walking_poses() -> Vec<Pose> {
        (0..200)
            .map(|i| {
                let phase = i as f64 * 0.37;
                let swing = 0.5 * phase.sin();
                let mut pose = Pose::rest(Point3::new(0.0, 0.0, 1.0), Rotation3::identity());
                let forward = |angle: f64| Vector3::new(0.0, angle.sin(), -angle.cos());
                for (bone, angle) in [
                    (Bone::LeftThigh, swing),
                    (Bone::RightThigh, -swing),
                    (Bone::LeftShank, swing - 0.2),
                    (Bone::RightShank, -swing - 0.2),
                    (Bone::LeftUpperArm, -swing),
                    (Bone::RightUpperArm, swing),
                    (Bone::LeftForearm, -swing + 0.3),
                    (Bone::RightForearm, swing + 0.3),
                ] {
                    pose.set_direction(bone, forward(angle));
                }
                pose
            })
            .collect()
    }

    #[test]
    fn the_shipped_prior_parses_and_has_every_part() {
        let prior = PosePrior::shipped().expect("the shipped prior parses");
        for part in PriorPart::ALL {
            assert!(prior.mixture(part).is_some(), "{part:?}");
        }
        assert!(!prior.trained_on.is_empty());
    }

    #[test]
    fn a_trained_prior_prefers_the_poses_it_saw_to_their_mirror_in_depth() {
        let poses = walking_poses();
        let prior = train(&poses, vec!["synthetic".into()], &TrainSettings::default())
            .expect("enough poses");
        let round = PosePrior::from_json(&prior.to_json().expect("finite")).expect("round trip");
        assert_eq!(round, prior);
        // The knee bent backwards in depth (the shank mirrored through the image plane of a
        // camera looking along y) costs more than the pose itself.
        // The pose whose shank is swung furthest back.
        let pose = *poses
            .iter()
            .min_by(|a, b| {
                a.direction(Bone::LeftShank)
                    .y
                    .total_cmp(&b.direction(Bone::LeftShank).y)
            })
            .expect("poses");
        let mut mirrored = pose;
        let shank = pose.direction(Bone::LeftShank);
        mirrored.set_direction(Bone::LeftShank, Vector3::new(shank.x, -shank.y, shank.z));
        assert!(
            prior.pose_cost(&mirrored) > prior.pose_cost(&pose) + 5.0,
            "{} against {}",
            prior.pose_cost(&mirrored),
            prior.pose_cost(&pose)
        );
    }

    #[test]
    fn the_cost_is_continuous_where_the_best_component_changes() {
        let prior =
            train(&walking_poses(), Vec::new(), &TrainSettings::default()).expect("enough poses");
        let mut pose = walking_poses()[3];
        pose.set_direction(Bone::RightUpperArm, -Vector3::z());
        let mut last = prior.pose_cost(&pose);
        for step in 1..=1000 {
            let angle = step as f64 * 0.002;
            pose.set_direction(
                Bone::RightUpperArm,
                Vector3::new(0.0, angle.sin(), -angle.cos()),
            );
            let cost = prior.pose_cost(&pose);
            assert!((cost - last).abs() < 1.0, "step {step}: {last} → {cost}");
            last = cost;
        }
    }

    #[test]
    fn bad_priors_are_refused_with_what_is_wrong() {
        assert!(matches!(
            PosePrior::from_json("{"),
            Err(PosePriorError::Parse(_))
        ));
        let mut prior =
            train(&walking_poses(), Vec::new(), &TrainSettings::default()).expect("enough poses");
        prior.parts[0].components[0].mean.pop();
        let text = serde_json::to_string(&prior).expect("serializes");
        let error = PosePrior::from_json(&text).unwrap_err();
        assert!(error.to_string().contains("wrong size"), "{error}");
        assert!(matches!(
            train(&walking_poses()[..3], Vec::new(), &TrainSettings::default()),
            Err(PosePriorError::TooFewPoses { .. })
        ));
    }
}
