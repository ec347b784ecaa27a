//! The pose prior's training set and its held-out use: the poses of motion capture takes
//! (every 30 fps frame, as [`mocap_annotator::body::skeleton::pose_from_joints`] reads them),
//! and, for the experiments, a prior per subject trained without that subject's takes
//! (leave-one-subject-out), so that no take is scored by a prior that saw it.

use std::collections::BTreeMap;

use mocap_annotator::body::Pose;
use mocap_annotator::body::pose_prior::{PosePrior, PosePriorError, TrainSettings, train};
use mocap_annotator::body::skeleton::pose_from_joints;
use mocap_annotator::bvh::{BvhMotion, SkeletonMapping};

/// The training frame rate: consecutive frames at 120 fps add little but weight.
const TRAINING_FPS: f64 = 30.0;

/// The poses of a take at [`TRAINING_FPS`] (frames whose joints are degenerate are left out;
/// a skeleton the mapping does not know gives none).
pub fn take_poses(motion: &BvhMotion) -> Vec<Pose> {
    let Ok(mapping) = SkeletonMapping::detect(motion) else {
        return Vec::new();
    };
    let step = ((1.0 / TRAINING_FPS) / motion.frame_time).round().max(1.0) as usize;
    (motion.first_captured_frame()..motion.frame_count())
        .step_by(step)
        .filter_map(|f| mapping.positions(motion, f))
        .filter_map(|joints| pose_from_joints(&joints))
        .collect()
}

/// The subject of a shared take, from its file name: CMU's `cmu_SS_TT` (and
/// `cmu_scaled_SS_TT`) is subject SS; any other take is its own subject.
pub fn subject_of(take: &str) -> String {
    let parts: Vec<&str> = take.split('_').collect();
    match parts.as_slice() {
        ["cmu", "scaled", subject, ..] | ["cmu", subject, ..] => format!("cmu {subject}"),
        _ => take.to_owned(),
    }
}

/// A prior trained on the named takes' poses.
pub fn train_on(takes: &[(String, Vec<Pose>)]) -> Result<PosePrior, PosePriorError> {
    let poses: Vec<Pose> = takes.iter().flat_map(|(_, p)| p.iter().copied()).collect();
    let names = takes.iter().map(|(n, _)| n.clone()).collect();
    train(&poses, names, &TrainSettings::default())
}

/// For every subject among the takes, a prior trained on the other subjects' takes (leaked:
/// the fit's settings hold a `&'static` prior, and an experiment makes a handful).
pub fn held_out_priors(
    takes: &[(String, Vec<Pose>)],
) -> Result<BTreeMap<String, &'static PosePrior>, PosePriorError> {
    let mut priors = BTreeMap::new();
    for (name, _) in takes {
        let subject = subject_of(name);
        if priors.contains_key(&subject) {
            continue;
        }
        let others: Vec<(String, Vec<Pose>)> = takes
            .iter()
            .filter(|(n, _)| subject_of(n) != subject)
            .cloned()
            .collect();
        let prior: &'static PosePrior = Box::leak(Box::new(train_on(&others)?));
        priors.insert(subject, prior);
    }
    Ok(priors)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn takes_of_one_subject_share_it() {
        assert_eq!(subject_of("cmu_131_01"), "cmu 131");
        assert_eq!(subject_of("cmu_scaled_131_01"), "cmu 131");
        assert_eq!(subject_of("cmu_01_03"), "cmu 01");
        assert_eq!(subject_of("assimp_Boxing_Toes"), "assimp_Boxing_Toes");
    }
}
