//! Field paths: how messages name a place in the file (`keyframes[3].floor[0].corners_px`),
//! and finding that path for a (line, column) that the JSON reader reports.
//!
//! The JSON reader knows where a value of the wrong type is, but not in which field; the
//! file up to that point is well-formed JSON, so a small scan that tracks the open objects
//! and arrays recovers the path. Hand-written for a reason: `serde_path_to_error` loses the
//! path inside any struct with a `#[serde(flatten)]` field (dtolnay/path-to-error#9, open),
//! and every type of the project flattens its unknown fields to keep them on a round trip.

/// One step of a field path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) enum PathSegment {
    /// A field of an object.
    Key(String),
    /// An element of an array.
    Index(usize),
}

/// Renders a path: `a.b[2].c`; keys that are not plain names are quoted: `actors["p 1"]`.
pub(super) fn render(segments: &[PathSegment]) -> String {
    let mut path = String::new();
    for segment in segments {
        match segment {
            PathSegment::Key(key) => push_key(&mut path, key),
            PathSegment::Index(index) => path.push_str(&format!("[{index}]")),
        }
    }
    path
}

/// Appends the object field `key` to `path`.
pub(super) fn push_key(path: &mut String, key: &str) {
    let plain = !key.is_empty()
        && key
            .chars()
            .all(|character| character.is_ascii_alphanumeric() || "_-".contains(character));
    if plain {
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(key);
    } else {
        path.push_str(&format!("[{key:?}]"));
    }
}

/// `path` followed by the field `key`.
pub(super) fn with_key(path: &str, key: &str) -> String {
    let mut extended = path.to_owned();
    push_key(&mut extended, key);
    extended
}

/// Byte offset of serde_json's (1-based line, column in bytes since the line's start).
pub(super) fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let mut line_start = 0;
    if line > 1 {
        let newlines = text.bytes().enumerate().filter(|&(_, byte)| byte == b'\n');
        match newlines.map(|(index, _)| index + 1).nth(line - 2) {
            Some(start) => line_start = start,
            None => return text.len(),
        }
    }
    line_start.saturating_add(column).min(text.len())
}

/// The path of the value that ends at (or contains) byte `offset` of `text`.
///
/// Meant for well-formed JSON up to `offset`; on anything else it returns its best guess.
pub(super) fn path_at(text: &str, offset: usize) -> Vec<PathSegment> {
    /// An open container and where the scan is inside it.
    enum Open {
        Object {
            key: Option<String>,
            awaiting_key: bool,
        },
        Array {
            index: usize,
        },
    }

    let bytes = text.as_bytes();
    let end = offset.min(bytes.len());
    let mut stack: Vec<Open> = Vec::new();
    let mut position = 0;
    while position < end {
        match bytes[position] {
            b'{' => stack.push(Open::Object {
                key: None,
                awaiting_key: true,
            }),
            b'[' => stack.push(Open::Array { index: 0 }),
            b'}' | b']' => {
                stack.pop();
            }
            b',' => match stack.last_mut() {
                Some(Open::Array { index }) => *index += 1,
                Some(Open::Object { key, awaiting_key }) => {
                    *key = None;
                    *awaiting_key = true;
                }
                None => {}
            },
            b'"' => {
                let start = position;
                position += 1;
                while position < bytes.len() && bytes[position] != b'"' {
                    if bytes[position] == b'\\' {
                        position += 1;
                    }
                    position += 1;
                }
                if let Some(Open::Object { key, awaiting_key }) = stack.last_mut()
                    && *awaiting_key
                {
                    let quoted = &bytes[start..(position + 1).min(bytes.len())];
                    *key = Some(decode_key(quoted));
                    *awaiting_key = false;
                }
            }
            _ => {}
        }
        position += 1;
    }

    stack
        .iter()
        .filter_map(|open| match open {
            Open::Object { key, .. } => key.clone().map(PathSegment::Key),
            Open::Array { index } => Some(PathSegment::Index(*index)),
        })
        .collect()
}

/// The text of a quoted JSON string, escapes resolved where they are valid.
fn decode_key(quoted: &[u8]) -> String {
    serde_json::from_slice::<String>(quoted).unwrap_or_else(|_| {
        let inner = quoted.get(1..quoted.len().saturating_sub(1)).unwrap_or(&[]);
        String::from_utf8_lossy(inner).into_owned()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path_after(text: &str, marker: &str) -> String {
        let offset = text.find(marker).map(|at| at + marker.len()).unwrap_or(0);
        render(&path_at(text, offset))
    }

    #[test]
    fn finds_the_path_of_a_value_in_nested_objects_and_arrays() {
        let text = r#"{"a": 1, "keyframes": [{"frame": 0}, {"floor": [{"corners_px": [[1, 2], [3, "x"]]}]}]}"#;
        assert_eq!(
            path_after(text, r#""x""#),
            "keyframes[1].floor[0].corners_px[1][1]"
        );
        assert_eq!(path_after(text, r#""a": 1"#), "a");
        assert_eq!(path_after(text, r#"{"frame": 0}"#), "keyframes[0]");
    }

    #[test]
    fn keys_with_commas_brackets_escapes_and_spaces() {
        let text = r#"{"actors": {"p, [1]\"": {"joints": {"head": 7}}}}"#;
        assert_eq!(path_after(text, "7"), r#"actors["p, [1]\""].joints.head"#);
    }

    #[test]
    fn offsets_from_lines_and_columns() {
        let text = "ab\ncde\nf";
        assert_eq!(offset_of(text, 1, 2), 2);
        assert_eq!(offset_of(text, 2, 1), 4);
        assert_eq!(offset_of(text, 3, 1), 8);
        assert_eq!(offset_of(text, 9, 1), text.len());
        assert_eq!(offset_of(text, 1, 99), text.len());
    }

    #[test]
    fn never_panics_on_broken_text() {
        for text in [
            "",
            "\"",
            "]]]}}",
            "{\"a",
            "{\"a\\",
            "[,,,",
            "{\"é\":\"\\u12",
        ] {
            for offset in 0..=text.len() + 2 {
                let _ = render(&path_at(text, offset));
            }
        }
    }
}
