//! The solver thread of the window. Every edit sends the whole project with a generation
//! number; the thread takes only the newest request waiting, answers first with the quick
//! incremental re-fit where the edit allows it ([`crate::motion::incremental`]), then with
//! the full [`solve_project`] (the same function `solve` runs headless), and then, when the
//! project has a video, with the in-betweens fitted to the joints tracked in it
//! ([`track_solution`], as `solve` does; its progress is shared with the window and a newer
//! request cancels it; the spans an edit did not touch keep their 2D tracks, see
//! [`TrackCache`]; with several views, each other view's video is tracked too and every
//! actor fitted again with all views' tracks, [`track_views`]), and then, unless the window turned it off, with every actor fitted again
//! with what the pose network sees in the video: that last answer comes from a thread of its
//! own at low priority ([`super::network_thread`]; its results are kept per frame in memory
//! and beside the project file, so that an edit re-runs it only where the regions it looks at
//! moved). The window keeps the newest generation it asked for and drops older answers; it
//! never waits for the threads.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::motion::incremental::refit_edited_keyframe;
use crate::motion::view_tracking::{ViewTrackCaches, ViewVideo, track_views};
use crate::motion::{
    InbetweenSettings, Solution, SolveError, TrackCache, solve_project, track_solution,
};
use crate::project::{CameraMotion, ClipInfo, Project};
use crate::video::probe::source_options;
use crate::video::{GrayReadAhead, SourceOptions};

use super::document::EditScope;
use super::network_thread::{self, NetworkJob, NetworkShared};

/// One request: solve this project.
#[derive(Debug)]
struct Request {
    generation: u64,
    project: Arc<Project>,
    clip: ClipInfo,
    scope: EditScope,
    previous: Option<Arc<Solution>>,
    /// The project's video, to track the in-betweens in.
    video: Option<PathBuf>,
    /// The other views' videos (by view id), tracked in too once the first view's is.
    view_videos: Vec<(String, PathBuf)>,
    /// Run the pose network on the video after the tracking.
    network: bool,
    /// The project's file, beside which the network's results are kept.
    project_file: Option<PathBuf>,
}

/// Which answer of a request a reply is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveStage {
    /// The edited key-frame re-fitted alone, its spans re-interpolated.
    Quick,
    /// The full solve, in-betweens interpolated.
    Full,
    /// The full solve with the in-betweens fitted to the video's tracks.
    Tracked,
    /// The tracked solve fitted again with the pose network's proposals and directions.
    Network,
}

/// An answer of the solver thread.
#[derive(Debug)]
pub struct SolveReply {
    pub generation: u64,
    pub stage: SolveStage,
    /// No other answer of this generation follows.
    pub last: bool,
    pub result: Result<Arc<Solution>, SolveError>,
    pub elapsed: Duration,
}

/// No tracking under way (the value of the shared progress).
pub(super) const NOT_TRACKING: u64 = u64::MAX;

/// A handle on the solver thread.
#[derive(Debug)]
pub struct BackgroundSolver {
    requests: Option<Sender<Request>>,
    replies: Receiver<SolveReply>,
    thread: Option<JoinHandle<()>>,
    network_thread: Option<JoinHandle<()>>,
    next_generation: u64,
    /// The generation being solved (0: idle), shared with the thread.
    busy: Arc<AtomicU64>,
    /// The generation the network's thread works on (0: idle).
    network_busy: Arc<AtomicU64>,
    /// The newest generation the window wants; older work is abandoned.
    wanted: Arc<AtomicU64>,
    /// The tracking's progress in thousandths, or [`NOT_TRACKING`].
    tracking: Arc<AtomicU64>,
    /// The pose network's progress in thousandths, or [`NOT_TRACKING`].
    network: Arc<AtomicU64>,
    /// The generation whose last answer was taken.
    answered: u64,
    latest: LatestAnswer,
}

/// Asks the window to draw a frame (an answer has come).
pub(super) type Notify = Arc<dyn Fn() + Send + Sync>;

