//! Project files for the tests: the spec's example and a richer one, and helpers that parse
//! a changed copy and return its error.

use std::path::Path;

use serde_json::{Value, json};

use super::{Project, ProjectError, parse_project};

/// The example of `shared/spec/project-format.md`, verbatim.
pub const SPEC_EXAMPLE: &str = r##"{
  "format": "mocap-annotator-project",
  "version": 1,
  "video": { "path": "clip.mp4", "width": 1920, "height": 1080, "fps": 25.0, "frame_count": 250 },
  "camera": { "motion": "moving", "principal_point": null, "focal_px": null },
  "references": [ { "id": "court", "width_m": 4.0, "length_m": 3.0 } ],
  "actors": [ { "id": "p1", "name": "Player 1", "color": "#e6194b" } ],
  "keyframes": [
    {
      "frame": 0,
      "floor": [ { "reference": "court", "corners_px": [[812.5, 640.0], [1320.0, 655.5], [1410.0, 905.0], [700.0, 880.0]] } ],
      "actors": {
        "p1": { "joints": {
          "head": { "px": [1012.0, 310.5] },
          "left_elbow": { "px": [980.0, 420.0], "occluded": true, "depth": "nearer" }
        } }
      }
    }
  ]
}"##;

/// The name the tests give the file in messages.
pub const FILE: &str = "clip.mocap.json";

/// A project without video, a static camera, two references, two actors, three key-frames,
/// and unknown fields at every level.
pub fn rich_project() -> Value {
    json!({
        "format": "mocap-annotator-project",
        "version": 1,
        "x_top": {"tool": "other", "list": [1, 2, 3]},
        "video": {"width": 1280, "height": 720, "fps": 30.0, "frame_count": 90, "x_video": true},
        "camera": {"motion": "static", "principal_point": [640.0, 360.0], "focal_px": 1000.0,
                   "x_camera": "lens A"},
        "references": [
            {"id": "tape", "width_m": 2.0, "length_m": 1.0, "x_reference": 1},
            {"id": "pallet", "width_m": 1.2, "length_m": 0.8, "origin_m": [3.0, -1.5],
             "yaw_deg": 90.0}
        ],
        "actors": [
            {"id": "worker", "name": "Worker", "color": "#3cb44b", "height_m": 1.78,
             "skeleton": "default", "x_actor": null},
            {"id": "helper"}
        ],
        "keyframes": [
            {
                "frame": 60,
                "x_keyframe": {"note": "checked"},
                "floor": [
                    {"reference": "tape", "corners_px": [[400.0, 500.0], [700.0, 510.0],
                                                          [760.0, 650.0], [350.0, 640.0]],
                     "x_floor": 2}
                ],
                "actors": {
                    "worker": {"x_marks": "ok", "joints": {
                        "pelvis": {"px": [600.0, 400.0], "x_joint": 3},
                        "right_wrist": {"px": [700.0, 380.0], "depth": "farther"},
                        "neck": {"px": [602.0, 250.0], "occluded": true}
                    }}
                }
            },
            {"frame": 0},
            {
                "frame": 30,
                "actors": {"helper": {"joints": {"head": {"px": [-100.0, 20.0]}}},
                           "worker": {"joints": {}}}
            }
        ]
    })
}

/// Parses `text` as the file [`FILE`].
pub fn parse(text: &str) -> Result<Project, ProjectError> {
    parse_project(text, Path::new(FILE))
}

/// The spec example as a JSON value.
pub fn spec_example() -> Value {
    serde_json::from_str(SPEC_EXAMPLE).unwrap_or(Value::Null)
}

/// The error of `document` after `change`; fails the test if it parses.
pub fn error_after(document: Value, change: impl FnOnce(&mut Value)) -> ProjectError {
    let mut document = document;
    change(&mut document);
    let text = serde_json::to_string_pretty(&document).unwrap_or_default();
    match parse(&text) {
        Ok(_) => panic!("expected an error for\n{text}"),
        Err(error) => error,
    }
}

/// Asserts that `error` is about key-frame `keyframe` and field `field`, and that its one-line
/// message names the file and contains every one of `words`.
pub fn assert_error(error: &ProjectError, keyframe: Option<u64>, field: &str, words: &[&str]) {
    let message = error.to_string();
    assert!(!message.contains('\n'), "more than one line: {message}");
    assert!(
        message.starts_with(FILE),
        "does not name the file: {message}"
    );
    assert_eq!(error.keyframe(), keyframe, "key-frame of: {message}");
    assert_eq!(error.field(), Some(field), "field of: {message}");
    if let Some(frame) = keyframe {
        // (A key-frame of another view than the first says which: "key-frame 4 of view …".)
        let named = message.contains(&format!("key-frame {frame}: {field}: "))
            || (message.contains(&format!("key-frame {frame} of view "))
                && message.contains(&format!(": {field}: ")));
        assert!(named, "key-frame and field not named in: {message}");
    } else if !field.is_empty() {
        assert!(
            message.contains(&format!(": {field}: ")),
            "field not named in: {message}"
        );
    }
    for word in words {
        assert!(message.contains(word), "{word:?} is not in: {message}");
    }
}
