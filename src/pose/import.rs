//! 2D detections made by other programs, read into the project's `detections` (spec "2D
//! detections"): a folder of OpenPose JSON files (one per frame, `people[].pose_keypoints_2d`
//! in the BODY_25 or BODY_25B layout, as OpenPose and Pose2Sim write them), and COCO-style
//! keypoint results (a list of `{image_id, keypoints: [x, y, v] × 17, score}`, as COCO
//! detectors and MediaPipe exports in that layout write them).
//!
//! A frame may hold several people. The actor's person is the one nearest the actor's clicks
//! where there are any, then followed from frame to frame (the nearest to the person chosen
//! in the frame before); with no clicks at all it starts from the tallest person of the first
//! frame.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::Point2;
use thiserror::Error;

use crate::body::Joint;
use crate::project::Project;
use crate::project::types::{Detections, ExtraFields};

/// The keypoint layouts read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeypointLayout {
    /// OpenPose's default body model (MidHip at 8).
    Body25,
    /// OpenPose's BODY_25B (Pose2Sim's default; Neck at 17, Head at 18).
    Body25B,
    /// COCO's 17 keypoints.
    Coco17,
}

impl KeypointLayout {
    /// The name written as the detections' `source`.
    pub const fn source_name(self) -> &'static str {
        match self {
            KeypointLayout::Body25 => "openpose-body25",
            KeypointLayout::Body25B => "openpose-body25b",
            KeypointLayout::Coco17 => "coco17",
        }
    }

    fn keypoint_count(self) -> usize {
        match self {
            KeypointLayout::Body25 | KeypointLayout::Body25B => 25,
            KeypointLayout::Coco17 => 17,
        }
    }

    /// The keypoints a joint of the skeleton is the mean of.
    fn keypoints_of(self, joint: Joint) -> &'static [usize] {
        use Joint::*;
        match self {
            KeypointLayout::Body25 => match joint {
                Pelvis => &[8],
                LeftHip => &[12],
                RightHip => &[9],
                LeftKnee => &[13],
                RightKnee => &[10],
                LeftAnkle => &[14],
                RightAnkle => &[11],
                LeftShoulder => &[5],
                RightShoulder => &[2],
                LeftElbow => &[6],
                RightElbow => &[3],
                LeftWrist => &[7],
                RightWrist => &[4],
                // The head's centre: between the ears.
                Head => &[17, 18],
                Neck => &[1],
                LeftToe => &[19],
                RightToe => &[22],
                LeftHand | RightHand => &[],
            },
            KeypointLayout::Body25B => match joint {
                Pelvis => &[11, 12],
                LeftHip => &[11],
                RightHip => &[12],
                LeftKnee => &[13],
                RightKnee => &[14],
                LeftAnkle => &[15],
                RightAnkle => &[16],
                LeftShoulder => &[5],
                RightShoulder => &[6],
                LeftElbow => &[7],
                RightElbow => &[8],
                LeftWrist => &[9],
                RightWrist => &[10],
                Head => &[18],
                Neck => &[17],
                LeftToe => &[19],
                RightToe => &[22],
                LeftHand | RightHand => &[],
            },
            KeypointLayout::Coco17 => match joint {
                Pelvis => &[11, 12],
                LeftHip => &[11],
                RightHip => &[12],
                LeftKnee => &[13],
                RightKnee => &[14],
                LeftAnkle => &[15],
                RightAnkle => &[16],
                LeftShoulder => &[5],
                RightShoulder => &[6],
                LeftElbow => &[7],
                RightElbow => &[8],
                LeftWrist => &[9],
                RightWrist => &[10],
                Head => &[3, 4],
                Neck => &[5, 6],
                LeftToe | RightToe | LeftHand | RightHand => &[],
            },
        }
    }
}

/// Why detections could not be read.
#[derive(Debug, Error)]
pub enum ImportError {
    #[error("{path}: cannot read: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not JSON of the expected layout: {reason}")]
    Malformed { path: PathBuf, reason: String },
    #[error("{path}: no keypoint files (*.json) in the folder")]
    Empty { path: PathBuf },
    #[error("actor {actor:?} is not listed in the project's actors")]
    UnknownActor { actor: String },
}

/// One person's keypoints in one frame: (x, y, confidence) per keypoint.
type Person = Vec<[f64; 3]>;

/// A person's joints in the skeleton's terms: (position, confidence) per joint.
type PersonJoints = [Option<(Point2<f64>, f64)>; Joint::COUNT];

/// The people of each frame, as a program found them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DetectedFrames {
    pub layout: Option<KeypointLayout>,
    pub frames: BTreeMap<u64, Vec<Person>>,
}

