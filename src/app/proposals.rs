//! Proposals (`P`): the joints of the current actor that are not marked on this frame, as
//! clicks to correct by dragging: where the pose network saw the joint, its own 2D point,
//! marked occluded where its visibility is below [`OCCLUDED_BELOW`]; elsewhere the
//! solution's joint there (tracked or interpolated between the key-frames). The frame becomes
//! a key-frame. One edit, which undo takes back.

use super::*;
use crate::motion::JointOrigin;

/// A network joint seen with less confidence than this is proposed as occluded (a guess,
/// which the fit weighs less), as the user would mark a joint hidden behind the body.
pub const OCCLUDED_BELOW: f64 = 0.5;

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
        let traces = fitted.traces.get(frame as usize);
        // (joint, px, from the network, occluded)
        let proposals: Vec<(Joint, [f64; 2], bool, bool)> = Joint::ALL
            .into_iter()
            .filter(|j| !marked.contains(j))
            .filter_map(|j| {
                let trace = traces.map(|t| t[j.index()]);
                let network = trace
                    .filter(|t| t.origin == JointOrigin::Proposed)
                    .and_then(|t| Some((t.target_px?, t.confidence)));
                let (px, occluded) = match network {
                    Some((px, confidence)) => (px, confidence < OCCLUDED_BELOW),
                    None => {
                        let p = camera.camera.project(&joints[j.index()])?;
                        ([p.x, p.y], false)
                    }
                };
                let inside = (0.0..width).contains(&px[0]) && (0.0..height).contains(&px[1]);
                let rounded = px.map(|v| (v * 10.0).round() / 10.0);
                inside.then_some((j, rounded, network.is_some(), occluded))
            })
            .collect();
        if proposals.is_empty() {
            self.status = format!("Every joint of {actor} in view is marked on frame {frame}.");
            return;
        }
        let from_network = proposals.iter().filter(|p| p.2).count();
        let occluded = proposals.iter().filter(|p| p.3).count();
        let count = proposals.len();
        self.apply_edit(Self::joints_scope(at, &actor), false, |p| {
            for (joint, px, _, occluded) in proposals {
                tools::place_joint(p, at, &actor, joint, px);
                if occluded {
                    tools::toggle_occluded(p, at, &actor, joint);
                }
            }
        });
        self.status = format!(
            "{count} joints of {actor} proposed on frame {frame} ({from_network} from the pose network, {occluded} of them barely visible: marked occluded): drag any to correct, undo takes them back."
        );
    }
}
