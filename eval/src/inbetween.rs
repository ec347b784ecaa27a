//! The in-between experiment (`mocap-annotator eval --bvh FILE --inbetweens`): the body
//! experiment's take and key-frames ([`super::body`]), solved the same way, and the errors
//! measured on every frame of the clip, split into key-frames and in-betweens, for the
//! in-betweens the solve makes (the key-frame poses interpolated: there is no video
//! to track) and, for comparison, linear interpolation of the same key-frame poses (pelvis
//! position included).

use nalgebra::Point3;

use super::body::{
    BodyEvalReport, BodyEvalSettings, Errors, EvalError, body_scenario, solve_scenario,
};
use mocap_annotator::body::Joint;
use mocap_annotator::motion::actors::interpolate_pose;

/// The figures of one take.
#[derive(Debug, Clone, PartialEq)]
pub struct InbetweenEvalReport {
    pub keyframes: BodyEvalReport,
    /// The solve's in-betweens (frames strictly between two key-frames).
    pub inbetweens: BodyEvalReport,
    /// Every frame from the first key-frame to the last.
    pub all_frames: BodyEvalReport,
    /// The in-betweens by linear interpolation of the same key-frame poses.
    pub linear_inbetweens: BodyEvalReport,
}

/// Runs the experiment on one take.
pub fn evaluate_inbetweens(
    motion: &mocap_annotator::bvh::BvhMotion,
    settings: &BodyEvalSettings,
) -> Result<InbetweenEvalReport, EvalError> {
    let scenario = body_scenario(motion, settings)?;
    let solution = solve_scenario(&scenario, settings.pose_prior)?;
    let actor = solution
        .actors
        .first()
        .ok_or_else(|| EvalError::Solve("no actor solved".into()))?;
    let (first, last) = match (
        scenario.keyframe_indices.first(),
        scenario.keyframe_indices.last(),
    ) {
        (Some(&a), Some(&b)) if b > a => (a, b),
        _ => return Err(EvalError::TooShort),
    };
    let keyed: Vec<(usize, mocap_annotator::body::Pose)> = actor
        .fit
        .keyframes
        .iter()
        .map(|k| (k.frame as usize, k.pose))
        .collect();
    let mut keyframe_errors = Errors::default();
    let mut inbetween_errors = Errors::default();
    let mut all_errors = Errors::default();
    let mut linear_errors = Errors::default();
    for frame in first..=last {
        let Some(fitted) = actor.joints(frame) else {
            continue;
        };
        let truth: &[Point3<f64>; Joint::COUNT] = &scenario.truth[frame];
        all_errors.add(&fitted, truth);
        if scenario.keyframe_indices.contains(&frame) {
            keyframe_errors.add(&fitted, truth);
            continue;
        }
        inbetween_errors.add(&fitted, truth);
        let next = keyed.partition_point(|(f, _)| *f < frame);
        if let (Some(a), Some(b)) = (
            next.checked_sub(1).and_then(|i| keyed.get(i)),
            keyed.get(next),
        ) {
            let s = (frame - a.0) as f64 / (b.0 - a.0) as f64;
            let pose = interpolate_pose(&a.1, &b.1, s);
            linear_errors.add(&pose.joint_positions(&actor.fit.lengths), truth);
        }
    }
    let report = |errors: &Errors| {
        errors.report(
            scenario.keyframe_indices.len(),
            scenario.stature_true_m,
            actor.fit.stature_m,
            0.0,
        )
    };
    Ok(InbetweenEvalReport {
        keyframes: report(&keyframe_errors),
        inbetweens: report(&inbetween_errors),
        all_frames: report(&all_errors),
        linear_inbetweens: report(&linear_errors),
    })
}
