//! The annotator window (eframe + egui, drawn with wgpu).
//!
//! The window owns a [`Document`] (the project, its undo history and autosave), a
//! [`VideoService`] (the decoding thread) and a [`BackgroundSolver`] (the solver thread).
//! It never waits for either: it sends requests and takes the answers that have arrived,
//! each thread waking it when one is ready. The video frame and the overlay are drawn by the
//! project's own pipelines ([`crate::render`]) in an egui paint callback; egui draws the
//! panels and the text.
//!
//! Layout: the menu bar on top; the tools on the left; the 3D view on the right; the
//! timeline at the bottom; the video in the middle.

pub mod cut_detection_job;
pub mod document;
pub mod playback;
pub mod solver;
pub mod tools;
pub mod view3d;

use playback::{NORMAL_SPEED, Playback, PlaybackStep, SPEEDS, describe_speed};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use eframe::egui::{self, Color32, Key, Modifiers, PointerButton, Pos2, Rect, Sense, Vec2};
use eframe::egui_wgpu;

use crate::body::Joint;
use crate::export::outputs::{OutputRequest, OutputSource, write_outputs};
use crate::export::write_file_atomic;
use crate::geometry::calibration::CalibrationError;
use crate::motion::shots::Shots;
use crate::motion::{JointOrigin, Solution, SolveError};
use crate::project::{Actor, ClipInfo, Project, Reference, save_project};
use crate::render::overlay::{OverlayStyle, actor_color, overlay_primitives};
use crate::render::{Primitive, ViewRenderer, ViewScene, ViewTransform};
use crate::video::cache::DEFAULT_CACHE_BYTES;
use crate::video::probe::source_options;
use crate::video::{FrameReply, RgbaFrame, SourceOptions, VideoInfo, VideoService};
use cut_detection_job::{CutDetectionJob, CutDetectionPoll};

use document::{Document, EditScope, recoverable_autosave};
use solver::{BackgroundSolver, LatestAnswer, SolveStage};
use tools::MarkRef;
use view3d::{Orbit, view3d_primitives};

/// How often the work is autosaved even without edits (it is also saved on every edit).
const AUTOSAVE_EVERY: Duration = Duration::from_secs(30);
/// Pick radius for marks, in screen points.
const PICK_RADIUS_PT: f32 = 10.0;
const VIDEO_VIEW: u64 = 1;
const VIEW_3D: u64 = 2;

/// The active tool.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tool {
    /// Select and drag marks.
    Select,
    /// Click the 4 corners of the selected reference.
    Floor,
    /// Click the joints in the template's order.
    Joints,
}

/// Where the window's frame comes from.
#[derive(Debug)]
struct VideoState {
    path: PathBuf,
    /// Opened at field rate (the project's `video.field_rate` when it was opened).
    field_rate: bool,
    service: VideoService,
    info: Option<VideoInfo>,
    error: Option<String>,
    /// The latest decoded frame (maybe not the current one while decoding catches up), and
    /// the factor its width and height were divided by.
    shown: Option<(u64, u32, Arc<RgbaFrame>)>,
    /// The frame and reduction last asked for.
    requested: Option<(u64, u32)>,
}

/// The factor (1, 2 or 4) by which a frame shown `scale` screen pixels per image pixel can
/// be reduced without losing a pixel on the screen.
fn display_reduction(scale: f32) -> u32 {
    match scale {
        s if s.is_finite() && s > 0.0 && s <= 0.25 => 4,
        s if s.is_finite() && s > 0.0 && s <= 0.5 => 2,
        _ => 1,
    }
}

/// Interface timings, for the README's figures (`MOCAP_ANNOTATOR_STATS=file`).
#[derive(Debug, Default)]
struct Stats {
    last_frame: Option<Instant>,
    frame_intervals_ms: Vec<f64>,
    edit_to_overlay_ms: Vec<f64>,
    edit_started: Option<Instant>,
    /// An edit whose solution a frame has drawn, and that frame's number: the time is taken
    /// when the next frame starts (the drawn frame has then been rendered and shown).
    edit_drawn: Option<(Instant, u64)>,
    /// Where the current playback's intervals start in `frame_intervals_ms`.
    playback_start: usize,
    /// Each finished playback's frame count and median interval (the first play of a clip
    /// decodes as it goes; a second finds the frames in the cache).
    playbacks: Vec<(usize, f64)>,
    /// For each timed edit, how long the solver took over the answer that was drawn, and
    /// which answer it was.
    edit_solves: Vec<(f64, SolveStage)>,
}

fn median_ms(values: &[f64]) -> f64 {
    let mut values = values.to_vec();
    values.sort_by(f64::total_cmp);
    values.get(values.len() / 2).copied().unwrap_or(f64::NAN)
}

/// A progress bar with what it measures, for the menu bar (laid out right to left).
fn progress_bar(ui: &mut egui::Ui, done: f32, what: &str) {
    ui.add(
        egui::ProgressBar::new(done)
            .desired_width(120.0)
            .show_percentage(),
    );
    ui.label(what);
}

/// The quality of every in-between, for the timeline's strip, in 8 steps (0 good … 7 bad):
/// the share of joints whose track was lost (only interpolated), or the tracked joints'
/// reprojection error, the worse over the actors; None on key-frames and where no actor was
/// tracked (without a video every in-between is interpolated, which is no fault of the
/// frame's).
fn inbetween_quality_steps(solution: &Solution) -> Vec<Option<u8>> {
    let tracked_actors: Vec<_> = solution
        .actors
        .iter()
        .filter(|a| {
            a.traces
                .iter()
                .flatten()
                .any(|t| t.origin == JointOrigin::Tracked)
        })
        .collect();
    let frame_count = tracked_actors
        .iter()
        .map(|a| a.traces.len())
        .max()
        .unwrap_or(0);
    let step_of = |frame: usize| -> Option<u8> {
        let mut worst: Option<f32> = None;
        for actor in &tracked_actors {
            let Some(trace) = actor.traces.get(frame) else {
                continue;
            };
            if trace
                .iter()
                .any(|t| matches!(t.origin, JointOrigin::Clicked | JointOrigin::Estimated))
            {
                return None;
            }
            let lost = trace
                .iter()
                .filter(|t| t.origin == JointOrigin::Interpolated)
                .count() as f32
                / trace.len().max(1) as f32;
            let errors: Vec<f64> = trace.iter().filter_map(|t| t.reprojection_px).collect();
            let error = if errors.is_empty() {
                0.0
            } else {
                ((errors.iter().sum::<f64>() / errors.len() as f64 - 2.0) / 10.0) as f32
            };
            let t = lost.max(error);
            worst = Some(worst.map_or(t, |w: f32| w.max(t)));
        }
        worst.map(|t| (t.clamp(0.0, 1.0) * 7.0).round() as u8)
    };
    (0..frame_count).map(step_of).collect()
}

/// What the solution says of the skeleton joint drawn nearest to `point_in_image` on
/// `frame` (within `radius_px`): where its value came from, the track's confidence and the
/// reprojection error against its 2D target.
fn hovered_joint_text(
    solution: &Solution,
    frame: usize,
    point_in_image: [f64; 2],
    radius_px: f64,
    pixel_aspect: f64,
) -> Option<String> {
    let camera = &solution.cameras.get(frame)?.camera;
    let target = nalgebra::Point2::new(point_in_image[0], point_in_image[1]);
    let mut best: Option<(f64, &crate::motion::ActorSolution, Joint)> = None;
    for actor in &solution.actors {
        let Some(joints) = actor.joints(frame) else {
            continue;
        };
        for joint in Joint::ALL {
            let Some(p) = camera.project(&joints[joint.index()]) else {
                continue;
            };
            let distance = ((p.x - target.x) * pixel_aspect).hypot(p.y - target.y);
            if distance <= radius_px && best.is_none_or(|(d, ..)| distance < d) {
                best = Some((distance, actor, joint));
            }
        }
    }
    let (_, actor, joint) = best?;
    let trace = actor.traces.get(frame).map(|t| t[joint.index()]);
    let mut text = format!("{} ({})", joint.name(), actor.actor_id);
    match trace {
        Some(trace) => {
            text.push_str(&format!(": {}", trace.origin.name()));
            if trace.origin == JointOrigin::Tracked {
                text.push_str(&format!(", confidence {:.2}", trace.confidence));
            }
            if let Some(error) = trace.reprojection_px {
                text.push_str(&format!(", {error:.1} px"));
            }
        }
        None => text.push_str(": interpolated"),
    }
    Some(text)
}

/// The application state behind the window.
pub struct AnnotatorApp {
    doc: Option<Document>,
    clip: Option<ClipInfo>,
    video: Option<VideoState>,
    frame: u64,
    playback: Option<Playback>,
    /// Index in [`SPEEDS`] of the playback speed.
    speed_index: usize,
    /// Playback starts again at the current shot's first frame when it passes its last.
    loop_playback: bool,
    /// The factor by which the video view can take its frames reduced (see
    /// [`display_reduction`]), from its last drawing.
    display_reduction: u32,
    /// The solver generation whose answer (a solution or an error) was taken last.
    answered_generation: u64,
    /// The generation a frame drew early (see [`LateOverlay`]) and that frame's number.
    late_drawn: Arc<Mutex<Option<(u64, u64)>>>,
    tool: Tool,
    actor: usize,
    reference: usize,
    selected: Option<MarkRef>,
    dragging: Option<MarkRef>,
    /// Corners placed so far by the floor tool on the current frame.
    pending_corners: Vec<[f64; 2]>,
    /// Image → viewport (points, relative to the view's top-left); None: fit.
    view: Option<ViewTransform>,
    /// The video view's rectangle on screen in the last frame (points).
    pub last_viewport: Option<Rect>,
    orbit: Orbit,
    /// The 3D view keeps the actors in its centre (until the user pans).
    orbit_follows: bool,
    solver: BackgroundSolver,
    solution: Option<Arc<Solution>>,
    solve_error: Option<String>,
    last_solve: Option<(Duration, SolveStage)>,
    status: String,
    show_help: bool,
    recent: Vec<PathBuf>,
    path_prompt: Option<PathPrompt>,
    recovery: Option<Project>,
    quit_prompt: bool,
    allow_close: bool,
    last_autosave: Instant,
    stats: Stats,
    stats_path: Option<PathBuf>,
    egui_ctx: egui::Context,
    overlay_export: Option<OverlayExport>,
    /// The video whose pixel aspect was offered to the project (once per video).
    aspect_offered_for: Option<PathBuf>,
    /// Shot cuts being detected in the video.
    cut_detection: Option<CutDetectionJob>,
    /// Detect the shot cuts once the video opens (a new project from a video).
    detect_cuts_when_opened: bool,
    /// The timeline's in-between quality steps of a solution.
    inbetween_quality: Option<(Arc<Solution>, Vec<Option<u8>>)>,
}

