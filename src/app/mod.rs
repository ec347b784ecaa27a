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
mod cuts;
pub mod detections_import;
pub mod document;
mod editing;
mod exports;
pub mod job;
mod lifecycle;
mod network_thread;
mod panels;
pub mod playback;
mod playing;
mod proposals;
mod shortcuts;
pub mod solver;
mod solving;
mod stats;
pub mod tools;
mod video_state;
mod views;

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
use crate::project::types::MAIN_VIEW;
use crate::project::{Actor, ClipInfo, Project, Reference, ViewClock, ViewFrame, save_project};
use crate::render::{Primitive, ViewRenderer, ViewScene, ViewTransform};
use crate::scene::{Orbit, OverlayStyle, actor_color, overlay_primitives, view3d_primitives};
use crate::video::cache::DEFAULT_CACHE_BYTES;
use crate::video::probe::source_options;
use crate::video::{FrameReply, RgbaFrame, SourceOptions, VideoInfo, VideoService};
use cut_detection_job::{CutDetectionJob, CutDetectionPoll};

use document::{Document, EditScope, recoverable_autosave};
use job::{BackgroundJob, JobPoll};
use lifecycle::{load_recent, new_actor};
use solver::{BackgroundSolver, LatestAnswer, SolveStage};
use solving::{hovered_joint_text, inbetween_quality_steps};
use tools::MarkRef;
use video_state::display_reduction;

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
    /// The view whose video it is.
    view: String,
    /// Which opening of a video this is (unique in the process): part of the key of the frame
    /// texture ([`frame_texture_key`]), so that another view's frame, or the same video's
    /// reopened at another frame numbering, is never taken for the one on screen.
    serial: u64,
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

/// The key of a decoded frame's texture in the video view: the video's opening (`serial`),
/// the frame and the factor it was reduced by. The renderer uploads a frame only when its
/// key changes.
fn frame_texture_key(serial: u64, frame: u64, reduction: u32) -> u64 {
    (serial << 40) ^ (frame << 3) ^ u64::from(reduction & 7)
}

/// Interface timings, for the README's figures (`MOCAP_ANNOTATOR_STATS=file`).
#[derive(Debug, Default)]
struct Stats {
    last_frame: Option<Instant>,
    frame_intervals_ms: Vec<f64>,
    edit_to_overlay_ms: Vec<f64>,
    edit_started: Option<Instant>,
    /// Whether the pose network was running on the solver thread when the timed edit came.
    edit_during_network: bool,
    /// The playback intervals and edit latencies (also in the lists above) taken while the
    /// pose network was running on the solver thread.
    frame_intervals_during_network_ms: Vec<f64>,
    edit_to_overlay_during_network_ms: Vec<f64>,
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
    /// The view in front: its video in the video view, the tools working on it.
    front_view: String,
    /// A check of the other views' time offsets under way, and the last one's findings.
    offset_check: Option<BackgroundJob<Vec<crate::motion::views::OffsetCheck>>>,
    offset_findings: Vec<crate::motion::views::OffsetCheck>,
    /// The first view's video once it has opened, and its size and length (the in-betweens
    /// are tracked in it when they match the project's).
    main_video: Option<(PathBuf, (u32, u32, u64))>,
    /// The views' clips being read from their videos.
    view_probe: Option<BackgroundJob<views::ProbedClips>>,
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
    /// The project as the newest solve request has it (shared with the solver thread).
    requested_project: Option<Arc<Project>>,
    /// The 3D view's rectangle on screen in the last frame (points).
    last_view_3d: Option<Rect>,
    /// A joint being dragged in the 3D view.
    joint_drag_3d: Option<JointDrag3d>,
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
    /// Detections being read (File > Import detections).
    detections_import: Option<detections_import::DetectionsImportJob>,
    /// Run the pose network on the video after each solve (Video > Pose network).
    use_network: bool,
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

/// A joint dragged in the 3D view: whose, and its depth in the 3D view's camera when the
/// drag began (it moves in the plane of that depth before it is constrained).
#[derive(Debug, Clone, PartialEq)]
struct JointDrag3d {
    actor: String,
    joint: Joint,
    depth_m: f64,
}

/// What a path prompt is for.
#[derive(Debug, Clone, PartialEq, Eq)]
enum PromptKind {
    Open,
    /// Where the project's video is, when it cannot be opened where the project says.
    LocateVideo,
    /// Another view's video (File > Add view…).
    AddView,
    /// Detections of another program (File > Import detections…).
    ImportDetections,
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
    job: BackgroundJob<Result<(), String>>,
}

#[derive(Debug, Clone)]
struct PathPrompt {
    kind: PromptKind,
    text: String,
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
    /// The view shown and its frame; the first view's frame of the same instant.
    view: String,
    frame: u64,
    main_frame: u64,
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
            ViewFrame::new(&self.view, self.frame),
            self.main_frame,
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
        Self::with_options(cc, file, WindowOptions::default())
    }

