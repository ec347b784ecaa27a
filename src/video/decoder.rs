//! Frame-accurate decoding of a video file through FFmpeg's libraries (ffmpeg-next).
//!
//! On opening, the video stream's packets are read once without decoding: their timestamps,
//! sorted, are the frames in presentation order (so the frame count is exact, B-frames and
//! variable frame rates included), and the key packets are where decoding can start. Frame N
//! is then decoded from the last key packet at or before it (or on from the frame decoded
//! last, when that is just before), and recognised by its timestamp. A packet that does not
//! decode is skipped: the frames around it stay usable, and a frame that cannot be had gives
//! an error naming it.
//!
//! The rotation of the stream's display matrix is applied, so frames come out upright.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Once};

use ffmpeg::codec::packet::side_data::Type as SideDataType;
use ffmpeg::software::scaling;
use ffmpeg::util::format::Pixel;
use ffmpeg::{Rational, format, frame, media};
use ffmpeg_next as ffmpeg;

use super::{RgbaFrame, VideoError, VideoInfo};
use crate::image::GrayImage;
use crate::image::rotate_ccw;

/// How many frames past the one decoded last a request may be and still be decoded onwards
/// rather than by seeking.
const DECODE_ON_WITHIN: u64 = 48;

pub(super) fn init_ffmpeg() {
    static INIT: Once = Once::new();
    INIT.call_once(|| {
        // init only registers devices and error strings on FFmpeg 5; nothing to report.
        let _ = ffmpeg::init();
        ffmpeg::util::log::set_level(ffmpeg::util::log::Level::Fatal);
    });
}

/// Seeks to earlier key packets tried when a seek lands past its frame, before decoding from
/// the start of the file.
const SEEKS_BEFORE_RESTART: usize = 2;

/// A video file opened for frame-accurate decoding.
pub struct VideoDecoder {
    path: PathBuf,
    info: VideoInfo,
    input: format::context::Input,
    stream_index: usize,
    time_base: Rational,
    decoder: ffmpeg::decoder::Video,
    scaler: Option<Converter>,
    gray_scaler: Option<Converter>,
    /// Timestamp of every frame, in presentation order.
    frame_pts: Vec<i64>,
    /// Timestamps of the key packets, sorted.
    key_pts: Vec<i64>,
    /// Index of the frame the decoder produced last, if it has not been moved since.
    last_decoded: Option<u64>,
    /// No packet carries a presentation timestamp (AVI): frames are numbered by counting
    /// them from the key frame decoding started at, not by their guessed timestamps (which
    /// a decoder's delay shifts by a frame).
    count_frames: bool,
    /// With `count_frames`: the index of the next frame out of the decoder.
    next_counted: Option<u64>,
    /// For interlaced video: the bwdif filter the decoded frames go through, rebuilt after
    /// every seek (it keeps the neighbouring frames), and whether it has been told the
    /// stream ended.
    deinterlacer: Option<Deinterlacer>,
}

/// FFmpeg's bwdif deinterlacer (one frame out per frame in, each field interpolated from its
/// own lines and the neighbouring frames'), as a filter graph.
struct Deinterlacer {
    graph: ffmpeg::filter::Graph,
    /// The filter's input: format, size, time base and pixel aspect of the decoded frames.
    args: String,
    /// Every field an image of its own ([`FIELD_RATE_FILTER`]).
    field_rate: bool,
    flushed: bool,
}

/// The filter of [`Deinterlacer`]: every frame that is flagged interlaced, at frame rate.
const DEINTERLACE_FILTER: &str = "bwdif=mode=send_frame:parity=auto:deint=interlaced";

/// The filter of [`Deinterlacer`] at field rate: each field of every frame becomes an image
/// of its own (every frame, flagged or not, so that field `2n` and `2n + 1` always come
/// from frame `n`). Its output time base is half the input's: the first field keeps twice
/// the frame's timestamp, the second is stamped half-way to the next frame.
const FIELD_RATE_FILTER: &str = "bwdif=mode=send_field:parity=auto:deint=all";