/// Reads a folder of OpenPose JSON files; the frame of each file is the last number in its
/// name (`cam01.0012.json`, `clip_000000000012_keypoints.json`), plus `frame_offset`. The
/// layout is `layout`, or, when `None`, told apart from the files (BODY_25 has its MidHip
/// between the two hips at 8, where BODY_25B has the right elbow).
pub fn read_openpose_folder(
    folder: &Path,
    layout: Option<KeypointLayout>,
    frame_offset: i64,
) -> Result<DetectedFrames, ImportError> {
    let entries = std::fs::read_dir(folder).map_err(|e| ImportError::Read {
        path: folder.to_path_buf(),
        source: e,
    })?;
    let mut files: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("json"))
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(ImportError::Empty {
            path: folder.to_path_buf(),
        });
    }
    let mut frames = BTreeMap::new();
    for (index, path) in files.iter().enumerate() {
        let number = path
            .file_stem()
            .and_then(|s| last_number(&s.to_string_lossy()))
            .unwrap_or(index as u64) as i64
            + frame_offset;
        if number < 0 {
            continue;
        }
        let text = std::fs::read_to_string(path).map_err(|e| ImportError::Read {
            path: path.clone(),
            source: e,
        })?;
        let malformed = |reason: String| ImportError::Malformed {
            path: path.clone(),
            reason,
        };
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| malformed(e.to_string()))?;
        let people = value
            .get("people")
            .and_then(|p| p.as_array())
            .ok_or_else(|| malformed("no \"people\" list".into()))?;
        let mut found = Vec::new();
        for person in people {
            let Some(values) = person.get("pose_keypoints_2d").and_then(|k| k.as_array()) else {
                continue;
            };
            let numbers: Vec<f64> = values
                .iter()
                .filter_map(serde_json::Value::as_f64)
                .collect();
            if numbers.len() != values.len() || numbers.len() != 75 {
                return Err(malformed(format!(
                    "pose_keypoints_2d has {} values, not the 75 of 25 keypoints",
                    values.len()
                )));
            }
            found.push(
                numbers
                    .chunks_exact(3)
                    .map(|c| [c[0], c[1], c[2]])
                    .collect(),
            );
        }
        frames.insert(number as u64, found);
    }
    let layout = layout.unwrap_or_else(|| detect_openpose_layout(&frames));
    Ok(DetectedFrames {
        layout: Some(layout),
        frames,
    })
}

/// Reads COCO-style keypoint results: a list of `{image_id, keypoints, score}` (or an object
/// with such a list under `annotations`); the frame is `image_id` plus `frame_offset`.
pub fn read_coco_results(path: &Path, frame_offset: i64) -> Result<DetectedFrames, ImportError> {
    let text = std::fs::read_to_string(path).map_err(|e| ImportError::Read {
        path: path.to_path_buf(),
        source: e,
    })?;
    let malformed = |reason: String| ImportError::Malformed {
        path: path.to_path_buf(),
        reason,
    };
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| malformed(e.to_string()))?;
    let list = value
        .as_array()
        .or_else(|| value.get("annotations").and_then(|a| a.as_array()))
        .ok_or_else(|| malformed("neither a list of results nor an \"annotations\" list".into()))?;
    let mut frames: BTreeMap<u64, Vec<Person>> = BTreeMap::new();
    for (index, entry) in list.iter().enumerate() {
        let frame = entry
            .get("image_id")
            .and_then(serde_json::Value::as_i64)
            .ok_or_else(|| malformed(format!("entry {index} has no integer image_id")))?
            + frame_offset;
        let values = entry
            .get("keypoints")
            .and_then(|k| k.as_array())
            .ok_or_else(|| malformed(format!("entry {index} has no keypoints")))?;
        let numbers: Vec<f64> = values
            .iter()
            .filter_map(serde_json::Value::as_f64)
            .collect();
        if numbers.len() != 51 {
            return Err(malformed(format!(
                "entry {index}: {} keypoint values, not the 51 of COCO's 17",
                values.len()
            )));
        }
        if frame < 0 {
            continue;
        }
        // COCO's visibility flag (0, 1, 2) as a confidence: 0 unseen, else the score.
        let score = entry
            .get("score")
            .and_then(serde_json::Value::as_f64)
            .unwrap_or(1.0)
            .clamp(0.0, 1.0);
        let person = numbers
            .chunks_exact(3)
            .map(|c| {
                let confidence = if c[2] > 0.0 { score.max(0.05) } else { 0.0 };
                [c[0], c[1], confidence]
            })
            .collect();
        frames.entry(frame as u64).or_default().push(person);
    }
    Ok(DetectedFrames {
        layout: Some(KeypointLayout::Coco17),
        frames,
    })
}