impl BackgroundSolver {
    pub fn spawn(notify: impl Fn() + Send + Sync + 'static) -> BackgroundSolver {
        let notify: Notify = Arc::new(notify);
        let (request_tx, request_rx) = mpsc::channel::<Request>();
        let (job_tx, job_rx) = mpsc::channel::<NetworkJob>();
        let (reply_tx, reply_rx) = mpsc::channel();
        let busy = Arc::new(AtomicU64::new(0));
        let network_busy = Arc::new(AtomicU64::new(0));
        let wanted = Arc::new(AtomicU64::new(0));
        let tracking = Arc::new(AtomicU64::new(NOT_TRACKING));
        let network = Arc::new(AtomicU64::new(NOT_TRACKING));
        let latest: LatestAnswer = Arc::new(Mutex::new(None));
        let shared = Shared {
            busy: Arc::clone(&busy),
            network_busy: Arc::clone(&network_busy),
            wanted: Arc::clone(&wanted),
            tracking: Arc::clone(&tracking),
            latest: Arc::clone(&latest),
        };
        let network_shared = NetworkShared {
            busy: Arc::clone(&network_busy),
            wanted: Arc::clone(&wanted),
            progress: Arc::clone(&network),
            latest: Arc::clone(&latest),
        };
        let network_notify = Arc::clone(&notify);
        let network_replies = reply_tx.clone();
        let network_thread = std::thread::Builder::new()
            .name("pose network".into())
            .spawn(move || {
                network_thread::run(job_rx, network_replies, network_notify, network_shared)
            })
            .ok();
        let thread = std::thread::Builder::new()
            .name("solver".into())
            .spawn(move || run(request_rx, reply_tx, job_tx, notify, shared))
            .ok();
        BackgroundSolver {
            requests: Some(request_tx),
            replies: reply_rx,
            thread,
            network_thread,
            next_generation: 0,
            busy,
            network_busy,
            wanted,
            tracking,
            network,
            answered: 0,
            latest,
        }
    }

    /// The slot where the thread also puts each solution it finds (with its generation)
    /// before sending it: a frame being drawn when it arrives can draw it at once, one frame
    /// before [`Self::replies`] hands it over.
    pub fn latest_answer(&self) -> LatestAnswer {
        Arc::clone(&self.latest)
    }

    /// Asks for a solve (with `video`, the in-betweens are then tracked in it, and in the
    /// other views' `view_videos`, and with `network` the pose network run on it, its results
    /// kept beside `project_file`); returns its generation.
    #[allow(clippy::too_many_arguments)]
    pub fn request(
        &mut self,
        project: Arc<Project>,
        clip: ClipInfo,
        scope: EditScope,
        previous: Option<Arc<Solution>>,
        video: Option<PathBuf>,
        view_videos: Vec<(String, PathBuf)>,
        network: bool,
        project_file: Option<PathBuf>,
    ) -> u64 {
        self.next_generation += 1;
        let generation = self.next_generation;
        self.wanted.store(generation, Ordering::SeqCst);
        if let Some(requests) = &self.requests {
            let _ = requests.send(Request {
                generation,
                project,
                clip,
                scope,
                previous,
                video,
                view_videos,
                network,
                project_file,
            });
        }
        generation
    }

    /// Abandons the work asked for so far (its answers will be dropped).
    pub fn cancel(&mut self) {
        self.next_generation += 1;
        self.wanted.store(self.next_generation, Ordering::SeqCst);
    }

    /// The newest generation asked for.
    pub fn wanted(&self) -> u64 {
        self.wanted.load(Ordering::SeqCst)
    }

    /// Whether the threads are solving something still wanted.
    pub fn is_busy(&self) -> bool {
        let wanted = self.wanted();
        [&self.busy, &self.network_busy]
            .iter()
            .any(|busy| busy.load(Ordering::SeqCst) == wanted && wanted != 0)
    }

    /// The tracking's progress (0 to 1) while the in-betweens of the newest request are
    /// being tracked.
    pub fn tracking_progress(&self) -> Option<f32> {
        let value = self.tracking.load(Ordering::SeqCst);
        (value != NOT_TRACKING && self.is_busy()).then(|| value as f32 / 1000.0)
    }

    /// The pose network's progress (0 to 1) while it runs for the newest request.
    pub fn network_progress(&self) -> Option<f32> {
        let value = self.network.load(Ordering::SeqCst);
        let working = self.network_busy.load(Ordering::SeqCst) == self.wanted();
        (value != NOT_TRACKING && working).then(|| value as f32 / 1000.0)
    }

    /// The answers that arrived for the newest generation (older ones are dropped).
    pub fn replies(&mut self) -> Vec<SolveReply> {
        let wanted = self.wanted();
        let replies: Vec<SolveReply> = self
            .replies
            .try_iter()
            .filter(|r| r.generation == wanted)
            .collect();
        if replies.iter().any(|r| r.last) {
            self.answered = wanted;
        }
        replies
    }

    /// Whether the last answer of the newest generation has been taken.
    pub fn answered(&self) -> bool {
        self.answered == self.wanted()
    }

    /// Waits up to `timeout` for the last answer of the newest generation (tests, tools).
    /// (Answers taken by [`Self::replies`] meanwhile are not given again: see
    /// [`Self::answered`].)
    pub fn wait_last(&mut self, timeout: Duration) -> Option<SolveReply> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.checked_duration_since(Instant::now())?;
            let reply = self.replies.recv_timeout(left).ok()?;
            if reply.generation == self.wanted() && reply.last {
                self.answered = reply.generation;
                return Some(reply);
            }
        }
    }
}

