//! [`ProjectError`]: everything that can go wrong reading, checking or writing a project.
//!
//! Each error's message is one line that names the file, and where it applies the key-frame
//! (by its frame number) and the field (a path such as `floor[0].corners_px`, relative to the
//! key-frame when there is one). Text that comes from the file or the system is escaped so
//! that it cannot break the line.

use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};

/// An error reading, checking or writing a project file.
#[derive(Debug, thiserror::Error)]
pub enum ProjectError {
    /// The project file could not be read.
    #[error("{}: cannot read the project file: {}", shown(.file), one_line(&.source.to_string()))]
    Read {
        /// The project file.
        file: PathBuf,
        /// Why.
        #[source]
        source: io::Error,
    },

    /// The file is not UTF-8 text.
    #[error(
        "{}: not UTF-8 text (invalid byte at offset {offset}): a project file is UTF-8 JSON",
        shown(.file)
    )]
    NotUtf8 {
        /// The project file.
        file: PathBuf,
        /// Byte offset of the first invalid byte.
        offset: usize,
    },

    /// The file is not well-formed JSON (or ends early).
    #[error("{}: line {line}, column {column}: {}", shown(.file), one_line(.message))]
    Json {
        /// The project file.
        file: PathBuf,
        /// 1-based line of the fault.
        line: usize,
        /// 1-based column (in bytes) of the fault.
        column: usize,
        /// What is wrong.
        message: String,
    },

    /// The file is JSON but not a mocap-annotator project (wrong or missing `format`).
    #[error("{}: not a mocap-annotator project: {}", shown(.file), one_line(.reason))]
    NotAProject {
        /// The file.
        file: PathBuf,
        /// What is wrong with it.
        reason: String,
    },

    /// The project was written in a format version newer than this program reads.
    #[error(
        "{}: version: the file has format version {found}, but this program reads version \
         {supported} and older: open it with a newer mocap-annotator",
        shown(.file)
    )]
    UnsupportedVersion {
        /// The project file.
        file: PathBuf,
        /// The version the file has.
        found: u64,
        /// The newest version this program reads.
        supported: u32,
    },

    /// A field has a wrong type or a value that makes no sense.
    #[error("{}", describe_invalid(.file, *.keyframe, .view.as_deref(), .field, .message, *.position))]
    Invalid {
        /// The project file.
        file: PathBuf,
        /// The frame number of the key-frame at fault, if the fault is in one.
        keyframe: Option<u64>,
        /// The view of that key-frame, when it is not the first.
        view: Option<Box<str>>,
        /// The field at fault: relative to the key-frame when `keyframe` is set, else from
        /// the top of the file. Empty for the file as a whole.
        field: String,
        /// What is wrong.
        message: String,
        /// (line, column) of the fault in the file, when the JSON reader knows it.
        position: Option<(u32, u32)>,
    },

    /// A clip dimension is unknown: the project does not give it and it cannot be read from
    /// the video. Raised by [`crate::project::Project::clip`], which does not know the
    /// project file's name: callers add it.
    #[error("{}", describe_clip_unknown(.field, .video_path.as_deref()))]
    ClipUnknown {
        /// The missing field, e.g. `video.fps`.
        field: &'static str,
        /// The video file of the project, if it has one.
        video_path: Option<String>,
    },

    /// The project could not be written.
    #[error("{}: cannot save the project: {action}: {}", shown(.file), one_line(&.source.to_string()))]
    Write {
        /// The project file being written.
        file: PathBuf,
        /// The step that failed.
        action: &'static str,
        /// Why.
        #[source]
        source: io::Error,
    },

    /// Saving would overwrite a file that must be kept.
    #[error("{}: refusing to overwrite this file: {}", shown(.file), one_line(.reason))]
    RefuseOverwrite {
        /// The existing file.
        file: PathBuf,
        /// Why it is kept.
        reason: String,
    },

    /// The project could not be turned into JSON.
    #[error("{}: cannot write the project as JSON: {}", shown(.file), one_line(&.source.to_string()))]
    Serialize {
        /// The project file being written.
        file: PathBuf,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
}

impl ProjectError {
    /// The frame number of the key-frame at fault, if the error is about one.
    pub fn keyframe(&self) -> Option<u64> {
        match self {
            ProjectError::Invalid { keyframe, .. } => *keyframe,
            _ => None,
        }
    }