impl Deinterlacer {
    fn new(args: String, field_rate: bool) -> Result<Deinterlacer, ffmpeg::Error> {
        let mut graph = ffmpeg::filter::Graph::new();
        let find = |name: &str| ffmpeg::filter::find(name).ok_or(ffmpeg::Error::FilterNotFound);
        graph.add(&find("buffer")?, "in", &args)?;
        graph.add(&find("buffersink")?, "out", "")?;
        graph
            .output("in", 0)?
            .input("out", 0)?
            .parse(if field_rate {
                FIELD_RATE_FILTER
            } else {
                DEINTERLACE_FILTER
            })?;
        graph.validate()?;
        Ok(Deinterlacer {
            graph,
            args,
            field_rate,
            flushed: false,
        })
    }

    /// The filter's input description for frames like `decoded`.
    fn args_for(decoded: &frame::Video, time_base: Rational, sar: Rational) -> String {
        let format: ffmpeg::ffi::AVPixelFormat = decoded.format().into();
        let sar = if sar.numerator() > 0 && sar.denominator() > 0 {
            sar
        } else {
            Rational::new(1, 1)
        };
        format!(
            "video_size={}x{}:pix_fmt={}:time_base={}/{}:pixel_aspect={}/{}",
            decoded.width(),
            decoded.height(),
            format as i32,
            time_base.numerator(),
            time_base.denominator().max(1),
            sar.numerator(),
            sar.denominator()
        )
    }

    /// A fresh filter (no frames kept), after a seek.
    fn reset(&mut self) -> Result<(), ffmpeg::Error> {
        *self = Deinterlacer::new(std::mem::take(&mut self.args), self.field_rate)?;
        Ok(())
    }
}

impl fmt::Debug for VideoDecoder {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("VideoDecoder")
            .field("path", &self.path)
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

/// The counter-clockwise rotation of a display matrix (FFmpeg's `av_display_rotation_get`),
/// rounded to a multiple of 90°.
fn rotation_ccw_deg(stream: &ffmpeg::Stream) -> i32 {
    let Some(side) = stream
        .side_data()
        .find(|s| s.kind() == SideDataType::DisplayMatrix)
    else {
        return 0;
    };
    let bytes = side.data();
    if bytes.len() < 36 {
        return 0;
    }
    let m: Vec<f64> = bytes
        .chunks_exact(4)
        .take(9)
        .map(|c| f64::from(i32::from_ne_bytes([c[0], c[1], c[2], c[3]])) / 65536.0)
        .collect();
    let (s0, s1) = (m[0].hypot(m[3]), m[1].hypot(m[4]));
    if s0 == 0.0 || s1 == 0.0 {
        return 0;
    }
    let degrees = -(m[1] / s1).atan2(m[0] / s0).to_degrees();
    ((degrees / 90.0).round() as i32 * 90).rem_euclid(360)
}

fn rational(r: Rational) -> Option<f64> {
    (r.numerator() > 0 && r.denominator() > 0)
        .then(|| f64::from(r.numerator()) / f64::from(r.denominator()))
}

/// `pts` in stream time base → microseconds, rounded down (a seek then never lands after).
fn to_microseconds_floor(pts: i64, time_base: Rational) -> i64 {
    let numerator = i128::from(pts) * i128::from(time_base.numerator()) * 1_000_000;
    let denominator = i128::from(time_base.denominator().max(1));
    numerator.div_euclid(denominator) as i64
}

impl VideoDecoder {
    /// Opens `path` and indexes its video stream (interlaced video deinterlaced at frame rate).
    pub fn open(path: &Path) -> Result<VideoDecoder, VideoError> {
        VideoDecoder::open_with(path, false)
    }

    /// Opens `path`; with `field_rate`, an interlaced video gives each field as an image of
    /// its own (frame index = field index, twice the frames and frame rate; progressive video
    /// is unaffected).
    pub fn open_with(path: &Path, field_rate: bool) -> Result<VideoDecoder, VideoError> {
        VideoDecoder::open_inner(path, field_rate, true)
    }

    /// What [`VideoDecoder::open_with`] would say of the video, at little cost: the packets
    /// are indexed and the decoder opened on one thread, and the first frame is decoded only
    /// when `field_rate` needs to know whether the video is interlaced (so `interlaced` is
    /// false otherwise).
    pub fn probe(path: &Path, field_rate: bool) -> Result<VideoInfo, VideoError> {
        VideoDecoder::open_inner(path, field_rate, false).map(|decoder| decoder.info)
    }

