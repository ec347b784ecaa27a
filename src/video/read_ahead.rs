//! Luminance frames for the tracker, decoded ahead on a thread of their own: while the
//! tracker works on frame N the thread decodes N+1, N+2… (up to [`READ_AHEAD_FRAMES`]), so
//! that decoding and tracking share the two cores instead of taking turns. A request out of
//! sequence restarts the thread's run from there (a seek); a frame that cannot be decoded is
//! an error for that frame only.

use std::path::Path;
use std::sync::mpsc::{self, Receiver, Sender, SyncSender, TryRecvError};
use std::thread::JoinHandle;

use super::{FrameSource, SourceOptions, VideoError, VideoInfo};
use crate::image::{GrayFrames, GrayImage};

/// How many frames the thread decodes ahead of the tracker (1080p: 2 MB each).
pub const READ_AHEAD_FRAMES: usize = 8;

/// One decoded frame of a run, or why it could not be.
struct Decoded {
    run: u64,
    index: u64,
    frame: Result<GrayImage, String>,
}

/// A handle on the read-ahead thread.
#[derive(Debug)]
pub struct GrayReadAhead {
    info: VideoInfo,
    path: std::path::PathBuf,
    /// Start a run at this frame (the run's number, the frame).
    restart: Option<Sender<(u64, u64)>>,
    decoded: Receiver<Decoded>,
    thread: Option<JoinHandle<()>>,
    run: u64,
    /// The next frame the current run delivers.
    next: Option<u64>,
}

impl std::fmt::Debug for Decoded {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Decoded(run {}, frame {})", self.run, self.index)
    }
}

impl GrayReadAhead {
    /// Opens `path` (a video or a folder of images) on a new thread; an error to open it is
    /// returned here.
    pub fn open(path: &Path, options: SourceOptions) -> Result<GrayReadAhead, VideoError> {
        let (restart_tx, restart_rx) = mpsc::channel::<(u64, u64)>();
        let (decoded_tx, decoded_rx) = mpsc::sync_channel::<Decoded>(READ_AHEAD_FRAMES);
        let (opened_tx, opened_rx) = mpsc::channel::<Result<VideoInfo, VideoError>>();
        let path = path.to_path_buf();
        let thread_path = path.clone();
        let thread = std::thread::Builder::new()
            .name("tracking frames".into())
            .spawn(move || {
                let source = match FrameSource::open(&thread_path, options) {
                    Ok(source) => {
                        let _ = opened_tx.send(Ok(source.info().clone()));
                        source
                    }
                    Err(error) => {
                        let _ = opened_tx.send(Err(error));
                        return;
                    }
                };
                decode_runs(source, &restart_rx, &decoded_tx);
            })
            .map_err(|e| VideoError::Open {
                path: path.clone(),
                message: format!("cannot start the decoding thread: {e}"),
            })?;
        let info = match opened_rx.recv() {
            Ok(Ok(info)) => info,
            Ok(Err(error)) => {
                let _ = thread.join();
                return Err(error);
            }
            Err(_) => {
                let _ = thread.join();
                return Err(VideoError::Stopped);
            }
        };
        Ok(GrayReadAhead {
            info,
            path,
            restart: Some(restart_tx),
            decoded: decoded_rx,
            thread: Some(thread),
            run: 0,
            next: None,
        })
    }

    pub fn info(&self) -> &VideoInfo {
        &self.info
    }
}

/// The thread's loop: each run decodes from its first frame on, until the end of the clip
/// or a newer run (runs start inside the clip: [`GrayReadAhead::gray_frame`] answers the
/// frames past its end itself).
fn decode_runs(
    mut source: FrameSource,
    restart: &Receiver<(u64, u64)>,
    decoded: &SyncSender<Decoded>,
) {
    let frame_count = source.info().frame_count;
    let Ok(mut run) = restart.recv() else { return };
    loop {
        let (number, first) = run;
        let mut index = first;
        let mut newer = None;
        while index < frame_count {
            match restart.try_recv() {
                Ok(next) => {
                    newer = Some(next);
                    break;
                }
                Err(TryRecvError::Disconnected) => return,
                Err(TryRecvError::Empty) => {}
            }
            // A frame that does not decode is an error for that frame; the run goes on.
            let frame = source.gray_frame(index).map_err(|e| e.to_string());
            if decoded
                .send(Decoded {
                    run: number,
                    index,
                    frame,
                })
                .is_err()
            {
                return;
            }
            index += 1;
        }
        run = match newer {
            Some(next) => next,
            None => match restart.recv() {
                Ok(next) => next,
                Err(_) => return,
            },
        };
    }
}

impl GrayFrames for GrayReadAhead {
    fn gray_frame(&mut self, index: u64) -> Result<GrayImage, String> {
        if index >= self.info.frame_count {
            // The thread's runs end with the clip: nothing to wait for.
            return Err(VideoError::FrameOutOfRange {
                path: self.path.clone(),
                frame: index,
                count: self.info.frame_count,
            }
            .to_string());
        }
        if self.next != Some(index) {
            self.run += 1;
            let stopped = || VideoError::Stopped.to_string();
            let restart = self.restart.as_ref().ok_or_else(stopped)?;
            restart.send((self.run, index)).map_err(|_| stopped())?;
        }
        loop {
            let Ok(decoded) = self.decoded.recv() else {
                self.next = None;
                return Err(VideoError::Stopped.to_string());
            };
            // Frames of an older run, decoded before it heard of this one.
            if decoded.run != self.run || decoded.index < index {
                continue;
            }
            self.next = Some(decoded.index + 1);
            return decoded.frame;
        }
    }
}

impl Drop for GrayReadAhead {
    fn drop(&mut self) {
        // Closing both channels ends the thread wherever it waits.
        self.restart = None;
        let (_, closed) = mpsc::sync_channel(0);
        drop(std::mem::replace(&mut self.decoded, closed));
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn demo() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo/cam01.mp4")
    }

    #[test]
    fn frames_in_order_and_out_of_order_are_the_decoder_s_frames() {
        let mut ahead = GrayReadAhead::open(&demo(), SourceOptions::frame_rate(25.0)).unwrap();
        let mut direct = FrameSource::open(&demo(), SourceOptions::frame_rate(25.0)).unwrap();
        assert_eq!(ahead.info().frame_count, 100);
        for index in [0, 1, 2, 3, 50, 51, 10, 99, 98] {
            let a = ahead.gray_frame(index).unwrap();
            let b = direct.gray_frame(index).unwrap();
            assert!(a == b, "frame {index}");
        }
        assert!(ahead.gray_frame(100).is_err());
        // Usable again after an error.
        assert!(ahead.gray_frame(5).unwrap() == direct.gray_frame(5).unwrap());
    }

    #[test]
    fn a_missing_video_is_an_error_when_opened() {
        let error = GrayReadAhead::open(
            Path::new("/nonexistent/clip.mp4"),
            SourceOptions::frame_rate(25.0),
        )
        .unwrap_err();
        assert!(error.to_string().contains("clip.mp4"), "{error}");
    }

    #[test]
    fn dropping_it_mid_run_stops_the_thread() {
        let mut ahead = GrayReadAhead::open(&demo(), SourceOptions::frame_rate(25.0)).unwrap();
        ahead.gray_frame(0).unwrap();
        drop(ahead);
    }
}
