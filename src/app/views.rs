//! The views of the project in the window (spec "several views"): which one is in front (its
//! video in the video view, the floor and joint tools on its key-frames), its frame at the
//! first view's current frame (the timeline keeps the first view's clock), adding and
//! removing views, their time offsets, and the check of those offsets against the first
//! view ([`crate::motion::views::check_time_offsets`], on a thread of its own).

use super::*;
use crate::motion::views::{OffsetCheck, check_time_offsets};
use crate::project::types::View;
use crate::video::probe::clip_of_project;

/// The views' clips probed from their videos, by view id (or what stopped each).
pub(super) type ProbedClips = Vec<(String, Result<ClipInfo, String>)>;

impl AnnotatorApp {
    /// The view in front.
    pub fn front_view(&self) -> &str {
        &self.front_view
    }

    /// The ids of the project's views, the first view's ([`MAIN_VIEW`]) first.
    pub fn view_ids(&self) -> Vec<String> {
        let mut ids = vec![MAIN_VIEW.to_owned()];
        if let Some(doc) = &self.doc {
            ids.extend(doc.project.views.iter().map(|v| v.id.clone()));
        }
        ids
    }

    /// Brings a view to the front: its video is opened in the video view and the tools work
    /// on its key-frames. An unknown id is refused with a message.
    pub fn set_front_view(&mut self, id: &str) {
        if id == self.front_view {
            return;
        }
        let Some(doc) = &self.doc else { return };
        if id != MAIN_VIEW && doc.project.view(id).is_none() {
            self.status = format!("The project has no view {id:?}.");
            return;
        }
        let video = self.view_video_file(id);
        self.front_view = id.to_owned();
        self.pending_corners.clear();
        self.selected = None;
        self.dragging = None;
        self.view = None;
        match video {
            Some(path) => self.start_view_video(id, &path),
            None => self.video = None,
        }
        self.status = match self.front_frame() {
            Some(_) => format!("View {id:?} in front."),
            None => format!(
                "View {id:?} in front; it has no frame at this instant (or its video has not \
                 opened yet)."
            ),
        };
    }

    /// The video file of a view, resolved against the project's folder.
    pub(super) fn view_video_file(&self, id: &str) -> Option<PathBuf> {
        let doc = self.doc.as_ref()?;
        let project_path = doc
            .path
            .clone()
            .unwrap_or_else(|| PathBuf::from("untitled.mocap.json"));
        if id == MAIN_VIEW {
            doc.project.video_file(&project_path)
        } else {
            doc.project.view_project(id)?.video_file(&project_path)
        }
    }

    /// The clock of the view in front (`None` until its rate and length are known).
    pub(super) fn front_clock(&self) -> Option<ViewClock> {
        let doc = self.doc.as_ref()?;
        if self.front_view == MAIN_VIEW {
            // The first view's clock is the window's, known from its clip.
            return self.clip.map(|c| ViewClock {
                fps: c.fps,
                frame_count: c.frame_count,
                time_offset_s: 0.0,
                main_fps: c.fps,
            });
        }
        ViewClock::of_view(&doc.project, &self.front_view)
    }

    /// The frame of the view in front at the first view's current frame: the view's
    /// key-frame taken then, if it has one, else its frame nearest in time; `None` where the
    /// view was not filming, or while its rate is unknown.
    pub fn front_frame(&self) -> Option<u64> {
        if self.front_view == MAIN_VIEW {
            return Some(self.frame);
        }
        let clock = self.front_clock()?;
        let doc = self.doc.as_ref()?;
        let keyed = doc
            .project
            .keyframes
            .iter()
            .filter(|k| k.view_id() == self.front_view)
            .find(|k| clock.main_frame(k.frame) == self.frame as i64)
            .map(|k| k.frame);
        keyed.or_else(|| clock.view_frame(self.frame))
    }

    /// The first view's frame of a frame of the view in front (clamped to the first view's
    /// clip).
    pub(super) fn main_frame_of_front(&self, frame: u64) -> u64 {
        let Some(clock) = self.front_clock() else {
            return self.frame;
        };
        let last = self.clip.map_or(0, |c| c.frame_count.saturating_sub(1)) as i64;
        clock.main_frame(frame).clamp(0, last.max(0)) as u64
    }

    /// The clip of the view in front, once known.
    pub(super) fn front_clip(&self) -> Option<ClipInfo> {
        if self.front_view == MAIN_VIEW {
            return self.clip;
        }
        self.doc
            .as_ref()?
            .project
            .view_project(&self.front_view)?
            .clip()
            .ok()
    }

