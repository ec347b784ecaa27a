//! The pose network's thread of the window: the solver thread hands it each tracked solution
//! that the network is to refine ([`refine_with_network`], as `solve` does), and goes back to
//! the edits. The thread runs at the lowest priority the system gives a normal thread (nice 19
//! on Linux), so that on a machine with few cores the window's drawing and the edits' solves,
//! which run at normal priority, take the cores first: measured on this 2-core machine with
//! the demo playing, frames of 49–52 ms while the network ran at normal priority on the solver
//! thread, against 25–29 ms without the network (README, "The pose network"). A newer edit
//! abandons its work at the next frame, and its answer is then dropped.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, Sender};
use std::time::Instant;

use crate::motion::network::NetworkSettings;
use crate::motion::{Solution, SolveError, refine_with_network};
use crate::pose::cache::{CacheKey, PoseCache};
use crate::pose::model::LandmarkModel;
use crate::project::{ClipInfo, Project};
use crate::video::FrameSource;
use crate::video::probe::source_options;

use super::solver::{
    Answers, KeptOpen, LatestAnswer, NOT_TRACKING, Notify, SolveReply, SolveStage, newest,
};

/// A tracked solution for the network to refine.
pub(super) struct NetworkJob {
    pub generation: u64,
    pub project: Arc<Project>,
    pub clip: ClipInfo,
    pub solution: Solution,
    pub video: PathBuf,
    /// The project's file, beside which the network's results are kept.
    pub project_file: Option<PathBuf>,
    /// When the solver thread took the request (the replies' elapsed time counts from it).
    pub started: Instant,
}

/// What the thread shares with the window and the solver thread.
pub(super) struct NetworkShared {
    /// The generation the thread is working on (0: idle).
    pub busy: Arc<AtomicU64>,
    pub wanted: Arc<AtomicU64>,
    /// Its progress in thousandths, or [`NOT_TRACKING`].
    pub progress: Arc<AtomicU64>,
    pub latest: LatestAnswer,
}

/// The thread's loop: the newest job waiting, refined, its answer sent (the tracked solution
/// again, as the last answer, where the network cannot run).
pub(super) fn run(
    jobs: Receiver<NetworkJob>,
    replies: Sender<SolveReply>,
    notify: Notify,
    shared: NetworkShared,
) {
    lower_priority();
    let NetworkShared {
        busy,
        wanted,
        progress,
        latest,
    } = shared;
    let answers = Answers {
        replies,
        latest,
        notify,
    };
    // The model, loaded when first wanted (None inside: it cannot be).
    let mut model: Option<Option<NetworkSettings>> = None;
    let mut frames: KeptOpen<FrameSource> = KeptOpen::default();
    let mut pose_cache: Option<PoseCache> = None;
    while let Ok(first) = jobs.recv() {
        let Some(job) = newest(&jobs, first) else {
            return;
        };
        let generation = job.generation;
        let still_wanted = || generation == wanted.load(Ordering::SeqCst);
        if !still_wanted() {
            continue;
        }
        busy.store(generation, Ordering::SeqCst);
        let started = job.started;
        let send = |stage, result| answers.send(generation, started, stage, true, result);
        let settings = model
            .get_or_insert_with(|| {
                LandmarkModel::bundled()
                    .ok()
                    .map(|model| NetworkSettings { model, step: 1 })
            })
            .as_ref();
        let options = source_options(&job.project, job.clip.fps);
        let source = frames
            .get(&job.video, options, |p, o| FrameSource::open(p, o).ok())
            .0;
        let mut solution = job.solution.clone();
        let (Some(settings), Some(source)) = (settings, source) else {
            busy.store(0, Ordering::SeqCst);
            if !send(SolveStage::Tracked, Ok(Arc::new(solution))) {
                return;
            }
            continue;
        };
        let key = CacheKey::new(settings.model.name(), &job.video, options.field_rate);
        let cache_file = job.project_file.as_deref().map(PoseCache::file_beside);
        if pose_cache.as_ref().is_none_or(|c| *c.key() != key) {
            pose_cache = Some(match &cache_file {
                Some(file) => PoseCache::load_or_new(file, key),
                None => PoseCache::new(key),
            });
        }
        let Some(cache) = pose_cache.as_mut() else {
            busy.store(0, Ordering::SeqCst);
            continue;
        };
        progress.store(0, Ordering::SeqCst);
        let mut report = |done: u64, total: u64| {
            progress.store(1000 * done / total.max(1), Ordering::SeqCst);
            still_wanted()
        };
        let refined = refine_with_network(
            &job.project,
            &job.clip,
            &mut solution,
            source,
            settings,
            cache,
            &mut report,
        );
        progress.store(NOT_TRACKING, Ordering::SeqCst);
        busy.store(0, Ordering::SeqCst);
        if let Some(file) = &cache_file {
            // Only a cache: a folder that cannot take it costs the next edit the inference.
            let _ = cache.save(file);
        }
        let sent = match refined {
            Ok(_) => send(SolveStage::Network, Ok(Arc::new(solution))),
            // A newer request is waiting.
            Err(SolveError::Cancelled) => true,
            // The network could not help: the tracked solution stands.
            Err(_) => send(SolveStage::Tracked, Ok(Arc::new(job.solution))),
        };
        if !sent {
            return;
        }
    }
}

/// The lowest priority this thread may take (best effort: where the system refuses, the
/// network runs at normal priority). On Linux, `SCHED_IDLE`: a thread of the window that wakes
/// takes its core at once.
fn lower_priority() {
    #[cfg(target_os = "linux")]
    {
        use thread_priority::unix::{
            NormalThreadSchedulePolicy, ThreadSchedulePolicy, set_thread_priority_and_policy,
            thread_native_id,
        };
        let idle = ThreadSchedulePolicy::Normal(NormalThreadSchedulePolicy::Idle);
        if set_thread_priority_and_policy(
            thread_native_id(),
            thread_priority::ThreadPriority::Min,
            idle,
        )
        .is_ok()
        {
            return;
        }
    }
    let _ = thread_priority::set_current_thread_priority(thread_priority::ThreadPriority::Min);
}
