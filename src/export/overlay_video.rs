//! The overlay video (`solve --overlay FILE.mp4`): every frame of the clip with the overlay
//! drawn over it by the same wgpu pipelines as the window ([`crate::render`]), rendered
//! offscreen and encoded as H.264 ([`crate::video::encoder`]). A clip without video gets the
//! overlay on a dark background. The file is written under a temporary name and renamed when
//! complete, so an interrupted export leaves no half-written video under the asked name.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use thiserror::Error;

use crate::motion::Solution;
use crate::project::{ClipInfo, Project};
use crate::render::offscreen::{OffscreenRenderer, RenderError};
use crate::render::{ViewScene, ViewTransform};
use crate::scene::{OverlayStyle, overlay_primitives};
use crate::video::encoder::VideoEncoder;
use crate::video::{VideoDecoder, VideoError};

/// Why the overlay video could not be written.
#[derive(Debug, Error)]
pub enum OverlayVideoError {
    #[error(transparent)]
    Video(#[from] VideoError),
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error("{path}: cannot finish the file: {source}")]
    Rename {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// Writes the overlay video of `solution` to `path`; `progress(done, total)` after each frame.
pub fn write_overlay_video(
    project: &Project,
    project_path: &Path,
    solution: &Solution,
    clip: &ClipInfo,
    path: &Path,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<(), OverlayVideoError> {
    let mut decoder = match project.video_file(project_path) {
        Some(video) => Some(VideoDecoder::open_with(&video, project.field_rate())?),
        None => None,
    };
    let mut renderer = OffscreenRenderer::new()?;
    let partial = partial_path(path);
    let mut encoder = VideoEncoder::create(
        &partial,
        clip.width,
        clip.height,
        clip.fps,
        clip.pixel_aspect,
    )?;
    let style = OverlayStyle {
        mark_uncertain_sides: false,
        ..OverlayStyle::default()
    };
    let image = [clip.width as f32, clip.height as f32];
    let result = (|| {
        for frame in 0..clip.frame_count {
            let picture = match decoder.as_mut() {
                // A frame that does not decode gets the overlay on the background.
                Some(d) => d.frame(frame, &mut |_, _| {}).ok(),
                None => None,
            };
            let scene = ViewScene {
                viewport_px: image,
                transform: ViewTransform::identity(),
                image_px: image,
                frame: picture.map(|p: Arc<_>| (frame, p)),
                background: [0.08, 0.08, 0.09, 1.0],
                primitives: overlay_primitives(project, Some(solution), frame, frame, &style),
            };
            let pixels = renderer.render(clip.width, clip.height, &scene)?;
            encoder.push_rgba(&pixels, clip.width)?;
            progress(frame + 1, clip.frame_count);
        }
        encoder.finish()?;
        Ok::<(), OverlayVideoError>(())
    })();
    if let Err(error) = result {
        let _ = std::fs::remove_file(&partial);
        return Err(error);
    }
    std::fs::rename(&partial, path).map_err(|source| {
        let _ = std::fs::remove_file(&partial);
        OverlayVideoError::Rename {
            path: path.to_path_buf(),
            source,
        }
    })
}

/// `clip.mp4` → `clip.partial.mp4` in the same folder (the extension tells FFmpeg the
/// container).
fn partial_path(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "overlay".into());
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mp4".into());
    path.with_file_name(format!(".{stem}.partial.{extension}"))
}