    /// Where the tools edit now: the view in front and its frame (with a message when that
    /// view has no frame at this instant).
    pub(super) fn edit_target(&mut self) -> Option<(String, u64)> {
        match self.front_frame() {
            Some(frame) => Some((self.front_view.clone(), frame)),
            None => {
                self.status = format!(
                    "View {:?} has no frame at frame {} of the first view: nothing to mark here.",
                    self.front_view, self.frame
                );
                None
            }
        }
    }

    /// Adds a view of the motion filmed by another camera (one undoable edit), its camera
    /// static or moving as the first view's is (the same kind of set-up, most likely), in
    /// sync with the first view until its offset is set, and brings it to the front. Its floor rectangle and joints are then marked as in the first view.
    pub fn add_view(&mut self, video: &Path) {
        if !video.is_file() {
            self.status = format!("{}: no such file", video.display());
            return;
        }
        let Some(doc) = &self.doc else { return };
        let ids = self.view_ids();
        let id = (2..)
            .map(|n| format!("view{n}"))
            .find(|id| !ids.contains(id))
            .unwrap_or_else(|| "view".into());
        let folder = doc
            .path
            .as_ref()
            .and_then(|p| p.parent())
            .map(Path::to_path_buf);
        let written = folder
            .as_deref()
            .and_then(|f| video.strip_prefix(f).ok())
            .unwrap_or(video)
            .to_string_lossy()
            .into_owned();
        let view = View {
            id: id.clone(),
            video: Some(crate::project::VideoInfo {
                path: Some(written),
                ..Default::default()
            }),
            camera: crate::project::CameraSettings {
                motion: doc.project.camera.motion,
                ..Default::default()
            },
            time_offset_s: None,
            extra: Default::default(),
        };
        self.apply_edit(EditScope::Everything, false, |p| p.views.push(view));
        self.set_front_view(&id);
        self.status = format!(
            "Added view {id:?} ({}). Mark the floor rectangle in it, then the joints; set its \
             time offset if it did not start with the first view.",
            video.display()
        );
    }

    /// Removes the view in front with its key-frames and detections (one undoable edit);
    /// the first view cannot be removed.
    pub fn remove_front_view(&mut self) {
        let id = self.front_view.clone();
        if id == MAIN_VIEW {
            self.status = "The first view cannot be removed.".into();
            return;
        }
        self.set_front_view(MAIN_VIEW);
        self.apply_edit(EditScope::Everything, false, |p| {
            p.views.retain(|v| v.id != id);
            p.keyframes.retain(|k| k.view_id() != id);
            p.detections.retain(|d| d.view_id() != id);
        });
        self.status = format!("Removed view {id:?} (Ctrl+Z brings it back).");
    }

    /// Sets a view's time offset in seconds (`merge`: the same drag of the value).
    pub fn set_view_offset(&mut self, id: &str, time_offset_s: f64, merge: bool) {
        if !time_offset_s.is_finite() {
            return;
        }
        let id = id.to_owned();
        self.apply_edit(EditScope::Everything, merge, |p| {
            if let Some(view) = p.views.iter_mut().find(|v| v.id == id) {
                view.time_offset_s = Some(time_offset_s);
            }
        });
    }

    /// The last offset check's findings.
    pub fn offset_findings(&self) -> &[OffsetCheck] {
        &self.offset_findings
    }

    /// Whether an offset check is under way.
    pub fn is_checking_offsets(&self) -> bool {
        self.offset_check.is_some()
    }

    /// Checks every other view's time offset against the first view, on a thread of its own
    /// (it fits the actors again from the first view alone): the findings appear in the
    /// views' panel.
    pub fn check_view_offsets(&mut self) {
        let (Some(doc), Some(clip), Some(solution)) = (&self.doc, self.clip, &self.solution) else {
            self.status = "The offsets are checked against a solution: none yet.".into();
            return;
        };
        if solution.views.is_empty() {
            self.status = "No other view is calibrated yet: mark the floor rectangle in it.".into();
            return;
        }
        let project = doc.project.clone();
        let solution = Arc::clone(solution);
        let ctx = self.egui_ctx.clone();
        match BackgroundJob::spawn(
            "offset check",
            move || ctx.request_repaint(),
            move |_| check_time_offsets(&project, &solution, &clip),
        ) {
            Ok(job) => {
                self.offset_check = Some(job);
                self.status = "Checking the views' time offsets…".into();
            }
            Err(error) => self.status = format!("Cannot check the offsets: {error}"),
        }
    }

