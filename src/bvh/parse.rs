//! The BVH text reader: HIERARCHY (ROOT / JOINT / End Site, OFFSET, CHANNELS) and MOTION.
//!
//! Tolerant of what real files do: CRLF, bare LF and bare CR line endings mixed in one file,
//! tabs or spaces, `{` and `}` on their own line or on the line of the keyword (or glued to
//! it), keywords and channel names in any letter case, a UTF-8 byte-order mark, blank lines
//! between data lines, and a `Frames:` count that disagrees with the data lines that follow
//! (every data line present is kept; the header's number is kept in
//! [`BvhMotion::declared_frames`]). Everything else that is wrong is a [`BvhError`] that names
//! the line (1-based, each of CRLF / LF / CR ends one line) and what was expected there.
//! The reader never panics and needs no recursion (a deeply nested file cannot overflow the
//! stack).

use thiserror::Error;

/// One degree of freedom of a joint, as named on a `CHANNELS` line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Channel {
    Xposition,
    Yposition,
    Zposition,
    Xrotation,
    Yrotation,
    Zrotation,
}

impl Channel {
    /// All six channels, in the order of their names in messages.
    pub const ALL: [Channel; 6] = [
        Channel::Xposition,
        Channel::Yposition,
        Channel::Zposition,
        Channel::Xrotation,
        Channel::Yrotation,
        Channel::Zrotation,
    ];

    /// The name written in a BVH file.
    pub const fn name(self) -> &'static str {
        match self {
            Channel::Xposition => "Xposition",
            Channel::Yposition => "Yposition",
            Channel::Zposition => "Zposition",
            Channel::Xrotation => "Xrotation",
            Channel::Yrotation => "Yrotation",
            Channel::Zrotation => "Zrotation",
        }
    }

    /// The channel of that name, in any letter case (`Xrotation`, `XROTATION`), or `None`.
    pub fn from_name(name: &str) -> Option<Channel> {
        Channel::ALL
            .iter()
            .copied()
            .find(|channel| channel.name().eq_ignore_ascii_case(name))
    }

    /// The axis the channel moves along or turns about: 0 = X, 1 = Y, 2 = Z.
    pub const fn axis(self) -> usize {
        match self {
            Channel::Xposition | Channel::Xrotation => 0,
            Channel::Yposition | Channel::Yrotation => 1,
            Channel::Zposition | Channel::Zrotation => 2,
        }
    }

    /// Whether this is a rotation (degrees) rather than a position (file units).
    pub const fn is_rotation(self) -> bool {
        matches!(
            self,
            Channel::Xrotation | Channel::Yrotation | Channel::Zrotation
        )
    }
}

/// A `ROOT` or `JOINT` of the hierarchy.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhJoint {
    /// The name as written (the rest of the `ROOT` / `JOINT` line, words joined by one space).
    pub name: String,
    /// Index of the parent in [`BvhMotion::joints`]; `None` for a root. A parent always comes
    /// before its children (the file's order, depth first).
    pub parent: Option<usize>,
    /// `OFFSET`: the joint's position in its parent's frame, in file units.
    pub offset: [f64; 3],
    /// `CHANNELS`, in the order written (which is also the order of the values on a data
    /// line, and the order the rotations are multiplied in).
    pub channels: Vec<Channel>,
    /// The line of the `ROOT` / `JOINT` keyword.
    pub line: usize,
}

/// An `End Site`: a point with no channels at the end of a chain (head top, finger tip, toe
/// tip).
#[derive(Debug, Clone, PartialEq)]
pub struct BvhEndSite {
    /// Index of the joint it belongs to in [`BvhMotion::joints`].
    pub parent: usize,
    /// `OFFSET` in the parent joint's frame, file units.
    pub offset: [f64; 3],
    /// The line of the `End Site` keyword.
    pub line: usize,
}