impl std::fmt::Debug for AnnotatorApp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AnnotatorApp")
            .field("frame", &self.frame)
            .field("tool", &self.tool)
            .finish_non_exhaustive()
    }
}

/// What a path prompt is for.
#[derive(Debug, Clone, PartialEq, Eq)]
enum PromptKind {
    Open,
    /// Where the project's video is, when it cannot be opened where the project says.
    LocateVideo,
    SaveAs,
    Export(ExportKind),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportKind {
    Bvh,
    Joints,
    Angles,
    Cameras,
    /// The share of time in each RULA / REBA level (JSON).
    ErgonomicsSummary,
    /// The video with the overlay drawn over it (H.264 mp4), made on a thread of its own.
    OverlayVideo,
}

/// An overlay video being written on its own thread.
#[derive(Debug)]
struct OverlayExport {
    path: PathBuf,
    /// Frames done, in thousandths of the clip.
    progress: Arc<std::sync::atomic::AtomicU64>,
    done: std::sync::mpsc::Receiver<Result<(), String>>,
}

#[derive(Debug, Clone)]
struct PathPrompt {
    kind: PromptKind,
    text: String,
}

fn recent_files_path() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))?;
    Some(base.join("mocap-annotator").join("recent.txt"))
}

fn load_recent() -> Vec<PathBuf> {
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

fn to_color32(c: [f32; 4]) -> Color32 {
    Color32::from_rgba_unmultiplied(
        (c[0] * 255.0) as u8,
        (c[1] * 255.0) as u8,
        (c[2] * 255.0) as u8,
        (c[3] * 255.0) as u8,
    )
}

/// The wgpu paint callback of one view.
struct ViewCallback {
    view_id: u64,
    scene: ViewScene,
    late: Option<LateOverlay>,
}

/// What the video view needs to draw a solution that arrives after its frame was laid out
/// but before it is rendered: the solver thread's newest answer is looked at (never waited
/// for) when the frame is prepared for the GPU, which saves the user one frame time between
/// an edit and its answer on the screen.
struct LateOverlay {
    answer: LatestAnswer,
    /// The generation whose answer is awaited.
    generation: u64,
    project: Arc<Project>,
    frame: u64,
    /// What the view draws over the solution (the floor tool's preview, the selection).
    extras: Vec<Primitive>,
    /// Where the frame that draws an answer early writes its generation and frame number.
    drawn: Arc<Mutex<Option<(u64, u64)>>>,
    frame_nr: u64,
}

impl LateOverlay {
    /// The scene with the awaited answer's overlay, if it has arrived.
    fn scene(&self, scene: &ViewScene) -> Option<ViewScene> {
        let solution = {
            let slot = self.answer.try_lock().ok()?;
            let (generation, solution) = slot.as_ref()?;
            (*generation == self.generation).then(|| Arc::clone(solution))?
        };
        let mut primitives = overlay_primitives(
            &self.project,
            Some(&solution),
            self.frame,
            &OverlayStyle::default(),
        );
        primitives.extend_from_slice(&self.extras);
        if let Ok(mut drawn) = self.drawn.try_lock() {
            *drawn = Some((self.generation, self.frame_nr));
        }
        Some(ViewScene {
            primitives,
            ..scene.clone()
        })
    }
}

impl egui_wgpu::CallbackTrait for ViewCallback {
    fn prepare(
        &self,
        device: &eframe::wgpu::Device,
        queue: &eframe::wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        _encoder: &mut eframe::wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<eframe::wgpu::CommandBuffer> {
        if let Some(renderer) = resources.get_mut::<ViewRenderer>() {
            let late = self.late.as_ref().and_then(|late| late.scene(&self.scene));
            renderer.prepare(
                device,
                queue,
                self.view_id,
                late.as_ref().unwrap_or(&self.scene),
            );
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut eframe::wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(renderer) = resources.get::<ViewRenderer>() {
            renderer.paint(pass, self.view_id);
        }
    }
}

impl AnnotatorApp {
    /// The application, with the view pipelines registered in egui's wgpu renderer (when
    /// there is one) and `file` opened if given.
    pub fn new(cc: &eframe::CreationContext<'_>, file: Option<&Path>) -> AnnotatorApp {
        if let Some(render_state) = cc.wgpu_render_state.as_ref() {
            let renderer = ViewRenderer::new(&render_state.device, render_state.target_format);
            render_state
                .renderer
                .write()
                .callback_resources
                .insert(renderer);
        }
        let ctx = cc.egui_ctx.clone();
        let notify_ctx = ctx.clone();
        let mut app = AnnotatorApp {
            doc: None,
            clip: None,
            video: None,
            frame: 0,
            playback: None,
            speed_index: NORMAL_SPEED,
            loop_playback: false,
            display_reduction: 1,
            answered_generation: 0,
            late_drawn: Arc::new(Mutex::new(None)),
            tool: Tool::Floor,
            actor: 0,
            reference: 0,
            selected: None,
            dragging: None,
            pending_corners: Vec::new(),
            view: None,
            last_viewport: None,
            orbit: Orbit::default(),
            orbit_follows: true,
            solver: BackgroundSolver::spawn(Box::new(move || notify_ctx.request_repaint())),
            solution: None,
            solve_error: None,
            last_solve: None,
            status: "Open a video or a project (File > Open, or drop a file here).".into(),
            show_help: false,
            recent: load_recent(),
            path_prompt: None,
            recovery: None,
            quit_prompt: false,
            allow_close: false,
            last_autosave: Instant::now(),
            stats: Stats::default(),
            stats_path: std::env::var_os("MOCAP_ANNOTATOR_STATS").map(PathBuf::from),
            egui_ctx: ctx,
            overlay_export: None,
            aspect_offered_for: None,
            cut_detection: None,
            detect_cuts_when_opened: false,
            inbetween_quality: None,
        };
        if let Some(file) = file {
            app.open_path(file);
        }
        app
    }

    // ---------------------------------------------------------------------------------
    // State access (also used by the tests)
    // ---------------------------------------------------------------------------------

    pub fn document(&self) -> Option<&Document> {
        self.doc.as_ref()
    }

    pub fn solution(&self) -> Option<&Arc<Solution>> {
        self.solution.as_ref()
    }

    pub fn current_frame(&self) -> u64 {
        self.frame
    }

    /// The clip's size, rate and length, once known (from the project or its video).
    pub fn clip(&self) -> Option<ClipInfo> {
        self.clip
    }

    /// What the opened video says of itself, once it has opened.
    pub fn video_info(&self) -> Option<&VideoInfo> {
        self.video.as_ref().and_then(|v| v.info.as_ref())
    }

    pub fn set_frame(&mut self, frame: u64) {
        let last = self.clip.map_or(0, |c| c.frame_count.saturating_sub(1));
        self.frame = frame.min(last);
        self.pending_corners.clear();
    }

    pub fn set_tool(&mut self, tool: Tool) {
        self.tool = tool;
        self.pending_corners.clear();
    }

    pub fn status(&self) -> &str {
        &self.status
    }

    pub fn solve_error(&self) -> Option<&str> {
        self.solve_error.as_deref()
    }

    /// Whether the window offers to recover an autosave newer than the project file.
    pub fn recovery_offered(&self) -> bool {
        self.recovery.is_some()
    }

    pub fn is_solving(&self) -> bool {
        self.solver.is_busy()
    }

    /// The screen position (points) of an image point in the video view, as last drawn.
    pub fn image_to_screen(&self, px: [f64; 2]) -> Option<Pos2> {
        let rect = self.last_viewport?;
        let t = self.transform_for(rect);
        let p = t.image_to_viewport([px[0] as f32, px[1] as f32]);
        Some(rect.min + Vec2::new(p[0], p[1]))
    }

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

    fn install(&mut self, doc: Document, clip: Option<ClipInfo>) {
        if let Some(job) = self.cut_detection.take() {
            job.cancel();
        }
        self.detect_cuts_when_opened = false;
        self.doc = Some(doc);
        self.clip = clip;
        self.video = None;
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

    fn start_video(&mut self, path: &Path) {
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
        self.video = Some(VideoState {
            path: path.to_path_buf(),
            field_rate: options.field_rate,
            service,
            info: None,
            error: None,
            shown: None,
            requested: None,
        });
    }

    fn remember(&mut self, path: &Path) {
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
        self.apply_edit(EditScope::Everything, false, |p| {
            if let Some(v) = p.video.as_mut() {
                v.path = Some(written);
            }
        });
        self.start_video(video);
        self.status = format!("The video is now {}", video.display());
    }

    // ---------------------------------------------------------------------------------
    // Edits, solving, saving
    // ---------------------------------------------------------------------------------

    /// Applies an edit to the project (undoable) and re-solves what it touched.
    pub fn apply_edit(&mut self, scope: EditScope, merge: bool, change: impl FnOnce(&mut Project)) {
        let Some(doc) = self.doc.as_mut() else {
            return;
        };
        if doc.edit_merged(merge, change) {
            self.stats.edit_started = Some(Instant::now());
            self.request_solve(scope);
            // Every edit is autosaved; the steps of a drag at most every second, and its
            // end when it stops.
            if !merge || self.last_autosave.elapsed() > Duration::from_secs(1) {
                self.autosave_now();
            }
        }
    }

    /// Works the interlaced video at field rate or at frame rate: the key-frames and shot
    /// cuts move with their images (frame n is field 2n); back to frame rate, a key-frame on
    /// a second field goes to its frame, refused when both fields of one frame are key-frames.
    pub fn set_field_rate(&mut self, field_rate: bool) {
        let Some(doc) = &self.doc else { return };
        if !field_rate {
            let mut frames = BTreeSet::new();
            if let Some(clash) = doc
                .project
                .keyframes
                .iter()
                .find(|k| !frames.insert(k.frame / 2))
            {
                self.status = format!(
                    "Both fields of frame {} are key-frames (fields {} and {}): remove one to \
                     go back to frame rate.",
                    clash.frame / 2,
                    clash.frame / 2 * 2,
                    clash.frame / 2 * 2 + 1
                );
                return;
            }
        }
        self.apply_edit(EditScope::Everything, false, |p| {
            if let Some(video) = p.video.as_mut() {
                video.field_rate = field_rate;
                // The clip's rate and length are read again from the video.
                video.fps = None;
                video.frame_count = None;
                // A cut stays with its picture as the key-frames do: frame n is fields 2n
                // and 2n + 1 (a cut on frame 0 is none).
                for cut in &mut video.shot_cuts {
                    *cut = if field_rate { *cut * 2 } else { *cut / 2 };
                }
                video.shot_cuts.retain(|&c| c > 0);
                video.shot_cuts.dedup();
            }
            for keyframe in &mut p.keyframes {
                keyframe.frame = if field_rate {
                    keyframe.frame * 2
                } else {
                    keyframe.frame / 2
                };
            }
        });
        self.status = if field_rate {
            "Field rate: every field is a frame.".into()
        } else {
            "Frame rate.".into()
        };
    }

    pub fn undo(&mut self) {
        if self.doc.as_mut().is_some_and(|d| d.undo()) {
            self.pending_corners.clear();
            self.request_solve(EditScope::Everything);
            self.autosave_now();
            self.status = "Undone.".into();
        }
    }

    pub fn redo(&mut self) {
        if self.doc.as_mut().is_some_and(|d| d.redo()) {
            self.request_solve(EditScope::Everything);
            self.autosave_now();
            self.status = "Redone.".into();
        }
    }

    fn request_solve(&mut self, scope: EditScope) {
        let (Some(doc), Some(clip)) = (&self.doc, self.clip) else {
            return;
        };
        if clip.frame_count == 0 || clip.width == 0 {
            return;
        }
        // Track the in-betweens in the video once it is open and matches the project.
        let video = self
            .video
            .as_ref()
            .filter(|v| {
                v.info.as_ref().is_some_and(|info| {
                    (info.width, info.height, info.frame_count)
                        == (clip.width, clip.height, clip.frame_count)
                })
            })
            .map(|v| v.path.clone());
        self.solver
            .request(&doc.project, clip, scope, self.solution.clone(), video);
    }

    /// Takes the solver's answers that have arrived.
    pub fn poll_solver(&mut self) {
        for reply in self.solver.replies() {
            self.last_solve = Some((reply.elapsed, reply.stage));
            match reply.result {
                Ok(solution) => {
                    self.solution = Some(solution);
                    self.answered_generation = reply.generation;
                    self.solve_error = self
                        .solution
                        .as_ref()
                        .and_then(|s| s.actor_failures.first())
                        .map(describe_solve_error);
                    if let Some(started) = self.stats.edit_started.take() {
                        self.stats
                            .edit_solves
                            .push((reply.elapsed.as_secs_f64() * 1e3, reply.stage));
                        let now_nr = self.egui_ctx.cumulative_frame_nr();
                        let drawn_early = self.late_drawn.lock().ok().and_then(|d| *d).filter(
                            |(generation, nr)| *generation == reply.generation && *nr < now_nr,
                        );
                        if drawn_early.is_some() {
                            // An earlier frame drew this answer and has been shown: this
                            // frame's start stops the clock.
                            self.stats
                                .edit_to_overlay_ms
                                .push(started.elapsed().as_secs_f64() * 1e3);
                        } else {
                            self.stats.edit_drawn = Some((started, now_nr));
                            // The next frame, which stops the clock, comes at once.
                            self.egui_ctx.request_repaint();
                        }
                    }
                }
                Err(error) => {
                    self.answered_generation = reply.generation;
                    // Keep the last good solution on screen; say what is wrong and where.
                    self.solve_error = Some(describe_solve_error(&error));
                    // Without any floor marks there is no camera to draw the old one with.
                    let no_floor = matches!(
                        error,
                        SolveError::Calibration {
                            source: CalibrationError::NoViews
                        }
                    );
                    if no_floor || self.solution.is_none() {
                        self.solution = None;
                    }
                }
            }
        }
    }

    /// Waits (tests only) until the solver has answered the newest request in full.
    pub fn wait_for_solver(&mut self, timeout: Duration) -> bool {
        if self.solver.answered() {
            // poll_solver took it already.
            return true;
        }
        let Some(reply) = self.solver.wait_last(timeout) else {
            return false;
        };
        self.last_solve = Some((reply.elapsed, reply.stage));
        match reply.result {
            Ok(solution) => {
                self.solve_error = solution.actor_failures.first().map(describe_solve_error);
                self.solution = Some(solution);
            }
            Err(error) => self.solve_error = Some(describe_solve_error(&error)),
        }
        true
    }

    fn autosave_now(&mut self) {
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

    /// Starts writing the overlay video on a thread of its own (progress in the menu bar).
    fn start_overlay_export(&mut self, path: &Path) {
        let (Some(doc), Some(clip), Some(solution)) = (&self.doc, self.clip, &self.solution) else {
            return;
        };
        if self.overlay_export.is_some() {
            self.status = "An overlay video is being written already.".into();
            return;
        }
        let project = doc.project.clone();
        // A relative video path is relative to the project's folder (or, before the first
        // save, to the folder the program runs in).
        let project_path = doc
            .path
            .clone()
            .unwrap_or_else(|| PathBuf::from("untitled.mocap.json"));
        let solution = Arc::clone(solution);
        let progress = Arc::new(std::sync::atomic::AtomicU64::new(0));
        let (done_tx, done_rx) = std::sync::mpsc::channel();
        let (thread_progress, target, ctx) = (
            Arc::clone(&progress),
            path.to_path_buf(),
            self.egui_ctx.clone(),
        );
        let spawned = std::thread::Builder::new()
            .name("overlay video".into())
            .spawn(move || {
                let mut report = |done: u64, total: u64| {
                    thread_progress.store(
                        1000 * done / total.max(1),
                        std::sync::atomic::Ordering::SeqCst,
                    );
                    ctx.request_repaint();
                };
                let request = OutputRequest {
                    overlay: Some(target),
                    ..OutputRequest::default()
                };
                let source = OutputSource {
                    project: &project,
                    project_path: &project_path,
                    solution: &solution,
                    clip: &clip,
                };
                let result = write_outputs(&request, &source, &mut report)
                    .map(|_| ())
                    .map_err(|e| e.to_string());
                let _ = done_tx.send(result);
                ctx.request_repaint();
            });
        match spawned {
            Ok(_) => {
                self.overlay_export = Some(OverlayExport {
                    path: path.to_path_buf(),
                    progress,
                    done: done_rx,
                });
                self.status = format!("Writing the overlay video {}…", path.display());
            }
            Err(e) => self.status = format!("Export failed: cannot start a thread: {e}"),
        }
    }

    /// Takes the overlay video's result when it is written.
    fn poll_overlay_export(&mut self) {
        let Some(export) = &self.overlay_export else {
            return;
        };
        match export.done.try_recv() {
            Ok(result) => {
                self.status = match result {
                    Ok(()) => format!("Exported the overlay video to {}", export.path.display()),
                    Err(e) => format!("Export failed: {}: {e}", export.path.display()),
                };
                self.overlay_export = None;
            }
            Err(std::sync::mpsc::TryRecvError::Empty) => {}
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                self.status = "Export failed: the overlay video's thread stopped.".into();
                self.overlay_export = None;
            }
        }
    }

    /// The overlay video's progress (0 to 1) while it is being written.
    pub fn overlay_export_progress(&self) -> Option<f32> {
        self.overlay_export
            .as_ref()
            .map(|e| e.progress.load(std::sync::atomic::Ordering::SeqCst) as f32 / 1000.0)
    }

    /// Writes one export of the current solution, through the builder `solve` uses. A BVH of
    /// several actors goes to the chosen file's folder as `<actor id>.bvh`, as `solve --bvh
    /// DIR` writes them.
    pub fn export(&mut self, kind: ExportKind, path: &Path) {
        let (Some(doc), Some(clip)) = (&self.doc, self.clip) else {
            return;
        };
        let Some(solution) = &self.solution else {
            self.status = "Nothing to export yet: the solve has not succeeded.".into();
            return;
        };
        if kind == ExportKind::OverlayVideo {
            self.start_overlay_export(path);
            return;
        }
        let target = Some(path.to_path_buf());
        let request = match kind {
            ExportKind::OverlayVideo => return,
            ExportKind::ErgonomicsSummary => OutputRequest {
                ergonomics_summary: target,
                ..OutputRequest::default()
            },
            ExportKind::Joints => OutputRequest {
                joints: target,
                ..OutputRequest::default()
            },
            ExportKind::Angles => OutputRequest {
                angles: target,
                ..OutputRequest::default()
            },
            ExportKind::Cameras => OutputRequest {
                cameras: target,
                ..OutputRequest::default()
            },
            ExportKind::Bvh => {
                let several = solution.actors.len() > 1;
                let folder = path.parent().filter(|f| !f.as_os_str().is_empty());
                let bvh = match (several, folder) {
                    (true, Some(folder)) => folder.to_path_buf(),
                    (true, None) => PathBuf::from("."),
                    (false, _) => path.to_path_buf(),
                };
                OutputRequest {
                    bvh: Some(bvh),
                    ..OutputRequest::default()
                }
            }
        };
        let project_path = doc
            .path
            .clone()
            .unwrap_or_else(|| PathBuf::from("untitled.mocap.json"));
        let source = OutputSource {
            project: &doc.project,
            project_path: &project_path,
            solution,
            clip: &clip,
        };
        self.status = match write_outputs(&request, &source, &mut |_, _| {}) {
            Ok(written) => match written.as_slice() {
                [one] => format!("Exported {}", one.display()),
                many => format!(
                    "Exported {} files to {}",
                    many.len(),
                    many.first()
                        .and_then(|p| p.parent())
                        .unwrap_or(Path::new("."))
                        .display()
                ),
            },
            Err(e) => format!("Export failed: {e}"),
        };
    }

    fn prompt(&mut self, kind: PromptKind) {
        let folder = self
            .doc
            .as_ref()
            .and_then(|d| d.path.as_ref())
            .and_then(|p| p.parent().map(Path::to_path_buf))
            .unwrap_or_else(|| std::env::current_dir().unwrap_or_default());
        let name = match &kind {
            PromptKind::Open | PromptKind::LocateVideo => String::new(),
            PromptKind::SaveAs => "clip.mocap.json".into(),
            PromptKind::Export(ExportKind::Bvh) => "motion.bvh".into(),
            PromptKind::Export(ExportKind::Joints) => "joints.csv".into(),
            PromptKind::Export(ExportKind::Angles) => "angles.csv".into(),
            PromptKind::Export(ExportKind::Cameras) => "cameras.json".into(),
            PromptKind::Export(ExportKind::ErgonomicsSummary) => "ergonomics.json".into(),
            PromptKind::Export(ExportKind::OverlayVideo) => "overlay.mp4".into(),
        };
        self.path_prompt = Some(PathPrompt {
            kind,
            text: folder.join(name).to_string_lossy().into_owned(),
        });
    }

    fn finish_prompt(&mut self, kind: PromptKind, path: PathBuf) {
        match kind {
            PromptKind::Open => self.open_path(&path),
            PromptKind::LocateVideo => self.relocate_video(&path),
            PromptKind::SaveAs => self.save_as(&path),
            PromptKind::Export(e) => self.export(e, &path),
        }
    }

    // ---------------------------------------------------------------------------------
    // Tools
    // ---------------------------------------------------------------------------------

    fn actor_id(&self) -> Option<String> {
        self.doc
            .as_ref()
            .and_then(|d| d.project.actors.get(self.actor))
            .map(|a| a.id.clone())
    }

    fn reference_id(&self) -> Option<String> {
        self.doc
            .as_ref()
            .and_then(|d| d.project.references.get(self.reference))
            .map(|r| r.id.clone())
    }

    /// A click of the active tool at an image point.
    pub fn click_at_image(&mut self, px: [f64; 2], pick_radius_px: f64) {
        let frame = self.frame;
        let aspect = self.pixel_aspect();
        let Some(doc) = &self.doc else { return };
        match self.tool {
            // A click selects the nearest mark (dragging moves marks with every tool).
            Tool::Select => {
                self.selected =
                    tools::nearest_mark(&doc.project, frame, px, pick_radius_px, aspect);
            }
            Tool::Floor => {
                let Some(reference) = self.reference_id() else {
                    return;
                };
                self.pending_corners.push(px);
                if self.pending_corners.len() == 4 {
                    let c = &self.pending_corners;
                    let corners = [c[0], c[1], c[2], c[3]];
                    self.pending_corners.clear();
                    self.apply_edit(EditScope::Cameras, false, |p| {
                        tools::set_floor(p, frame, &reference, corners);
                    });
                    self.status = format!("Floor '{reference}' marked on frame {frame}.");
                }
            }
            Tool::Joints => {
                let Some(actor) = self.actor_id() else { return };
                let Some(joint) = tools::next_joint_to_place(&doc.project, frame, &actor) else {
                    self.status = "Every joint of this actor is marked on this frame.".into();
                    return;
                };
                self.apply_edit(
                    EditScope::Joints {
                        frame,
                        actor: actor.clone(),
                    },
                    false,
                    |p| tools::place_joint(p, frame, &actor, joint, px),
                );
                self.selected = Some(MarkRef::Joint { actor, joint });
            }
        }
    }

    /// Drags a mark to an image point (`merge`: continuing the same drag).
    pub fn drag_mark_to(&mut self, mark: &MarkRef, px: [f64; 2], merge: bool) {
        let frame = self.frame;
        match mark.clone() {
            MarkRef::Corner { reference, index } => {
                self.apply_edit(EditScope::Cameras, merge, |p| {
                    tools::move_corner(p, frame, &reference, index, px);
                });
            }
            MarkRef::Joint { actor, joint } => {
                self.apply_edit(
                    EditScope::Joints {
                        frame,
                        actor: actor.clone(),
                    },
                    merge,
                    |p| tools::place_joint(p, frame, &actor, joint, px),
                );
            }
        }
    }

    fn selected_joint(&self) -> Option<(String, Joint)> {
        match &self.selected {
            Some(MarkRef::Joint { actor, joint }) => Some((actor.clone(), *joint)),
            _ => None,
        }
    }

    pub fn toggle_selected_occluded(&mut self) {
        let frame = self.frame;
        if let Some((actor, joint)) = self.selected_joint() {
            let scope = EditScope::Joints {
                frame,
                actor: actor.clone(),
            };
            self.apply_edit(scope, false, |p| {
                tools::toggle_occluded(p, frame, &actor, joint)
            });
        }
    }

    pub fn flip_selected_depth(&mut self) {
        let frame = self.frame;
        if let Some((actor, joint)) = self.selected_joint() {
            let scope = EditScope::Joints {
                frame,
                actor: actor.clone(),
            };
            self.apply_edit(scope, false, |p| {
                tools::cycle_depth(p, frame, &actor, joint)
            });
        }
    }

    pub fn delete_selected(&mut self) {
        let frame = self.frame;
        match self.selected.take() {
            Some(MarkRef::Joint { actor, joint }) => {
                let scope = EditScope::Joints {
                    frame,
                    actor: actor.clone(),
                };
                self.apply_edit(scope, false, |p| {
                    tools::delete_joint(p, frame, &actor, joint)
                });
            }
            Some(MarkRef::Corner { reference, .. }) => {
                self.apply_edit(EditScope::Cameras, false, |p| {
                    tools::remove_floor(p, frame, &reference);
                });
            }
            None => {}
        }
    }

    pub fn toggle_keyframe(&mut self) {
        let frame = self.frame;
        let Some(doc) = &self.doc else { return };
        if tools::is_keyframe(&doc.project, frame) {
            self.apply_edit(EditScope::Everything, false, |p| {
                tools::remove_keyframe(p, frame)
            });
            self.status = format!("Frame {frame} is no longer a key-frame.");
        } else {
            self.apply_edit(EditScope::Everything, false, |p| {
                tools::add_keyframe(p, frame)
            });
            self.status = format!("Frame {frame} is a key-frame.");
        }
    }

    pub fn copy_previous_pose(&mut self) {
        let frame = self.frame;
        let Some(actor) = self.actor_id() else { return };
        let mut copied = false;
        let scope = EditScope::Joints {
            frame,
            actor: actor.clone(),
        };
        self.apply_edit(scope, false, |p| {
            copied = tools::copy_previous_pose(p, frame, &actor)
        });
        self.status = if copied {
            format!("Copied {actor}'s marks from the previous key-frame.")
        } else {
            "No earlier key-frame has marks of this actor.".into()
        };
    }

    fn jump_keyframe(&mut self, forward: bool) {
        let Some(doc) = &self.doc else { return };
        let (previous, next) = tools::neighbouring_keyframes(&doc.project, self.frame);
        if let Some(f) = if forward { next } else { previous } {
            self.set_frame(f);
        }
    }

    // ---------------------------------------------------------------------------------
    // Per-frame work
    // ---------------------------------------------------------------------------------

    fn poll_video(&mut self) {
        self.sync_pixel_aspect();
        // The project's field rate changed (an edit, undo or redo): the video is opened
        // again, and its clip (twice or half the frames) replaces the old one.
        let field_rate = self.doc.as_ref().is_some_and(|d| d.project.field_rate());
        if let Some(video) = &self.video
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
        let want = (self.frame, self.display_reduction);
        if video.info.is_some() && video.requested != Some(want) {
            let ahead = if self.playback.is_some() { 30 } else { 4 };
            let _ = video.service.request(want.0, ahead, want.1);
            video.requested = Some(want);
        }
        if let Some((clip, codec)) = opened {
            self.video_opened(clip, &codec);
        }
    }

    fn video_opened(&mut self, clip: ClipInfo, codec: &str) {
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

    // ---------------------------------------------------------------------------------
    // Shot cuts
    // ---------------------------------------------------------------------------------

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
        match CutDetectionJob::spawn(
            &video.path,
            options,
            Box::new(move || ctx.request_repaint()),
        ) {
            Ok(job) => {
                self.status = format!("Detecting the shot cuts of {}…", video.path.display());
                self.cut_detection = Some(job);
            }
            Err(e) => self.status = format!("Cannot detect shot cuts: {e}"),
        }
    }

    /// Takes the detection's cuts when it ends.
    fn poll_cut_detection(&mut self) {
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

    fn advance_playback(&mut self) {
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
    fn playback_range(&self, frame_count: u64) -> std::ops::Range<u64> {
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

    fn transform_for(&self, rect: Rect) -> ViewTransform {
        let image = self
            .clip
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
    fn sync_pixel_aspect(&mut self) {
        let written = self.doc.as_ref().and_then(|d| d.project.pixel_aspect());
        if let Some(clip) = self.clip.as_mut() {
            clip.pixel_aspect = written.unwrap_or(1.0);
        }
    }

    /// Width / height of the clip's pixels (1 until the clip is known).
    fn pixel_aspect(&self) -> f64 {
        self.clip
            .map(|c| c.pixel_aspect)
            .filter(|a| a.is_finite() && *a > 0.0)
            .unwrap_or(1.0)
    }

    fn end_playback_stats(&mut self) {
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

    fn write_stats(&self) {
        let Some(path) = &self.stats_path else { return };
        let playbacks: Vec<String> = self
            .stats
            .playbacks
            .iter()
            .map(|(frames, median)| format!("[{frames}, {median:.2}]"))
            .collect();
        let solves: Vec<String> = self
            .stats
            .edit_solves
            .iter()
            .map(|(ms, stage)| format!("[{ms:.2}, \"{stage:?}\"]"))
            .collect();
        let text = format!(
            "{{\"frames\": {}, \"frame_interval_median_ms\": {:.2}, \"playbacks_frames_median_ms\": [{}], \"edits\": {}, \"edit_to_overlay_median_ms\": {:.2}, \"edit_solve_ms_stage\": [{}]}}\n",
            self.stats.frame_intervals_ms.len(),
            median_ms(&self.stats.frame_intervals_ms),
            playbacks.join(", "),
            self.stats.edit_to_overlay_ms.len(),
            median_ms(&self.stats.edit_to_overlay_ms),
            solves.join(", "),
        );
        let _ = write_file_atomic(path, text.as_bytes());
    }

    // ---------------------------------------------------------------------------------
    // Drawing
    // ---------------------------------------------------------------------------------

    fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let shift_command = Modifiers::COMMAND | Modifiers::SHIFT;
        let pressed =
            |key: Key, modifiers: Modifiers| ctx.input_mut(|i| i.consume_key(modifiers, key));
        if pressed(Key::Z, shift_command) || pressed(Key::Y, Modifiers::COMMAND) {
            self.redo();
        }
        if pressed(Key::Z, Modifiers::COMMAND) {
            self.undo();
        }
        if pressed(Key::S, shift_command) {
            self.prompt(PromptKind::SaveAs);
        }
        if pressed(Key::S, Modifiers::COMMAND) {
            self.save();
        }
        if pressed(Key::O, Modifiers::COMMAND) {
            self.prompt(PromptKind::Open);
        }
        if pressed(Key::Q, Modifiers::COMMAND) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        if self.doc.is_none() {
            return;
        }
        if pressed(Key::Space, Modifiers::NONE) {
            self.toggle_playback();
        }
        if pressed(Key::L, Modifiers::NONE) {
            self.set_loop_playback(!self.loop_playback);
        }
        if pressed(Key::Minus, Modifiers::NONE) {
            self.set_speed_index(self.speed_index.saturating_sub(1));
        }
        if pressed(Key::Equals, Modifiers::NONE) || pressed(Key::Plus, Modifiers::NONE) {
            self.set_speed_index(self.speed_index + 1);
        }
        let step = |app: &mut AnnotatorApp, delta: i64| {
            app.playback = None;
            let f = (app.frame as i64 + delta).max(0) as u64;
            app.set_frame(f);
        };
        if pressed(Key::ArrowRight, Modifiers::SHIFT) {
            step(self, 10);
        }
        if pressed(Key::ArrowLeft, Modifiers::SHIFT) {
            step(self, -10);
        }
        if pressed(Key::ArrowRight, Modifiers::NONE) {
            step(self, 1);
        }
        if pressed(Key::ArrowLeft, Modifiers::NONE) {
            step(self, -1);
        }
        if pressed(Key::PageDown, Modifiers::NONE) || pressed(Key::CloseBracket, Modifiers::NONE) {
            self.jump_keyframe(true);
        }
        if pressed(Key::PageUp, Modifiers::NONE) || pressed(Key::OpenBracket, Modifiers::NONE) {
            self.jump_keyframe(false);
        }
        if pressed(Key::Home, Modifiers::NONE) {
            self.set_frame(0);
        }
        if pressed(Key::End, Modifiers::NONE) {
            self.set_frame(u64::MAX);
        }
        if pressed(Key::F, Modifiers::NONE) {
            self.set_tool(Tool::Floor);
        }
        if pressed(Key::J, Modifiers::NONE) {
            self.set_tool(Tool::Joints);
        }
        if pressed(Key::V, Modifiers::NONE) {
            self.set_tool(Tool::Select);
        }
        if pressed(Key::K, Modifiers::NONE) {
            self.toggle_keyframe();
        }
        if pressed(Key::O, Modifiers::NONE) {
            self.toggle_selected_occluded();
        }
        if pressed(Key::D, Modifiers::NONE) {
            self.flip_selected_depth();
        }
        if pressed(Key::C, Modifiers::NONE) {
            self.copy_previous_pose();
        }
        if pressed(Key::X, Modifiers::NONE) {
            self.toggle_shot_cut();
        }
        if pressed(Key::Delete, Modifiers::NONE) || pressed(Key::Backspace, Modifiers::NONE) {
            self.delete_selected();
        }
        if pressed(Key::Escape, Modifiers::NONE) {
            self.pending_corners.clear();
            self.selected = None;
        }
        if pressed(Key::Tab, Modifiers::NONE) {
            let count = self
                .doc
                .as_ref()
                .map_or(0, |d| d.project.actors.len())
                .max(1);
            self.actor = (self.actor + 1) % count;
        }
        if pressed(Key::F1, Modifiers::NONE) || pressed(Key::Questionmark, Modifiers::NONE) {
            self.show_help = !self.show_help;
        }
        if pressed(Key::Num0, Modifiers::NONE) {
            self.view = None;
        }
    }

    fn menu_bar(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open…  (Ctrl+O)").clicked() {
                    ui.close();
                    match rfd::FileDialog::new()
                        .add_filter(
                            "project or video",
                            &[
                                "json", "mp4", "mkv", "webm", "avi", "mov", "mpg", "mpeg", "ts",
                            ],
                        )
                        .pick_file()
                    {
                        Some(path) => self.open_path(&path),
                        None => self.prompt(PromptKind::Open),
                    }
                }
                ui.menu_button("Open recent", |ui| {
                    if self.recent.is_empty() {
                        ui.label("(none)");
                    }
                    for path in self.recent.clone() {
                        if ui.button(path.to_string_lossy()).clicked() {
                            ui.close();
                            self.open_path(&path);
                        }
                    }
                });
                ui.separator();
                if ui
                    .add_enabled(self.doc.is_some(), egui::Button::new("Save  (Ctrl+S)"))
                    .clicked()
                {
                    ui.close();
                    self.save();
                }
                if ui
                    .add_enabled(
                        self.doc.is_some(),
                        egui::Button::new("Save as…  (Ctrl+Shift+S)"),
                    )
                    .clicked()
                {
                    ui.close();
                    self.prompt(PromptKind::SaveAs);
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    ui.close();
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("Edit", |ui| {
                let (can_undo, can_redo) = self
                    .doc
                    .as_ref()
                    .map_or((false, false), |d| (d.can_undo(), d.can_redo()));
                if ui
                    .add_enabled(can_undo, egui::Button::new("Undo  (Ctrl+Z)"))
                    .clicked()
                {
                    ui.close();
                    self.undo();
                }
                if ui
                    .add_enabled(can_redo, egui::Button::new("Redo  (Ctrl+Shift+Z)"))
                    .clicked()
                {
                    ui.close();
                    self.redo();
                }
            });
            ui.menu_button("Video", |ui| {
                let has_video = self.video.is_some() && self.doc.is_some();
                if ui
                    .add_enabled(
                        has_video && self.cut_detection.is_none(),
                        egui::Button::new("Detect shot cuts"),
                    )
                    .on_hover_text("Find the hard cuts of an edited clip; they replace the project's (undo takes them back).")
                    .clicked()
                {
                    ui.close();
                    self.detect_shot_cuts();
                }
                if ui
                    .add_enabled(self.doc.is_some(), egui::Button::new("Shot cut here  (X)"))
                    .clicked()
                {
                    ui.close();
                    self.toggle_shot_cut();
                }
            });
            ui.menu_button("Export", |ui| {
                let ready = self.solution.is_some();
                for (label, kind) in [
                    ("BVH…", ExportKind::Bvh),
                    ("Joint positions (CSV)…", ExportKind::Joints),
                    ("Angles (CSV)…", ExportKind::Angles),
                    ("Cameras (JSON)…", ExportKind::Cameras),
                    ("Ergonomics summary (JSON)…", ExportKind::ErgonomicsSummary),
                    ("Overlay video (MP4)…", ExportKind::OverlayVideo),
                ] {
                    if ui.add_enabled(ready, egui::Button::new(label)).clicked() {
                        ui.close();
                        self.prompt(PromptKind::Export(kind));
                    }
                }
            });
            ui.menu_button("Help", |ui| {
                if ui.button("Shortcuts  (F1)").clicked() {
                    ui.close();
                    self.show_help = true;
                }
            });
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                if let Some(done) = self.overlay_export_progress() {
                    progress_bar(ui, done, "writing the overlay video");
                }
                if let Some(done) = self.cut_detection_progress() {
                    if ui.small_button("Cancel").clicked()
                        && let Some(job) = &self.cut_detection
                    {
                        job.cancel();
                    }
                    progress_bar(ui, done, "detecting shot cuts");
                }
                if self.solver.is_busy() {
                    if ui.small_button("Cancel").clicked() {
                        self.solver.cancel();
                    }
                    match self.solver.tracking_progress() {
                        Some(done) => progress_bar(ui, done, "tracking the in-betweens"),
                        None => {
                            ui.spinner();
                            ui.label("solving…");
                        }
                    }
                } else if let Some((elapsed, stage)) = self.last_solve {
                    ui.weak(format!(
                        "{} in {:.0} ms",
                        match stage {
                            SolveStage::Quick => "re-fitted",
                            SolveStage::Full => "solved",
                            SolveStage::Tracked => "solved and tracked",
                        },
                        elapsed.as_secs_f64() * 1e3
                    ));
                }
            });
        });
    }

    fn tools_panel(&mut self, ui: &mut egui::Ui) {
        let Some(doc) = &self.doc else {
            ui.label("No project.");
            return;
        };
        let project = doc.project.clone();
        if let Some(error) = self.video.as_ref().and_then(|v| v.error.clone()) {
            egui::Frame::group(ui.style()).show(ui, |ui| {
                ui.colored_label(
                    Color32::from_rgb(255, 170, 80),
                    "The video cannot be opened",
                );
                ui.label(error);
                if ui.button("Locate the video…").clicked() {
                    self.prompt(PromptKind::LocateVideo);
                }
            });
        }
        ui.heading("Tools");
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.tool, Tool::Select, "Select (V)");
            ui.selectable_value(&mut self.tool, Tool::Floor, "Floor (F)");
            ui.selectable_value(&mut self.tool, Tool::Joints, "Joints (J)");
        });
        ui.separator();
        let motion = project.camera.motion;
        let mut chosen = motion;
        ui.horizontal(|ui| {
            ui.label("Camera:");
            ui.selectable_value(&mut chosen, crate::project::CameraMotion::Static, "static");
            ui.selectable_value(&mut chosen, crate::project::CameraMotion::Moving, "moving");
        });
        if chosen != motion {
            self.apply_edit(EditScope::Cameras, false, |p| p.camera.motion = chosen);
        }
        let interlaced = self
            .video
            .as_ref()
            .and_then(|v| v.info.as_ref())
            .is_some_and(|info| info.interlaced);
        if interlaced {
            let mut field_rate = project.field_rate();
            ui.checkbox(&mut field_rate, "Field rate (each field a frame)")
                .on_hover_text(
                    "Interlaced video: work at twice the frame rate, every field an image of \
                     its own (finer timing for fast motion). Key-frames keep their images.",
                );
            if field_rate != project.field_rate() {
                self.set_field_rate(field_rate);
            }
        }
        egui::ComboBox::from_label("floor reference")
            .selected_text(
                project
                    .references
                    .get(self.reference)
                    .map_or("—".into(), |r| r.id.clone()),
            )
            .show_ui(ui, |ui| {
                for (i, r) in project.references.iter().enumerate() {
                    ui.selectable_value(&mut self.reference, i, &r.id);
                }
            });
        if let Some(reference) = project.references.get(self.reference) {
            let (mut width, mut length) = (reference.width_m, reference.length_m);
            ui.horizontal(|ui| {
                ui.label("0-1");
                ui.add(
                    egui::DragValue::new(&mut width)
                        .speed(0.01)
                        .range(0.01..=1000.0)
                        .suffix(" m"),
                );
                ui.label("1-2");
                ui.add(
                    egui::DragValue::new(&mut length)
                        .speed(0.01)
                        .range(0.01..=1000.0)
                        .suffix(" m"),
                );
            });
            if (width, length) != (reference.width_m, reference.length_m) {
                let index = self.reference;
                self.apply_edit(EditScope::Cameras, true, |p| {
                    if let Some(r) = p.references.get_mut(index) {
                        r.width_m = width;
                        r.length_m = length;
                    }
                });
            }
        }
        if self.tool == Tool::Floor {
            ui.weak(format!(
                "Click corner {} of 4 (counter-clockwise seen from above).",
                self.pending_corners.len()
            ));
        }
        ui.separator();
        ui.label("Actor (Tab)");
        ui.horizontal(|ui| {
            for (i, actor) in project.actors.iter().enumerate() {
                let color = to_color32(actor_color(&project, i));
                let text =
                    egui::RichText::new(actor.name.as_deref().unwrap_or(&actor.id)).color(color);
                ui.selectable_value(&mut self.actor, i, text);
            }
            if ui.small_button("+").on_hover_text("Add an actor").clicked() {
                let id = format!("actor{}", project.actors.len() + 1);
                self.apply_edit(EditScope::Everything, false, |p| {
                    p.actors.push(new_actor(&id))
                });
                self.actor = project.actors.len();
            }
        });
        // The small skeleton template: the joints in click order, the next one highlighted.
        if let Some(actor) = project.actors.get(self.actor) {
            let next = tools::next_joint_to_place(&project, self.frame, &actor.id);
            let marks = tools::actor_marks(&project, self.frame, &actor.id);
            ui.label("Joints on this frame:");
            egui::Grid::new("joints")
                .num_columns(2)
                .striped(true)
                .show(ui, |ui| {
                    for joint in tools::CLICK_ORDER {
                        let mark = marks.and_then(|m| m.joints.get(joint.name()));
                        let mut text = egui::RichText::new(joint.name());
                        if Some(joint) == next && self.tool == Tool::Joints {
                            text = text.strong().color(Color32::YELLOW);
                        } else if mark.is_none() {
                            text = text.weak();
                        }
                        ui.label(text);
                        let state = match mark {
                            None => String::new(),
                            Some(m) => {
                                let mut s = String::from("marked");
                                if m.occluded {
                                    s.push_str(" occluded");
                                }
                                if let Some(d) = m.depth {
                                    s.push_str(match d {
                                        crate::project::DepthHint::Nearer => " nearer",
                                        crate::project::DepthHint::Farther => " farther",
                                    });
                                }
                                s
                            }
                        };
                        ui.label(state);
                        ui.end_row();
                    }
                });
        }
        ui.separator();
        ui.horizontal(|ui| {
            let is_key = tools::is_keyframe(&project, self.frame);
            if ui
                .button(if is_key {
                    "Remove key-frame (K)"
                } else {
                    "Add key-frame (K)"
                })
                .clicked()
            {
                self.toggle_keyframe();
            }
        });
        if ui.button("Copy previous key-frame's pose (C)").clicked() {
            self.copy_previous_pose();
        }
        if let Some(error) = &self.solve_error {
            ui.separator();
            ui.colored_label(Color32::from_rgb(255, 120, 90), error);
        }
    }

    fn video_view(&mut self, ui: &mut egui::Ui) {
        let size = ui.available_size();
        let (rect, response) = ui.allocate_exact_size(size, Sense::click_and_drag());
        self.last_viewport = Some(rect);
        let Some(doc) = &self.doc else {
            ui.painter().rect_filled(rect, 0.0, Color32::from_gray(24));
            return;
        };
        let mut transform = self.transform_for(rect);
        let to_view = |p: Pos2| [p.x - rect.min.x, p.y - rect.min.y];

        // Zoom about the cursor, pan with the middle or right button.
        if let Some(hover) = response.hover_pos() {
            let scroll = ui.input(|i| i.smooth_scroll_delta().y);
            let zoom = ui.input(|i| i.zoom_delta());
            let factor = zoom * (scroll / 400.0).exp();
            if (factor - 1.0).abs() > 1e-4 {
                transform = transform.zoomed_about(to_view(hover), factor);
                self.view = Some(transform);
            }
        }
        if response.dragged_by(PointerButton::Middle)
            || response.dragged_by(PointerButton::Secondary)
        {
            let d = response.drag_delta();
            transform.offset[0] += d.x;
            transform.offset[1] += d.y;
            self.view = Some(transform);
        }
        let image_of = |p: Pos2| {
            let q = transform.viewport_to_image(to_view(p));
            [f64::from(q[0]), f64::from(q[1])]
        };
        let pick_radius = f64::from(PICK_RADIUS_PT / transform.scale);
        let aspect = self.pixel_aspect();

        // Dragging a mark; a click places or selects.
        if response.drag_started_by(PointerButton::Primary)
            && let Some(p) = response.interact_pointer_pos()
        {
            self.dragging =
                tools::nearest_mark(&doc.project, self.frame, image_of(p), pick_radius, aspect);
            if let Some(mark) = &self.dragging {
                self.selected = Some(mark.clone());
            }
        }
        if response.dragged_by(PointerButton::Primary)
            && let (Some(mark), Some(p)) = (self.dragging.clone(), response.interact_pointer_pos())
        {
            let merge = !response.drag_started();
            self.drag_mark_to(&mark, image_of(p), merge);
        }
        if response.drag_stopped() && self.dragging.take().is_some() {
            self.autosave_now();
        }
        if response.clicked_by(PointerButton::Primary)
            && let Some(p) = response.interact_pointer_pos()
        {
            self.click_at_image(image_of(p), pick_radius);
        }

        // The frame and overlay, drawn by the project's pipelines.
        let Some(doc) = &self.doc else { return };
        let ppp = ui.ctx().pixels_per_point();
        let image = self
            .clip
            .map_or([1920.0, 1080.0], |c| [c.width as f32, c.height as f32]);
        let mut primitives = overlay_primitives(
            &doc.project,
            self.solution.as_deref(),
            self.frame,
            &OverlayStyle::default(),
        );
        let solution_primitives = primitives.len();
        // The floor tool's live preview.
        if self.tool == Tool::Floor && !self.pending_corners.is_empty() {
            let color = crate::render::overlay::FLOOR_COLOR;
            let mut points: Vec<[f32; 2]> = self
                .pending_corners
                .iter()
                .map(|c| [c[0] as f32, c[1] as f32])
                .collect();
            if let Some(hover) = response.hover_pos() {
                let q = image_of(hover);
                points.push([q[0] as f32, q[1] as f32]);
            }
            for w in points.windows(2) {
                primitives.push(Primitive::line(w[0], w[1], 2.0, color));
            }
            for p in &points {
                primitives.push(Primitive::disc(*p, 8.0, color));
            }
        }
        if let Some(MarkRef::Joint { actor, joint }) = &self.selected
            && let Some(m) = tools::actor_marks(&doc.project, self.frame, actor)
                .and_then(|m| m.joints.get(joint.name()))
        {
            primitives.push(Primitive::ring(
                [m.px[0] as f32, m.px[1] as f32],
                24.0,
                crate::render::overlay::HIGHLIGHT_COLOR,
            ));
        }
        let frame = self
            .video
            .as_ref()
            .and_then(|v| v.shown.as_ref())
            // The texture's key: the frame and its reduction.
            .map(|(f, reduction, image)| (f << 3 | u64::from(*reduction), Arc::clone(image)));
        // The frames asked for from now on: no larger than the view shows them.
        let [scale_x, scale_y] = transform.scaled(ppp).scales();
        self.display_reduction = display_reduction(scale_x.max(scale_y));
        let scene = ViewScene {
            viewport_px: [rect.width() * ppp, rect.height() * ppp],
            transform: transform.scaled(ppp),
            image_px: image,
            frame,
            background: [0.08, 0.08, 0.09, 1.0],
            primitives,
        };
        // While the newest edit has no answer yet, the frame may draw the one that arrives
        // while it is being drawn.
        let wanted = self.solver.wanted();
        let late =
            (self.answered_generation != wanted && self.solver.is_busy()).then(|| LateOverlay {
                answer: self.solver.latest_answer(),
                generation: wanted,
                project: Arc::new(doc.project.clone()),
                frame: self.frame,
                extras: scene.primitives[solution_primitives..].to_vec(),
                drawn: Arc::clone(&self.late_drawn),
                frame_nr: ui.ctx().cumulative_frame_nr(),
            });
        ui.painter().rect_filled(rect, 0.0, Color32::from_gray(20));
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            ViewCallback {
                view_id: VIDEO_VIEW,
                scene,
                late,
            },
        ));
        // Corner numbers and the hovered joint's reprojection error, as text.
        let painter = ui.painter_at(rect);
        if let Some(keyframe) = doc.project.keyframe(self.frame) {
            for mark in &keyframe.floor {
                for (i, c) in mark.corners_px.iter().enumerate() {
                    let p = transform.image_to_viewport([c[0] as f32, c[1] as f32]);
                    painter.text(
                        rect.min + Vec2::new(p[0] + 8.0, p[1] - 8.0),
                        egui::Align2::LEFT_BOTTOM,
                        i.to_string(),
                        egui::FontId::proportional(15.0),
                        Color32::from_rgb(255, 220, 30),
                    );
                }
            }
        }
        if let (Some(hover), Some(solution)) = (response.hover_pos(), &self.solution) {
            let q = image_of(hover);
            let text = if let Some(MarkRef::Joint { actor, joint }) =
                tools::nearest_mark(&doc.project, self.frame, q, pick_radius, aspect)
                && let Some(fit) = solution.actors.iter().find(|a| a.actor_id == actor)
                && let Some(k) = fit.fit.keyframes.iter().find(|k| k.frame == self.frame)
                && let Some(error) = k.reprojection_px[joint.index()]
            {
                Some(format!(
                    "{} ({actor}): clicked, {error:.1} px",
                    joint.name()
                ))
            } else {
                hovered_joint_text(solution, self.frame as usize, q, pick_radius, aspect)
            };
            if let Some(text) = text {
                painter.text(
                    hover + Vec2::new(14.0, 14.0),
                    egui::Align2::LEFT_TOP,
                    text,
                    egui::FontId::proportional(14.0),
                    Color32::WHITE,
                );
            }
        }
        let frame_text = match (&self.video, self.clip) {
            (Some(v), _) if v.error.is_some() => v.error.clone().unwrap_or_default(),
            (Some(v), _) if v.info.is_none() => "opening the video…".into(),
            (None, _) => "no video: annotations only".into(),
            _ => String::new(),
        };
        if !frame_text.is_empty() {
            painter.text(
                rect.left_top() + Vec2::new(8.0, 8.0),
                egui::Align2::LEFT_TOP,
                frame_text,
                egui::FontId::proportional(14.0),
                Color32::LIGHT_GRAY,
            );
        }
    }

    fn view_3d(&mut self, ui: &mut egui::Ui) {
        let size = ui.available_size();
        let (rect, response) = ui.allocate_exact_size(size, Sense::click_and_drag());
        let Some(doc) = &self.doc else { return };
        if response.dragged_by(PointerButton::Primary) && !ui.input(|i| i.modifiers.shift) {
            let d = response.drag_delta();
            self.orbit.rotate(f64::from(d.x), f64::from(d.y));
        } else if response.dragged() {
            let d = response.drag_delta();
            self.orbit.pan(f64::from(d.x), f64::from(d.y));
            self.orbit_follows = false;
        }
        if response.double_clicked() {
            self.orbit_follows = true;
        }
        // Follow the actors: orbit their mean pelvis in this frame.
        if self.orbit_follows
            && let Some(solution) = &self.solution
        {
            let pelvises: Vec<nalgebra::Point3<f64>> = solution
                .actors
                .iter()
                .filter_map(|a| a.joints(self.frame as usize))
                .map(|j| j[Joint::Pelvis.index()])
                .collect();
            if !pelvises.is_empty() {
                let mean = pelvises
                    .iter()
                    .fold(nalgebra::Vector3::zeros(), |s, p| s + p.coords)
                    / pelvises.len() as f64;
                self.orbit.target = nalgebra::Point3::from(mean);
            }
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta().y);
            if scroll.abs() > 0.0 {
                self.orbit.zoom(f64::from((-scroll / 300.0).exp()));
            }
        }
        let ppp = ui.ctx().pixels_per_point();
        let physical = [
            f64::from(rect.width() * ppp),
            f64::from(rect.height() * ppp),
        ];
        let image = self.clip.map_or([1920.0, 1080.0], |c| {
            [f64::from(c.width), f64::from(c.height)]
        });
        let primitives = view3d_primitives(
            &self.orbit,
            physical,
            &doc.project,
            self.solution.as_deref(),
            self.frame,
            image,
        );
        let scene = ViewScene {
            viewport_px: [physical[0] as f32, physical[1] as f32],
            transform: ViewTransform::identity(),
            image_px: [physical[0] as f32, physical[1] as f32],
            frame: None,
            background: [0.1, 0.11, 0.13, 1.0],
            primitives,
        };
        ui.painter()
            .rect_filled(rect, 0.0, Color32::from_rgb(26, 28, 33));
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            ViewCallback {
                view_id: VIEW_3D,
                scene,
                late: None,
            },
        ));
        ui.painter_at(rect).text(
            rect.left_top() + Vec2::new(6.0, 4.0),
            egui::Align2::LEFT_TOP,
            "drag: orbit   Shift+drag: pan   wheel: zoom   double-click: follow",
            egui::FontId::proportional(12.0),
            Color32::GRAY,
        );
    }

    fn timeline(&mut self, ui: &mut egui::Ui) {
        let Some(clip) = self.clip else {
            ui.label("No clip.");
            return;
        };
        let last = clip.frame_count.saturating_sub(1).max(1);
        ui.horizontal(|ui| {
            if ui
                .button(if self.playback.is_some() {
                    "Pause"
                } else {
                    "Play"
                })
                .clicked()
            {
                self.toggle_playback();
            }
            let mut speed_index = self.speed_index;
            egui::ComboBox::from_id_salt("playback speed")
                .width(56.0)
                .selected_text(describe_speed(self.playback_speed()))
                .show_ui(ui, |ui| {
                    for (i, speed) in SPEEDS.iter().enumerate() {
                        ui.selectable_value(&mut speed_index, i, describe_speed(*speed));
                    }
                })
                .response
                .on_hover_text("Playback speed (- and =)");
            if speed_index != self.speed_index {
                self.set_speed_index(speed_index);
            }
            let mut looping = self.loop_playback;
            if ui
                .checkbox(&mut looping, "Loop")
                .on_hover_text("Play the current shot over and over (L)")
                .changed()
            {
                self.set_loop_playback(looping);
            }
            ui.label(format!(
                "frame {} / {}   {:.2} s",
                self.frame,
                last,
                self.frame as f64 / clip.fps.max(1e-9)
            ));
            if let Some(doc) = &self.doc {
                let keys = doc.project.keyframes.len();
                ui.weak(format!("{keys} key-frames"));
                let shots = Shots::of_project(&doc.project, clip.frame_count);
                if shots.count() > 1 {
                    let shot = shots.shot_of(self.frame);
                    let range = shots.range(shot);
                    ui.weak(format!(
                        "shot {} of {} (frames {}–{})",
                        shot + 1,
                        shots.count(),
                        range.start,
                        range.end.saturating_sub(1)
                    ));
                }
            }
        });
        let Some(doc) = &self.doc else { return };
        let height = 46.0;
        let (rect, response) = ui.allocate_exact_size(
            Vec2::new(ui.available_width(), height),
            Sense::click_and_drag(),
        );
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 2.0, Color32::from_gray(32));
        let x_of = |f: f64| rect.left() + (f / last as f64) as f32 * rect.width();
        // The quality strip: each key-frame's mean reprojection error, green to red.
        let strip = Rect::from_min_max(
            Pos2::new(rect.left(), rect.bottom() - 10.0),
            rect.right_bottom(),
        );
        painter.rect_filled(strip, 0.0, Color32::from_gray(55));
        let quality_color = |t: f32| {
            let t = t.clamp(0.0, 1.0);
            Color32::from_rgb((60.0 + 195.0 * t) as u8, (200.0 - 150.0 * t) as u8, 60)
        };
        let solution = self.solution.clone();
        if let Some(solution) = &solution {
            // The in-betweens' quality, worked out once per solution (not every repaint).
            if !self
                .inbetween_quality
                .as_ref()
                .is_some_and(|(of, _)| Arc::ptr_eq(of, solution))
            {
                self.inbetween_quality =
                    Some((Arc::clone(solution), inbetween_quality_steps(solution)));
            }
            let steps = self
                .inbetween_quality
                .as_ref()
                .map(|(_, steps)| steps.as_slice())
                .unwrap_or_default();
            let frame_count = steps.len();
            let mut run: Option<(usize, u8)> = None;
            for frame in 0..=frame_count {
                let step = steps.get(frame).copied().flatten();
                let same = matches!((run, step), (Some((_, a)), Some(b)) if a == b);
                if same {
                    continue;
                }
                if let Some((start, level)) = run.take() {
                    painter.rect_filled(
                        Rect::from_min_max(
                            Pos2::new(x_of(start as f64 - 0.5), strip.top() + 3.0),
                            Pos2::new(x_of(frame as f64 - 0.5), strip.bottom()),
                        ),
                        0.0,
                        quality_color(f32::from(level) / 7.0),
                    );
                }
                run = step.map(|s| (frame, s));
            }
            for actor in &solution.actors {
                for k in &actor.fit.keyframes {
                    let errors: Vec<f64> = k.reprojection_px.iter().flatten().copied().collect();
                    if errors.is_empty() {
                        continue;
                    }
                    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
                    let color = quality_color(((mean - 2.0) / 10.0) as f32);
                    let x = x_of(k.frame as f64);
                    painter.rect_filled(
                        Rect::from_min_max(
                            Pos2::new(x - 3.0, strip.top()),
                            Pos2::new(x + 3.0, strip.bottom()),
                        ),
                        0.0,
                        color,
                    );
                }
            }
        }
        // Shot cuts: a dashed line across the timeline just before the frame that begins a
        // new shot.
        for &cut in doc.project.shot_cuts() {
            let x = x_of(cut as f64 - 0.5);
            painter.add(egui::Shape::dashed_line(
                &[Pos2::new(x, rect.top()), Pos2::new(x, rect.bottom())],
                egui::Stroke::new(2.0, Color32::from_rgb(240, 120, 220)),
                4.0,
                3.0,
            ));
        }
        // Key-frame markers per actor (a row each), floor marks in yellow on top.
        let actor_count = doc.project.actors.len().max(1);
        for keyframe in &doc.project.keyframes {
            let x = x_of(keyframe.frame as f64);
            if !keyframe.floor.is_empty() {
                painter.line_segment(
                    [
                        Pos2::new(x, rect.top() + 2.0),
                        Pos2::new(x, rect.top() + 8.0),
                    ],
                    egui::Stroke::new(3.0, Color32::from_rgb(255, 217, 25)),
                );
            }
            for (i, actor) in doc.project.actors.iter().enumerate() {
                if keyframe.actors.contains_key(&actor.id) {
                    let row_h = (height - 22.0) / actor_count as f32;
                    let y0 = rect.top() + 10.0 + row_h * i as f32;
                    painter.line_segment(
                        [Pos2::new(x, y0), Pos2::new(x, y0 + row_h - 1.0)],
                        egui::Stroke::new(3.0, to_color32(actor_color(&doc.project, i))),
                    );
                }
            }
        }
        let x = x_of(self.frame as f64);
        painter.line_segment(
            [Pos2::new(x, rect.top()), Pos2::new(x, rect.bottom())],
            egui::Stroke::new(2.0, Color32::WHITE),
        );
        if (response.clicked() || response.dragged())
            && let Some(p) = response.interact_pointer_pos()
        {
            let f = (((p.x - rect.left()) / rect.width()).clamp(0.0, 1.0) as f64 * last as f64)
                .round() as u64;
            self.playback = None;
            self.set_frame(f);
        }
    }

    fn help_window(&mut self, ctx: &egui::Context) {
        let mut open = self.show_help;
        egui::Window::new("Shortcuts")
            .open(&mut open)
            .resizable(false)
            .show(ctx, |ui| {
                egui::Grid::new("shortcuts")
                    .num_columns(2)
                    .striped(true)
                    .show(ui, |ui| {
                        for (keys, what) in SHORTCUTS {
                            ui.monospace(*keys);
                            ui.label(*what);
                            ui.end_row();
                        }
                    });
            });
        self.show_help = open;
    }

    fn modals(&mut self, ctx: &egui::Context) {
        if let Some(recovered) = self.recovery.clone() {
            egui::Modal::new(egui::Id::unique("recovery")).show(ctx, |ui| {
                ui.heading("Recover unsaved work?");
                ui.label("The program stopped before the last edits of this project were saved. They are in its autosave file.");
                ui.horizontal(|ui| {
                    if ui.button("Recover").clicked() {
                        if let Some(doc) = self.doc.as_mut() {
                            doc.recover(recovered.clone());
                        }
                        self.recovery = None;
                        self.request_solve(EditScope::Everything);
                        self.status = "Recovered the autosaved edits (Ctrl+Z undoes the recovery).".into();
                    }
                    if ui.button("Discard").clicked() {
                        self.recovery = None;
                    }
                });
            });
        }
        if let Some(mut prompt) = self.path_prompt.clone() {
            let title = match &prompt.kind {
                PromptKind::Open => "Open a project or a video",
                PromptKind::LocateVideo => "Where is the project's video?",
                PromptKind::SaveAs => "Save the project as",
                PromptKind::Export(_) => "Export to",
            };
            let mut done: Option<Option<PathBuf>> = None;
            egui::Modal::new(egui::Id::unique("path prompt")).show(ctx, |ui| {
                ui.heading(title);
                let edit =
                    ui.add(egui::TextEdit::singleline(&mut prompt.text).desired_width(480.0));
                if edit.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter)) {
                    done = Some(Some(PathBuf::from(&prompt.text)));
                }
                ui.horizontal(|ui| {
                    if ui.button("OK").clicked() {
                        done = Some(Some(PathBuf::from(&prompt.text)));
                    }
                    if ui.button("Browse…").clicked() {
                        let picked = match prompt.kind {
                            PromptKind::Open | PromptKind::LocateVideo => {
                                rfd::FileDialog::new().pick_file()
                            }
                            _ => rfd::FileDialog::new().save_file(),
                        };
                        if let Some(p) = picked {
                            prompt.text = p.to_string_lossy().into_owned();
                        }
                    }
                    if ui.button("Cancel").clicked() {
                        done = Some(None);
                    }
                });
            });
            match done {
                Some(Some(path)) => {
                    self.path_prompt = None;
                    self.finish_prompt(prompt.kind, path);
                }
                Some(None) => self.path_prompt = None,
                None => self.path_prompt = Some(prompt),
            }
        }
        if self.quit_prompt {
            egui::Modal::new(egui::Id::unique("quit")).show(ctx, |ui| {
                ui.heading("Save the changes before quitting?");
                ui.horizontal(|ui| {
                    if ui.button("Save").clicked() {
                        self.save();
                        if !self.doc.as_ref().is_some_and(Document::is_dirty) {
                            self.allow_close = true;
                            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                        }
                        self.quit_prompt = false;
                    }
                    if ui.button("Quit without saving").clicked() {
                        self.allow_close = true;
                        self.quit_prompt = false;
                        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                    }
                    if ui.button("Cancel").clicked() {
                        self.quit_prompt = false;
                    }
                });
            });
        }
    }

    fn start_screen(&mut self, ui: &mut egui::Ui) {
        ui.vertical_centered(|ui| {
            ui.add_space(80.0);
            ui.heading("mocap-annotator");
            ui.label("Turn monocular video into 3D human motion.");
            ui.add_space(20.0);
            if ui.button("Open a project or a video…").clicked() {
                match rfd::FileDialog::new().pick_file() {
                    Some(path) => self.open_path(&path),
                    None => self.prompt(PromptKind::Open),
                }
            }
            ui.add_space(12.0);
            ui.label("…or drop a file on this window.");
            if !self.recent.is_empty() {
                ui.add_space(20.0);
                ui.label("Recent:");
                for path in self.recent.clone() {
                    if ui.link(path.to_string_lossy()).clicked() {
                        self.open_path(&path);
                    }
                }
            }
        });
    }
}