    fn open_inner(
        path: &Path,
        field_rate: bool,
        for_decoding: bool,
    ) -> Result<VideoDecoder, VideoError> {
        init_ffmpeg();
        let open_error = |e: ffmpeg::Error| VideoError::Open {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        if !path.exists() {
            return Err(VideoError::Open {
                path: path.to_path_buf(),
                message: "no such file".into(),
            });
        }
        // The index: one pass over the packets, no decoding.
        let mut scan = format::input(path).map_err(open_error)?;
        let stream =
            scan.streams()
                .best(media::Type::Video)
                .ok_or_else(|| VideoError::NoVideoStream {
                    path: path.to_path_buf(),
                })?;
        let stream_index = stream.index();
        let time_base = stream.time_base();
        let fps_declared = rational(stream.avg_frame_rate()).or_else(|| rational(stream.rate()));
        let rotation = rotation_ccw_deg(&stream);
        let mut frame_pts = Vec::new();
        let mut key_pts = Vec::new();
        let mut reorder_delay = 0;
        let mut any_pts = false;
        let mut packet = ffmpeg::Packet::empty();
        let mut failures = 0;
        loop {
            match packet.read(&mut scan) {
                Ok(()) => {
                    failures = 0;
                    if packet.stream() != stream_index {
                        continue;
                    }
                    // A packet without its presentation timestamp (common in MPEG program
                    // streams) is placed by its decoding timestamp and the stream's
                    // reordering delay seen on the packets that have both.
                    let pts = match (packet.pts(), packet.dts()) {
                        (Some(pts), dts) => {
                            any_pts = true;
                            if let Some(dts) = dts {
                                reorder_delay = pts - dts;
                            }
                            pts
                        }
                        (None, Some(dts)) => dts + reorder_delay,
                        (None, None) => frame_pts.last().map_or(0, |p: &i64| p + 1),
                    };
                    frame_pts.push(pts);
                    if packet.is_key() {
                        key_pts.push(pts);
                    }
                }
                Err(ffmpeg::Error::Eof) => break,
                Err(_) => {
                    failures += 1;
                    if failures > 64 {
                        break;
                    }
                }
            }
        }
        drop(scan);
        let count_frames = !any_pts;
        frame_pts.sort_unstable();
        frame_pts.dedup();
        key_pts.sort_unstable();
        key_pts.dedup();
        if frame_pts.is_empty() {
            return Err(VideoError::NoFrames {
                path: path.to_path_buf(),
            });
        }
        if key_pts.first() != frame_pts.first() {
            // Decoding can always start at the beginning.
            key_pts.insert(0, frame_pts[0]);
        }

        let input = format::input(path).map_err(open_error)?;
        let stream = input
            .stream(stream_index)
            .ok_or_else(|| VideoError::NoVideoStream {
                path: path.to_path_buf(),
            })?;
        let mut context = ffmpeg::codec::context::Context::from_parameters(stream.parameters())
            .map_err(open_error)?;
        context.set_threading(ffmpeg::threading::Config {
            // (Each frame thread keeps its own pictures: a probe needs none.)
            count: if for_decoding { 2 } else { 1 },
            ..ffmpeg::threading::Config::kind(ffmpeg::threading::Type::Frame)
        });
        let codec = context.id().name().to_string();
        let decoder = context.decoder().video().map_err(open_error)?;
        let (coded_w, coded_h) = (decoder.width(), decoder.height());
        // The codec's sample aspect ratio (what the bitstream says: MPEG-2's and H.264's
        // own fields), for the upright image (a quarter turn swaps the pixel's sides).
        let sar = rational(decoder.aspect_ratio()).unwrap_or(1.0);
        let sar = if rotation % 180 == 0 { sar } else { 1.0 / sar };
        let (width, height) = if rotation % 180 == 0 {
            (coded_w, coded_h)
        } else {
            (coded_h, coded_w)
        };
        let frame_count = frame_pts.len() as u64;
        let fps = fps_declared.unwrap_or_else(|| {
            let span = (frame_pts[frame_pts.len() - 1] - frame_pts[0]) as f64
                * rational(time_base).unwrap_or(1.0 / 25.0);
            if span > 0.0 {
                (frame_count - 1) as f64 / span
            } else {
                25.0
            }
        });
        let mut this = VideoDecoder {
            path: path.to_path_buf(),
            info: VideoInfo {
                width,
                height,
                fps,
                frame_count,
                rotation_ccw_deg: rotation,
                sample_aspect_ratio: sar,
                interlaced: false,
                field_rate: false,
                codec,
            },
            input,
            stream_index,
            time_base,
            decoder,
            scaler: None,
            gray_scaler: None,
            frame_pts,
            key_pts,
            last_decoded: None,
            count_frames,
            next_counted: None,
            deinterlacer: None,
        };
        // Interlaced? The first frame's flag says (containers seldom do); then the frames go
        // through the deinterlacer.
        if (for_decoding || field_rate)
            && let Ok(first) = this.decode_native(0)
            && first.is_interlaced()
        {
            let args = Deinterlacer::args_for(&first, this.time_base, this.decoder.aspect_ratio());
            // An FFmpeg without bwdif leaves the frames as they are, still usable.
            this.deinterlacer = Deinterlacer::new(args, field_rate).ok();
            this.info.interlaced = this.deinterlacer.is_some();
            if this.info.interlaced && field_rate {
                this.info.field_rate = true;
                this.info.fps *= 2.0;
                this.info.frame_count *= 2;
            }
        }
        this.last_decoded = None;
        Ok(this)
    }

    pub fn info(&self) -> &VideoInfo {
        &self.info
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn decode_error(&self, frame: u64, message: impl Into<String>) -> VideoError {
        VideoError::Decode {
            path: self.path.clone(),
            frame,
            message: message.into(),
        }
    }

    /// Images per frame of the stream: 2 at field rate, else 1.
    fn images_per_frame(&self) -> u64 {
        if self.info.field_rate { 2 } else { 1 }
    }

    /// The image index of a frame out of [`Self::receive`], from its timestamp: at frame rate
    /// the nearest frame's; at field rate (timestamps in half the time base) field `2n` is
    /// stamped `2·pts(n)` and field `2n + 1` after it, before `2·pts(n + 1)`.
    fn index_of_output(&self, out: &frame::Video) -> Option<u64> {
        if !self.info.field_rate {
            return out
                .timestamp()
                .or(out.pts())
                .map(|pts| self.index_of_pts(pts));
        }
        let doubled = out.pts()?;
        // The nearest of the fields' stamps (increasing with the field index), so that a
        // stamp a tick off (a packet placed by its decoding time) still finds its field.
        let fields = 2 * self.frame_pts.len();
        // The first field stamped at or after `doubled` (a binary search).
        let (mut low, mut high) = (0, fields);
        while low < high {
            let middle = (low + high) / 2;
            if self.field_stamp(middle) < doubled {
                low = middle + 1;
            } else {
                high = middle;
            }
        }
        let after = low;
        let nearest = match (after.checked_sub(1), (after < fields).then_some(after)) {
            (Some(before), Some(after)) => {
                if doubled - self.field_stamp(before) <= self.field_stamp(after) - doubled {
                    before
                } else {
                    after
                }
            }
            (Some(only), None) | (None, Some(only)) => only,
            (None, None) => return None,
        };
        Some(nearest as u64)
    }

    /// The stamp bwdif gives field `k` at field rate, in half the stream's time base: `2·p(n)`
    /// for the first field of frame n, `p(n) + p(n + 1)` for the second (the last frame's
    /// next frame extrapolated, as the filter does).
    fn field_stamp(&self, k: usize) -> i64 {
        let pts = &self.frame_pts;
        let n = k / 2;
        if k.is_multiple_of(2) {
            return 2 * pts[n];
        }
        let next = match (pts.get(n + 1), n.checked_sub(1).map(|m| pts[m])) {
            (Some(&next), _) => next,
            (None, Some(previous)) => 2 * pts[n] - previous,
            (None, None) => pts[n] + 1,
        };
        pts[n] + next
    }

    /// The frame index of a decoded timestamp (the nearest frame where it is not exact).
    fn index_of_pts(&self, pts: i64) -> u64 {
        match self.frame_pts.binary_search(&pts) {
            Ok(i) => i as u64,
            Err(i) => {
                let after = i.min(self.frame_pts.len() - 1);
                let before = i.saturating_sub(1);
                let closer =
                    if (self.frame_pts[after] - pts).abs() < (pts - self.frame_pts[before]).abs() {
                        after
                    } else {
                        before
                    };
                closer as u64
            }
        }
    }

    fn seek_to_key_before(
        &mut self,
        target_pts: i64,
        keys_back: usize,
    ) -> Result<(), ffmpeg::Error> {
        let at_or_before = self.key_pts.partition_point(|&k| k <= target_pts);
        let key = at_or_before
            .checked_sub(1 + keys_back)
            .map_or(self.frame_pts[0], |i| self.key_pts[i]);
        if key == self.frame_pts[0] || keys_back >= SEEKS_BEFORE_RESTART {
            // From the start: a seek to the earliest time there is (a seek to the first
            // frame's timestamp can land past the first frames of a stream that does not
            // start at 0: MPEG program and transport streams), or, where the demuxer refuses
            // that, the file opened again.
            if self.input.seek(i64::MIN, ..).is_err() {
                self.input = format::input(&self.path)?;
            }
        } else {
            let micros = to_microseconds_floor(key, self.time_base);
            self.input.seek(micros, ..micros)?;
        }
        self.decoder.flush();
        self.last_decoded = None;
        self.next_counted = self
            .count_frames
            .then(|| self.frame_pts.partition_point(|&p| p < key) as u64 * self.images_per_frame());
        if let Some(deinterlacer) = &mut self.deinterlacer {
            deinterlacer.reset()?;
        }
        Ok(())
    }

    /// `decoded` converted to `target` (RGBA or GRAY8) by a cached scaler, its width and
    /// height divided by `reduction` (rounded up; 1 keeps them): width, height and rows
    /// without padding, before rotation.
    fn convert(
        scaler: &mut Option<Converter>,
        decoded: &frame::Video,
        target: Pixel,
        bytes_per_pixel: usize,
        reduction: u32,
    ) -> Result<(u32, u32, Vec<u8>), ffmpeg::Error> {
        let (format, w, h) = (decoded.format(), decoded.width(), decoded.height());
        let reduction = reduction.max(1);
        let (out_w, out_h) = (w.div_ceil(reduction), h.div_ceil(reduction));
        let converter = match scaler.take() {
            Some(c) if c.source == (format, w, h) && c.output == (out_w, out_h) => scaler.insert(c),
            _ => scaler.insert(Converter {
                context: scaling::Context::get(
                    format,
                    w,
                    h,
                    target,
                    out_w,
                    out_h,
                    if reduction > 1 {
                        // Each output pixel averages the pixels it covers.
                        scaling::Flags::AREA
                    } else {
                        scaling::Flags::BILINEAR
                    },
                )?,
                source: (format, w, h),
                output: (out_w, out_h),
                converted: frame::Video::empty(),
            }),
        };
        // The converted frame is kept: swscale writes into the same memory every time
        // (a fresh 8 MB buffer a 1080p frame costs its page faults, as much as the decode).
        converter.context.run(decoded, &mut converter.converted)?;
        let converted = &converter.converted;
        let stride = converted.stride(0);
        let row = bytes_per_pixel * out_w as usize;
        let data = converted.data(0);
        if stride == row {
            return match data.get(..row * out_h as usize) {
                Some(all) => Ok((out_w, out_h, all.to_vec())),
                None => Err(ffmpeg::Error::InvalidData),
            };
        }
        let mut pixels = Vec::with_capacity(row * out_h as usize);
        for y in 0..out_h as usize {
            let start = y * stride;
            if start + row > data.len() {
                return Err(ffmpeg::Error::InvalidData);
            }
            pixels.extend_from_slice(&data[start..start + row]);
        }
        Ok((out_w, out_h, pixels))
    }

    fn convert_to_rgba(
        &mut self,
        decoded: &frame::Video,
        reduction: u32,
    ) -> Result<RgbaFrame, ffmpeg::Error> {
        let (width, height, pixels) =
            Self::convert(&mut self.scaler, decoded, Pixel::RGBA, 4, reduction)?;
        Ok(RgbaFrame {
            width,
            height,
            pixels,
        }
        .rotated_ccw(self.info.rotation_ccw_deg))
    }

    /// Decodes frame `index`'s luminance, upright (for tracking).
    pub fn gray_frame(&mut self, index: u64) -> Result<GrayImage, VideoError> {
        let result = self.decode_native(index).and_then(|decoded| {
            match luma_plane(&decoded) {
                Some(plane) => plane,
                None => Self::convert(&mut self.gray_scaler, &decoded, Pixel::GRAY8, 1, 1),
            }
            .map_err(|e| self.decode_error(index, format!("cannot convert: {e}")))
        });
        match result {
            Ok((w, h, pixels)) => {
                let (width, height, pixels) =
                    rotate_ccw(w, h, 1, pixels, self.info.rotation_ccw_deg);
                Ok(GrayImage {
                    width,
                    height,
                    pixels,
                })
            }
            Err(e) => {
                self.last_decoded = None;
                Err(e)
            }
        }
    }

    /// Decodes frame `index`; the frame also goes to `also`, for the cache.
    pub fn frame(
        &mut self,
        index: u64,
        also: &mut dyn FnMut(u64, Arc<RgbaFrame>),
    ) -> Result<Arc<RgbaFrame>, VideoError> {
        self.frame_reduced(index, 1, also)
    }

    /// [`Self::frame`] with its width and height divided by `reduction` (rounded up): a
    /// view that shows the frame smaller than its pixels needs no more, and a quarter of the
    /// pixels is a quarter of the conversion, the memory and the upload.
    pub fn frame_reduced(
        &mut self,
        index: u64,
        reduction: u32,
        also: &mut dyn FnMut(u64, Arc<RgbaFrame>),
    ) -> Result<Arc<RgbaFrame>, VideoError> {
        let result = self.decode_native(index).and_then(|decoded| {
            let rgba = Arc::new(
                self.convert_to_rgba(&decoded, reduction)
                    .map_err(|e| self.decode_error(index, format!("cannot convert: {e}")))?,
            );
            also(index, Arc::clone(&rgba));
            Ok(rgba)
        });
        if result.is_err() {
            // The decoder's position is unknown after a failure: seek next time.
            self.last_decoded = None;
        }
        result
    }

    /// The next frame out of the decoder, through the deinterlacer when there is one (which
    /// gives each frame once it has the next, and the last when the decoder has ended).
    fn receive(&mut self, out: &mut frame::Video) -> bool {
        let Some(deinterlacer) = &mut self.deinterlacer else {
            return self.decoder.receive_frame(out).is_ok();
        };
        loop {
            if let Some(mut sink) = deinterlacer.graph.get("out")
                && sink.sink().frame(out).is_ok()
            {
                return true;
            }
            let mut raw = frame::Video::empty();
            match self.decoder.receive_frame(&mut raw) {
                Ok(()) => {
                    // The filter stamps its output from the input's pts, which a packet
                    // without one leaves unset: the decoder's best guess stands in.
                    if raw.pts().is_none() {
                        let guess = raw.timestamp();
                        raw.set_pts(guess);
                    }
                    if let Some(mut source) = deinterlacer.graph.get("in") {
                        // A frame the filter refuses (another size mid-stream) is skipped.
                        let _ = source.source().add(&raw);
                    }
                }
                Err(ffmpeg::Error::Eof) if !deinterlacer.flushed => {
                    deinterlacer.flushed = true;
                    if let Some(mut source) = deinterlacer.graph.get("in") {
                        let _ = source.source().flush();
                    }
                }
                Err(_) => return false,
            }
        }
    }

    /// Decodes frame `index` in the stream's own pixel format.
    fn decode_native(&mut self, index: u64) -> Result<frame::Video, VideoError> {
        let count = self.info.frame_count;
        if index >= count {
            return Err(VideoError::FrameOutOfRange {
                path: self.path.clone(),
                frame: index,
                count,
            });
        }
        let target_pts = self.frame_pts[(index / self.images_per_frame()) as usize];
        let decode_on = matches!(self.last_decoded, Some(last) if last < index && index - last <= DECODE_ON_WITHIN);
        let mut keys_back = 0;
        if !decode_on {
            self.seek_to_key_before(target_pts, keys_back)
                .map_err(|e| self.decode_error(index, format!("cannot seek: {e}")))?;
        }
        let mut decoded = frame::Video::empty();
        let mut packet = ffmpeg::Packet::empty();
        let mut at_end = false;
        let mut read_failures = 0;
        loop {
            // Take every frame the decoder has ready.
            while self.receive(&mut decoded) {
                let got = match self.next_counted {
                    Some(counted) => {
                        self.next_counted = Some(counted + 1);
                        counted
                    }
                    None => {
                        let Some(index) = self.index_of_output(&decoded) else {
                            continue;
                        };
                        index
                    }
                };
                self.last_decoded = Some(got);
                if got < index {
                    continue;
                }
                if got > index && keys_back < SEEKS_BEFORE_RESTART {
                    // The seek landed past the target (a key packet with an earlier
                    // timestamp than its neighbours): start from an earlier key.
                    keys_back += 1;
                    self.seek_to_key_before(target_pts, keys_back)
                        .map_err(|e| self.decode_error(index, format!("cannot seek: {e}")))?;
                    at_end = false;
                    break;
                }
                if got == index {
                    return Ok(decoded);
                }
                return Err(self.decode_error(index, "the frame did not decode (damaged data?)"));
            }
            if at_end {
                return Err(self.decode_error(index, "the stream ended before this frame decoded"));
            }
            match packet.read(&mut self.input) {
                Ok(()) => {
                    read_failures = 0;
                    if packet.stream() == self.stream_index {
                        // Frames shown before the target that no other frame refers to
                        // (most B-frames) need not be decoded at all on the way to it;
                        // never with the deinterlacer, whose output depends on the frame
                        // before the target, nor where the container gives no times.
                        let before_target = !self.count_frames
                            && self.deinterlacer.is_none()
                            && packet.pts().is_some_and(|pts| pts < target_pts);
                        self.decoder.skip_frame(if before_target {
                            ffmpeg::Discard::NonReference
                        } else {
                            ffmpeg::Discard::Default
                        });
                        // A damaged packet is skipped; the frames that decode stay usable.
                        let _ = self.decoder.send_packet(&packet);
                    }
                }
                Err(ffmpeg::Error::Eof) => {
                    let _ = self.decoder.send_eof();
                    at_end = true;
                }
                Err(_) => {
                    read_failures += 1;
                    if read_failures > 64 {
                        let _ = self.decoder.send_eof();
                        at_end = true;
                    }
                }
            }
        }
    }

    /// Decodes every frame in order without converting it (the throughput of the decoder
    /// alone, for the benchmark against `ffmpeg -f null`). Returns the number of frames.
    pub fn decode_all_raw(&mut self) -> Result<u64, VideoError> {
        self.seek_to_key_before(self.frame_pts[0], 0)
            .map_err(|e| self.decode_error(0, format!("cannot seek: {e}")))?;
        let mut decoded = frame::Video::empty();
        let mut packet = ffmpeg::Packet::empty();
        let mut frames = 0u64;
        loop {
            match packet.read(&mut self.input) {
                Ok(()) => {
                    if packet.stream() == self.stream_index {
                        let _ = self.decoder.send_packet(&packet);
                    }
                }
                Err(ffmpeg::Error::Eof) => break,
                Err(_) => continue,
            }
            while self.receive(&mut decoded) {
                frames += 1;
            }
        }
        let _ = self.decoder.send_eof();
        while self.decoder.receive_frame(&mut decoded).is_ok() {
            frames += 1;
        }
        self.last_decoded = None;
        Ok(frames)
    }
}

/// Width, height and the tightly packed bytes of one image plane.
type Plane = (u32, u32, Vec<u8>);

/// A scaler from one source format and size, with the frame it writes into.
struct Converter {
    context: scaling::Context,
    source: (Pixel, u32, u32),
    output: (u32, u32),
    converted: frame::Video,
}

/// The luma plane of an 8-bit YUV frame as it is (no scaling: the tracker is blind to the
/// limited range's offset and gain), or None for other pixel formats, which go through
/// swscale. Copying the plane is about 4 times faster than converting it.
fn luma_plane(decoded: &frame::Video) -> Option<Result<Plane, ffmpeg::Error>> {
    let planar_8bit = matches!(
        decoded.format(),
        Pixel::YUV420P
            | Pixel::YUVJ420P
            | Pixel::YUV422P
            | Pixel::YUVJ422P
            | Pixel::YUV444P
            | Pixel::YUVJ444P
            | Pixel::YUV440P
            | Pixel::YUVJ440P
            | Pixel::YUV411P
            | Pixel::YUV410P
            | Pixel::NV12
            | Pixel::NV21
    );
    if !planar_8bit {
        return None;
    }
    let (w, h) = (decoded.width() as usize, decoded.height() as usize);
    let stride = decoded.stride(0);
    let data = decoded.data(0);
    let mut pixels = Vec::with_capacity(w * h);
    for y in 0..h {
        let start = y * stride;
        let Some(row) = data.get(start..start + w) else {
            return Some(Err(ffmpeg::Error::InvalidData));
        };
        pixels.extend_from_slice(row);
    }
    Some(Ok((w as u32, h as u32, pixels)))
}