/// A parsed BVH file.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhMotion {
    /// Every `ROOT` and `JOINT`, in the file's order (depth first: a parent before its
    /// children). A file may have several roots.
    pub joints: Vec<BvhJoint>,
    /// Every `End Site`, in the file's order.
    pub end_sites: Vec<BvhEndSite>,
    /// `Frame Time:` in seconds (positive).
    pub frame_time: f64,
    /// The `Frames:` count of the header. It may disagree with `frames.len()` (assimp's
    /// Boxing_Toes.bvh says 3069 and has 3070 data lines); see [`BvhMotion::frames_disagree`].
    pub declared_frames: usize,
    /// One entry per data line actually present, each with [`BvhMotion::channel_count`]
    /// values: the joints' channels in joint order, each joint's in its `CHANNELS` order.
    /// Positions in file units, rotations in degrees.
    pub frames: Vec<Vec<f64>>,
}

impl BvhMotion {
    /// The number of values on each data line (the sum of the `CHANNELS` counts).
    pub fn channel_count(&self) -> usize {
        self.joints.iter().map(|joint| joint.channels.len()).sum()
    }

    /// The number of frames actually present (data lines).
    pub fn frame_count(&self) -> usize {
        self.frames.len()
    }

    /// Whether the header's `Frames:` count differs from the number of data lines.
    pub fn frames_disagree(&self) -> bool {
        self.declared_frames != self.frames.len()
    }

    /// Whether a frame is a pose written by hand rather than captured: at least one rotation
    /// channel and every rotation a whole number of degrees. cgspeed's CMU conversion writes
    /// such a T-pose as its first data line (all rotations 0 but the thighs at about ±20°,
    /// with the root position of the next frame), which is not part of the capture: it can
    /// put the feet far below the floor (CMU 140_03: 0.77 m).
    pub fn is_synthetic_pose(&self, frame: usize) -> bool {
        let Some(values) = self.frames.get(frame) else {
            return false;
        };
        let channels = self.joints.iter().flat_map(|joint| joint.channels.iter());
        let mut rotations = channels
            .zip(values.iter())
            .filter(|(channel, _)| channel.is_rotation())
            .peekable();
        rotations.peek().is_some() && rotations.all(|(_, value)| value.fract() == 0.0)
    }

    /// The first captured frame: 1 if frame 0 is a synthetic pose
    /// ([`BvhMotion::is_synthetic_pose`]), else 0.
    pub fn first_captured_frame(&self) -> usize {
        usize::from(self.is_synthetic_pose(0))
    }

    /// The index of the joint of that name: an exact match first, else one that differs
    /// only in letter case.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints
            .iter()
            .position(|joint| joint.name == name)
            .or_else(|| {
                self.joints
                    .iter()
                    .position(|joint| joint.name.eq_ignore_ascii_case(name))
            })
    }

    /// The children of a joint (indices into [`BvhMotion::joints`]).
    pub fn children(&self, joint: usize) -> impl Iterator<Item = usize> + '_ {
        self.joints
            .iter()
            .enumerate()
            .filter(move |(_, child)| child.parent == Some(joint))
            .map(|(index, _)| index)
    }

    /// The End Sites of a joint (indices into [`BvhMotion::end_sites`]).
    pub fn end_sites_of(&self, joint: usize) -> impl Iterator<Item = usize> + '_ {
        self.end_sites
            .iter()
            .enumerate()
            .filter(move |(_, site)| site.parent == joint)
            .map(|(index, _)| index)
    }
}

/// Why a BVH text could not be read. Every variant names the 1-based line.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum BvhError {
    /// The text ends before the file is complete.
    #[error("line {line}: the file ends here, but {expected} was expected (truncated file?)")]
    Truncated { line: usize, expected: String },
    /// A keyword, brace or value other than the one the grammar needs.
    #[error("line {line}: expected {expected}, found `{found}`")]
    Unexpected {
        line: usize,
        expected: String,
        found: String,
    },
    /// A `CHANNELS` entry that is none of the six channels.
    #[error(
        "line {line}: unknown channel `{found}` (expected Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation; the CHANNELS count says {declared})"
    )]
    UnknownChannel {
        line: usize,
        found: String,
        declared: usize,
    },
    /// A number that parses but is infinite or NaN (`inf`, `nan`, `1e999`).
    #[error("line {line}: {what} is `{found}`, which is not a finite number")]
    NonFinite {
        line: usize,
        what: String,
        found: String,
    },
    /// A data line with more or fewer values than the hierarchy has channels.
    #[error(
        "line {line}: frame {frame} (0-based) has {found} values, expected {expected} (the sum of the CHANNELS counts)"
    )]
    WrongValueCount {
        line: usize,
        frame: usize,
        found: usize,
        expected: usize,
    },
}

