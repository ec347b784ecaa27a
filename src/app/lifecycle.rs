//! The document's lifecycle: a new project for a clip, opening, installing a document and its video, the recent files, locating a moved video, saving (atomic, autosaved).

use super::*;

impl AnnotatorApp {
    /// Starts a new project for a clip without video (annotations only).
    pub fn new_project_for_clip(&mut self, clip: ClipInfo) {
        let mut project =
            Project::new_for_clip(clip.width, clip.height, clip.fps, clip.frame_count);
        add_defaults(&mut project);
        self.install(Document::new(project, None), Some(clip));
    }

    /// Opens a project (`*.json`) or a video (anything else).
    pub fn open_path(&mut self, path: &Path) {
        let is_project = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        if is_project {
            match Document::open(path) {
                Ok(doc) => {
                    self.recovery = recoverable_autosave(path, &doc.project);
                    let clip = doc.project.clip().ok();
                    let video = doc.project.video_file(path);
                    self.install(doc, clip);
                    if let Some(video) = video {
                        self.start_video(&video);
                    }
                    self.status = format!("Opened {}", path.display());
                    self.remember(path);
                }
                Err(error) => self.status = format!("Cannot open: {error}"),
            }
        } else {
            // A new project from a video: its size and length come with the first reply.
            let mut project = Project::new_for_clip(0, 0, 0.0, 0);
            if let Some(v) = project.video.as_mut() {
                v.path = Some(path.to_string_lossy().into_owned());
                v.width = None;
                v.height = None;
                v.fps = None;
                v.frame_count = None;
            }
            add_defaults(&mut project);
            self.install(Document::new(project, None), None);
            self.start_video(path);
            self.detect_cuts_when_opened = true;
            self.status = format!("Opening {}…", path.display());
            self.remember(path);
        }
    }

    pub(super) fn install(&mut self, doc: Document, clip: Option<ClipInfo>) {
        if let Some(job) = self.cut_detection.take() {
            job.cancel();
        }
        // Detections read for the project being replaced are not given to the new one.
        self.detections_import = None;
        self.detect_cuts_when_opened = false;
        self.doc = Some(doc);
        self.clip = clip;
        self.video = None;
        self.front_view = MAIN_VIEW.into();
        self.offset_check = None;
        self.offset_findings.clear();
        self.view_probe = None;
        self.main_video = None;
        self.probe_view_clips();
        self.frame = 0;
        self.playback = None;
        self.selected = None;
        self.dragging = None;
        self.pending_corners.clear();
        self.view = None;
        self.solution = None;
        self.solve_error = None;
        self.actor = 0;
        self.reference = 0;
        self.request_solve(EditScope::Everything);
    }

    /// Opens the first view's video.
    pub(super) fn start_video(&mut self, path: &Path) {
        self.start_view_video(MAIN_VIEW, path);
    }

    /// Opens a view's video in the video view (the window decodes the view in front).
    pub(super) fn start_view_video(&mut self, view: &str, path: &Path) {
        if view == MAIN_VIEW && self.main_video.as_ref().is_none_or(|(p, _)| p != path) {
            // Another video: tracked in once it has opened.
            self.main_video = None;
        }
        let ctx = self.egui_ctx.clone();
        let fps = self.clip.map_or(25.0, |c| c.fps);
        let options = match &self.doc {
            Some(doc) => source_options(&doc.project, fps),
            None => SourceOptions::frame_rate(fps),
        };
        let service = VideoService::spawn(
            path,
            options,
            DEFAULT_CACHE_BYTES,
            Box::new(move || ctx.request_repaint()),
        );
        static OPENED: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        self.video = Some(VideoState {
            view: view.to_owned(),
            serial: OPENED.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            path: path.to_path_buf(),
            field_rate: options.field_rate,
            service,
            info: None,
            error: None,
            shown: None,
            requested: None,
        });
    }

    pub(super) fn remember(&mut self, path: &Path) {
        let absolute = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        self.recent.retain(|p| p != &absolute);
        self.recent.insert(0, absolute);
        self.recent.truncate(10);
        if let Some(file) = recent_files_path() {
            if let Some(folder) = file.parent() {
                let _ = std::fs::create_dir_all(folder);
            }
            let text: Vec<String> = self
                .recent
                .iter()
                .map(|p| p.to_string_lossy().into_owned())
                .collect();
            let _ = write_file_atomic(&file, text.join("\n").as_bytes());
        }
    }

