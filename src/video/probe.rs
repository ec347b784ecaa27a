//! The clip of a project, read from its video: the spec's `video.path` says that with a video
//! file the size, rate and length are read from it and a value the project writes that
//! disagrees is reported. [`clip_of_project`] opens the video (a file through FFmpeg, or a
//! folder of images), takes its values, and lists the disagreements; a project without a
//! video, or whose video cannot be opened, falls back on the values it writes.

use std::path::Path;

use thiserror::Error;

use super::{FrameSource, SourceOptions, VideoError, VideoInfo};
use crate::project::{ClipInfo, Project, ProjectError, check_keyframes_in_clip};

/// The clip of a project and what was noticed on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct ProjectClip {
    /// Size, rate and length: the video's where it could be opened, else the project's.
    pub clip: ClipInfo,
    /// What the video says of itself, when it was opened.
    pub video: Option<VideoInfo>,
    /// Values written in the project that the video contradicts, and a video that could not
    /// be opened: one sentence each, for the user.
    pub warnings: Vec<String>,
    /// The project's video file when it could not be opened, and why (the clip's values are
    /// then the project's).
    pub unreadable_video: Option<(std::path::PathBuf, String)>,
}

/// Why the clip is not known.
#[derive(Debug, Error)]
pub enum ClipError {
    /// The project does not write the clip's dimensions and its video cannot be read.
    #[error("{field}: not given in the project, and its video cannot be read: {source}")]
    VideoUnreadable {
        field: &'static str,
        #[source]
        source: VideoError,
    },
    /// No video, and the project does not write the clip's dimensions.
    #[error(transparent)]
    Project(#[from] ProjectError),
    /// Another view's clip is not known.
    #[error("view {view:?}: {source}")]
    View {
        view: String,
        #[source]
        source: Box<ClipError>,
    },
}

/// `project` with the size, rate and length of each of its other views (spec "several
/// views") read from that view's video as [`clip_of_project`] reads the first view's, and
/// the warnings on the way (each naming its view). Only the copy in memory changes.
pub fn with_view_clips(
    project: &Project,
    project_path: &Path,
) -> Result<(Project, Vec<String>), ClipError> {
    let mut filled = project.clone();
    let mut warnings = Vec::new();
    for view in &mut filled.views {
        let Some(view_project) = project.view_project(&view.id) else {
            continue;
        };
        let probed = clip_of_project(&view_project, project_path).map_err(|e| ClipError::View {
            view: view.id.clone(),
            source: Box::new(e),
        })?;
        warnings.extend(
            probed
                .warnings
                .iter()
                .map(|w| format!("view {:?}: {w}", view.id)),
        );
        let video = view.video.get_or_insert_with(Default::default);
        video.width = Some(probed.clip.width);
        video.height = Some(probed.clip.height);
        video.fps = Some(probed.clip.fps);
        video.frame_count = Some(probed.clip.frame_count);
    }
    Ok((filled, warnings))
}

/// The options to open `project`'s video with (`clip_fps` is the rate of a folder of images).
pub fn source_options(project: &Project, clip_fps: f64) -> SourceOptions {
    SourceOptions {
        folder_fps: clip_fps,
        field_rate: project.field_rate(),
    }
}

/// The clip of `project` (loaded from `project_path`): see the module doc.
pub fn clip_of_project(project: &Project, project_path: &Path) -> Result<ProjectClip, ClipError> {
    let written = project.clip();
    let Some(video_path) = project.video_file(project_path) else {
        return Ok(ProjectClip {
            clip: written?,
            video: None,
            warnings: Vec::new(),
            unreadable_video: None,
        });
    };
    let opened = FrameSource::probe(&video_path, source_options(project, project.written_fps()));
    match opened {
        Ok(info) => {
            check_keyframes_in_clip(project, project_path, info.frame_count)?;
            let warnings = disagreements(project, &video_path, &info);
            Ok(ProjectClip {
                clip: ClipInfo {
                    width: info.width,
                    height: info.height,
                    fps: info.fps,
                    frame_count: info.frame_count,
                    // Square unless the project says otherwise (the spec); the window writes
                    // the stream's aspect in the project, and a warning says it here.
                    pixel_aspect: project.pixel_aspect().unwrap_or(1.0),
                },
                video: Some(info),
                warnings,
                unreadable_video: None,
            })
        }
        Err(error) => match written {
            Ok(clip) => Ok(ProjectClip {
                clip,
                video: None,
                warnings: vec![format!(
                    "{error}: the clip's size, rate and length are the project's"
                )],
                unreadable_video: Some((video_path, error.to_string())),
            }),
            Err(ProjectError::ClipUnknown { field, .. }) => Err(ClipError::VideoUnreadable {
                field,
                source: error,
            }),
            Err(other) => Err(other.into()),
        },
    }
}

/// The values `project` writes that `info` (of the video at `video_path`) contradicts.
fn disagreements(project: &Project, video_path: &Path, info: &VideoInfo) -> Vec<String> {
    let Some(written) = project.video.as_ref() else {
        return Vec::new();
    };
    let mut warnings = Vec::new();
    if project.pixel_aspect().is_none() && (info.sample_aspect_ratio - 1.0).abs() > 1e-9 {
        warnings.push(format!(
            "{}: the video's pixels are {:.4} times as wide as high (its sample aspect ratio) \
             but the project does not say so: they are taken as square; write \
             \"pixel_aspect\": {:.6} in its \"video\" section (the window does) to honour them",
            video_path.display(),
            info.sample_aspect_ratio,
            info.sample_aspect_ratio
        ));
    }
    if project.field_rate() && !info.field_rate {
        warnings.push(format!(
            "{}: video.field_rate is asked for but the video is {}: its frames are worked \
             as they are",
            video_path.display(),
            if info.interlaced {
                "not deinterlaced by this FFmpeg"
            } else {
                "not interlaced (its first frame is not flagged)"
            }
        ));
    }
    if let Some(&last) = project.shot_cuts().last()
        && last >= info.frame_count
    {
        warnings.push(format!(
            "{}: video.shot_cuts has a cut at frame {last}, past the video's end ({} frames): \
             it is ignored",
            video_path.display(),
            info.frame_count
        ));
    }
    let mut check = |field: &str, written: Option<String>, actual: String| {
        if let Some(written) = written
            && written != actual
        {
            warnings.push(format!(
                "{}: video.{field} is {written} in the project but {actual} in the video; \
                 the video's is used",
                video_path.display()
            ));
        }
    };
    check(
        "width",
        written.width.map(|w| w.to_string()),
        info.width.to_string(),
    );
    check(
        "height",
        written.height.map(|h| h.to_string()),
        info.height.to_string(),
    );
    check(
        "frame_count",
        written.frame_count.map(|n| n.to_string()),
        info.frame_count.to_string(),
    );
    // Rates agree when they round to the same thousandth (29.97 and 30000/1001).
    let rate = |fps: f64| format!("{fps:.3}");
    check("fps", written.fps.map(rate), rate(info.fps));
    warnings
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::project::load_project;
    use std::path::PathBuf;

    fn demo_path() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo/balancing.mocap.json")
    }

