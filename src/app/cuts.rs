//! Shot cuts from the window: detected in the video on a background job, toggled by hand.

use super::*;

impl AnnotatorApp {
    /// Finds the shot cuts of the video on a thread of its own (progress in the menu bar);
    /// when found, they replace the project's, as one edit that undo takes back.
    pub fn detect_shot_cuts(&mut self) {
        let (Some(doc), Some(video)) = (&self.doc, &self.video) else {
            self.status = "No video to detect shot cuts in.".into();
            return;
        };
        if self.cut_detection.is_some() {
            self.status = "The shot cuts are being detected already.".into();
            return;
        }
        let fps = self.clip.map_or(25.0, |c| c.fps);
        let options = source_options(&doc.project, fps);
        let ctx = self.egui_ctx.clone();
        match CutDetectionJob::spawn(&video.path, options, move || ctx.request_repaint()) {
            Ok(job) => {
                self.status = format!("Detecting the shot cuts of {}…", video.path.display());
                self.cut_detection = Some(job);
            }
            Err(e) => self.status = format!("Cannot detect shot cuts: {e}"),
        }
    }

    /// Takes the detection's cuts when it ends.
    pub(super) fn poll_cut_detection(&mut self) {
        let Some(job) = &self.cut_detection else {
            return;
        };
        let poll = job.poll();
        let video = job.video().display().to_string();
        match poll {
            CutDetectionPoll::Running => return,
            CutDetectionPoll::Found(cuts) => {
                let described = describe_cuts(&cuts);
                let changed = self
                    .doc
                    .as_ref()
                    .is_some_and(|d| d.project.shot_cuts() != cuts.as_slice());
                if changed {
                    self.apply_edit(EditScope::Everything, false, |p| {
                        if let Some(v) = p.video.as_mut() {
                            v.shot_cuts = cuts;
                        }
                    });
                }
                self.status = format!("{described} in {video}.");
            }
            CutDetectionPoll::Failed(e) => {
                self.status = format!("Shot cuts not detected: {e}");
            }
            CutDetectionPoll::Cancelled => self.status = "Shot cut detection cancelled.".into(),
        }
        self.cut_detection = None;
    }

    /// The detection's progress (0 to 1) while it runs.
    pub fn cut_detection_progress(&self) -> Option<f32> {
        self.cut_detection.as_ref().map(CutDetectionJob::progress)
    }

    /// A shot cut at the current frame is removed, or one is added (the frame begins a new
    /// shot).
    pub fn toggle_shot_cut(&mut self) {
        let Some(doc) = &self.doc else { return };
        let frame = self.frame;
        if frame == 0 {
            self.status = "Frame 0 begins the first shot: a cut goes on a later frame.".into();
            return;
        }
        let had = doc.project.shot_cuts().contains(&frame);
        self.apply_edit(EditScope::Everything, false, |p| {
            if let Some(v) = p.video.as_mut() {
                if had {
                    v.shot_cuts.retain(|&c| c != frame);
                } else {
                    let at = v.shot_cuts.partition_point(|&c| c < frame);
                    v.shot_cuts.insert(at, frame);
                }
            }
        });
        self.status = if had {
            format!("Removed the shot cut at frame {frame}.")
        } else {
            format!("Frame {frame} begins a new shot.")
        };
    }
}

/// "No shot cuts", "1 shot cut (frame 40)", "3 shot cuts (frames 40, 80, 100)".
pub(super) fn describe_cuts(cuts: &[u64]) -> String {
    let frames: Vec<String> = cuts.iter().map(u64::to_string).collect();
    match cuts.len() {
        0 => "No shot cuts".into(),
        1 => format!("1 shot cut (frame {})", frames[0]),
        n if n <= 12 => format!("{n} shot cuts (frames {})", frames.join(", ")),
        n => format!("{n} shot cuts (frames {}, …)", frames[..12].join(", ")),
    }
}
