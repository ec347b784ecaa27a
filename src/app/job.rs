//! One kind of background work for the window: a named thread that runs a closure, reports
//! its progress (thousandths, read without locking), can be asked to stop, and hands back
//! its result through a channel that the window polls each frame (never waits on). The
//! window is woken (`notify`) as the work progresses and when it ends. The shot-cut
//! detection and the overlay video are such jobs; the solver is a long-lived worker with a
//! queue of requests of its own ([`super::solver`]).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, TryRecvError};

/// What the work sees of its job: where to report progress and whether to stop.
pub struct JobContext {
    progress: Arc<AtomicU64>,
    cancel: Arc<AtomicBool>,
    notify: Box<dyn Fn() + Send>,
}

impl std::fmt::Debug for JobContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JobContext")
            .field("progress", &self.progress)
            .field("cancel", &self.cancel)
            .finish_non_exhaustive()
    }
}

impl JobContext {
    /// Records `done` of `total` (waking the window when the thousandth changes); false once
    /// the job was asked to stop, so that it can be passed as a progress callback.
    pub fn report(&self, done: u64, total: u64) -> bool {
        let thousandths = 1000 * done.min(total) / total.max(1);
        if thousandths != self.progress.swap(thousandths, Ordering::SeqCst) {
            (self.notify)();
        }
        !self.cancelled()
    }

    /// Whether the job was asked to stop.
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::SeqCst)
    }
}

/// A job under way.
#[derive(Debug)]
pub struct BackgroundJob<T> {
    progress: Arc<AtomicU64>,
    cancel: Arc<AtomicBool>,
    done: Receiver<T>,
}

/// What [`BackgroundJob::poll`] found.
#[derive(Debug, PartialEq)]
pub enum JobPoll<T> {
    Running,
    Done(T),
    /// The thread ended without a result (it panicked).
    Lost,
}

impl<T: Send + 'static> BackgroundJob<T> {
    /// Runs `work` on a new thread called `name`; `notify` wakes the window.
    pub fn spawn(
        name: &str,
        notify: impl Fn() + Send + Clone + 'static,
        work: impl FnOnce(&JobContext) -> T + Send + 'static,
    ) -> Result<BackgroundJob<T>, String> {
        let progress = Arc::new(AtomicU64::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let (done_tx, done_rx) = mpsc::channel();
        let context = JobContext {
            progress: Arc::clone(&progress),
            cancel: Arc::clone(&cancel),
            notify: Box::new(notify.clone()),
        };
        std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                let result = work(&context);
                let _ = done_tx.send(result);
                notify();
            })
            .map_err(|e| format!("cannot start a thread: {e}"))?;
        Ok(BackgroundJob {
            progress,
            cancel,
            done: done_rx,
        })
    }

    /// The share done, 0 to 1.
    pub fn progress(&self) -> f32 {
        self.progress.load(Ordering::SeqCst) as f32 / 1000.0
    }

    /// Asks the work to stop (it sees [`JobContext::cancelled`]).
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::SeqCst);
    }

    /// Whether it was asked to stop.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::SeqCst)
    }

    /// Its result, once it has one.
    pub fn poll(&self) -> JobPoll<T> {
        match self.done.try_recv() {
            Ok(result) => JobPoll::Done(result),
            Err(TryRecvError::Empty) => JobPoll::Running,
            Err(TryRecvError::Disconnected) => JobPoll::Lost,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_job_reports_progress_stops_when_asked_and_hands_back_its_result() {
        let job = BackgroundJob::spawn(
            "test",
            || {},
            |context| {
                let mut steps = 0u64;
                while context.report(steps.min(9), 10) {
                    steps += 1;
                    std::thread::sleep(std::time::Duration::from_millis(1));
                }
                steps
            },
        )
        .unwrap_or_else(|e| panic!("{e}"));
        while job.progress() < 0.5 {
            std::thread::yield_now();
        }
        assert_eq!(job.poll(), JobPoll::Running);
        job.cancel();
        let steps = loop {
            if let JobPoll::Done(steps) = job.poll() {
                break steps;
            }
            std::thread::yield_now();
        };
        assert!(steps >= 5);
        assert!(job.is_cancelled());
    }
}
