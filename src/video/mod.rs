//! Video frames for the annotator: decoding through FFmpeg's libraries ([`decoder`]), a folder
//! of images as a second kind of source ([`images`]), a bounded LRU cache ([`cache`]), a
//! background decoding thread with prefetch ahead of playback ([`service`]), and luminance
//! frames decoded ahead of the tracker on a thread of their own ([`read_ahead`]).
//!
//! Frames are numbered 0.. in presentation order, as in the project file. Every frame comes
//! out as 8-bit RGBA, upright (the stream's rotation applied).

pub mod cache;
pub mod cut_detection;
pub mod decoder;
pub mod encoder;
pub mod images;
pub mod probe;
pub mod read_ahead;
pub mod service;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use thiserror::Error;

use crate::image::{GrayFrames, GrayImage, RgbaFrames};

pub use crate::image::RgbaFrame;
pub use cache::FrameCache;
pub use decoder::VideoDecoder;
pub use images::ImageFolder;
pub use probe::{ClipError, ProjectClip, clip_of_project};
pub use read_ahead::GrayReadAhead;
pub use service::{FrameReply, VideoService};

/// What a source says about itself.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoInfo {
    /// Width and height of the upright frames, in pixels.
    pub width: u32,
    pub height: u32,
    /// Frames per second (the stream's average frame rate).
    pub fps: f64,
    /// Exact number of frames (counted, not estimated from the duration).
    pub frame_count: u64,
    /// Counter-clockwise rotation applied to the decoded images (0, 90, 180, 270).
    pub rotation_ccw_deg: i32,
    /// Width / height of one pixel (1 for square pixels).
    pub sample_aspect_ratio: f64,
    /// Interlaced (two fields per frame) and deinterlaced by FFmpeg's bwdif (false when this
    /// FFmpeg has no bwdif: the frames then come as they are).
    pub interlaced: bool,
    /// Interlaced and opened at field rate: every field is an image of its own, so
    /// `frame_count` and `fps` count fields (twice the stream's frames and rate).
    pub field_rate: bool,
    /// The stream's codec, for messages ("h264", "vp9", "png").
    pub codec: String,
}

/// Why a frame could not be had.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum VideoError {
    #[error("{path}: cannot open the video: {message}")]
    Open { path: PathBuf, message: String },
    #[error("{path}: the file has no video stream")]
    NoVideoStream { path: PathBuf },
    #[error("{path}: the video has no frames that can be read")]
    NoFrames { path: PathBuf },
    #[error("{path}: frame {frame} does not exist (the clip has {count} frames)")]
    FrameOutOfRange {
        path: PathBuf,
        frame: u64,
        count: u64,
    },
    #[error("{path}: frame {frame}: cannot decode: {message}")]
    Decode {
        path: PathBuf,
        frame: u64,
        message: String,
    },
    #[error("{path}: no PNG or JPEG images in the folder")]
    EmptyFolder { path: PathBuf },
    #[error("the video thread has stopped")]
    Stopped,
}

/// How a source of frames is opened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SourceOptions {
    /// The frame rate of a folder of images (a video file says its own).
    pub folder_fps: f64,
    /// An interlaced video gives every field as an image of its own (the project's
    /// `video.field_rate`).
    pub field_rate: bool,
}

impl SourceOptions {
    /// A folder of images at `folder_fps`; interlaced video at frame rate.
    pub fn frame_rate(folder_fps: f64) -> SourceOptions {
        SourceOptions {
            folder_fps,
            field_rate: false,
        }
    }
}

/// A source of frames: a video file or a folder of images.
#[derive(Debug)]
pub enum FrameSource {
    Video(Box<VideoDecoder>),
    Images(ImageFolder),
}

impl FrameSource {
    /// Opens a video file, or a folder of images.
    pub fn open(path: &Path, options: SourceOptions) -> Result<FrameSource, VideoError> {
        if path.is_dir() {
            Ok(FrameSource::Images(ImageFolder::open(
                path,
                options.folder_fps,
            )?))
        } else {
            Ok(FrameSource::Video(Box::new(VideoDecoder::open_with(
                path,
                options.field_rate,
            )?)))
        }
    }