/// Longest piece of the input quoted in a message.
const QUOTE_MAX: usize = 40;

fn quote(text: &str) -> String {
    if text.chars().count() <= QUOTE_MAX {
        text.to_string()
    } else {
        let mut short: String = text.chars().take(QUOTE_MAX).collect();
        short.push('…');
        short
    }
}

/// The lines of a text, each of `\r\n`, `\n` and `\r` ending one, numbered from 1.
fn numbered_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let mut rest = text;
    let mut number = 0;
    std::iter::from_fn(move || {
        if rest.is_empty() {
            return None;
        }
        number += 1;
        let bytes = rest.as_bytes();
        let end = bytes
            .iter()
            .position(|&b| b == b'\n' || b == b'\r')
            .unwrap_or(bytes.len());
        let line = rest.get(..end).unwrap_or("");
        let skip = match bytes.get(end) {
            Some(b'\r') if bytes.get(end + 1) == Some(&b'\n') => 2,
            Some(_) => 1,
            None => 0,
        };
        rest = rest.get(end + skip..).unwrap_or("");
        Some((number, line))
    })
}

/// The words of a line, with `{` and `}` always words of their own.
fn words(line: &str) -> Vec<&str> {
    let mut out = Vec::new();
    for piece in line.split_whitespace() {
        let mut start = 0;
        for (index, c) in piece.char_indices() {
            if c == '{' || c == '}' {
                if let Some(word) = piece.get(start..index)
                    && !word.is_empty()
                {
                    out.push(word);
                }
                if let Some(brace) = piece.get(index..index + 1) {
                    out.push(brace);
                }
                start = index + 1;
            }
        }
        if let Some(word) = piece.get(start..)
            && !word.is_empty()
        {
            out.push(word);
        }
    }
    out
}

/// A cursor over the words of the header, line by line.
struct Words<'a, I: Iterator<Item = (usize, &'a str)>> {
    lines: I,
    line: usize,
    current: std::vec::IntoIter<&'a str>,
}

impl<'a, I: Iterator<Item = (usize, &'a str)>> Words<'a, I> {
    fn new(lines: I) -> Self {
        Words {
            lines,
            line: 0,
            current: Vec::new().into_iter(),
        }
    }

    /// The next word and its line, or `None` at the end of the text.
    fn next(&mut self) -> Option<(usize, &'a str)> {
        loop {
            if let Some(word) = self.current.next() {
                return Some((self.line, word));
            }
            let (number, line) = self.lines.next()?;
            self.line = number;
            self.current = words(line).into_iter();
        }
    }

    /// The words left on the current line (consumed).
    fn rest_of_line(&mut self) -> Vec<&'a str> {
        self.current.by_ref().collect()
    }

    /// The next word, or a [`BvhError::Truncated`] that says what was expected.
    fn expect_any(&mut self, expected: &str) -> Result<(usize, &'a str), BvhError> {
        self.next().ok_or_else(|| BvhError::Truncated {
            line: self.line,
            expected: expected.to_string(),
        })
    }

    /// The next word, which must be `keyword` (any letter case).
    fn expect_keyword(&mut self, keyword: &str) -> Result<usize, BvhError> {
        let expected = format!("`{keyword}`");
        let (line, word) = self.expect_any(&expected)?;
        if word.eq_ignore_ascii_case(keyword) {
            Ok(line)
        } else {
            Err(BvhError::Unexpected {
                line,
                expected,
                found: quote(word),
            })
        }
    }

    fn expect_number(&mut self, what: &str) -> Result<f64, BvhError> {
        let (line, word) = self.expect_any(what)?;
        parse_number(line, word, what)
    }
}

fn parse_number(line: usize, word: &str, what: &str) -> Result<f64, BvhError> {
    parse_number_with(line, word, || what.to_string())
}