impl Drop for BackgroundSolver {
    fn drop(&mut self) {
        self.wanted.store(u64::MAX, Ordering::SeqCst);
        self.requests = None;
        // The solver thread's end closes the network's jobs, which ends that thread.
        for thread in [self.thread.take(), self.network_thread.take()]
            .into_iter()
            .flatten()
        {
            let _ = thread.join();
        }
    }
}

/// A video kept open from one request to the next: opened again only when its path or the
/// options it is read with change (one that cannot be opened is not tried again on every
/// edit: the window reports the video's own errors).
pub(super) struct KeptOpen<T> {
    open: Option<(PathBuf, SourceOptions, Option<T>)>,
}

impl<T> Default for KeptOpen<T> {
    fn default() -> Self {
        Self { open: None }
    }
}

impl<T> KeptOpen<T> {
    /// The frames of `path` read with `options` (None where it cannot be opened), and
    /// whether they were opened just now.
    pub(super) fn get(
        &mut self,
        path: &std::path::Path,
        options: SourceOptions,
        open: impl FnOnce(&std::path::Path, SourceOptions) -> Option<T>,
    ) -> (Option<&mut T>, bool) {
        let stale = self
            .open
            .as_ref()
            .is_none_or(|(kept, kept_options, _)| kept != path || *kept_options != options);
        if stale {
            self.open = Some((path.to_path_buf(), options, open(path, options)));
        }
        (
            self.open
                .as_mut()
                .and_then(|(_, _, frames)| frames.as_mut()),
            stale,
        )
    }
}

/// The other views' videos, kept open from one request to the next (by view id), and their
/// spans' tracks.
#[derive(Default)]
struct OtherViews {
    sources: BTreeMap<String, KeptOpen<GrayReadAhead>>,
    caches: ViewTrackCaches,
}

impl OtherViews {
    /// Tracks the other views of `request` in their videos and fits again with every view's
    /// tracks ([`track_views`]); a view whose video cannot be opened is left out, as the
    /// first view's is. Err: cancelled.
    fn track(
        &mut self,
        request: &Request,
        solution: &mut Solution,
        progress: &mut dyn FnMut(u64, u64) -> bool,
    ) -> Result<(), SolveError> {
        if solution.views.is_empty() || request.view_videos.is_empty() {
            return Ok(());
        }
        let wanted: BTreeMap<&String, &PathBuf> =
            request.view_videos.iter().map(|(v, p)| (v, p)).collect();
        self.sources.retain(|view, _| wanted.contains_key(view));
        for view in wanted.keys() {
            self.sources.entry((*view).clone()).or_default();
        }
        let mut videos = Vec::new();
        for (view, source) in self.sources.iter_mut() {
            let (Some(path), Some(solved)) = (
                wanted.get(view),
                solution.views.iter().find(|v| &v.id == view),
            ) else {
                continue;
            };
            // A folder of images at the view's own rate.
            let options = source_options(&request.project, solved.clip.fps);
            let (frames, reopened) =
                source.get(path, options, |p, o| GrayReadAhead::open(p, o).ok());
            if reopened {
                self.caches.forget(view);
            }
            if let Some(frames) = frames {
                videos.push(ViewVideo {
                    view: view.clone(),
                    frames,
                });
            }
        }
        track_views(
            &request.project,
            &request.clip,
            solution,
            &mut videos,
            &InbetweenSettings::default(),
            &mut self.caches,
            progress,
        )
        .map(|_| ())
    }
}

/// The newest of `first` and the messages already waiting behind it (None: the sender is
/// gone).
pub(super) fn newest<T>(receiver: &Receiver<T>, mut first: T) -> Option<T> {
    loop {
        match receiver.try_recv() {
            Ok(newer) => first = newer,
            Err(TryRecvError::Empty) => return Some(first),
            Err(TryRecvError::Disconnected) => return None,
        }
    }
}

/// Where a thread's answers go: the slot a frame being drawn looks at, the window's channel,
/// and the window's repaint.
pub(super) struct Answers {
    pub replies: Sender<SolveReply>,
    pub latest: LatestAnswer,
    pub notify: Notify,
}

impl Answers {
    /// Sends one answer of `generation` (asked for at `started`); false once the window is
    /// gone.
    pub fn send(
        &self,
        generation: u64,
        started: Instant,
        stage: SolveStage,
        last: bool,
        result: Result<Arc<Solution>, SolveError>,
    ) -> bool {
        if let (Ok(solution), Ok(mut slot)) = (&result, self.latest.lock()) {
            *slot = Some((generation, Arc::clone(solution)));
        }
        let sent = self
            .replies
            .send(SolveReply {
                generation,
                stage,
                last,
                result,
                elapsed: started.elapsed(),
            })
            .is_ok();
        (self.notify)();
        sent
    }
}

