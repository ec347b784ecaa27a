//! Incremental solving after an edit of one actor's joints on one key-frame: that key-frame
//! is re-fitted with the actor's bone lengths and cameras kept (the fit's warm start from
//! its previous pose), and only the spans it touches (from the key-frame before it to the
//! one after) are re-interpolated; every other frame keeps its pose, tracked or not. It
//! answers in milliseconds,
//! so the window shows the edit's effect at once; the full solve (bone lengths and every
//! key-frame together) follows on the solver thread and replaces it.

use crate::body::fit::refit_keyframe;
use crate::project::Project;

use super::Solution;
use super::actors::{actor_observations, interpolate_poses};
use super::inbetween::untracked_traces;
use super::shots::Shots;

/// The solution after the joints of `actor_id` on `frame` changed, or None where a full
/// solve is needed (the actor was not fitted before, or the key-frame does not fit alone).
pub fn refit_edited_keyframe(
    project: &Project,
    previous: &Solution,
    frame: u64,
    actor_id: &str,
) -> Option<Solution> {
    let mut solution = previous.clone();
    let actor = solution
        .actors
        .iter_mut()
        .find(|a| a.actor_id == actor_id)?;
    let observations = actor_observations(project, actor_id, &previous.cameras);
    let frame_count = actor.poses.len() as u64;
    match observations.iter().find(|o| o.frame == frame) {
        None => {
            // The key-frame lost all of this actor's marks.
            actor.fit.keyframes.retain(|k| k.frame != frame);
            if actor.fit.keyframes.is_empty() {
                return None;
            }
        }
        Some(observation) => {
            let existing = actor.fit.keyframes.iter().position(|k| k.frame == frame);
            let start = existing.map(|i| actor.fit.keyframes[i].pose);
            let mut refit = refit_keyframe(&actor.fit, observation, start.as_ref())?;
            // The uncertain sides stay as the last full solve measured them until the next
            // one (which follows) measures them again.
            if let Some(i) = existing {
                refit.guessed.clone_from(&actor.fit.keyframes[i].guessed);
            }
            if !refit
                .pose
                .pelvis_position
                .coords
                .iter()
                .all(|v| v.is_finite())
            {
                return None;
            }
            match existing {
                Some(i) => actor.fit.keyframes[i] = refit,
                None => {
                    actor.fit.keyframes.push(refit);
                    actor.fit.keyframes.sort_by_key(|k| k.frame);
                }
            }
        }
    }
    // The spans the edit touches: from the key-frame before it to the one after.
    let before = actor
        .fit
        .keyframes
        .iter()
        .map(|k| k.frame)
        .filter(|&f| f < frame)
        .max();
    let after = actor
        .fit
        .keyframes
        .iter()
        .map(|k| k.frame)
        .filter(|&f| f > frame)
        .min();
    let first = before.unwrap_or(0) as usize;
    let last = after.map_or(frame_count, |f| f + 1).min(frame_count) as usize;
    let poses = interpolate_poses(&actor.fit, &Shots::of_project(project, frame_count));
    let traces = untracked_traces(&actor.fit, project, actor_id, frame_count);
    if actor.poses.len() != poses.len() || actor.traces.len() != traces.len() {
        actor.poses = poses;
        actor.traces = traces;
    } else {
        actor.poses[first..last].copy_from_slice(&poses[first..last]);
        actor.traces[first..last].copy_from_slice(&traces[first..last]);
    }
    Some(solution)
}