/// Parses a finite number; `what` (built only on error) says which value it is.
fn parse_number_with(
    line: usize,
    word: &str,
    what: impl FnOnce() -> String,
) -> Result<f64, BvhError> {
    match word.parse::<f64>() {
        Ok(value) if value.is_finite() => Ok(value),
        Ok(_) => Err(BvhError::NonFinite {
            line,
            what: what(),
            found: quote(word),
        }),
        Err(_) => Err(BvhError::Unexpected {
            line,
            expected: format!("a number for {}", what()),
            found: quote(word),
        }),
    }
}

fn parse_count(line: usize, word: &str, what: &str) -> Result<usize, BvhError> {
    word.parse::<usize>().map_err(|_| BvhError::Unexpected {
        line,
        expected: what.to_string(),
        found: quote(word),
    })
}

/// What is open while reading the hierarchy.
#[derive(Debug, Clone, Copy)]
enum Open {
    Joint { index: usize, has_offset: bool },
    EndSite { index: usize, has_offset: bool },
}

/// Reads a BVH file's text. See the module documentation for what is tolerated.
pub fn parse_bvh(text: &str) -> Result<BvhMotion, BvhError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut words = Words::new(numbered_lines(text));

    words.expect_keyword("HIERARCHY")?;

    let mut joints: Vec<BvhJoint> = Vec::new();
    let mut end_sites: Vec<BvhEndSite> = Vec::new();
    let mut stack: Vec<Open> = Vec::new();

    loop {
        let top = stack.last().copied();
        let expected = match top {
            None if joints.is_empty() => "`ROOT`",
            None => "`ROOT` or `MOTION`",
            Some(Open::Joint { .. }) => "`OFFSET`, `CHANNELS`, `JOINT`, `End Site` or `}`",
            Some(Open::EndSite { .. }) => "`OFFSET` or `}`",
        };
        let (line, word) = words.expect_any(expected)?;
        let is = |keyword: &str| word.eq_ignore_ascii_case(keyword);
        let unexpected = || BvhError::Unexpected {
            line,
            expected: expected.to_string(),
            found: quote(word),
        };
        match top {
            None => {
                if is("ROOT") {
                    let index = begin_joint(&mut words, &mut joints, line, None)?;
                    stack.push(Open::Joint {
                        index,
                        has_offset: false,
                    });
                } else if is("MOTION") && !joints.is_empty() {
                    break;
                } else {
                    return Err(unexpected());
                }
            }
            Some(Open::Joint { index, has_offset }) => {
                if is("OFFSET") {
                    if has_offset {
                        return Err(BvhError::Unexpected {
                            line,
                            expected: "one `OFFSET` per joint".to_string(),
                            found: "a second `OFFSET`".to_string(),
                        });
                    }
                    let offset = read_offset(&mut words)?;
                    if let Some(joint) = joints.get_mut(index) {
                        joint.offset = offset;
                    }
                    stack.pop();
                    stack.push(Open::Joint {
                        index,
                        has_offset: true,
                    });
                } else if is("CHANNELS") {
                    let channels = read_channels(&mut words)?;
                    if let Some(joint) = joints.get_mut(index) {
                        joint.channels.extend(channels);
                    }
                } else if is("JOINT") {
                    if !has_offset {
                        return Err(missing_offset(line, word));
                    }
                    let child = begin_joint(&mut words, &mut joints, line, Some(index))?;
                    stack.push(Open::Joint {
                        index: child,
                        has_offset: false,
                    });
                } else if is("End") {
                    if !has_offset {
                        return Err(missing_offset(line, word));
                    }
                    words.expect_keyword("Site")?;
                    // Anything else on the `End Site` line (some exporters name the site)
                    // is ignored, up to a `{`.
                    let rest = words.rest_of_line();
                    let brace_on_line = rest.contains(&"{");
                    if let Some(extra) = rest.iter().skip_while(|w| **w != "{").nth(1) {
                        return Err(BvhError::Unexpected {
                            line,
                            expected: "the end of the line after `{`".to_string(),
                            found: quote(extra),
                        });
                    }
                    if !brace_on_line {
                        words.expect_keyword("{")?;
                    }
                    end_sites.push(BvhEndSite {
                        parent: index,
                        offset: [0.0; 3],
                        line,
                    });
                    stack.push(Open::EndSite {
                        index: end_sites.len() - 1,
                        has_offset: false,
                    });
                } else if word == "}" {
                    if !has_offset {
                        return Err(missing_offset(line, word));
                    }
                    stack.pop();
                } else {
                    return Err(unexpected());
                }
            }
            Some(Open::EndSite { index, has_offset }) => {
                if is("OFFSET") && !has_offset {
                    let offset = read_offset(&mut words)?;
                    if let Some(site) = end_sites.get_mut(index) {
                        site.offset = offset;
                    }
                    stack.pop();
                    stack.push(Open::EndSite {
                        index,
                        has_offset: true,
                    });
                } else if word == "}" && has_offset {
                    stack.pop();
                } else if word == "}" {
                    return Err(missing_offset(line, word));
                } else {
                    return Err(BvhError::Unexpected {
                        line,
                        expected: if has_offset { "`}`" } else { "`OFFSET`" }.to_string(),
                        found: quote(word),
                    });
                }
            }
        }
    }

    // MOTION must end its line; then `Frames: N` and `Frame Time: T`, one per line.
    if let Some(extra) = words.rest_of_line().first() {
        return Err(BvhError::Unexpected {
            line: words.line,
            expected: "the end of the line after `MOTION`".to_string(),
            found: quote(extra),
        });
    }
    let mut lines = words.lines;
    let mut last_line = words.line;
    let mut next_line = |expected: &str| -> Result<(usize, &str), BvhError> {
        loop {
            match lines.next() {
                Some((number, line)) => {
                    last_line = number;
                    if !line.trim().is_empty() {
                        return Ok((number, line.trim()));
                    }
                }
                None => {
                    return Err(BvhError::Truncated {
                        line: last_line,
                        expected: expected.to_string(),
                    });
                }
            }
        }
    };

    let (line, text) = next_line("`Frames: N`")?;
    let value = labelled_value(text, &["frames"]).ok_or_else(|| BvhError::Unexpected {
        line,
        expected: "`Frames: N`".to_string(),
        found: quote(text),
    })?;
    let declared_frames = parse_count(line, value, "the number of frames after `Frames:`")?;

    let (line, text) = next_line("`Frame Time: SECONDS`")?;
    let value = labelled_value(text, &["frame", "time"]).ok_or_else(|| BvhError::Unexpected {
        line,
        expected: "`Frame Time: SECONDS`".to_string(),
        found: quote(text),
    })?;
    let frame_time = parse_number(line, value, "the frame time after `Frame Time:`")?;
    if frame_time <= 0.0 {
        return Err(BvhError::Unexpected {
            line,
            expected: "a positive frame time".to_string(),
            found: quote(value),
        });
    }

    let channel_count: usize = joints.iter().map(|joint| joint.channels.len()).sum();
    let mut frames: Vec<Vec<f64>> = Vec::new();
    for (line, text) in lines {
        let mut values = Vec::with_capacity(channel_count);
        let mut count = 0usize;
        for word in text.split_whitespace() {
            count += 1;
            if count <= channel_count {
                let frame = frames.len();
                values.push(parse_number_with(line, word, || {
                    format!("value {count} of frame {frame}")
                })?);
            }
        }
        if count == 0 {
            continue; // blank line
        }
        if count != channel_count {
            return Err(BvhError::WrongValueCount {
                line,
                frame: frames.len(),
                found: count,
                expected: channel_count,
            });
        }
        frames.push(values);
    }

    Ok(BvhMotion {
        joints,
        end_sites,
        frame_time,
        declared_frames,
        frames,
    })
}

