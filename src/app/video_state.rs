//! The window's video: the decoding thread's frames taken as they arrive, the clip's values once it opens, the image-to-screen transform and the pixel aspect.

use super::*;

impl AnnotatorApp {
    pub(super) fn poll_video(&mut self) {
        self.sync_pixel_aspect();
        // The project's field rate changed (an edit, undo or redo): the video is opened
        // again, and its clip (twice or half the frames) replaces the old one.
        let field_rate = self.doc.as_ref().is_some_and(|d| d.project.field_rate());
        if let Some(video) = &self.video
            && video.view == MAIN_VIEW
            && video.field_rate != field_rate
        {
            let path = video.path.clone();
            self.clip = None;
            // The current picture stays: frame n is field 2n (after an edit, undo or redo).
            self.frame = if field_rate {
                self.frame * 2
            } else {
                self.frame / 2
            };
            // Cuts being detected would come in the other frame numbering.
            if let Some(job) = self.cut_detection.take() {
                job.cancel();
                self.status = "Shot cut detection cancelled: the frame numbering changed.".into();
            }
            self.start_video(&path);
        }
        let Some(video) = self.video.as_mut() else {
            return;
        };
        let mut opened: Option<(ClipInfo, String)> = None;
        // The first view's video opened again as it was (back from another view in front).
        let mut reopened = false;
        for reply in video.service.replies() {
            match reply {
                FrameReply::Opened(Ok(info)) => {
                    let clip = ClipInfo {
                        width: info.width,
                        height: info.height,
                        fps: info.fps,
                        frame_count: info.frame_count,
                        pixel_aspect: self
                            .doc
                            .as_ref()
                            .and_then(|d| d.project.pixel_aspect())
                            .unwrap_or(info.sample_aspect_ratio),
                    };
                    let codec = if info.interlaced {
                        format!("{}, interlaced: deinterlaced by bwdif", info.codec)
                    } else {
                        info.codec.clone()
                    };
                    opened = Some((clip, codec));
                    if video.view == MAIN_VIEW {
                        let main = Some((
                            video.path.clone(),
                            (info.width, info.height, info.frame_count),
                        ));
                        reopened = self.main_video == main && self.clip.is_some();
                        self.main_video = main;
                    }
                    video.info = Some(info);
                }
                FrameReply::Opened(Err(error)) => {
                    video.error = Some(error.to_string());
                    self.status = error.to_string();
                }
                FrameReply::Frame {
                    frame,
                    reduction,
                    result,
                } => match result {
                    Ok(image) => {
                        video.shown = Some((frame, reduction, image));
                        video.error = None;
                    }
                    Err(error) => video.error = Some(error.to_string()),
                },
            }
        }
        let view = video.view.clone();
        if let Some((clip, codec)) = opened
            && !reopened
        {
            if view == MAIN_VIEW {
                self.video_opened(clip, &codec);
            } else {
                self.view_video_opened(&view, clip, &codec);
            }
        }
        // The frame of the view in front at the first view's current frame (none where that
        // view was not filming).
        let front_frame = self.front_frame();
        let reduction = self.display_reduction;
        let playing = self.playback.is_some();
        if let Some(video) = self.video.as_mut()
            && let Some(frame) = front_frame
        {
            let want = (frame, reduction);
            if video.info.is_some() && video.requested != Some(want) {
                let ahead = if playing { 30 } else { 4 };
                let _ = video.service.request(want.0, ahead, want.1);
                video.requested = Some(want);
            }
        }
    }

    /// Another view's video opened: its size, rate and length are written into the project
    /// (as the first view's are, so that it stands alone), and the solve runs again.
    fn view_video_opened(&mut self, view: &str, clip: ClipInfo, codec: &str) {
        let Some(doc) = self.doc.as_mut() else { return };
        let Some(entry) = doc.project.views.iter_mut().find(|v| v.id == view) else {
            return;
        };
        let video = entry.video.get_or_insert_with(Default::default);
        let known = (video.width, video.height, video.frame_count);
        if known.0.is_some()
            && known != (Some(clip.width), Some(clip.height), Some(clip.frame_count))
        {
            self.status = format!(
                "View {view:?}: the project says {}×{}, {} frames; the video has {}×{}, {} frames.",
                known.0.unwrap_or(0),
                known.1.unwrap_or(0),
                known.2.unwrap_or(0),
                clip.width,
                clip.height,
                clip.frame_count
            );
        } else {
            self.status = format!(
                "View {view:?}: {}×{}, {:.2} fps, {} frames ({codec}).",
                clip.width, clip.height, clip.fps, clip.frame_count
            );
        }
        let before = (video.width, video.height, video.fps, video.frame_count);
        video.width = Some(clip.width);
        video.height = Some(clip.height);
        video.fps = Some(clip.fps);
        video.frame_count = Some(clip.frame_count);
        // (Brought to the front again, the view's clip is as it was: nothing to solve.)
        if before != (video.width, video.height, video.fps, video.frame_count) {
            self.request_solve(EditScope::Everything);
        }
    }