    /// Points the project at its video found elsewhere (an undoable edit: relative to the
    /// project's folder when it is inside it), and opens it.
    /// Points the view in front at another video file (one undoable edit) and opens it.
    pub fn relocate_video(&mut self, video: &Path) {
        if !video.exists() {
            self.status = format!("{}: no such file", video.display());
            return;
        }
        let folder = self
            .doc
            .as_ref()
            .and_then(|d| d.path.as_ref())
            .and_then(|p| p.parent())
            .map(Path::to_path_buf);
        let written = folder
            .as_deref()
            .and_then(|f| video.strip_prefix(f).ok())
            .unwrap_or(video)
            .to_string_lossy()
            .into_owned();
        let view = self.front_view.clone();
        self.apply_edit(EditScope::Everything, false, |p| {
            let video = if view == MAIN_VIEW {
                p.video.as_mut()
            } else {
                p.views
                    .iter_mut()
                    .find(|v| v.id == view)
                    .map(|v| v.video.get_or_insert_with(Default::default))
            };
            if let Some(v) = video {
                v.path = Some(written);
            }
        });
        self.start_view_video(&view, video);
        self.status = format!("The video is now {}", video.display());
    }

    pub(super) fn autosave_now(&mut self) {
        let Some(doc) = self.doc.as_mut() else {
            return;
        };
        if doc.path.is_none() {
            // Nowhere to put a sidecar before the first save.
            return;
        }
        if let Some((path, project)) = doc.take_autosave() {
            self.last_autosave = Instant::now();
            // Off the interface thread: a save is an fsync.
            let _ = std::thread::Builder::new()
                .name("autosave".into())
                .spawn(move || {
                    let _ = save_project(&project, &path);
                });
        }
    }

    /// Saves to the project's path (or asks for one).
    pub fn save(&mut self) {
        let Some(doc) = self.doc.as_mut() else {
            return;
        };
        if doc.path.is_none() {
            self.prompt(PromptKind::SaveAs);
            return;
        }
        match doc.save() {
            Ok(_) => {
                self.status = format!(
                    "Saved {}",
                    doc.path.as_deref().unwrap_or(Path::new("")).display()
                )
            }
            Err(error) => self.status = format!("Not saved: {error}"),
        }
    }

    /// Saves to `path` and makes it the project's file.
    pub fn save_as(&mut self, path: &Path) {
        let Some(doc) = self.doc.as_mut() else {
            return;
        };
        // A video path relative to the new folder where it can be.
        if let Some(video) = doc.project.video.as_mut()
            && let Some(p) = video.path.clone()
        {
            let absolute = match &doc.path {
                Some(old) => resolve_relative(old, &p),
                None => PathBuf::from(&p),
            };
            video.path = Some(relative_to(path, &absolute));
        }
        match doc.save_as(path) {
            Ok(()) => {
                self.status = format!("Saved {}", path.display());
                self.remember(path);
            }
            Err(error) => self.status = format!("Not saved: {error}"),
        }
    }
}

pub(super) fn recent_files_path() -> Option<PathBuf> {
    // $XDG_CONFIG_HOME or ~/.config on Linux, the platform's place elsewhere.
    Some(
        dirs::config_dir()?
            .join("mocap-annotator")
            .join("recent.txt"),
    )
}

pub(super) fn load_recent() -> Vec<PathBuf> {
    recent_files_path()
        .and_then(|p| std::fs::read_to_string(p).ok())
        .map(|t| {
            t.lines()
                .filter(|l| !l.is_empty())
                .map(PathBuf::from)
                .collect()
        })
        .unwrap_or_default()
}

pub(super) fn new_actor(id: &str) -> Actor {
    Actor {
        id: id.to_string(),
        name: None,
        color: None,
        height_m: None,
        skeleton: None,
        bone_lengths_m: Default::default(),
        extra: Default::default(),
    }
}

/// A new project gets one reference and one actor to start with.
pub(super) fn add_defaults(project: &mut Project) {
    if project.references.is_empty() {
        project.references.push(Reference {
            id: "floor".into(),
            width_m: 2.0,
            length_m: 2.0,
            origin_m: None,
            yaw_deg: None,
            extra: Default::default(),
        });
    }
    if project.actors.is_empty() {
        project.actors.push(new_actor("actor1"));
    }
}

/// A project's relative path resolved against the project file's folder.
pub(super) fn resolve_relative(project_path: &Path, path: &str) -> PathBuf {
    let p = Path::new(path);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        project_path.parent().unwrap_or(Path::new(".")).join(p)
    }
}

/// `target` relative to the folder of `project_path` where it is inside it, else absolute.
pub(super) fn relative_to(project_path: &Path, target: &Path) -> String {
    let folder = project_path.parent().unwrap_or(Path::new("."));
    let folder = std::fs::canonicalize(folder).unwrap_or_else(|_| folder.to_path_buf());
    let target_abs = std::fs::canonicalize(target).unwrap_or_else(|_| target.to_path_buf());
    target_abs
        .strip_prefix(&folder)
        .map(|r| r.to_string_lossy().into_owned())
        .unwrap_or_else(|_| target_abs.to_string_lossy().into_owned())
}