fn missing_offset(line: usize, word: &str) -> BvhError {
    BvhError::Unexpected {
        line,
        expected: "`OFFSET` first".to_string(),
        found: quote(word),
    }
}

/// The value after a label such as `Frames:` or `Frame Time:` (label words in any case,
/// any spacing, the colon glued to the last word or not).
fn labelled_value<'t>(text: &'t str, label: &[&str]) -> Option<&'t str> {
    let mut rest = text.trim_start();
    for word in label {
        let head = rest.get(..word.len())?;
        if !head.eq_ignore_ascii_case(word) {
            return None;
        }
        rest = rest.get(word.len()..)?.trim_start();
    }
    let rest = rest.strip_prefix(':')?.trim();
    if rest.is_empty() || rest.split_whitespace().count() != 1 {
        return None;
    }
    Some(rest)
}

/// Reads the name after `ROOT` / `JOINT` and the `{` (same line or a later one) and adds
/// the joint.
fn begin_joint<'a, I: Iterator<Item = (usize, &'a str)>>(
    words: &mut Words<'a, I>,
    joints: &mut Vec<BvhJoint>,
    line: usize,
    parent: Option<usize>,
) -> Result<usize, BvhError> {
    let rest = words.rest_of_line();
    let name_words: Vec<&str> = rest.iter().copied().take_while(|w| *w != "{").collect();
    if name_words.is_empty() {
        return Err(BvhError::Unexpected {
            line,
            expected: "a joint name after `ROOT` / `JOINT`".to_string(),
            found: rest
                .first()
                .map_or("the end of the line", |w| w)
                .to_string(),
        });
    }
    let mut after_brace = rest.iter().skip_while(|w| **w != "{");
    let brace_on_line = after_brace.next().is_some();
    if let Some(extra) = after_brace.next() {
        return Err(BvhError::Unexpected {
            line,
            expected: "the end of the line after `{`".to_string(),
            found: quote(extra),
        });
    }
    if !brace_on_line {
        words.expect_keyword("{")?;
    }
    joints.push(BvhJoint {
        name: name_words.join(" "),
        parent,
        offset: [0.0; 3],
        channels: Vec::new(),
        line,
    });
    Ok(joints.len() - 1)
}