fn last_number(text: &str) -> Option<u64> {
    let digits: Vec<&str> = text
        .split(|c: char| !c.is_ascii_digit())
        .filter(|s| !s.is_empty())
        .collect();
    digits.last()?.parse().ok()
}

/// BODY_25 puts its MidHip (8) between the hips (9, 12); BODY_25B puts the right elbow there.
fn detect_openpose_layout(frames: &BTreeMap<u64, Vec<Person>>) -> KeypointLayout {
    let (mut between, mut checked) = (0, 0);
    for person in frames.values().flatten() {
        let (m, r, l) = (person[8], person[9], person[12]);
        if m[2] <= 0.0 || r[2] <= 0.0 || l[2] <= 0.0 {
            continue;
        }
        checked += 1;
        let mid = [(r[0] + l[0]) / 2.0, (r[1] + l[1]) / 2.0];
        let width = (r[0] - l[0]).hypot(r[1] - l[1]).max(1.0);
        if (m[0] - mid[0]).hypot(m[1] - mid[1]) < 0.5 * width {
            between += 1;
        }
    }
    if checked > 0 && 2 * between > checked {
        KeypointLayout::Body25
    } else {
        KeypointLayout::Body25B
    }
}

/// A person's joints in the skeleton's terms: (position, confidence) per joint, where its
/// keypoints were found.
fn joints_of(
    person: &Person,
    layout: KeypointLayout,
) -> [Option<(Point2<f64>, f64)>; Joint::COUNT] {
    std::array::from_fn(|j| {
        let of = layout.keypoints_of(Joint::ALL[j]);
        if of.is_empty() {
            return None;
        }
        let mut sum = Point2::origin().coords;
        let mut confidence = f64::INFINITY;
        for &k in of {
            let [x, y, c] = *person.get(k)?;
            if c <= 0.0 || !x.is_finite() || !y.is_finite() {
                return None;
            }
            sum += nalgebra::Vector2::new(x, y);
            confidence = confidence.min(c);
        }
        Some((
            Point2::from(sum / of.len() as f64),
            confidence.clamp(0.0, 1.0),
        ))
    })
}

/// The mean distance between two sets of joints, over the joints both have.
fn distance(a: &PersonJoints, b: &[Option<Point2<f64>>; Joint::COUNT]) -> Option<f64> {
    let pairs: Vec<f64> = a
        .iter()
        .zip(b)
        .filter_map(|(a, b)| Some((a.as_ref()?.0 - (*b)?).norm()))
        .collect();
    (pairs.len() >= 3).then(|| pairs.iter().sum::<f64>() / pairs.len() as f64)
}

/// The actor's person in every frame of `detected`, as the project's detections (see the
/// module doc for how the person is chosen); frames without a person near enough are left
/// out.
pub fn detections_for_actor(
    project: &Project,
    actor_id: &str,
    view: Option<&str>,
    detected: &DetectedFrames,
) -> Result<Detections, ImportError> {
    if project.actor(actor_id).is_none() {
        return Err(ImportError::UnknownActor {
            actor: actor_id.to_owned(),
        });
    }
    let layout = detected.layout.unwrap_or(KeypointLayout::Body25);
    let view_id = view.unwrap_or(crate::project::types::MAIN_VIEW);
    let clicks: BTreeMap<u64, [Option<Point2<f64>>; Joint::COUNT]> = project
        .keyframes
        .iter()
        .filter(|k| k.view_id() == view_id)
        .filter_map(|k| {
            let marks = k.actors.get(actor_id)?;
            let mut points = [None; Joint::COUNT];
            for (joint, _, px) in marks.clicked_joints() {
                points[joint.index()] = Some(Point2::new(px[0], px[1]));
            }
            Some((k.frame, points))
        })
        .collect();
    let mut previous: Option<[Option<Point2<f64>>; Joint::COUNT]> = None;
    let mut frames = BTreeMap::new();
    for (&frame, people) in &detected.frames {
        let candidates: Vec<PersonJoints> = people
            .iter()
            .filter(|p| p.len() == layout.keypoint_count())
            .map(|p| joints_of(p, layout))
            .collect();
        let reference = clicks.get(&frame).copied().or(previous);
        let chosen = match reference {
            Some(reference) => candidates
                .iter()
                .filter_map(|c| Some((distance(c, &reference)?, c)))
                .min_by(|a, b| a.0.total_cmp(&b.0))
                // Nearer than the body's own size, or it is someone else.
                .filter(|(d, c)| *d < 0.5 * height_of(c).max(50.0))
                .map(|(_, c)| *c),
            None => candidates
                .iter()
                .max_by(|a, b| height_of(a).total_cmp(&height_of(b)))
                .copied(),
        };
        let Some(person) = chosen else { continue };
        previous = Some(std::array::from_fn(|j| person[j].map(|(p, _)| p)));
        let joints: BTreeMap<String, [f64; 3]> = Joint::ALL
            .iter()
            .zip(person.iter())
            .filter_map(|(joint, found)| {
                let (p, c) = (*found)?;
                Some((
                    joint.name().to_owned(),
                    [round2(p.x), round2(p.y), round3(c)],
                ))
            })
            .collect();
        if !joints.is_empty() {
            frames.insert(frame.to_string(), joints);
        }
    }
    Ok(Detections {
        actor: actor_id.to_owned(),
        view: view
            .filter(|v| *v != crate::project::types::MAIN_VIEW)
            .map(str::to_owned),
        source: Some(layout.source_name().to_owned()),
        frames,
        extra: ExtraFields::new(),
    })
}

