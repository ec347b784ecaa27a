//! Reading a project file: the file's text, its JSON, its `format` and `version`, the typed
//! fields, and then [`validate_project`]. Every failure is one [`ProjectError`] whose message
//! names the file and, where it applies, the key-frame, the field and the line and column.

use std::fs;
use std::path::Path;

use serde_json::Value;
use serde_json::error::Category;

use super::error::ProjectError;
use super::json_path::{PathSegment, offset_of, path_at, render};
use super::types::{FORMAT_VERSION, PROJECT_FORMAT, Project};
use super::validate::validate_project;

/// Reads, parses and validates the project file at `path`.
pub fn load_project(path: &Path) -> Result<Project, ProjectError> {
    let bytes = fs::read(path).map_err(|source| ProjectError::Read {
        file: path.to_path_buf(),
        source,
    })?;
    let text = String::from_utf8(bytes).map_err(|error| ProjectError::NotUtf8 {
        file: path.to_path_buf(),
        offset: error.utf8_error().valid_up_to(),
    })?;
    parse_project(&text, path)
}

/// Parses and validates the text of a project file; `source` names the file in messages.
///
/// A leading UTF-8 byte-order mark is ignored. The checks run in order and the first
/// failure is returned: JSON syntax, `format`, `version`, field types, then the values
/// ([`validate_project`]).
pub fn parse_project(text: &str, source: &Path) -> Result<Project, ProjectError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let document: Value =
        serde_json::from_str(text).map_err(|error| syntax_error(&error, text, source))?;
    match read_header(&document) {
        Header::Project { version } if version <= u64::from(FORMAT_VERSION) => {}
        Header::Project { version } => {
            return Err(ProjectError::UnsupportedVersion {
                file: source.to_path_buf(),
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        Header::NotAProject(reason) => {
            return Err(ProjectError::NotAProject {
                file: source.to_path_buf(),
                reason,
            });
        }
        Header::BadVersion(message) => {
            return Err(ProjectError::invalid(source, None, "version", message));
        }
    }
    let project: Project = serde_json::from_str(text)
        .map_err(|error| field_type_error(&error, text, &document, source))?;
    validate_project(&project, source)?;
    Ok(project)
}

/// What the `format` and `version` fields of a JSON document say.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) enum Header {
    /// A mocap-annotator project of that format version (≥ 1; maybe newer than this program).
    Project { version: u64 },
    /// Not a mocap-annotator project, and why.
    NotAProject(String),
    /// A mocap-annotator project whose `version` is missing or not a version.
    BadVersion(String),
}

/// Reads the `format` and `version` of a parsed JSON document.
pub(super) fn read_header(document: &Value) -> Header {
    let Some(fields) = document.as_object() else {
        return Header::NotAProject(format!(
            "the file holds {}, not a JSON object with \"format\": \"{PROJECT_FORMAT}\"",
            kind_of(document)
        ));
    };
    match fields.get("format") {
        None => {
            return Header::NotAProject(format!(
                "format: missing (a project file has \"format\": \"{PROJECT_FORMAT}\")"
            ));
        }
        Some(Value::String(format)) if format == PROJECT_FORMAT => {}
        Some(other) => {
            return Header::NotAProject(format!(
                "format: {} is not \"{PROJECT_FORMAT}\"",
                brief(other)
            ));
        }
    }
    match fields.get("version") {
        None => Header::BadVersion(format!(
            "missing: a project file says which format version it has (this program \
             reads version {FORMAT_VERSION})"
        )),
        Some(version) => match version.as_u64() {
            Some(0) => Header::BadVersion(
                "version 0 does not exist: the first format version is 1".to_owned(),
            ),
            Some(version) => Header::Project { version },
            None => Header::BadVersion(format!(
                "{} is not a format version (a whole number; this program reads version \
                 {FORMAT_VERSION})",
                brief(version)
            )),
        },
    }
}

/// A JSON value as a message shows it: short values in full, others by their kind.
fn brief(value: &Value) -> String {
    let text = value.to_string();
    if text.chars().count() <= 40 {
        text
    } else {
        kind_of(value).to_owned()
    }
}

fn kind_of(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// serde_json's message without its trailing " at line L column C".
fn message_of(error: &serde_json::Error) -> String {
    let full = error.to_string();
    let position = format!(" at line {} column {}", error.line(), error.column());
    full.strip_suffix(&position).unwrap_or(&full).to_owned()
}

/// The error for text that is not well-formed JSON.
fn syntax_error(error: &serde_json::Error, text: &str, source: &Path) -> ProjectError {
    let detail = message_of(error);
    if detail.starts_with("number out of range")
        && let Some(located) = out_of_range_number(error, text, source)
    {
        return located;
    }
    let message = match error.classify() {
        Category::Eof => format!("the file ends early (is it truncated?): {detail}"),
        _ if detail.starts_with("number out of range") => {
            "a number is too large (beyond about 1.8e308): numbers must be finite".to_owned()
        }
        _ => format!("not valid JSON: {detail}"),
    };
    ProjectError::Json {
        file: source.to_path_buf(),
        line: error.line(),
        column: error.column(),
        message,
    }
}

/// serde's message in the words of JSON rather than of Rust (`array`, not `sequence`; `an
/// object`, not `struct FloorMark`).
fn in_json_terms(message: &str) -> String {
    if message == "expected value" {
        // serde_json's word for a number, array... where an enum's string belongs.
        return "invalid type: expected a string".to_owned();
    }
    let mut text = message.to_owned();
    while let Some(at) = text.find("expected struct ") {
        let name_start = at + "expected struct ".len();
        let name_end = text[name_start..]
            .find(|character: char| !(character.is_alphanumeric() || character == '_'))
            .map_or(text.len(), |length| name_start + length);
        text.replace_range(at..name_end, "expected an object");
    }
    for (serde_words, json_words) in [
        ("invalid type: sequence", "invalid type: array"),
        ("invalid type: map", "invalid type: object"),
        (
            "invalid type: floating point `",
            "invalid type: fractional number `",
        ),
        ("expected a sequence", "expected an array"),
        ("expected a map", "expected an object"),
        ("expected f64", "expected a number"),
        (
            "expected u32",
            "expected a whole number from 0 to 4294967295",
        ),
        ("expected u64", "expected a whole number, 0 or more"),
        (
            "expected an array of length 2",
            "expected an array of 2 numbers [x, y]",
        ),
    ] {
        text = text.replace(serde_words, json_words);
    }
    text
}

/// The error for well-formed JSON whose fields have the wrong type (or a bad enum value,
/// a missing required field...): names the field that the reader stopped at.
/// A number too large for f64 names its key-frame and field: the number is replaced by 0 so
/// that the rest of the file parses, and the field is found as for a type error.
fn out_of_range_number(
    error: &serde_json::Error,
    text: &str,
    source: &Path,
) -> Option<ProjectError> {
    let offset = offset_of(text, error.line(), error.column()).min(text.len());
    let is_number_byte =
        |b: u8| b.is_ascii_digit() || matches!(b, b'e' | b'E' | b'+' | b'-' | b'.');
    let bytes = text.as_bytes();
    let mut start = offset;
    while start > 0 && is_number_byte(bytes[start - 1]) {
        start -= 1;
    }
    let mut end = offset;
    while end < bytes.len() && is_number_byte(bytes[end]) {
        end += 1;
    }
    if start == end {
        return None;
    }
    let patched = format!("{}0{}", &text[..start], &text[end..]);
    let document: Value = serde_json::from_str(&patched).ok()?;
    let segments = path_at(&patched, start);
    let (keyframe, field) = locate(&segments, &document);
    Some(ProjectError::Invalid {
        file: source.to_path_buf(),
        keyframe,
        view: None,
        field,
        message: "a number is too large (beyond about 1.8e308): numbers must be finite".to_owned(),
        position: Some((line_number(error.line()), line_number(error.column()))),
    })
}

/// The key-frame (by its frame number) and the field path, relative to that key-frame, of a
/// position in the document.
fn locate(segments: &[PathSegment], document: &Value) -> (Option<u64>, String) {
    match segments {
        [PathSegment::Key(top), PathSegment::Index(index), rest @ ..]
            if top == "keyframes" && !rest.is_empty() =>
        {
            let frame = document
                .get("keyframes")
                .and_then(|keyframes| keyframes.get(*index))
                .and_then(|keyframe| keyframe.get("frame"))
                .and_then(Value::as_u64);
            match frame {
                Some(frame) if !matches!(rest, [PathSegment::Key(key)] if key == "frame") => {
                    (Some(frame), render(rest))
                }
                _ => (None, render(segments)),
            }
        }
        _ => (None, render(segments)),
    }
}

fn field_type_error(
    error: &serde_json::Error,
    text: &str,
    document: &Value,
    source: &Path,
) -> ProjectError {
    let mut message = in_json_terms(&message_of(error));
    let mut segments = path_at(text, offset_of(text, error.line(), error.column()));
    if message.starts_with("trailing characters") {
        // The JSON is well-formed, so this is a fixed-size array that got too many values;
        // the reader stopped at the first extra one.
        message = "too many values: expected an array of 2 numbers [x, y]".to_owned();
        if matches!(segments.last(), Some(PathSegment::Index(_))) {
            segments.pop();
        }
    }
    let (keyframe, field) = locate(&segments, document);
    ProjectError::Invalid {
        file: source.to_path_buf(),
        keyframe,
        view: None,
        field,
        message,
        position: Some((line_number(error.line()), line_number(error.column()))),
    }
}

/// A line or column number as the error keeps it (saturating: a file of 4 billion lines is
/// not a project).
fn line_number(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    use std::fs;

    use serde_json::json;

    use super::super::test_files::{
        FILE, SPEC_EXAMPLE, assert_error, error_after, parse, rich_project, spec_example,
    };
    use super::super::types::{CameraMotion, DepthHint};
    use super::*;

    #[test]
    fn the_spec_example_parses_as_the_spec_says() {
        let project = parse(SPEC_EXAMPLE).unwrap();
        assert_eq!(project.video_path(), Some("clip.mp4"));
        assert_eq!(project.camera.motion, CameraMotion::Moving);
        assert_eq!(project.camera.principal_point, None);
        assert_eq!(project.references[0].width_m, 4.0);
        assert_eq!(project.actors[0].name.as_deref(), Some("Player 1"));
        assert_eq!(project.actors[0].skeleton_name(), "default");
        let keyframe = project.keyframe(0).unwrap();
        assert_eq!(keyframe.floor[0].corners_px[1], [1320.0, 655.5]);
        let marks = &keyframe.actors["p1"];
        assert_eq!(marks.joints["head"].px, Some([1012.0, 310.5]));
        assert!(!marks.joints["head"].occluded);
        assert_eq!(marks.joints["head"].depth, None);
        let elbow = &marks.joints["left_elbow"];
        assert!(elbow.occluded);
        assert_eq!(elbow.depth, Some(DepthHint::Nearer));
        assert!(project.keyframe(1).is_none());
    }

    #[test]
    fn a_byte_order_mark_is_ignored() {
        assert!(parse(&format!("\u{feff}{SPEC_EXAMPLE}")).is_ok());
    }

    #[test]
    fn an_unreadable_file_names_the_path() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("missing.mocap.json");
        let error = load_project(&path).unwrap_err();
        assert!(matches!(error, ProjectError::Read { .. }));
        let message = error.to_string();
        assert!(
            message.starts_with(&path.display().to_string()),
            "{message}"
        );
        assert!(
            message.contains("cannot read the project file"),
            "{message}"
        );
    }

    #[test]
    fn a_file_that_is_not_utf8() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("latin1.mocap.json");
        fs::write(&path, b"{\"format\": \"caf\xe9\"}").unwrap();
        let error = load_project(&path).unwrap_err();
        assert!(
            error
                .to_string()
                .contains("not UTF-8 text (invalid byte at offset 15)")
        );
    }

    #[test]
    fn load_project_reads_a_file() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join(FILE);
        fs::write(&path, SPEC_EXAMPLE).unwrap();
        assert_eq!(load_project(&path).unwrap(), parse(SPEC_EXAMPLE).unwrap());
    }

    #[test]
    fn truncated_json_says_so_with_line_and_column() {
        let cut = &SPEC_EXAMPLE[..SPEC_EXAMPLE.find("\"actors\": [").unwrap()];
        let error = parse(cut).unwrap_err();
        let message = error.to_string();
        assert!(
            matches!(error, ProjectError::Json { line: 7, .. }),
            "{message}"
        );
        assert!(
            message.starts_with("clip.mocap.json: line 7, column 2: "),
            "{message}"
        );
        assert!(message.contains("ends early"), "{message}");
        let error = parse("").unwrap_err();
        assert!(error.to_string().contains("ends early"), "{error}");
    }

    #[test]
    fn malformed_json_says_where() {
        let broken = SPEC_EXAMPLE.replace("\"version\": 1,", "\"version\": 1,,");
        let message = parse(&broken).unwrap_err().to_string();
        assert!(
            message.starts_with("clip.mocap.json: line 3, column 16: not valid JSON"),
            "{message}"
        );
    }

    #[test]
    fn numbers_too_large_for_f64_are_refused() {
        let huge = SPEC_EXAMPLE.replace("[1012.0, 310.5]", "[1e999, 310.5]");
        let message = parse(&huge).unwrap_err().to_string();
        assert!(
            message.starts_with("clip.mocap.json: key-frame 0: actors.p1.joints.head.px[0]: "),
            "{message}"
        );
        assert!(
            message.contains("too large") && message.contains("(line 14, column 32)"),
            "{message}"
        );
        // A tiny exponent is just zero.
        let tiny = SPEC_EXAMPLE.replace("[1012.0, 310.5]", "[1e-999, 310.5]");
        assert_eq!(
            parse(&tiny).unwrap().keyframes[0].actors["p1"].joints["head"].px,
            Some([0.0, 310.5])
        );
    }

    #[test]
    fn a_wrong_type_names_keyframe_field_line_and_column() {
        let wrong = SPEC_EXAMPLE.replace("[1320.0, 655.5]", "[\"1320\", 655.5]");
        let error = parse(&wrong).unwrap_err();
        assert_error(
            &error,
            Some(0),
            "floor[0].corners_px[1][0]",
            &[
                "invalid type: string \"1320\", expected a number",
                "(line 11, column ",
            ],
        );
        let error = error_after(spec_example(), |document| {
            document["video"]["width"] = json!("wide");
        });
        assert_error(
            &error,
            None,
            "video.width",
            &["expected a whole number from 0"],
        );
        let error = error_after(spec_example(), |document| {
            document["video"]["width"] = json!(1920.5);
        });
        assert_error(&error, None, "video.width", &["fractional number `1920.5`"]);
        let error = error_after(spec_example(), |document| {
            document["keyframes"][0]["actors"]["p1"]["joints"]["head"]["occluded"] = json!(1);
        });
        assert_error(
            &error,
            Some(0),
            "actors.p1.joints.head.occluded",
            &["expected a boolean"],
        );
    }

    #[test]
    fn a_missing_required_field_names_its_object() {
        let error = error_after(spec_example(), |document| {
            if let Some(mark) = document["keyframes"][0]["floor"][0].as_object_mut() {
                mark.remove("reference");
            }
        });
        assert_error(&error, Some(0), "floor[0]", &["missing field `reference`"]);
        let error = error_after(spec_example(), |document| {
            if let Some(reference) = document["references"][0].as_object_mut() {
                reference.remove("length_m");
            }
        });
        assert_error(&error, None, "references[0]", &["missing field `length_m`"]);
    }

    #[test]
    fn a_point_with_the_wrong_number_of_coordinates() {
        let error = error_after(spec_example(), |document| {
            document["keyframes"][0]["actors"]["p1"]["joints"]["head"]["px"] = json!([1, 2, 3]);
        });
        assert_error(
            &error,
            Some(0),
            "actors.p1.joints.head.px",
            &["too many values"],
        );
        let error = error_after(spec_example(), |document| {
            document["keyframes"][0]["actors"]["p1"]["joints"]["head"]["px"] = json!([1]);
        });
        assert_error(
            &error,
            Some(0),
            "actors.p1.joints.head.px",
            &["invalid length 1, expected an array of 2 numbers [x, y]"],
        );
    }

    #[test]
    fn unknown_enum_values() {
        let error = error_after(spec_example(), |document| {
            document["camera"]["motion"] = json!("panning");
        });
        assert_error(
            &error,
            None,
            "camera.motion",
            &["`panning`", "`static` or `moving`"],
        );
        let error = error_after(spec_example(), |document| {
            document["keyframes"][0]["actors"]["p1"]["joints"]["left_elbow"]["depth"] =
                json!("near");
        });
        assert_error(
            &error,
            Some(0),
            "actors.p1.joints.left_elbow.depth",
            &["`near`"],
        );
        let error = error_after(spec_example(), |document| {
            document["keyframes"][0]["actors"]["p1"]["joints"]["left_elbow"]["depth"] = json!(1);
        });
        assert_error(
            &error,
            Some(0),
            "actors.p1.joints.left_elbow.depth",
            &["invalid type: expected a string"],
        );
        let error = error_after(spec_example(), |document| {
            document["keyframes"][0]["floor"][0] = json!(null);
        });
        assert_error(
            &error,
            Some(0),
            "floor[0]",
            &["invalid type: null, expected an object"],
        );
        let error = error_after(spec_example(), |document| {
            document["actors"] = json!({"p1": {}});
        });
        assert_error(
            &error,
            None,
            "actors",
            &["invalid type: object, expected an array"],
        );
    }

    #[test]
    fn negative_and_fractional_frames() {
        let error = error_after(rich_project(), |document| {
            document["keyframes"][1]["frame"] = json!(-3);
        });
        assert_error(
            &error,
            None,
            "keyframes[1].frame",
            &["frame -3 is negative", "0-based"],
        );
        let error = error_after(rich_project(), |document| {
            document["keyframes"][1]["frame"] = json!(2.5);
        });
        assert_error(
            &error,
            None,
            "keyframes[1].frame",
            &["expected a frame index"],
        );
    }

    #[test]
    fn a_key_that_appears_twice() {
        let twice = SPEC_EXAMPLE.replace(
            "\"head\": { \"px\": [1012.0, 310.5] },",
            "\"head\": { \"px\": [1012.0, 310.5] }, \"head\": { \"px\": [1.0, 2.0] },",
        );
        let error = parse(&twice).unwrap_err();
        assert_error(
            &error,
            Some(0),
            "actors.p1.joints.head",
            &["\"head\" appears twice"],
        );
        let twice = SPEC_EXAMPLE.replace("\"version\": 1,", "\"version\": 1, \"video\": null,");
        let error = parse(&twice).unwrap_err();
        assert_error(&error, None, "video", &["duplicate field `video`"]);
    }

    #[test]
    fn another_format_is_not_a_project() {
        let error = error_after(spec_example(), |document| {
            document["format"] = json!("blender-scene");
        });
        assert!(matches!(error, ProjectError::NotAProject { .. }));
        assert_eq!(
            error.to_string(),
            "clip.mocap.json: not a mocap-annotator project: format: \"blender-scene\" is not \
             \"mocap-annotator-project\""
        );
        let error = error_after(spec_example(), |document| {
            if let Some(top) = document.as_object_mut() {
                top.remove("format");
            }
        });
        assert!(error.to_string().contains("format: missing"), "{error}");
        let error = parse("[1, 2]").unwrap_err();
        assert!(error.to_string().contains("holds an array"), "{error}");
    }

    #[test]
    fn a_newer_version_says_both_versions() {
        let error = error_after(spec_example(), |document| {
            document["version"] = json!(2);
        });
        assert!(matches!(
            error,
            ProjectError::UnsupportedVersion {
                found: 2,
                supported: 1,
                ..
            }
        ));
        assert_eq!(error.field(), Some("version"));
        let message = error.to_string();
        assert!(
            message.starts_with("clip.mocap.json: version: "),
            "{message}"
        );
        assert!(
            message.contains("the file has format version 2"),
            "{message}"
        );
        assert!(
            message.contains("this program reads version 1"),
            "{message}"
        );
        // A newer file may change field types: the version is reported, not the type.
        let error = error_after(spec_example(), |document| {
            document["version"] = json!(3);
            document["keyframes"] = json!({"by_frame": {}});
        });
        assert!(matches!(
            error,
            ProjectError::UnsupportedVersion { found: 3, .. }
        ));
    }

    #[test]
    fn version_zero_missing_or_not_a_number() {
        let error = error_after(spec_example(), |document| {
            document["version"] = json!(0);
        });
        assert_error(&error, None, "version", &["version 0 does not exist"]);
        let error = error_after(spec_example(), |document| {
            if let Some(top) = document.as_object_mut() {
                top.remove("version");
            }
        });
        assert_error(&error, None, "version", &["missing"]);
        for version in [json!("1"), json!(1.5), json!(-1), json!(null)] {
            let error = error_after(spec_example(), |document| {
                document["version"] = version;
            });
            assert_error(&error, None, "version", &["is not a format version"]);
        }
    }
}
