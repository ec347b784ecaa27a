//! The angles CSV of `solve --angles` (spec "Outputs of solve", angles CSV): one row per frame
//! per actor with every posture angle of [`crate::body::posture`] in degrees, then the frame's
//! RULA and REBA scores ([`crate::ergonomics::from_posture`]); a cell is empty where the value
//! is undefined in that frame (the horizontal angle of a vertical segment). Also the per-clip
//! ergonomics summary of `solve --ergonomics-summary`. The README documents each column.

use serde_json::json;

use crate::body::posture::{PostureAngles, posture_angles};
use crate::ergonomics::ClipErgonomicsSummary;
use crate::ergonomics::from_posture::frame_scores;
use crate::ergonomics::reba::RebaRiskLevel;
use crate::ergonomics::rula::RulaActionLevel;
use crate::motion::ActorSolution;

/// The score columns after the angles.
pub const SCORE_COLUMNS: [&str; 4] = [
    "rula_score",
    "rula_action_level",
    "reba_score",
    "reba_action_level",
];

/// The header: `frame`, `actor`, `source`, the angle columns, then the score columns.
pub fn header() -> Vec<String> {
    let mut header: Vec<String> = ["frame", "actor", "source"].map(str::to_owned).to_vec();
    header.extend(neutral_columns().into_iter().map(|(name, _)| name));
    header.extend(SCORE_COLUMNS.map(str::to_owned));
    header
}

fn neutral_columns() -> Vec<(String, Option<f64>)> {
    PostureAngles {
        segments: [(0.0, None); 14],
        trunk_flexion_deg: 0.0,
        trunk_lateral_bending_deg: 0.0,
        trunk_axial_rotation_deg: 0.0,
        neck_flexion_deg: 0.0,
        neck_lateral_bending_deg: 0.0,
        left: Default::default(),
        right: Default::default(),
        ankle_height_difference_m: 0.0,
    }
    .columns()
}

/// The CSV for every actor over the clip (written by the `csv` crate: RFC 4180 quoting).
pub fn angles_csv(actors: &[ActorSolution], frame_count: u64) -> Vec<u8> {
    let header = header();
    let mut csv = super::csv_writer(420 * actors.len() * frame_count as usize);
    // Writing into memory fails only on allocation, which aborts anyway.
    let _ = csv.write_record(&header);
    let mut row: Vec<String> = Vec::with_capacity(header.len());
    for frame in 0..frame_count as usize {
        for actor in actors {
            let Some(joints) = actor.joints(frame) else {
                continue;
            };
            let source = actor.poses[frame].1;
            row.clear();
            row.push(frame.to_string());
            row.push(actor.actor_id.clone());
            row.push(source.name().to_owned());
            match posture_angles(&joints) {
                Some(angles) => {
                    for (_, value) in angles.columns() {
                        row.push(value.map(|v| format!("{v:.2}")).unwrap_or_default());
                    }
                    let (rula, reba) = frame_scores(&angles);
                    match rula {
                        Some(r) => {
                            row.push(r.grand_score.to_string());
                            row.push(r.action_level.number().to_string());
                        }
                        None => row.extend([String::new(), String::new()]),
                    }
                    match reba {
                        Some(r) => {
                            row.push(r.reba_score.to_string());
                            row.push(r.risk_level.action_level().to_string());
                        }
                        None => row.extend([String::new(), String::new()]),
                    }
                }
                None => row.resize(header.len(), String::new()),
            }
            let _ = csv.write_record(&row);
        }
    }
    super::csv_bytes(csv)
}

/// The per-clip ergonomics summary of every actor: the share of the clip's frames in each
/// RULA action level and REBA risk level (JSON).
pub fn ergonomics_summary_json(actors: &[ActorSolution], frame_count: u64) -> String {
    let mut per_actor = Vec::new();
    for actor in actors {
        let mut summary = ClipErgonomicsSummary::new();
        for frame in 0..frame_count as usize {
            let scores = actor
                .joints(frame)
                .and_then(|j| posture_angles(&j))
                .map(|a| frame_scores(&a));
            let (rula, reba) = scores.unwrap_or((None, None));
            summary.record_rula_frame(rula.as_ref());
            summary.record_reba_frame(reba.as_ref());
        }
        let rula: Vec<_> = RulaActionLevel::ALL
            .iter()
            .map(|l| {
                json!({
                    "action_level": l.number(),
                    "description": l.description(),
                    "frames": summary.rula_frames_at(*l),
                    "share": summary.rula_share_at(*l),
                })
            })
            .collect();
        let reba: Vec<_> = RebaRiskLevel::ALL
            .iter()
            .map(|l| {
                json!({
                    "action_level": l.action_level(),
                    "description": l.description(),
                    "frames": summary.reba_frames_at(*l),
                    "share": summary.reba_share_at(*l),
                })
            })
            .collect();
        per_actor.push(json!({
            "actor": actor.actor_id,
            "frames": frame_count,
            "rula": { "scored_frames": summary.rula_scored_frames(), "levels": rula },
            "reba": { "scored_frames": summary.reba_scored_frames(), "levels": reba },
        }));
    }
    let mut text = serde_json::to_string_pretty(&json!({ "actors": per_actor }))
        .unwrap_or_else(|_| "{}".into());
    text.push('\n');
    text
}
