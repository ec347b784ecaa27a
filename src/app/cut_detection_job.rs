//! Shot-cut detection of the window's video on a thread of its own
//! ([`crate::video::cut_detection`]): the window shows its progress, may cancel it, and takes
//! the cuts when they are found (as one undoable edit of `video.shot_cuts`).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, TryRecvError};

use crate::video::cut_detection::detect_cuts;
use crate::video::{GrayReadAhead, SourceOptions};

/// A detection under way.
#[derive(Debug)]
pub struct CutDetectionJob {
    video: PathBuf,
    /// Frames read, in thousandths of the clip.
    progress: Arc<AtomicU64>,
    cancel: Arc<AtomicBool>,
    done: Receiver<Result<Vec<u64>, String>>,
}

/// What [`CutDetectionJob::poll`] found.
#[derive(Debug, PartialEq)]
pub enum CutDetectionPoll {
    Running,
    Found(Vec<u64>),
    Failed(String),
    Cancelled,
}

impl CutDetectionJob {
    /// Starts reading `video` (opened with `options`) on a new thread; `notify` is called
    /// as it progresses and when it ends.
    pub fn spawn(
        video: &Path,
        options: SourceOptions,
        notify: Box<dyn Fn() + Send>,
    ) -> Result<CutDetectionJob, String> {
        let progress = Arc::new(AtomicU64::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let (done_tx, done_rx) = mpsc::channel();
        let (thread_progress, thread_cancel, path) = (
            Arc::clone(&progress),
            Arc::clone(&cancel),
            video.to_path_buf(),
        );
        std::thread::Builder::new()
            .name("shot cuts".into())
            .spawn(move || {
                let result = GrayReadAhead::open(&path, options)
                    .map_err(|e| e.to_string())
                    .and_then(|mut frames| {
                        let count = frames.info().frame_count;
                        let mut report = |done: u64, total: u64| {
                            let thousandths = 1000 * done / total.max(1);
                            if thousandths != thread_progress.swap(thousandths, Ordering::SeqCst) {
                                notify();
                            }
                            !thread_cancel.load(Ordering::SeqCst)
                        };
                        detect_cuts(&mut frames, count, &mut report)
                            .ok_or_else(|| "cancelled".to_owned())
                    });
                let _ = done_tx.send(result);
                notify();
            })
            .map_err(|e| format!("cannot start a thread: {e}"))?;
        Ok(CutDetectionJob {
            video: video.to_path_buf(),
            progress,
            cancel,
            done: done_rx,
        })
    }

    /// The video being read.
    pub fn video(&self) -> &Path {
        &self.video
    }

    /// The share of the clip read, 0 to 1.
    pub fn progress(&self) -> f32 {
        self.progress.load(Ordering::SeqCst) as f32 / 1000.0
    }

    /// Asks the thread to stop ([`CutDetectionPoll::Cancelled`] follows).
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::SeqCst);
    }

    /// Whether it has ended, and how.
    pub fn poll(&self) -> CutDetectionPoll {
        match self.done.try_recv() {
            Ok(Ok(cuts)) => CutDetectionPoll::Found(cuts),
            Ok(Err(_)) if self.cancel.load(Ordering::SeqCst) => CutDetectionPoll::Cancelled,
            Ok(Err(message)) => CutDetectionPoll::Failed(message),
            Err(TryRecvError::Empty) => CutDetectionPoll::Running,
            Err(TryRecvError::Disconnected) => {
                CutDetectionPoll::Failed("the detection's thread stopped".into())
            }
        }
    }
}