fn read_offset<'a, I: Iterator<Item = (usize, &'a str)>>(
    words: &mut Words<'a, I>,
) -> Result<[f64; 3], BvhError> {
    Ok([
        words.expect_number("the X of the OFFSET")?,
        words.expect_number("the Y of the OFFSET")?,
        words.expect_number("the Z of the OFFSET")?,
    ])
}

fn read_channels<'a, I: Iterator<Item = (usize, &'a str)>>(
    words: &mut Words<'a, I>,
) -> Result<Vec<Channel>, BvhError> {
    let what = "the number of channels after `CHANNELS`";
    let (line, word) = words.expect_any(what)?;
    let declared = parse_count(line, word, what)?;
    let mut channels = Vec::new();
    for _ in 0..declared {
        let (line, word) = words.expect_any("a channel name")?;
        match Channel::from_name(word) {
            Some(channel) => channels.push(channel),
            None => {
                return Err(BvhError::UnknownChannel {
                    line,
                    found: quote(word),
                    declared,
                });
            }
        }
    }
    Ok(channels)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;

    const SMALL: &str = "HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Spine
\t{
\t\tOFFSET 0 10 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 5 0
\t\t}
\t}
\tJOINT Leg
\t{
\t\tOFFSET 2 -8 0
\t\tCHANNELS 1 Xrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 -8 1
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.04
1 2 3 0 0 0 0 0 0 0
4 5 6 10 20 30 40 50 60 70.5
";

    #[test]
    fn reads_hierarchy_end_sites_and_frames() {
        let motion = parse_bvh(SMALL).unwrap();
        assert_eq!(motion.joints.len(), 3);
        assert_eq!(motion.joints[0].name, "Hips");
        assert_eq!(motion.joints[0].parent, None);
        assert_eq!(motion.joints[1].parent, Some(0));
        assert_eq!(motion.joints[2].parent, Some(0));
        assert_eq!(motion.joints[2].offset, [2.0, -8.0, 0.0]);
        assert_eq!(motion.joints[2].channels, vec![Channel::Xrotation]);
        assert_eq!(
            motion.joints[0].channels,
            vec![
                Channel::Xposition,
                Channel::Yposition,
                Channel::Zposition,
                Channel::Zrotation,
                Channel::Xrotation,
                Channel::Yrotation
            ]
        );
        assert_eq!(motion.end_sites.len(), 2);
        assert_eq!(motion.end_sites[0].parent, 1);
        assert_eq!(motion.end_sites[1].parent, 2);
        assert_eq!(motion.end_sites[1].offset, [0.0, -8.0, 1.0]);
        assert_eq!(motion.channel_count(), 10);
        assert_eq!(motion.frame_time, 0.04);
        assert_eq!(motion.declared_frames, 2);
        assert!(!motion.frames_disagree());
        assert_eq!(motion.frames.len(), 2);
        assert_eq!(motion.frames[1][9], 70.5);
        assert_eq!(motion.joint_index("spine"), Some(1));
        assert_eq!(motion.children(0).collect::<Vec<_>>(), vec![1, 2]);
        assert_eq!(motion.end_sites_of(2).collect::<Vec<_>>(), vec![1]);
        assert_eq!(motion.channel_value(1, 2, Channel::Xrotation), Some(70.5));
        assert_eq!(motion.channel_value(1, 0, Channel::Zposition), Some(6.0));
        assert!(motion.is_synthetic_pose(0));
        assert!(!motion.is_synthetic_pose(1) && !motion.is_synthetic_pose(2));
        assert_eq!(motion.first_captured_frame(), 1);
    }

    #[test]
    fn crlf_cr_and_mixed_line_endings_give_the_same_motion() {
        let reference = parse_bvh(SMALL).unwrap();
        let crlf = SMALL.replace('\n', "\r\n");
        // CRLF ends one line: even the joints' line numbers are the same.
        assert_eq!(parse_bvh(&crlf).unwrap(), reference);
        let cr = SMALL.replace('\n', "\r");
        assert_eq!(parse_bvh(&cr).unwrap(), reference);
        // Every other line CRLF, the rest LF (as in the CMU files), and a BOM.
        let mixed: String = std::iter::once("\u{feff}".to_string())
            .chain(SMALL.split('\n').enumerate().map(|(i, line)| {
                if i % 2 == 0 {
                    format!("{line}\r\n")
                } else {
                    format!("{line}\n")
                }
            }))
            .collect();
        assert_eq!(parse_bvh(&mixed).unwrap(), reference);
    }

    #[test]
    fn braces_on_the_keyword_line_spaces_and_letter_case() {
        let text = "hierarchy\nROOT Hips {\n  OFFSET 0 0 0\n  CHANNELS 3 XPOSITION yposition Zposition\n  JOINT Left Arm{\n    OFFSET 1 0 0\n    CHANNELS 3 Zrotation Yrotation Xrotation\n    End Site {\n      OFFSET 1 0 0 }\n  }\n}\nMotion\nFrames:1\nFrame   Time :   .5\n\n 1   2\t3  0 0 0 \n\n";
        let motion = parse_bvh(text).unwrap();
        assert_eq!(motion.joints.len(), 2);
        assert_eq!(motion.joints[1].name, "Left Arm");
        assert_eq!(motion.joints[1].parent, Some(0));
        assert_eq!(motion.end_sites.len(), 1);
        assert_eq!(motion.frame_time, 0.5);
        assert_eq!(motion.frames, vec![vec![1.0, 2.0, 3.0, 0.0, 0.0, 0.0]]);
    }

    #[test]
    fn a_frames_count_that_disagrees_keeps_the_lines_present() {
        let more = SMALL.replace("Frames: 2", "Frames: 1");
        let motion = parse_bvh(&more).unwrap();
        assert_eq!((motion.declared_frames, motion.frames.len()), (1, 2));
        assert!(motion.frames_disagree());
        let fewer = SMALL.replace("Frames: 2", "Frames: 5");
        let motion = parse_bvh(&fewer).unwrap();
        assert_eq!((motion.declared_frames, motion.frames.len()), (5, 2));
    }

    #[test]
    fn truncated_files_are_errors_that_name_the_line() {
        // Cut inside the hierarchy: after "Frames" and every earlier line.
        let lines: Vec<&str> = SMALL.lines().collect();
        for keep in 0..lines.len() - 3 {
            let text = lines[..keep].join("\n");
            let error = parse_bvh(&text).unwrap_err();
            match &error {
                BvhError::Truncated { line, .. } => assert!(*line <= keep, "{error}"),
                other => panic!("cut after {keep} lines: {other}"),
            }
            assert!(error.to_string().contains("truncated"), "{error}");
        }
        // Cut inside the last data line.
        let cut = SMALL.trim_end().trim_end_matches(" 70.5").to_string();
        let error = parse_bvh(&cut).unwrap_err();
        assert_eq!(
            error,
            BvhError::WrongValueCount {
                line: 29,
                frame: 1,
                found: 9,
                expected: 10
            }
        );
        assert_eq!(
            error.to_string(),
            "line 29: frame 1 (0-based) has 9 values, expected 10 (the sum of the CHANNELS counts)"
        );
        assert!(matches!(
            parse_bvh(""),
            Err(BvhError::Truncated { line: 0, .. })
        ));
    }

    #[test]
    fn bad_channels_numbers_and_structure_are_errors() {
        let unknown = SMALL.replace("CHANNELS 1 Xrotation", "CHANNELS 1 Wrotation");
        assert_eq!(
            parse_bvh(&unknown).unwrap_err(),
            BvhError::UnknownChannel {
                line: 18,
                found: "Wrotation".into(),
                declared: 1
            }
        );
        let too_few_names = SMALL.replace("CHANNELS 1 Xrotation", "CHANNELS 2 Xrotation");
        assert!(matches!(
            parse_bvh(&too_few_names).unwrap_err(),
            BvhError::UnknownChannel { line: 19, .. }
        ));
        let nan = SMALL.replace("4 5 6 10", "4 5 nan 10");
        let error = parse_bvh(&nan).unwrap_err();
        assert!(
            matches!(error, BvhError::NonFinite { line: 29, .. }),
            "{error}"
        );
        assert!(error.to_string().contains("value 3 of frame 1"), "{error}");
        let huge = SMALL.replace("OFFSET 2 -8 0", "OFFSET 2 -8e999 0");
        assert!(matches!(
            parse_bvh(&huge).unwrap_err(),
            BvhError::NonFinite { line: 17, .. }
        ));
        let word = SMALL.replace("4 5 6 10", "4 5 six 10");
        assert!(matches!(
            parse_bvh(&word).unwrap_err(),
            BvhError::Unexpected { line: 29, .. }
        ));
        let too_many = SMALL.replace("0 0 0 0 0 0 0\n", "0 0 0 0 0 0 0 0\n");
        assert!(matches!(
            parse_bvh(&too_many).unwrap_err(),
            BvhError::WrongValueCount {
                line: 28,
                found: 11,
                ..
            }
        ));
        let no_header = SMALL.replace("HIERARCHY", "HIERARCHIE");
        assert!(matches!(
            parse_bvh(&no_header).unwrap_err(),
            BvhError::Unexpected { line: 1, .. }
        ));
        let unclosed = SMALL.replace("}\nMOTION", "MOTION");
        assert!(matches!(
            parse_bvh(&unclosed).unwrap_err(),
            BvhError::Unexpected { line: 24, .. }
        ));
        let zero_time = SMALL.replace("Frame Time: 0.04", "Frame Time: 0");
        assert!(matches!(
            parse_bvh(&zero_time).unwrap_err(),
            BvhError::Unexpected { line: 27, .. }
        ));
        let no_offset = SMALL.replace("\t\tOFFSET 0 10 0\n", "");
        assert!(parse_bvh(&no_offset).is_err());
        let no_name = SMALL.replace("JOINT Leg", "JOINT");
        assert!(matches!(
            parse_bvh(&no_name).unwrap_err(),
            BvhError::Unexpected { line: 15, .. }
        ));
    }

    #[test]
    fn long_garbage_is_quoted_short() {
        let garbage = format!("HIERARCHY\n{}\n", "x".repeat(10_000));
        let message = parse_bvh(&garbage).unwrap_err().to_string();
        assert!(message.len() < 200, "{message}");
        assert!(!message.contains('\n'));
    }
}
