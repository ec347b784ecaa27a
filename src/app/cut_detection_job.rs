//! Shot-cut detection of the window's video as a [`BackgroundJob`]
//! ([`crate::video::cut_detection`]): the window shows its progress, may cancel it, and takes
//! the cuts when they are found (as one undoable edit of `video.shot_cuts`).

use std::path::{Path, PathBuf};

use super::job::{BackgroundJob, JobPoll};
use crate::video::cut_detection::detect_cuts;
use crate::video::{GrayReadAhead, SourceOptions};

/// A detection under way.
#[derive(Debug)]
pub struct CutDetectionJob {
    video: PathBuf,
    job: BackgroundJob<Result<Vec<u64>, String>>,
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
        notify: impl Fn() + Send + Clone + 'static,
    ) -> Result<CutDetectionJob, String> {
        let path = video.to_path_buf();
        let job = BackgroundJob::spawn("shot cuts", notify, move |context| {
            let mut frames = GrayReadAhead::open(&path, options).map_err(|e| e.to_string())?;
            let count = frames.info().frame_count;
            detect_cuts(&mut frames, count, &mut |done, total| {
                context.report(done, total)
            })
            .ok_or_else(|| "cancelled".to_owned())
        })?;
        Ok(CutDetectionJob {
            video: video.to_path_buf(),
            job,
        })
    }

    /// The video being read.
    pub fn video(&self) -> &Path {
        &self.video
    }

    /// The share of the clip read, 0 to 1.
    pub fn progress(&self) -> f32 {
        self.job.progress()
    }

    /// Asks the thread to stop ([`CutDetectionPoll::Cancelled`] follows).
    pub fn cancel(&self) {
        self.job.cancel();
    }

    /// Whether it has ended, and how.
    pub fn poll(&self) -> CutDetectionPoll {
        match self.job.poll() {
            JobPoll::Done(Ok(cuts)) => CutDetectionPoll::Found(cuts),
            JobPoll::Done(Err(_)) if self.job.is_cancelled() => CutDetectionPoll::Cancelled,
            JobPoll::Done(Err(message)) => CutDetectionPoll::Failed(message),
            JobPoll::Running => CutDetectionPoll::Running,
            JobPoll::Lost => CutDetectionPoll::Failed("the detection's thread stopped".into()),
        }
    }
}
