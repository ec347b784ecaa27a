//! The joints CSV of `solve --joints` (spec "Outputs of solve"): one row per frame, per actor,
//! per joint of the skeleton (optional markers included, estimated where not marked), in the
//! world frame, with where the value came from and its reprojection error where the joint
//! has a 2D target in that frame. Written by the `csv` crate, which quotes as RFC 4180 says
//! (an actor id may hold commas, quotes or line breaks).

use crate::body::Joint;
use crate::motion::{ActorSolution, JointOrigin};

/// The spec's columns.
pub const HEADER: [&str; 8] = [
    "frame",
    "actor",
    "joint",
    "x_m",
    "y_m",
    "z_m",
    "source",
    "reprojection_px",
];
/// The optional columns after the spec's (`solve --joint-origins`): where each joint's value
/// came from (`clicked`, `estimated`, `tracked`, `interpolated`) and how much its 2D evidence
/// was trusted, in [0, 1].
pub const ORIGIN_COLUMNS: [&str; 2] = ["origin", "confidence"];

/// The CSV for every actor over the clip; with `origins`, the [`ORIGIN_COLUMNS`] too.
/// `reprojection_px` is against the click on key-frames and against the fused track on
/// tracked in-betweens.
pub fn joints_csv(actors: &[ActorSolution], frame_count: u64, origins: bool) -> Vec<u8> {
    let capacity = 72 * Joint::COUNT * actors.len() * frame_count as usize;
    let mut csv = super::csv_writer(capacity);
    let mut header: Vec<&str> = HEADER.to_vec();
    if origins {
        header.extend(ORIGIN_COLUMNS);
    }
    // Writing into memory fails only on allocation, which aborts anyway.
    let _ = csv.write_record(&header);
    let mut row: Vec<String> = Vec::with_capacity(header.len());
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
                row.clear();
                row.push(frame.to_string());
                row.push(actor.actor_id.clone());
                row.push(joint.name().to_owned());
                row.extend([p.x, p.y, p.z].map(|v| format!("{v:.5}")));
                // A joint the user placed in 3D is `edited` (the spec's third source).
                let edited = trace.is_some_and(|t| t.origin == JointOrigin::Edited);
                row.push(if edited { "edited" } else { source.name() }.to_owned());
                row.push(
                    trace
                        .and_then(|t| t.reprojection_px)
                        .map(|e| format!("{e:.3}"))
                        .unwrap_or_default(),
                );
                if origins {
                    match trace {
                        Some(t) => {
                            row.push(t.origin.name().to_owned());
                            row.push(format!("{:.3}", t.confidence));
                        }
                        None => row.extend([String::new(), String::new()]),
                    }
                }
                let _ = csv.write_record(&row);
            }
        }
    }
    super::csv_bytes(csv)
}
