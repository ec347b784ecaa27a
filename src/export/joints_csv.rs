//! The joints CSV of `solve --joints` (spec "Outputs of solve"): one row per frame, per actor,
//! per joint of the skeleton (optional markers included, estimated where not marked), in the
//! world frame, with where the value came from and its reprojection error where the joint
//! has a 2D target in that frame.

use std::fmt::Write;

use crate::body::Joint;
use crate::motion::ActorSolution;

pub const HEADER: &str = "frame,actor,joint,x_m,y_m,z_m,source,reprojection_px";

/// The CSV text for every actor over the clip.
pub fn joints_csv(actors: &[ActorSolution], frame_count: u64) -> String {
    let mut text = String::with_capacity(64 * Joint::COUNT * actors.len() * frame_count as usize);
    text.push_str(HEADER);
    text.push('\n');
    for frame in 0..frame_count as usize {
        for actor in actors {
            let Some(joints) = actor.joints(frame) else {
                continue;
            };
            let source = actor.poses[frame].1;
            let keyframe = actor.fit.keyframes.iter().find(|k| k.frame == frame as u64);
            for joint in Joint::ALL {
                let p = joints[joint.index()];
                let reprojection = keyframe
                    .and_then(|k| k.reprojection_px[joint.index()])
                    .map(|e| format!("{e:.3}"))
                    .unwrap_or_default();
                let _ = writeln!(
                    text,
                    "{frame},{},{},{:.5},{:.5},{:.5},{},{reprojection}",
                    actor.actor_id,
                    joint.name(),
                    p.x,
                    p.y,
                    p.z,
                    source.name()
                );
            }
        }
    }
    text
}