/// The keyboard shortcuts, as the help panel lists them.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("Ctrl+O", "open a project or a video"),
    ("Ctrl+S / Ctrl+Shift+S", "save / save as"),
    ("Ctrl+Z / Ctrl+Shift+Z", "undo / redo"),
    ("Ctrl+Q", "quit (asks to save unsaved changes)"),
    ("Space", "play / pause"),
    ("-  =", "slower / faster playback (0.1× to 2×)"),
    ("L", "loop the playback over the current shot (or not)"),
    ("Left Right", "previous / next frame (Shift: 10 frames)"),
    ("PgUp PgDn  [ ]", "previous / next key-frame"),
    ("Home End", "first / last frame"),
    ("F  J  V", "floor tool / joint tool / select"),
    ("K", "add or remove a key-frame here"),
    ("C", "copy the previous key-frame's pose"),
    ("X", "a shot cut here: the frame begins a new shot (or not)"),
    ("O", "the selected joint is occluded (or not)"),
    (
        "D",
        "depth hint of the selected joint: nearer, farther, none",
    ),
    ("Delete", "remove the selected mark"),
    ("Tab", "next actor"),
    ("Esc", "cancel the floor corners being placed"),
    ("wheel / middle-drag", "zoom about the cursor / pan"),
    ("0", "fit the frame in the view"),
    ("F1  ?", "this help"),
];