    /// [`AnnotatorApp::new`] with the choices of the command line.
    pub fn with_options(
        cc: &eframe::CreationContext<'_>,
        file: Option<&Path>,
        options: WindowOptions,
    ) -> AnnotatorApp {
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
            front_view: MAIN_VIEW.into(),
            offset_check: None,
            offset_findings: Vec::new(),
            view_probe: None,
            main_video: None,
            actor: 0,
            reference: 0,
            selected: None,
            dragging: None,
            pending_corners: Vec::new(),
            view: None,
            last_viewport: None,
            orbit: Orbit::default(),
            requested_project: None,
            last_view_3d: None,
            joint_drag_3d: None,
            orbit_follows: true,
            solver: BackgroundSolver::spawn(move || notify_ctx.request_repaint()),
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
            detections_import: None,
            use_network: options.use_network,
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

    // ---------------------------------------------------------------------------------
    // Edits, solving, saving
    // ---------------------------------------------------------------------------------

    // ---------------------------------------------------------------------------------
    // Tools
    // ---------------------------------------------------------------------------------

    // ---------------------------------------------------------------------------------
    // Per-frame work
    // ---------------------------------------------------------------------------------

    // ---------------------------------------------------------------------------------
    // Shot cuts
    // ---------------------------------------------------------------------------------

    // ---------------------------------------------------------------------------------
    // Drawing
    // ---------------------------------------------------------------------------------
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
    (
        "P",
        "propose the joints not marked here from the solution (the pose network's where it ran)",
    ),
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
    (
        "1 … 9",
        "the view in front: the first view, the second… (File > Add view…)",
    ),
    ("F1  ?", "this help"),
];

impl eframe::App for AnnotatorApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        let now = Instant::now();
        if self.playback.is_some()
            && let Some(last) = self.stats.last_frame
        {
            let interval_ms = now.duration_since(last).as_secs_f64() * 1e3;
            self.stats.frame_intervals_ms.push(interval_ms);
            if self.solver.network_progress().is_some() {
                self.stats
                    .frame_intervals_during_network_ms
                    .push(interval_ms);
            }
        }
        self.stats.last_frame = Some(now);
        // An edit's solution drawn by an earlier frame is on the screen now.
        if let Some((started, drawn_by)) = self.stats.edit_drawn
            && ctx.cumulative_frame_nr() > drawn_by
        {
            self.record_edit_latency(now.duration_since(started).as_secs_f64() * 1e3);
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
        self.poll_detections_import();
        if self.solver.tracking_progress().is_some() {
            // The progress bar moves without input.
            ctx.request_repaint_after(Duration::from_millis(200));
        }
        self.advance_playback();
        self.poll_video();
        self.poll_views();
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

/// What the command line chose for the window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WindowOptions {
    /// Whether the pose network runs after each solve (Video > Pose network).
    pub use_network: bool,
}

impl Default for WindowOptions {
    fn default() -> Self {
        Self { use_network: true }
    }
}

/// Opens the window (blocks until it is closed).
pub fn run_window(file: Option<&Path>, window_options: WindowOptions) -> Result<(), eframe::Error> {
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
        Box::new(move |cc| {
            Ok(Box::new(AnnotatorApp::with_options(
                cc,
                file.as_deref(),
                window_options,
            )))
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The demo project and its solve without the video.
    fn demo_solved() -> (Project, Solution) {
        let demo = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("assets/demo/balancing.mocap.json");
        let project = crate::project::load_project(&demo).unwrap();
        let clip = project.clip().unwrap();
        let solution = crate::motion::solve_project(&project, &clip).unwrap();
        (project, solution)
    }

    /// Frame 0 of one view's video and frame 0 of another's (or of the same video opened
    /// again) are different textures: switching the view in front on a frame showed the
    /// other view's picture under its overlay until the frame changed.
    #[test]
    fn a_frame_textures_key_tells_the_videos_apart() {
        let keys: std::collections::BTreeSet<u64> = (0..3)
            .flat_map(|serial| {
                [0u64, 1, 15, 1 << 30].into_iter().flat_map(move |frame| {
                    [1u32, 2, 4].map(|r| frame_texture_key(serial, frame, r))
                })
            })
            .collect();
        assert_eq!(keys.len(), 3 * 4 * 3);
    }

    /// The timeline's strip rates the network's frames too: a frame whose joints the network
    /// saw well is good, one where it saw half of them poorly stands out; key-frames and a
    /// solution that never saw the video are not rated.
    #[test]
    fn the_quality_strip_rates_the_frames_the_network_saw() {
        use crate::motion::{JointOrigin, JointTrace, PoseSource};
        let (project, mut solution) = demo_solved();
        assert!(
            inbetween_quality_steps(&solution)
                .iter()
                .all(Option::is_none)
        );
        let seen = |confidence| JointTrace {
            origin: JointOrigin::Proposed,
            confidence,
            reprojection_px: Some(2.0),
            target_px: Some([500.0, 500.0]),
        };
        let actor = &mut solution.actors[0];
        let (good, poor) = (5, 6);
        assert_eq!(actor.poses[good].1, PoseSource::Inbetween);
        actor.traces[good] = [seen(0.9); Joint::COUNT];
        actor.traces[poor] = std::array::from_fn(|i| seen(if i % 2 == 0 { 0.3 } else { 0.9 }));
        let steps = inbetween_quality_steps(&solution);
        assert_eq!(steps[good], Some(0));
        assert!(steps[poor].is_some_and(|s| s >= 3), "{:?}", steps[poor]);
        assert_eq!(steps[project.keyframes[0].frame as usize], None);
    }

    /// A solution that arrives while a frame is laid out is drawn by that frame when it is
    /// prepared; another generation's, or a slot the solver holds, leaves the frame as it was.
    #[test]
    fn a_late_answer_is_drawn_by_the_frame_being_prepared_never_waited_for() {
        let (project, solution) = demo_solved();
        let solution = Arc::new(solution);
        let clip = project.clip().unwrap();
        let frame = project.keyframes[0].frame;
        let answer: LatestAnswer = Arc::new(Mutex::new(None));
        let drawn = Arc::new(Mutex::new(None));
        let extra = Primitive::disc([10.0, 10.0], 8.0, [1.0, 1.0, 1.0, 1.0]);
        let late = LateOverlay {
            answer: Arc::clone(&answer),
            generation: 7,
            project: Arc::new(project.clone()),
            view: MAIN_VIEW.into(),
            frame,
            main_frame: frame,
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
        let expected = overlay_primitives(
            &project,
            Some(&solution),
            frame,
            frame,
            &OverlayStyle::default(),
        );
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
