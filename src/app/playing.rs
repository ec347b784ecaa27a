//! Playback: frames advanced at the chosen speed within the shot (or looped), never faster than they decode.

use super::*;

impl AnnotatorApp {
    pub(super) fn advance_playback(&mut self) {
        let (Some(playback), Some(clip)) = (self.playback, self.clip) else {
            return;
        };
        let range = self.playback_range(clip.frame_count);
        match playback.step(clip.fps, &range, self.loop_playback, Instant::now()) {
            PlaybackStep::Frame(frame, next_due) => {
                self.frame = frame;
                // No faster than the clip's frames come (a slow playback idles between).
                self.egui_ctx.request_repaint_after(next_due);
            }
            PlaybackStep::Restart(first) => {
                self.frame = first;
                self.playback = Some(Playback::new(first, playback.speed, Instant::now()));
                self.egui_ctx.request_repaint();
            }
            PlaybackStep::End(last) => {
                self.frame = last;
                self.playback = None;
                self.end_playback_stats();
                self.write_stats();
            }
        }
    }

    /// The frames a playback from the current frame runs over: the current shot when
    /// looping, else to the clip's end.
    pub(super) fn playback_range(&self, frame_count: u64) -> std::ops::Range<u64> {
        match &self.doc {
            Some(doc) if self.loop_playback => {
                let shots = Shots::of_project(&doc.project, frame_count);
                shots.range(shots.shot_of(self.frame))
            }
            _ => 0..frame_count,
        }
    }

    pub fn toggle_playback(&mut self) {
        self.playback = match self.playback {
            Some(_) => {
                self.end_playback_stats();
                self.write_stats();
                None
            }
            None => {
                self.stats.playback_start = self.stats.frame_intervals_ms.len();
                let range = self.playback_range(self.clip.map_or(0, |c| c.frame_count));
                if self.frame + 1 >= range.end {
                    self.frame = if self.loop_playback { range.start } else { 0 };
                }
                Some(Playback::new(
                    self.frame,
                    self.playback_speed(),
                    Instant::now(),
                ))
            }
        };
    }

    /// The playback speed, as a fraction of the clip's rate.
    pub fn playback_speed(&self) -> f64 {
        SPEEDS.get(self.speed_index).copied().unwrap_or(1.0)
    }

    /// Sets the playback speed to `SPEEDS[index]` (clamped); a playback under way goes on
    /// from the current frame at the new speed.
    pub fn set_speed_index(&mut self, index: usize) {
        self.speed_index = index.min(SPEEDS.len() - 1);
        if self.playback.is_some() {
            self.playback = Some(Playback::new(
                self.frame,
                self.playback_speed(),
                Instant::now(),
            ));
        }
        self.status = format!("Playback at {}", describe_speed(self.playback_speed()));
    }

    pub fn set_loop_playback(&mut self, looping: bool) {
        self.loop_playback = looping;
        self.status = if looping {
            "Playback loops over the current shot".into()
        } else {
            "Playback stops at the end of the clip".into()
        };
    }

    pub fn loops_playback(&self) -> bool {
        self.loop_playback
    }

    pub fn is_playing(&self) -> bool {
        self.playback.is_some()
    }
}