fn height_of(joints: &PersonJoints) -> f64 {
    let ys: Vec<f64> = joints.iter().flatten().map(|(p, _)| p.y).collect();
    let low = ys.iter().copied().fold(f64::INFINITY, f64::min);
    let high = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if high > low { high - low } else { 0.0 }
}

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// Puts `detections` in the project, replacing the ones of the same actor, view and source.
pub fn add_detections(project: &mut Project, detections: Detections) {
    project.detections.retain(|d| {
        !(d.actor == detections.actor
            && d.view_id() == detections.view_id()
            && d.source == detections.source)
    });
    project.detections.push(detections);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A standing person in BODY_25: MidHip (8) between the hips (9, 12).
    fn body25_person() -> Person {
        let mut p = vec![[0.0, 0.0, 0.0]; 25];
        p[8] = [100.0, 200.0, 0.9];
        p[9] = [90.0, 200.0, 0.9];
        p[12] = [110.0, 200.0, 0.9];
        p[1] = [100.0, 120.0, 0.9];
        p[10] = [90.0, 260.0, 0.8];
        p[13] = [110.0, 260.0, 0.8];
        p
    }

    #[test]
    fn the_layout_is_told_apart_and_coco_results_are_read() {
        let frames: BTreeMap<u64, Vec<Person>> = [(0, vec![body25_person()])].into();
        assert_eq!(detect_openpose_layout(&frames), KeypointLayout::Body25);
        // In BODY_25B, 8 is the right elbow, far from the hips.
        let mut b = body25_person();
        b[8] = [40.0, 150.0, 0.9];
        let frames: BTreeMap<u64, Vec<Person>> = [(0, vec![b])].into();
        assert_eq!(detect_openpose_layout(&frames), KeypointLayout::Body25B);
        let joints = joints_of(&body25_person(), KeypointLayout::Body25);
        assert_eq!(
            joints[Joint::Pelvis.index()].map(|j| j.0),
            Some(Point2::new(100.0, 200.0))
        );
        assert_eq!(
            joints[Joint::LeftKnee.index()].map(|j| j.0),
            Some(Point2::new(110.0, 260.0))
        );
        assert!(
            joints[Joint::Head.index()].is_none(),
            "no ears found: no head"
        );

        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let file = dir.path().join("results.json");
        let keypoints: Vec<f64> = (0..17)
            .flat_map(|k| [k as f64, 2.0 * k as f64, 2.0])
            .collect();
        let text = serde_json::json!([{ "image_id": 4, "keypoints": keypoints, "score": 0.8 }]);
        std::fs::write(&file, text.to_string()).unwrap_or_else(|e| panic!("{e}"));
        let read = read_coco_results(&file, 1).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(read.frames.keys().copied().collect::<Vec<_>>(), [5]);
        assert_eq!(read.frames[&5][0][13], [13.0, 26.0, 0.8]);
        std::fs::write(&file, b"[{\"image_id\": 1, \"keypoints\": [1, 2, 3]}]")
            .unwrap_or_else(|e| panic!("{e}"));
        let error = read_coco_results(&file, 0)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            error.contains("results.json") && error.contains("51"),
            "{error}"
        );
    }

    #[test]
    fn the_frame_is_the_last_number_of_the_name() {
        assert_eq!(last_number("cam01.0012"), Some(12));
        assert_eq!(last_number("clip_000000000007_keypoints"), Some(7));
        assert_eq!(last_number("no digits"), None);
    }
}