    /// What [`FrameSource::open`] would say of `path`, at little cost (see
    /// [`VideoDecoder::probe`]).
    pub fn probe(path: &Path, options: SourceOptions) -> Result<VideoInfo, VideoError> {
        if path.is_dir() {
            Ok(ImageFolder::open(path, options.folder_fps)?.info().clone())
        } else {
            VideoDecoder::probe(path, options.field_rate)
        }
    }

    pub fn info(&self) -> &VideoInfo {
        match self {
            FrameSource::Video(v) => v.info(),
            FrameSource::Images(i) => i.info(),
        }
    }

    pub fn path(&self) -> &Path {
        match self {
            FrameSource::Video(v) => v.path(),
            FrameSource::Images(i) => i.path(),
        }
    }

    /// Decodes one frame. A video decodes from the key packet before it (or on from the last
    /// frame decoded); every frame decoded on the way is given to `also`, for caching.
    pub fn frame(
        &mut self,
        index: u64,
        also: &mut dyn FnMut(u64, Arc<RgbaFrame>),
    ) -> Result<Arc<RgbaFrame>, VideoError> {
        self.frame_reduced(index, 1, also)
    }

    /// [`Self::frame`] with the width and height of a video's frame divided by `reduction`
    /// (rounded up), for a view that shows it smaller; a folder's images come whole.
    pub fn frame_reduced(
        &mut self,
        index: u64,
        reduction: u32,
        also: &mut dyn FnMut(u64, Arc<RgbaFrame>),
    ) -> Result<Arc<RgbaFrame>, VideoError> {
        match self {
            FrameSource::Video(v) => v.frame_reduced(index, reduction, also),
            FrameSource::Images(i) => i.frame(index).map(Arc::new),
        }
    }

    /// Decodes one frame's luminance (for tracking; cheaper than RGBA for a video).
    pub fn gray_frame(&mut self, index: u64) -> Result<GrayImage, VideoError> {
        match self {
            FrameSource::Video(v) => v.gray_frame(index),
            FrameSource::Images(i) => i.frame(index).map(|f| f.to_gray()),
        }
    }
}

impl GrayFrames for FrameSource {
    fn gray_frame(&mut self, index: u64) -> Result<GrayImage, String> {
        FrameSource::gray_frame(self, index).map_err(|e| e.to_string())
    }
}

impl RgbaFrames for FrameSource {
    fn rgba_frame(&mut self, index: u64) -> Result<Arc<RgbaFrame>, String> {
        self.frame(index, &mut |_, _| {}).map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numbered(width: u32, height: u32) -> RgbaFrame {
        let pixels = (0..width * height)
            .flat_map(|i| [i as u8, (i >> 8) as u8, 0, 255])
            .collect();
        RgbaFrame {
            width,
            height,
            pixels,
        }
    }

    #[test]
    fn rotations_move_the_corners_where_they_belong() {
        let frame = numbered(3, 2);
        let pixel = |f: &RgbaFrame, x: u32, y: u32| f.pixels[(4 * (y * f.width + x)) as usize];
        // Top-left pixel (value 0); top-right is 2.
        let ccw = frame.clone().rotated_ccw(90);
        assert_eq!((ccw.width, ccw.height), (2, 3));
        // Turned counter-clockwise, the top-right corner comes to the top-left.
        assert_eq!(pixel(&ccw, 0, 0), 2);
        let half = frame.clone().rotated_ccw(180);
        assert_eq!(pixel(&half, 0, 0), 5);
        let cw = frame.clone().rotated_ccw(270);
        assert_eq!(pixel(&cw, 0, 0), 3);
        assert_eq!(frame.clone().rotated_ccw(360), frame);
        assert_eq!(frame.clone().rotated_ccw(45), frame);
        assert_eq!(
            frame.clone().rotated_ccw(90).rotated_ccw(270),
            frame,
            "a quarter turn and back"
        );
    }
}
