//! Proposals (`P`): the joints of the current actor that are not marked on this frame, taken
//! from the solution there (fitted to the pose network's 2D joints where it ran, else
//! tracked or interpolated between the key-frames) as clicks to correct by dragging; the
//! frame becomes a key-frame. One edit, which undo takes back.

use super::*;
use crate::motion::JointOrigin;

impl AnnotatorApp {
    /// See the module doc.
    pub fn accept_proposal(&mut self) {
        let Some(actor) = self.actor_id() else { return };
        let Some((view, frame)) = self.edit_target() else {
            return;
        };
        if view != MAIN_VIEW {
            self.status =
                "Proposals come from the first view's solve: bring it to the front (1).".into();
            return;
        }
        let Some(solution) = self.solution.clone() else {
            self.status = "No solution yet to propose joints from.".into();
            return;
        };
        let Some(fitted) = solution.actors.iter().find(|a| a.actor_id == actor) else {
            self.status = format!("{actor} is not solved yet: nothing to propose.");
            return;
        };
        let (Some(joints), Some(camera)) = (
            fitted.joints(frame as usize),
            solution.cameras.iter().find(|c| c.frame == frame),
        ) else {
            self.status = format!("Frame {frame} has no solution to propose joints from.");
            return;
        };
        let (width, height) = self.clip.map_or((f64::INFINITY, f64::INFINITY), |c| {
            (c.width as f64, c.height as f64)
        });
        let at = ViewFrame::new(&view, frame);
        let marked: Vec<Joint> = self
            .doc
            .as_ref()
            .and_then(|d| d.project.keyframe_at(at))
            .and_then(|k| k.actors.get(&actor))
            .map(|m| {
                Joint::ALL
                    .into_iter()
                    .filter(|j| m.joints.contains_key(j.name()))
                    .collect()
            })
            .unwrap_or_default();
        let proposals: Vec<(Joint, [f64; 2])> = Joint::ALL
            .into_iter()
            .filter(|j| !marked.contains(j))
            .filter_map(|j| {
                let p = camera.camera.project(&joints[j.index()])?;
                let inside = (0.0..width).contains(&p.x) && (0.0..height).contains(&p.y);
                inside.then(|| {
                    (
                        j,
                        [(p.x * 10.0).round() / 10.0, (p.y * 10.0).round() / 10.0],
                    )
                })
            })
            .collect();
        if proposals.is_empty() {
            self.status = format!("Every joint of {actor} in view is marked on frame {frame}.");
            return;
        }
        let from_network = proposals
            .iter()
            .filter(|(j, _)| {
                fitted
                    .traces
                    .get(frame as usize)
                    .is_some_and(|t| t[j.index()].origin == JointOrigin::Proposed)
            })
            .count();
        let count = proposals.len();
        self.apply_edit(Self::joints_scope(at, &actor), false, |p| {
            for (joint, px) in proposals {
                tools::place_joint(p, at, &actor, joint, px);
            }
        });
        self.status = format!(
            "{count} joints of {actor} proposed on frame {frame} ({from_network} from the pose network): drag any to correct, undo takes them back."
        );
    }
}
