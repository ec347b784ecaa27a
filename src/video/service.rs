//! The video thread: owns the frame source and the cache, answers frame requests over a
//! channel, and decodes ahead of playback while no request waits. The window never waits
//! for it: it sends requests, takes whatever replies have arrived, and the thread wakes the
//! window (`notify`) when a reply is ready. Requests that a newer one has overtaken are
//! dropped unanswered.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, TryRecvError};
use std::thread::JoinHandle;
use std::time::Duration;

use super::{FrameCache, FrameSource, RgbaFrame, SourceOptions, VideoError, VideoInfo};

/// What the video thread sends back.
#[derive(Debug)]
pub enum FrameReply {
    /// The source opened (or not).
    Opened(Result<VideoInfo, VideoError>),
    /// A requested frame, at the reduction asked for (a folder's images come whole).
    Frame {
        frame: u64,
        reduction: u32,
        result: Result<Arc<RgbaFrame>, VideoError>,
    },
}

#[derive(Debug)]
enum Request {
    /// Decode this frame (its width and height divided by `reduction`), then the `ahead`
    /// frames after it into the cache.
    Show {
        frame: u64,
        ahead: u64,
        reduction: u32,
    },
    Stop,
}

/// A handle on the video thread.
#[derive(Debug)]
pub struct VideoService {
    path: PathBuf,
    requests: Sender<Request>,
    replies: Receiver<FrameReply>,
    thread: Option<JoinHandle<()>>,
}

type Notify = Box<dyn Fn() + Send>;

impl VideoService {
    /// Starts the thread, which opens `path` (a video, or a folder of images) and replies [`FrameReply::Opened`] first.
    pub fn spawn(
        path: &Path,
        options: SourceOptions,
        cache_bytes: usize,
        notify: Notify,
    ) -> VideoService {
        let (request_tx, request_rx) = mpsc::channel();
        let (reply_tx, reply_rx) = mpsc::channel();
        let owned = path.to_path_buf();
        let thread = std::thread::Builder::new()
            .name("video-decoder".into())
            .spawn(move || run(owned, options, cache_bytes, request_rx, reply_tx, notify))
            .ok();
        VideoService {
            path: path.to_path_buf(),
            requests: request_tx,
            replies: reply_rx,
            thread,
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Asks for a frame, and for `ahead` frames after it to be decoded into the cache, their
    /// width and height divided by `reduction` (1, 2 or 4; others are taken as the nearest
    /// below): a view that shows them smaller needs no more.
    pub fn request(&self, frame: u64, ahead: u64, reduction: u32) -> Result<(), VideoError> {
        let reduction = match reduction {
            0 | 1 => 1,
            2 | 3 => 2,
            _ => 4,
        };
        self.requests
            .send(Request::Show {
                frame,
                ahead,
                reduction,
            })
            .map_err(|_| VideoError::Stopped)
    }

    /// The replies that have arrived, without waiting.
    pub fn replies(&self) -> Vec<FrameReply> {
        self.replies.try_iter().collect()
    }

    /// Waits up to `timeout` for one reply (tests and headless tools).
    pub fn wait_reply(&self, timeout: Duration) -> Option<FrameReply> {
        self.replies.recv_timeout(timeout).ok()
    }
}

impl Drop for VideoService {
    /// Tells the thread to stop and lets it go: the window must not wait for a video that
    /// is still being opened (the thread ends once it reads the request, or finds the
    /// channel closed).
    fn drop(&mut self) {
        let _ = self.requests.send(Request::Stop);
        drop(self.thread.take());
    }
}

fn run(
    path: PathBuf,
    options: SourceOptions,
    cache_bytes: usize,
    requests: Receiver<Request>,
    replies: Sender<FrameReply>,
    notify: Notify,
) {
    let send = |reply: FrameReply| {
        let sent = replies.send(reply).is_ok();
        notify();
        sent
    };
    let mut source = match FrameSource::open(&path, options) {
        Ok(source) => {
            if !send(FrameReply::Opened(Ok(source.info().clone()))) {
                return;
            }
            source
        }
        Err(error) => {
            send(FrameReply::Opened(Err(error)));
            return;
        }
    };
    let mut cache = FrameCache::new(cache_bytes);
    // The frames still to decode ahead of the last one shown, and their reduction.
    let mut prefetch: Option<(u64, u64, u32)> = None;
    loop {
        let request = match prefetch {
            // Prefetching: look for a request without waiting.
            Some(_) => match requests.try_recv() {
                Ok(r) => Some(r),
                Err(TryRecvError::Empty) => None,
                Err(TryRecvError::Disconnected) => return,
            },
            None => match requests.recv_timeout(Duration::from_secs(3600)) {
                Ok(r) => Some(r),
                Err(RecvTimeoutError::Timeout) => continue,
                Err(RecvTimeoutError::Disconnected) => return,
            },
        };
        match request {
            Some(Request::Stop) => return,
            Some(Request::Show {
                mut frame,
                mut ahead,
                mut reduction,
            }) => {
                // Only the newest request matters.
                loop {
                    match requests.try_recv() {
                        Ok(Request::Show {
                            frame: f,
                            ahead: a,
                            reduction: r,
                        }) => {
                            frame = f;
                            ahead = a;
                            reduction = r;
                        }
                        Ok(Request::Stop) | Err(TryRecvError::Disconnected) => return,
                        Err(TryRecvError::Empty) => break,
                    }
                }
                let result = match cache.get((frame, reduction)) {
                    Some(hit) => Ok(hit),
                    None => source.frame_reduced(frame, reduction, &mut |i, f| {
                        cache.insert((i, reduction), f)
                    }),
                };
                if !send(FrameReply::Frame {
                    frame,
                    reduction,
                    result,
                }) {
                    return;
                }
                let count = source.info().frame_count;
                prefetch = (ahead > 0 && frame + 1 < count)
                    .then(|| (frame + 1, (frame + ahead).min(count - 1), reduction));
            }
            None => {
                if let Some((next, last, reduction)) = prefetch {
                    if !cache.contains((next, reduction)) {
                        // A frame that does not decode is simply not cached.
                        let _ = source.frame_reduced(next, reduction, &mut |i, f| {
                            cache.insert((i, reduction), f)
                        });
                    }
                    prefetch = (next < last).then_some((next + 1, last, reduction));
                }
            }
        }
    }
}