/// "No shot cuts", "1 shot cut (frame 40)", "3 shot cuts (frames 40, 80, 100)".
fn describe_cuts(cuts: &[u64]) -> String {
    let frames: Vec<String> = cuts.iter().map(u64::to_string).collect();
    match cuts.len() {
        0 => "No shot cuts".into(),
        1 => format!("1 shot cut (frame {})", frames[0]),
        n if n <= 12 => format!("{n} shot cuts (frames {})", frames.join(", ")),
        n => format!("{n} shot cuts (frames {}, …)", frames[..12].join(", ")),
    }
}

fn new_actor(id: &str) -> Actor {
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
fn add_defaults(project: &mut Project) {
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
fn resolve_relative(project_path: &Path, path: &str) -> PathBuf {
    let p = Path::new(path);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        project_path.parent().unwrap_or(Path::new(".")).join(p)
    }
}

/// `target` relative to the folder of `project_path` where it is inside it, else absolute.
fn relative_to(project_path: &Path, target: &Path) -> String {
    let folder = project_path.parent().unwrap_or(Path::new("."));
    let folder = std::fs::canonicalize(folder).unwrap_or_else(|_| folder.to_path_buf());
    let target_abs = std::fs::canonicalize(target).unwrap_or_else(|_| target.to_path_buf());
    target_abs
        .strip_prefix(&folder)
        .map(|r| r.to_string_lossy().into_owned())
        .unwrap_or_else(|_| target_abs.to_string_lossy().into_owned())
}

fn describe_solve_error(error: &SolveError) -> String {
    let text = format!("{:#}", anyhow::Error::new(error.clone()));
    match error.frame() {
        Some(frame) => format!("Key-frame {frame}: {text}"),
        None => text,
    }
}

impl eframe::App for AnnotatorApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        let now = Instant::now();
        if self.playback.is_some()
            && let Some(last) = self.stats.last_frame
        {
            self.stats
                .frame_intervals_ms
                .push(now.duration_since(last).as_secs_f64() * 1e3);
        }
        self.stats.last_frame = Some(now);
        // An edit's solution drawn by an earlier frame is on the screen now.
        if let Some((started, drawn_by)) = self.stats.edit_drawn
            && ctx.cumulative_frame_nr() > drawn_by
        {
            self.stats
                .edit_to_overlay_ms
                .push(now.duration_since(started).as_secs_f64() * 1e3);
            self.stats.edit_drawn = None;
        }

        // Files dropped on the window.
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        if let Some(path) = dropped.first() {
            self.open_path(path);
        }
        // Quitting with unsaved changes asks first.
        if ctx.input(|i| i.viewport().close_requested())
            && !self.allow_close
            && self.doc.as_ref().is_some_and(Document::is_dirty)
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.quit_prompt = true;
        }

        self.poll_solver();
        self.poll_overlay_export();
        self.poll_cut_detection();
        if self.solver.tracking_progress().is_some() {
            // The progress bar moves without input.
            ctx.request_repaint_after(Duration::from_millis(200));
        }
        self.advance_playback();
        self.poll_video();
        self.shortcuts(&ctx);
        if self.last_autosave.elapsed() > AUTOSAVE_EVERY {
            self.autosave_now();
            self.last_autosave = Instant::now();
        }

        // The video view and the 3D view fill their panels with their own background: the
        // panels' fill under them would be one more layer for a software rasterizer to shade
        // (at 1920×1080, 43 and 37 ms a frame against 51 and 42 ms with it).
        let under_a_view = egui::Frame::NONE;
        egui::Panel::top("menu").show(ui, |ui| self.menu_bar(ui));
        egui::Panel::bottom("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                let dirty = self.doc.as_ref().is_some_and(Document::is_dirty);
                let name = self
                    .doc
                    .as_ref()
                    .and_then(|d| d.path.as_ref())
                    .map_or("untitled".into(), |p| p.display().to_string());
                ui.label(format!("{name}{}", if dirty { " •" } else { "" }));
                ui.separator();
                ui.label(&self.status);
            });
        });
        if self.doc.is_none() {
            egui::CentralPanel::default().show(ui, |ui| self.start_screen(ui));
            self.modals(&ctx);
            return;
        }
        egui::Panel::bottom("timeline").show(ui, |ui| self.timeline(ui));
        egui::Panel::left("tools")
            .resizable(true)
            .default_size(250.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.tools_panel(ui));
            });
        egui::Panel::right("3d")
            .frame(under_a_view)
            .resizable(true)
            .default_size(360.0)
            .show(ui, |ui| self.view_3d(ui));
        egui::CentralPanel::default()
            .frame(under_a_view)
            .show(ui, |ui| self.video_view(ui));
        self.help_window(&ctx);
        self.modals(&ctx);
    }

    fn on_exit(&mut self) {
        self.autosave_now();
        self.write_stats();
    }
}