    pub(super) fn video_opened(&mut self, clip: ClipInfo, codec: &str) {
        if let Some(doc) = self.doc.as_ref()
            && let Ok(w) = doc.project.clip()
            && (w.width != clip.width
                || w.height != clip.height
                || w.frame_count != clip.frame_count)
        {
            self.status = format!(
                "The project says {}×{}, {} frames; the video has {}×{}, {} frames.",
                w.width, w.height, w.frame_count, clip.width, clip.height, clip.frame_count
            );
        }
        let stream_aspect = clip.pixel_aspect;
        if self.clip.is_none() {
            self.clip = Some(clip);
            if let Some(doc) = self.doc.as_mut()
                && let Some(v) = doc.project.video.as_mut()
            {
                // Written into the project so that it stands alone.
                v.width = Some(clip.width);
                v.height = Some(clip.height);
                v.fps = Some(clip.fps);
                v.frame_count = Some(clip.frame_count);
            }
            let pixels = if (clip.pixel_aspect - 1.0).abs() > 1e-6 {
                format!(", pixels {:.3} times as wide as high", clip.pixel_aspect)
            } else {
                String::new()
            };
            self.status = format!(
                "{}×{}{pixels}, {:.2} fps, {} frames ({codec}).",
                clip.width, clip.height, clip.fps, clip.frame_count
            );
        }
        // The stream's pixel aspect, when the project does not say: offered once per video as
        // an edit of the project (the spec's pixels are square unless the project says
        // otherwise), which undo takes back; the clip's aspect follows the project.
        let written_aspect = self.doc.as_ref().and_then(|d| d.project.pixel_aspect());
        let video_path = self.video.as_ref().map(|v| v.path.clone());
        if written_aspect.is_none()
            && (stream_aspect - 1.0).abs() > 1e-9
            && self.aspect_offered_for != video_path
        {
            self.aspect_offered_for = video_path;
            self.apply_edit(EditScope::Everything, false, |p| {
                if let Some(v) = p.video.as_mut() {
                    v.pixel_aspect = Some(stream_aspect);
                }
            });
            // (Not an edit of the user's to time.)
            self.stats.edit_started = None;
            self.status = format!(
                "{} Its pixels are {stream_aspect:.3} times as wide as high: written in the \
                 project (undo to treat them as square).",
                self.status
            );
        }
        self.sync_pixel_aspect();
        if std::mem::take(&mut self.detect_cuts_when_opened) {
            self.detect_shot_cuts();
        }
        self.request_solve(EditScope::Everything);
    }

    pub(super) fn transform_for(&self, rect: Rect) -> ViewTransform {
        let image = self
            .front_clip()
            .map_or([1920.0, 1080.0], |c| [c.width as f32, c.height as f32]);
        let aspect = self.pixel_aspect() as f32;
        match self.view {
            // (A view zoomed before the clip's pixel aspect was known takes it now.)
            Some(view) => ViewTransform {
                pixel_aspect: aspect,
                ..view
            },
            None => ViewTransform::fit_with_aspect(image, aspect, [rect.width(), rect.height()]),
        }
    }

    /// The clip's pixel aspect is the project's (square when it does not say): after an
    /// edit, an undo or a redo as after opening.
    pub(super) fn sync_pixel_aspect(&mut self) {
        let written = self.doc.as_ref().and_then(|d| d.project.pixel_aspect());
        if let Some(clip) = self.clip.as_mut() {
            clip.pixel_aspect = written.unwrap_or(1.0);
        }
    }

    /// Width / height of the pixels of the view in front (1 until its clip is known).
    pub(super) fn pixel_aspect(&self) -> f64 {
        self.front_clip()
            .map(|c| c.pixel_aspect)
            .filter(|a| a.is_finite() && *a > 0.0)
            .unwrap_or(1.0)
    }
}

/// The factor (1, 2 or 4) by which a frame shown `scale` screen pixels per image pixel can
/// be reduced without losing a pixel on the screen.
pub(super) fn display_reduction(scale: f32) -> u32 {
    match scale {
        s if s.is_finite() && s > 0.0 && s <= 0.25 => 4,
        s if s.is_finite() && s > 0.0 && s <= 0.5 => 2,
        _ => 1,
    }
}
