//! Writing a video: RGBA frames encoded as H.264 (libx264, yuv420p) into an mp4 (or any
//! container FFmpeg guesses from the file name), through ffmpeg-next. The overlay video
//! export uses it.

use std::path::{Path, PathBuf};

use ffmpeg::software::scaling;
use ffmpeg::util::format::Pixel;
use ffmpeg::{Dictionary, Rational, codec, encoder, format, frame};
use ffmpeg_next as ffmpeg;

use super::VideoError;

/// An open video file being written.
pub struct VideoEncoder {
    path: PathBuf,
    output: format::context::Output,
    encoder: encoder::Video,
    scaler: scaling::Context,
    stream_index: usize,
    encoder_time_base: Rational,
    stream_time_base: Rational,
    width: u32,
    height: u32,
    next_pts: i64,
}

impl std::fmt::Debug for VideoEncoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VideoEncoder")
            .field("path", &self.path)
            .field("size", &(self.width, self.height))
            .finish_non_exhaustive()
    }
}

/// A frame rate as a rational (29.97 → 30000/1001).
fn fps_rational(fps: f64) -> Rational {
    for den in [1, 1001] {
        let num = fps * f64::from(den);
        let rounded = if den == 1001 {
            (num / 1000.0).round() * 1000.0
        } else {
            num.round()
        };
        if (num - rounded).abs() < 1e-3 * f64::from(den) && rounded > 0.0 {
            return Rational::new(rounded as i32, den);
        }
    }
    Rational::new((fps * 1000.0).round().max(1.0) as i32, 1000)
}

impl VideoEncoder {
    /// Creates `path` for `width`×`height` frames (rounded down to even sizes, as yuv420p
    /// needs) at `fps`, of pixels `pixel_aspect` times as wide as high (written in the stream,
    /// so that players show the picture at its shape).
    pub fn create(
        path: &Path,
        width: u32,
        height: u32,
        fps: f64,
        pixel_aspect: f64,
    ) -> Result<VideoEncoder, VideoError> {
        super::decoder::init_ffmpeg();
        let fail = |message: String| VideoError::Open {
            path: path.to_path_buf(),
            message,
        };
        let (width, height) = (width & !1, height & !1);
        if width == 0 || height == 0 || !fps.is_finite() || fps <= 0.0 {
            return Err(fail(format!("cannot encode {width}×{height} at {fps} fps")));
        }
        let mut output = format::output(path).map_err(|e| fail(format!("cannot create: {e}")))?;
        let global_header = output
            .format()
            .flags()
            .contains(format::Flags::GLOBAL_HEADER);
        let codec = encoder::find_by_name("libx264")
            .or_else(|| encoder::find(codec::Id::H264))
            .ok_or_else(|| fail("FFmpeg has no H.264 encoder (libx264)".into()))?;
        let mut stream = output.add_stream(codec).map_err(|e| fail(e.to_string()))?;
        let stream_index = stream.index();
        let mut context = codec::context::Context::new_with_codec(codec)
            .encoder()
            .video()
            .map_err(|e| fail(e.to_string()))?;
        let rate = fps_rational(fps);
        let time_base = Rational::new(rate.denominator(), rate.numerator());
        context.set_width(width);
        context.set_height(height);
        context.set_format(Pixel::YUV420P);
        context.set_time_base(time_base);
        context.set_frame_rate(Some(rate));
        if pixel_aspect.is_finite() && pixel_aspect > 0.0 && pixel_aspect != 1.0 {
            context.set_aspect_ratio(pixel_aspect);
        }
        if global_header {
            context.set_flags(codec::Flags::GLOBAL_HEADER);
        }
        let mut options = Dictionary::new();
        options.set("preset", "veryfast");
        options.set("crf", "20");
        // No B-frames: every packet presents in decode order, so players and frame counters
        // agree on the first and last frames.
        options.set("bf", "0");
        let encoder = context
            .open_with(options)
            .map_err(|e| fail(format!("cannot open the H.264 encoder: {e}")))?;
        stream.set_parameters(&encoder);
        stream.set_time_base(time_base);
        output
            .write_header()
            .map_err(|e| fail(format!("cannot write the header: {e}")))?;
        let stream_time_base = output
            .stream(stream_index)
            .map_or(time_base, |s| s.time_base());
        let scaler = scaling::Context::get(
            Pixel::RGBA,
            width,
            height,
            Pixel::YUV420P,
            width,
            height,
            scaling::Flags::BILINEAR,
        )
        .map_err(|e| fail(e.to_string()))?;
        Ok(VideoEncoder {
            path: path.to_path_buf(),
            output,
            encoder,
            scaler,
            stream_index,
            encoder_time_base: time_base,
            stream_time_base,
            width,
            height,
            next_pts: 0,
        })
    }

    fn error(&self, message: String) -> VideoError {
        VideoError::Decode {
            path: self.path.clone(),
            frame: self.next_pts.max(0) as u64,
            message,
        }
    }

    fn drain(&mut self) -> Result<(), VideoError> {
        let mut packet = ffmpeg::Packet::empty();
        while self.encoder.receive_packet(&mut packet).is_ok() {
            packet.set_stream(self.stream_index);
            // One frame long: without it the muxer ends the track at the last frame's start
            // and players drop that frame.
            packet.set_duration(1);
            packet.rescale_ts(self.encoder_time_base, self.stream_time_base);
            packet
                .write_interleaved(&mut self.output)
                .map_err(|e| self.error(format!("cannot write: {e}")))?;
        }
        Ok(())
    }

    /// Appends one RGBA frame (`source_width`×… rows; cropped to the encoder's even size).
    pub fn push_rgba(&mut self, pixels: &[u8], source_width: u32) -> Result<(), VideoError> {
        let row = 4 * self.width as usize;
        let source_row = 4 * source_width as usize;
        if source_width < self.width || pixels.len() < source_row * self.height as usize {
            return Err(self.error("the frame is smaller than the video".into()));
        }
        let mut rgba = frame::Video::new(Pixel::RGBA, self.width, self.height);
        let stride = rgba.stride(0);
        let data = rgba.data_mut(0);
        for y in 0..self.height as usize {
            data[y * stride..y * stride + row]
                .copy_from_slice(&pixels[y * source_row..y * source_row + row]);
        }
        let mut yuv = frame::Video::empty();
        self.scaler
            .run(&rgba, &mut yuv)
            .map_err(|e| self.error(format!("cannot convert: {e}")))?;
        yuv.set_pts(Some(self.next_pts));
        self.next_pts += 1;
        self.encoder
            .send_frame(&yuv)
            .map_err(|e| self.error(format!("cannot encode: {e}")))?;
        self.drain()
    }

    /// Flushes the encoder and closes the file.
    pub fn finish(mut self) -> Result<(), VideoError> {
        self.encoder
            .send_eof()
            .map_err(|e| self.error(format!("cannot finish: {e}")))?;
        self.drain()?;
        self.output
            .write_trailer()
            .map_err(|e| self.error(format!("cannot finish the file: {e}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_rates_become_exact_rationals() {
        assert_eq!(fps_rational(30.0), Rational::new(30, 1));
        assert_eq!(fps_rational(29.97002997), Rational::new(30000, 1001));
        assert_eq!(fps_rational(12.5), Rational::new(12500, 1000));
    }
}