/// What the thread shares with the window.
struct Shared {
    busy: Arc<AtomicU64>,
    network_busy: Arc<AtomicU64>,
    wanted: Arc<AtomicU64>,
    tracking: Arc<AtomicU64>,
    latest: LatestAnswer,
}

/// The newest solution the thread has found and its generation, for a frame being drawn
/// when it arrives (see [`BackgroundSolver::latest_answer`]).
pub type LatestAnswer = Arc<Mutex<Option<(u64, Arc<Solution>)>>>;

fn run(
    requests: Receiver<Request>,
    replies: Sender<SolveReply>,
    network_jobs: Sender<NetworkJob>,
    notify: Notify,
    shared: Shared,
) {
    let Shared {
        busy,
        network_busy,
        wanted,
        tracking,
        latest,
    } = shared;
    let answers = Answers {
        replies,
        latest,
        notify,
    };
    // The video stays open from one request to the next (None: it could not be opened).
    let mut source: KeptOpen<GrayReadAhead> = KeptOpen::default();
    // The 2D tracks of the spans tracked so far in that video.
    let mut cache = TrackCache::default();
    // The same for the other views' videos.
    let mut other_views = OtherViews::default();
    while let Ok(first) = requests.recv() {
        // Only the newest request matters.
        let Some(request) = newest(&requests, first) else {
            return;
        };
        let generation = request.generation;
        let still_wanted = || generation == wanted.load(Ordering::SeqCst);
        if !still_wanted() {
            continue;
        }
        busy.store(generation, Ordering::SeqCst);
        let started = Instant::now();
        let send = |stage, last, result| answers.send(generation, started, stage, last, result);
        if let (EditScope::Joints { frame, actor }, Some(previous)) =
            (&request.scope, &request.previous)
            && let Some(quick) = refit_edited_keyframe(&request.project, previous, *frame, actor)
            && !send(SolveStage::Quick, false, Ok(Arc::new(quick)))
        {
            return;
        }
        if !still_wanted() {
            busy.store(0, Ordering::SeqCst);
            continue;
        }
        let mut solution = match solve_project(&request.project, &request.clip) {
            Ok(solution) => solution,
            Err(error) => {
                busy.store(0, Ordering::SeqCst);
                if !send(SolveStage::Full, true, Err(error)) {
                    return;
                }
                continue;
            }
        };
        // The video to track in, opened once per path (one that cannot be opened is not
        // tried again on every edit: the in-betweens stay interpolated, and the window
        // reports the video's own errors).
        let frames = match &request.video {
            // (A moving camera's floor corners are tracked even before any actor is.)
            Some(path)
                if !solution.actors.is_empty()
                    || request.project.camera.motion == CameraMotion::Moving =>
            {
                let options = source_options(&request.project, request.clip.fps);
                let (frames, reopened) =
                    source.get(path, options, |p, o| GrayReadAhead::open(p, o).ok());
                if reopened {
                    cache = TrackCache::default();
                }
                frames
            }
            _ => None,
        };
        let Some(frames) = frames else {
            busy.store(0, Ordering::SeqCst);
            if !send(SolveStage::Full, true, Ok(Arc::new(solution))) {
                return;
            }
            continue;
        };
        if !send(SolveStage::Full, false, Ok(Arc::new(solution.clone()))) {
            return;
        }
        tracking.store(0, Ordering::SeqCst);
        let mut progress = |done: u64, total: u64| {
            tracking.store(1000 * done / total.max(1), Ordering::SeqCst);
            still_wanted()
        };
        let tracked = track_solution(
            &request.project,
            &request.clip,
            &mut solution,
            frames,
            &InbetweenSettings::default(),
            &mut cache,
            &mut progress,
        );
        let tracked =
            tracked.and_then(|_| other_views.track(&request, &mut solution, &mut progress));
        tracking.store(NOT_TRACKING, Ordering::SeqCst);
        // Cancelled: a newer request is waiting, and this answer would be dropped.
        if tracked.is_err() {
            busy.store(0, Ordering::SeqCst);
            continue;
        }
        let video = match &request.video {
            Some(video) if request.network && !solution.actors.is_empty() => video.clone(),
            _ => {
                busy.store(0, Ordering::SeqCst);
                if !send(SolveStage::Tracked, true, Ok(Arc::new(solution))) {
                    return;
                }
                continue;
            }
        };
        if !send(SolveStage::Tracked, false, Ok(Arc::new(solution.clone()))) {
            return;
        }
        // The network's thread answers last; this one is free for the next edit.
        let job = NetworkJob {
            generation,
            project: Arc::clone(&request.project),
            clip: request.clip,
            solution,
            video,
            project_file: request.project_file.clone(),
            started,
        };
        network_busy.store(generation, Ordering::SeqCst);
        busy.store(0, Ordering::SeqCst);
        if network_jobs.send(job).is_err() {
            return;
        }
    }
}