/// Opens the window (blocks until it is closed).
pub fn run_window(file: Option<&Path>) -> Result<(), eframe::Error> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("mocap-annotator")
            .with_inner_size([1400.0, 860.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        // Dithering costs a noise evaluation per pixel, which software rendering feels.
        dithering: std::env::var_os("MOCAP_ANNOTATOR_DITHER").is_some(),
        ..Default::default()
    };
    let file = file.map(Path::to_path_buf);
    eframe::run_native(
        "mocap-annotator",
        options,
        Box::new(move |cc| Ok(Box::new(AnnotatorApp::new(cc, file.as_deref())))),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A solution that arrives while a frame is laid out is drawn by that frame when it is
    /// prepared; another generation's, or a slot the solver holds, leaves the frame as it was.
    #[test]
    fn a_late_answer_is_drawn_by_the_frame_being_prepared_never_waited_for() {
        let demo = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("assets/demo/balancing.mocap.json");
        let project = crate::project::load_project(&demo).unwrap();
        let clip = project.clip().unwrap();
        let solution = Arc::new(crate::motion::solve_project(&project, &clip).unwrap());
        let frame = project.keyframes[0].frame;
        let answer: LatestAnswer = Arc::new(Mutex::new(None));
        let drawn = Arc::new(Mutex::new(None));
        let extra = Primitive::disc([10.0, 10.0], 8.0, [1.0, 1.0, 1.0, 1.0]);
        let late = LateOverlay {
            answer: Arc::clone(&answer),
            generation: 7,
            project: Arc::new(project.clone()),
            frame,
            extras: vec![extra],
            drawn: Arc::clone(&drawn),
            frame_nr: 41,
        };
        let laid_out = ViewScene {
            viewport_px: [800.0, 600.0],
            transform: crate::render::ViewTransform::identity(),
            image_px: [clip.width as f32, clip.height as f32],
            frame: None,
            background: [0.0, 0.0, 0.0, 1.0],
            primitives: vec![extra],
        };
        // Nothing has arrived yet.
        assert!(late.scene(&laid_out).is_none());
        // Another generation's answer is not this edit's.
        *answer.lock().unwrap() = Some((6, Arc::clone(&solution)));
        assert!(late.scene(&laid_out).is_none());
        // This edit's answer: the overlay of the solution, then what the view adds over it.
        *answer.lock().unwrap() = Some((7, Arc::clone(&solution)));
        let held = answer.lock().unwrap();
        assert!(
            late.scene(&laid_out).is_none(),
            "a held slot is not waited for"
        );
        drop(held);
        let scene = late.scene(&laid_out).unwrap();
        let expected =
            overlay_primitives(&project, Some(&solution), frame, &OverlayStyle::default());
        assert!(!expected.is_empty());
        assert_eq!(scene.primitives.len(), expected.len() + 1);
        assert_eq!(scene.primitives.last(), Some(&extra));
        assert_eq!(scene.viewport_px, laid_out.viewport_px);
        assert_eq!(*drawn.lock().unwrap(), Some((7, 41)));
    }

    #[test]
    fn frames_are_reduced_only_as_far_as_the_view_shrinks_them() {
        assert_eq!(display_reduction(1.0), 1);
        assert_eq!(display_reduction(0.51), 1);
        assert_eq!(display_reduction(0.5), 2);
        assert_eq!(display_reduction(0.3), 2);
        assert_eq!(display_reduction(0.25), 4);
        assert_eq!(display_reduction(0.01), 4);
        assert_eq!(display_reduction(4.0), 1);
        for absurd in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            assert_eq!(display_reduction(absurd), 1, "{absurd}");
        }
    }
}