    #[test]
    fn the_demo_agrees_with_its_video() {
        let project = load_project(&demo_path()).unwrap();
        let clip = clip_of_project(&project, &demo_path()).unwrap();
        assert_eq!(clip.clip, project.clip().unwrap());
        assert!(clip.warnings.is_empty(), "{:?}", clip.warnings);
        assert!(clip.video.is_some());
    }

    #[test]
    fn values_left_out_are_read_from_the_video_and_wrong_ones_reported() {
        let mut project = load_project(&demo_path()).unwrap();
        let truth = project.clip().unwrap();
        if let Some(video) = project.video.as_mut() {
            video.width = None;
            video.fps = None;
            video.frame_count = Some(99);
        }
        let clip = clip_of_project(&project, &demo_path()).unwrap();
        assert_eq!(clip.clip, truth);
        assert_eq!(clip.warnings.len(), 1, "{:?}", clip.warnings);
        assert!(
            clip.warnings[0].contains("video.frame_count is 99 in the project but 100"),
            "{}",
            clip.warnings[0]
        );
    }

    #[test]
    fn a_missing_video_falls_back_on_the_project_or_names_what_is_missing() {
        let mut project = load_project(&demo_path()).unwrap();
        if let Some(video) = project.video.as_mut() {
            video.path = Some("no-such-clip.mp4".into());
        }
        let clip = clip_of_project(&project, &demo_path()).unwrap();
        assert_eq!(clip.clip, project.clip().unwrap());
        assert!(
            clip.warnings[0].contains("no-such-clip.mp4"),
            "{:?}",
            clip.warnings
        );
        if let Some(video) = project.video.as_mut() {
            video.height = None;
        }
        let message = clip_of_project(&project, &demo_path())
            .unwrap_err()
            .to_string();
        assert!(
            message.starts_with("video.height: not given in the project"),
            "{message}"
        );
        assert!(message.contains("no-such-clip.mp4"), "{message}");
    }
}