    /// The field at fault (relative to [`ProjectError::keyframe`] when that is set), if the
    /// error is about one field.
    pub fn field(&self) -> Option<&str> {
        match self {
            ProjectError::Invalid { field, .. } => Some(field),
            ProjectError::ClipUnknown { field, .. } => Some(field),
            ProjectError::UnsupportedVersion { .. } => Some("version"),
            _ => None,
        }
    }

    /// A validation error: `field` of key-frame `keyframe` (or of the file) is wrong.
    pub(super) fn invalid(
        file: &Path,
        keyframe: Option<u64>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> ProjectError {
        ProjectError::Invalid {
            file: file.to_path_buf(),
            keyframe,
            view: None,
            field: field.into(),
            message: message.into(),
            position: None,
        }
    }

    /// The same error, in a key-frame of view `view` (not the first).
    pub(super) fn in_view(self, view: &str) -> ProjectError {
        match self {
            ProjectError::Invalid {
                file,
                keyframe: Some(frame),
                field,
                message,
                position,
                ..
            } => ProjectError::Invalid {
                file,
                keyframe: Some(frame),
                view: Some(view.into()),
                field,
                message,
                position,
            },
            other => other,
        }
    }
}

/// The file name as shown in messages, on one line.
fn shown(file: &Path) -> String {
    one_line(&file.display().to_string())
}

fn describe_invalid(
    file: &Path,
    keyframe: Option<u64>,
    view: Option<&str>,
    field: &str,
    message: &str,
    position: Option<(u32, u32)>,
) -> String {
    let mut line = shown(file);
    if let Some(frame) = keyframe {
        let _ = write!(line, ": key-frame {frame}");
        if let Some(view) = view {
            let _ = write!(line, " of view {}", one_line(&format!("{view:?}")));
        }
    }
    if !field.is_empty() {
        line.push_str(": ");
        line.push_str(&one_line(field));
    }
    line.push_str(": ");
    line.push_str(&one_line(message));
    if let Some((row, column)) = position {
        let _ = write!(line, " (line {row}, column {column})");
    }
    line
}

fn describe_clip_unknown(field: &str, video_path: Option<&str>) -> String {
    match video_path {
        Some(video) => format!(
            "{field}: not given in the project, and the video {} was not read: open it \
             (the window and `solve` read the clip's size, rate and length from it) or write \
             width, height, fps and frame_count in the project's \"video\" section",
            one_line(&format!("{video:?}"))
        ),
        None => format!(
            "{field}: missing: a project without a video file must give video.width, \
             video.height, video.fps and video.frame_count"
        ),
    }
}

/// `text` with line breaks and other control characters escaped, so it stays on one line.
pub(super) fn one_line(text: &str) -> String {
    let mut line = String::with_capacity(text.len());
    for character in text.chars() {
        if character.is_control() || matches!(character, '\u{2028}' | '\u{2029}') {
            line.extend(character.escape_default());
        } else {
            line.push(character);
        }
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_line_escapes_line_breaks_and_control_characters() {
        assert_eq!(one_line("a\nb\r\tc\u{2028}d"), "a\\nb\\r\\tc\\u{2028}d");
        assert_eq!(one_line("plain (812.5, 640.0)"), "plain (812.5, 640.0)");
    }

    #[test]
    fn invalid_names_file_keyframe_and_field() {
        let error = ProjectError::invalid(
            Path::new("clip.mocap.json"),
            Some(40),
            "floor[0].corners_px",
            "corners 1 and 2 are the same point (812.5, 640.0)",
        );
        assert_eq!(
            error.to_string(),
            "clip.mocap.json: key-frame 40: floor[0].corners_px: corners 1 and 2 are the same \
             point (812.5, 640.0)"
        );
        assert_eq!(error.keyframe(), Some(40));
        assert_eq!(error.field(), Some("floor[0].corners_px"));
    }

    #[test]
    fn a_file_name_with_a_line_break_stays_on_one_line() {
        let error = ProjectError::invalid(Path::new("a\nb.json"), None, "version", "missing");
        assert_eq!(error.to_string(), "a\\nb.json: version: missing");
    }
}
