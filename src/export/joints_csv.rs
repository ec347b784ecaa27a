//! The joints CSV of `solve --joints` (spec "Outputs of solve"): one row per frame, per actor,
//! per joint of the skeleton (optional markers included, estimated where not marked), in the
//! world frame, with where the value came from and its reprojection error where the joint
//! has a 2D target in that frame.

use std::fmt::Write;

use crate::body::Joint;
use crate::motion::ActorSolution;

pub const HEADER: &str = "frame,actor,joint,x_m,y_m,z_m,source,reprojection_px";
/// The optional columns after the spec's (`solve --joint-origins`): where each joint's value
/// came from (`clicked`, `estimated`, `tracked`, `interpolated`) and how much its 2D evidence
/// was trusted, in [0, 1].
pub const ORIGIN_COLUMNS: &str = "origin,confidence";

/// The CSV text for every actor over the clip; with `origins`, the [`ORIGIN_COLUMNS`] too.
/// `reprojection_px` is against the click on key-frames and against the fused track on
/// tracked in-betweens.
pub fn joints_csv(actors: &[ActorSolution], frame_count: u64, origins: bool) -> String {
    let mut text = String::with_capacity(72 * Joint::COUNT * actors.len() * frame_count as usize);
    text.push_str(HEADER);
    if origins {
        text.push(',');
        text.push_str(ORIGIN_COLUMNS);
    }
    text.push('\n');
    for frame in 0..frame_count as usize {
        for actor in actors {
            let Some(joints) = actor.joints(frame) else {
                continue;
            };
            let source = actor.poses[frame].1;
            let traces = actor.traces.get(frame);
            for joint in Joint::ALL {
                let p = joints[joint.index()];
                let trace = traces.map(|t| t[joint.index()]);
                let reprojection = trace
                    .and_then(|t| t.reprojection_px)
                    .map(|e| format!("{e:.3}"))
                    .unwrap_or_default();
                let _ = write!(
                    text,
                    "{frame},{},{},{:.5},{:.5},{:.5},{},{reprojection}",
                    actor.actor_id,
                    joint.name(),
                    p.x,
                    p.y,
                    p.z,
                    source.name()
                );
                if origins {
                    match trace {
                        Some(t) => {
                            let _ = write!(text, ",{},{:.3}", t.origin.name(), t.confidence);
                        }
                        None => text.push_str(",,"),
                    }
                }
                text.push('\n');
            }
        }
    }
    text
}