    /// Takes the offset check's findings once it has ended; brings back to the first view a
    /// window whose view in front was removed (an undo).
    pub(super) fn poll_views(&mut self) {
        if self.front_view != MAIN_VIEW
            && self
                .doc
                .as_ref()
                .is_none_or(|d| d.project.view(&self.front_view).is_none())
        {
            self.set_front_view(MAIN_VIEW);
        }
        if let Some(job) = &self.offset_check {
            match job.poll() {
                JobPoll::Running => {}
                JobPoll::Done(findings) => {
                    let fps_of = |id: &str| {
                        self.doc
                            .as_ref()
                            .and_then(|d| ViewClock::of_view(&d.project, id))
                            .map_or(f64::INFINITY, |c| c.fps)
                    };
                    self.status = describe_offset_findings(&findings, fps_of);
                    self.offset_findings = findings;
                    self.offset_check = None;
                }
                JobPoll::Lost => {
                    self.status = "The offset check stopped before it ended.".into();
                    self.offset_check = None;
                }
            }
        }
        if let Some(job) = &self.view_probe {
            match job.poll() {
                JobPoll::Running => {}
                JobPoll::Done(probed) => {
                    self.view_probe = None;
                    self.views_probed(probed);
                }
                JobPoll::Lost => self.view_probe = None,
            }
        }
    }

    /// Reads, on a thread of its own, the size, rate and length of every view whose video
    /// the project names without them (a project written by another tool), so that the
    /// solve can calibrate those views before they are brought to the front.
    pub(super) fn probe_view_clips(&mut self) {
        let Some(doc) = &self.doc else { return };
        let project_path = doc
            .path
            .clone()
            .unwrap_or_else(|| PathBuf::from("untitled.mocap.json"));
        let missing: Vec<(String, Project)> = doc
            .project
            .views
            .iter()
            .filter_map(|v| {
                let view_project = doc.project.view_project(&v.id)?;
                (view_project.clip().is_err() && view_project.video_path().is_some())
                    .then(|| (v.id.clone(), view_project))
            })
            .collect();
        if missing.is_empty() {
            return;
        }
        let ctx = self.egui_ctx.clone();
        self.view_probe = BackgroundJob::spawn(
            "view clips",
            move || ctx.request_repaint(),
            move |_| {
                missing
                    .into_iter()
                    .map(|(id, project)| {
                        let clip = clip_of_project(&project, &project_path)
                            .map(|probed| probed.clip)
                            .map_err(|e| e.to_string());
                        (id, clip)
                    })
                    .collect()
            },
        )
        .ok();
    }

    fn views_probed(&mut self, probed: ProbedClips) {
        let Some(doc) = self.doc.as_mut() else { return };
        let mut failures = Vec::new();
        for (id, clip) in probed {
            match clip {
                Ok(clip) => {
                    if let Some(view) = doc.project.views.iter_mut().find(|v| v.id == id) {
                        let video = view.video.get_or_insert_with(Default::default);
                        video.width = Some(clip.width);
                        video.height = Some(clip.height);
                        video.fps = Some(clip.fps);
                        video.frame_count = Some(clip.frame_count);
                    }
                }
                Err(error) => failures.push(format!("view {id:?}: {error}")),
            }
        }
        if !failures.is_empty() {
            self.status = failures.join("; ");
        }
        self.request_solve(EditScope::Everything);
    }
}

/// The offset check's findings in one sentence per view.
fn describe_offset_findings(findings: &[OffsetCheck], fps_of: impl Fn(&str) -> f64) -> String {
    if findings.is_empty() {
        return "No view has clicks at instants the first view's key-frames span: nothing to \
                check."
            .into();
    }
    findings
        .iter()
        .map(|check| {
            let ((offset, distance), (best, best_distance)) = (check.current, check.best);
            if !check.is_doubtful(fps_of(&check.view)) {
                format!(
                    "View {:?}: offset {offset:.3} s fits ({distance:.1} px from the first \
                     view's epipolar lines; no offset within ±1 s fits clearly better).",
                    check.view
                )
            } else {
                format!(
                    "View {:?}: offset {best:.3} s fits better than {offset:.3} s \
                     ({best_distance:.1} px against {distance:.1} px): is the offset right?",
                    check.view
                )
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}
