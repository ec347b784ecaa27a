//! Interface timings for the README (`MOCAP_ANNOTATOR_STATS=file`): frame intervals,
//! edit-to-overlay latency, playback rates, written as JSON on exit.

use super::*;

impl AnnotatorApp {
    pub(super) fn end_playback_stats(&mut self) {
        let intervals = self
            .stats
            .frame_intervals_ms
            .get(self.stats.playback_start..)
            .unwrap_or_default();
        if !intervals.is_empty() {
            let entry = (intervals.len(), median_ms(intervals));
            self.stats.playbacks.push(entry);
        }
    }

    /// One edit's time from the edit to the frame on screen that shows its answer.
    pub(super) fn record_edit_latency(&mut self, ms: f64) {
        self.stats.edit_to_overlay_ms.push(ms);
        if self.stats.edit_during_network {
            self.stats.edit_to_overlay_during_network_ms.push(ms);
        }
    }

    pub(super) fn write_stats(&self) {
        let Some(path) = &self.stats_path else { return };
        let round = |v: f64| (v * 100.0).round() / 100.0;
        let stats = serde_json::json!({
            "frames": self.stats.frame_intervals_ms.len(),
            "frame_interval_median_ms": round(median_ms(&self.stats.frame_intervals_ms)),
            "playbacks_frames_median_ms": self
                .stats
                .playbacks
                .iter()
                .map(|(frames, median)| serde_json::json!([frames, round(*median)]))
                .collect::<Vec<_>>(),
            "frames_during_network": self.stats.frame_intervals_during_network_ms.len(),
            "frame_interval_during_network_median_ms": round(median_ms(
                &self.stats.frame_intervals_during_network_ms
            )),
            "edits_during_network": self.stats.edit_to_overlay_during_network_ms.len(),
            "edit_to_overlay_during_network_median_ms": round(median_ms(
                &self.stats.edit_to_overlay_during_network_ms
            )),
            "edits": self.stats.edit_to_overlay_ms.len(),
            "edit_to_overlay_median_ms": round(median_ms(&self.stats.edit_to_overlay_ms)),
            "edit_solve_ms_stage": self
                .stats
                .edit_solves
                .iter()
                .map(|(ms, stage)| serde_json::json!([round(*ms), format!("{stage:?}")]))
                .collect::<Vec<_>>(),
        });
        let mut text = stats.to_string();
        text.push('\n');
        let _ = write_file_atomic(path, text.as_bytes());
    }
}

/// The median, NaN (written as null) for none.
pub(super) fn median_ms(values: &[f64]) -> f64 {
    let mut values = values.to_vec();
    values.sort_by(f64::total_cmp);
    values.get(values.len() / 2).copied().unwrap_or(f64::NAN)
}
