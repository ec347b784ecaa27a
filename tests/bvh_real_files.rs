//! The BVH reader on real motion capture: every take of the shared data's `bvh` folder (CMU
//! in both cgspeed namings, the bvh11 copy rescaled to metres, assimp's Boxing_Toes; see that
//! folder's SOURCE.md) parses with the frame and joint counts SOURCE.md gives, its unit is
//! detected, and mapped to our skeleton it is a plausible human: stature 1.3–2.0 m, rigid
//! limbs over the whole take, the performer's left on the performer's left, feet on the
//! floor. The full takes are checked where the shared data is here (`MOCAP_SHARED_DATA`),
//! skipped with a note elsewhere; the bundled copies in `tests/data/bvh` (`cmu_02_03.bvh`
//! whole, the first 300 frames of three others, each kept for a quirk; credited in its
//! SOURCE.md) are always checked. Finally random mutations and truncations of a copy never
//! make the reader panic.
//!
//! `cargo test --release --test bvh_real_files -- --nocapture` prints one line per file.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code: a failed unwrap is a failed test

use std::path::{Path, PathBuf};

use mocap_annotator::body::Joint;
use mocap_annotator::bvh::{
    BvhMotion, CMU_UNIT_M, Channel, NamingScheme, SkeletonMapping, parse_bvh, skeleton_positions,
};
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;

const BUNDLED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bvh/cmu_02_03.bvh");

mod support;

/// What SOURCE.md says about a file.
struct Expected {
    file: &'static str,
    frames: usize,
    declared: usize,
    joints: usize,
    end_sites: usize,
    channels: usize,
    unit_m: f64,
    scheme: NamingScheme,
}

const fn cmu(file: &'static str, frames: usize, scheme: NamingScheme) -> Expected {
    Expected {
        file,
        frames,
        declared: frames,
        joints: 31,
        end_sites: 7,
        channels: 96,
        unit_m: CMU_UNIT_M,
        scheme,
    }
}

const MB: NamingScheme = NamingScheme::CmuMotionBuilder;
const MAX: NamingScheme = NamingScheme::CmuThreeDsMax;

const EXPECTED: [Expected; 11] = [
    Expected {
        file: "assimp_Boxing_Toes.bvh",
        frames: 3070,
        declared: 3069,
        joints: 21,
        end_sites: 5,
        channels: 66,
        unit_m: 0.01,
        scheme: NamingScheme::HipsAbChest,
    },
    cmu("cmu_01_01.bvh", 2752, MB),
    cmu("cmu_01_03.bvh", 4511, MB),
    cmu("cmu_02_03.bvh", 174, MB),
    cmu("cmu_10_06.bvh", 573, MB),
    cmu("cmu_115_06.bvh", 358, MB),
    cmu("cmu_124_01.bvh", 644, MB),
    cmu("cmu_131_01.bvh", 994, MAX),
    cmu("cmu_131_03.bvh", 1102, MAX),
    cmu("cmu_140_03.bvh", 1024, MB),
    Expected {
        unit_m: 1.0,
        ..cmu("cmu_scaled_131_01.bvh", 995, MAX)
    },
];

/// The segments that are one BVH bone (or a chain through zero-offset joints), so rigid.
const RIGID: [(Joint, Joint, &str); 12] = [
    (Joint::LeftHip, Joint::LeftKnee, "left thigh"),
    (Joint::RightHip, Joint::RightKnee, "right thigh"),
    (Joint::LeftKnee, Joint::LeftAnkle, "left shank"),
    (Joint::RightKnee, Joint::RightAnkle, "right shank"),
    (Joint::LeftAnkle, Joint::LeftToe, "left foot"),
    (Joint::RightAnkle, Joint::RightToe, "right foot"),
    (Joint::LeftShoulder, Joint::LeftElbow, "left upper arm"),
    (Joint::RightShoulder, Joint::RightElbow, "right upper arm"),
    (Joint::LeftElbow, Joint::LeftWrist, "left forearm"),
    (Joint::RightElbow, Joint::RightWrist, "right forearm"),
    (Joint::LeftWrist, Joint::LeftHand, "left hand"),
    (Joint::RightWrist, Joint::RightHand, "right hand"),
];

/// The performer's forward (from the feet: ankle to toe) and right, from joints only (so
/// independent of which side is called left): right = forward × body-up, where body-up goes
/// from the pelvis to the neck, and forward is made perpendicular to body-up.
fn forward_and_right(joints: &[Point3<f64>; 19]) -> (Vector3<f64>, Vector3<f64>) {
    let at = |joint: Joint| joints[joint.index()];
    let up = (at(Joint::Neck) - at(Joint::Pelvis)).normalize();
    let feet =
        (at(Joint::LeftToe) - at(Joint::LeftAnkle)) + (at(Joint::RightToe) - at(Joint::RightAnkle));
    let forward = (feet - up * feet.dot(&up)).normalize();
    (forward, forward.cross(&up))
}

fn left_is_left(joints: &[Point3<f64>; 19]) -> bool {
    let at = |joint: Joint| joints[joint.index()];
    let (_, right) = forward_and_right(joints);
    (at(Joint::LeftHip) - at(Joint::RightHip)).dot(&right) < 0.0
        && (at(Joint::LeftShoulder) - at(Joint::RightShoulder)).dot(&right) < 0.0
}

/// The heading of a horizontal direction in the world, degrees from +X towards +Y.
fn heading_deg(direction: &Vector3<f64>) -> f64 {
    direction.y.atan2(direction.x).to_degrees()
}

/// Checks one parsed file and prints a line about it.
fn check_take(name: &str, motion: &BvhMotion, expected: Option<&Expected>) {
    if let Some(expected) = expected {
        assert_eq!(motion.frames.len(), expected.frames, "{name}: data lines");
        assert_eq!(motion.declared_frames, expected.declared, "{name}: Frames:");
        assert_eq!(motion.joints.len(), expected.joints, "{name}: joints");
        assert_eq!(
            motion.end_sites.len(),
            expected.end_sites,
            "{name}: End Sites"
        );
        assert_eq!(
            motion.channel_count(),
            expected.channels,
            "{name}: channels"
        );
    }
    assert!(motion.frames.len() > 1, "{name}: no frames");

    let mapping = SkeletonMapping::detect(motion).unwrap_or_else(|e| panic!("{name}: {e}"));
    if let Some(expected) = expected {
        assert_eq!(mapping.scheme, expected.scheme, "{name}");
        assert_eq!(mapping.detected_unit_m, Some(expected.unit_m), "{name}");
    }
    let stature_m = mapping.rest_stature_units * mapping.unit_m;
    assert!(
        (1.3..=2.0).contains(&stature_m),
        "{name}: rest-pose stature {stature_m:.3} m"
    );

    let first_real = motion.first_captured_frame();
    let all: Vec<[Point3<f64>; 19]> = (0..motion.frames.len())
        .map(|frame| mapping.positions(motion, frame).unwrap())
        .collect();
    assert_eq!(
        skeleton_positions(motion, first_real).unwrap(),
        all[first_real]
    );

    // Rigid limbs: every bone length the same in every frame, to 1e-9 m. The hand (the End
    // Site of the CMU finger joint, which bends) is rigid over the captured frames only: the
    // synthetic T-pose line has the finger joint at 0° where the capture holds it at a
    // constant angle, which moves the End Site by about 0.13 mm.
    let length = |joints: &[Point3<f64>; 19], a: Joint, b: Joint| {
        (joints[a.index()] - joints[b.index()]).norm()
    };
    for (a, b, what) in RIGID {
        let from = if b == Joint::LeftHand || b == Joint::RightHand {
            first_real
        } else {
            0
        };
        let reference = length(&all[from], a, b);
        assert!(reference > 0.02, "{name}: {what} is {reference} m long");
        let worst = all[from..]
            .iter()
            .map(|joints| (length(joints, a, b) - reference).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "{name}: {what} changes by {worst:e} m");
    }
    let hip_width: Vec<f64> = all
        .iter()
        .map(|j| length(j, Joint::LeftHip, Joint::RightHip))
        .collect();
    let hip_width_change = hip_width
        .iter()
        .map(|w| (w - hip_width[0]).abs())
        .fold(0.0, f64::max);

    // Left and right: in the first real frame, and (reported) over the whole take.
    assert!(
        left_is_left(&all[first_real]),
        "{name}: frame {first_real}: the left hip or shoulder is on the performer's right"
    );
    let left_ok = all[first_real..]
        .iter()
        .filter(|joints| left_is_left(joints))
        .count() as f64
        / (all.len() - first_real) as f64;
    let rest = mapping.positions_in_pose(&motion.rest_pose()).unwrap();
    assert!(
        left_is_left(&rest),
        "{name}: rest pose: left and right swapped"
    );
    let (rest_forward, _) = forward_and_right(&rest);
    let (first_forward, _) = forward_and_right(&all[first_real]);

    // Feet on the floor: the floor inferred as the 5th percentile over the take of the
    // lowest ankle or toe joint is near world Z = 0, and no frame's feet are far below it.
    let feet = [
        Joint::LeftAnkle,
        Joint::RightAnkle,
        Joint::LeftToe,
        Joint::RightToe,
    ];
    let mut lowest: Vec<f64> = all[first_real..]
        .iter()
        .map(|joints| {
            feet.iter()
                .map(|f| joints[f.index()].z)
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    lowest.sort_by(f64::total_cmp);
    let floor = lowest[lowest.len() / 20];
    let minimum = lowest[0];
    assert!(
        (-0.05..=0.15).contains(&floor),
        "{name}: the feet's floor is at {floor:.3} m"
    );
    assert!(
        floor - minimum < 0.15,
        "{name}: a foot goes {:.3} m below the floor",
        floor - minimum
    );

    println!(
        "{name}: {} frames (header {}), {} joints, {} End Sites, {} channels, {}, \
         unit {} m, rest stature {:.3} units = {:.3} m, facing {:.0}° in the rest pose \
         and {:.0}° in frame {first_real} (heading from +X to +Y), left on the left in \
         {:.1} % of frames, feet floor {:.3} m, lowest {:.3} m, hip width {:.3} m \
         (changes by {:.1e} m), pelvis {:.3} m below the root in the rest pose",
        motion.frames.len(),
        motion.declared_frames,
        motion.joints.len(),
        motion.end_sites.len(),
        motion.channel_count(),
        mapping.scheme.description(),
        mapping.unit_m,
        mapping.rest_stature_units,
        stature_m,
        heading_deg(&rest_forward),
        heading_deg(&first_forward),
        100.0 * left_ok,
        floor,
        minimum,
        hip_width[0],
        hip_width_change,
        (motion.rest_pose().joints[0].y * mapping.unit_m) - rest[Joint::Pelvis.index()].z,
    );
}

fn bvh_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| {
            path.extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("bvh"))
        })
        .collect();
    files.sort();
    files
}

#[test]
fn every_shared_bvh_file_parses_and_maps_to_a_plausible_skeleton() {
    let Some(dir) = support::shared_data("bvh", "every shared BVH take") else {
        return;
    };
    let files = bvh_files(&dir);
    for expected in &EXPECTED {
        assert!(
            files
                .iter()
                .any(|f| f.file_name().unwrap() == expected.file),
            "{} is missing from {}",
            expected.file,
            dir.display()
        );
    }
    let mut mappings_printed = std::collections::HashSet::new();
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let text = std::fs::read_to_string(path).unwrap();
        let motion = parse_bvh(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        let expected = EXPECTED.iter().find(|e| e.file == name);
        if expected.is_none() {
            println!("note: {name} is not in the table of expected counts; generic checks only");
        }
        check_take(&name, &motion, expected);
        let mapping = SkeletonMapping::detect(&motion).unwrap();
        let key = format!(
            "{:?} {}",
            mapping.scheme,
            mapping.describe(&motion, Joint::LeftHand)
        );
        if mappings_printed.insert(key) {
            let table: Vec<String> = Joint::ALL
                .iter()
                .map(|&joint| format!("{joint} = {}", mapping.describe(&motion, joint)))
                .collect();
            println!("  mapping ({name}): {}", table.join("; "));
        }
    }
}

#[test]
fn the_bundled_cmu_02_03_copy_parses_and_maps() {
    let text = std::fs::read_to_string(BUNDLED).unwrap();
    // The quirks SOURCE.md lists: CRLF except 4 bare LF, the first data line a T-pose.
    assert_eq!(text.len(), 135_012);
    assert_eq!(text.matches("\r\n").count(), 357);
    assert_eq!(text.matches('\n').count(), 361);
    let motion = parse_bvh(&text).unwrap();
    assert!(motion.is_synthetic_pose(0) && !motion.is_synthetic_pose(1));
    assert_eq!(
        motion.channel_value(
            0,
            motion.joint_index("LeftUpLeg").unwrap(),
            Channel::Zrotation
        ),
        Some(-21.0)
    );
    check_take("tests/data/bvh/cmu_02_03.bvh", &motion, Some(&EXPECTED[3]));
    // The same text with LF only, or CR only, gives the same motion.
    assert_eq!(parse_bvh(&text.replace("\r\n", "\n")).unwrap(), motion);
    assert_eq!(
        parse_bvh(&text.replace("\r\n", "\n").replace('\n', "\r")).unwrap(),
        motion
    );
}

/// The bundled first 300 frames of three takes, each kept for a quirk: the boxing take's
/// header that counts one frame less than its data lines (centimetres, ZXY), the bvh11
/// naming with mixed channel orders (ZYX body, ZXY hands), and its copy rescaled to metres.
#[test]
fn the_bundled_excerpts_parse_and_map_to_a_plausible_skeleton() {
    let excerpt = |full: &Expected, file: &'static str, declared: usize| Expected {
        file,
        frames: 300,
        declared,
        ..*full
    };
    let excerpts = [
        excerpt(&EXPECTED[0], "assimp_Boxing_Toes_first300.bvh", 299),
        excerpt(&EXPECTED[7], "cmu_131_01_first300.bvh", 300),
        excerpt(&EXPECTED[10], "cmu_scaled_131_01_first300.bvh", 300),
    ];
    for expected in &excerpts {
        let path = support::bundled("bvh").join(expected.file);
        let motion = parse_bvh(&std::fs::read_to_string(&path).unwrap()).unwrap();
        check_take(expected.file, &motion, Some(expected));
    }
    let channel_orders = |file: &str| -> std::collections::BTreeSet<String> {
        let text = std::fs::read_to_string(support::bundled("bvh").join(file)).unwrap();
        text.lines()
            .filter_map(|line| line.trim().strip_prefix("CHANNELS 3 "))
            .map(str::to_owned)
            .collect()
    };
    assert_eq!(
        channel_orders("cmu_131_01_first300.bvh").len(),
        2,
        "the excerpt keeps both channel orders"
    );
}

#[test]
fn the_boxing_header_mismatch_is_kept_and_reported() {
    let excerpt = support::bundled("bvh/assimp_Boxing_Toes_first300.bvh");
    let motion = parse_bvh(&std::fs::read_to_string(excerpt).unwrap()).unwrap();
    assert!(motion.frames_disagree());
    assert_eq!((motion.declared_frames, motion.frames.len()), (299, 300));
    assert_eq!(motion.frame_time, 0.01);
    let Some(path) = support::shared_data("bvh/assimp_Boxing_Toes.bvh", "the boxing header") else {
        return;
    };
    let motion = parse_bvh(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert!(motion.frames_disagree());
    assert_eq!((motion.declared_frames, motion.frames.len()), (3069, 3070));
    assert_eq!(motion.frame_time, 0.01);
}

/// One edit of the text.
#[derive(Debug, Clone)]
enum Mutation {
    Truncate(f64),
    Replace(f64, u8),
    Insert(f64, u8),
    Delete(f64, usize),
    Duplicate(f64, usize),
}

/// Bytes that matter to a BVH reader, and a few that do not belong in one.
const INTERESTING: &[u8] = b"{}\r\n\t -+.0123456789eEnaifINFxX:\0\xff\xc3";

fn mutation() -> impl Strategy<Value = Mutation> {
    let byte = (0..INTERESTING.len()).prop_map(|i| INTERESTING[i]);
    prop_oneof![
        (0.0..1.0f64).prop_map(Mutation::Truncate),
        (0.0..1.0f64, byte.clone()).prop_map(|(at, b)| Mutation::Replace(at, b)),
        (0.0..1.0f64, byte).prop_map(|(at, b)| Mutation::Insert(at, b)),
        (0.0..1.0f64, 1..400usize).prop_map(|(at, n)| Mutation::Delete(at, n)),
        (0.0..1.0f64, 1..400usize).prop_map(|(at, n)| Mutation::Duplicate(at, n)),
    ]
}

fn apply(bytes: &mut Vec<u8>, mutation: &Mutation) {
    let at = |fraction: f64, len: usize| ((fraction * len as f64) as usize).min(len);
    match *mutation {
        Mutation::Truncate(f) => bytes.truncate(at(f, bytes.len())),
        Mutation::Replace(f, b) => {
            let i = at(f, bytes.len());
            if i < bytes.len() {
                bytes[i] = b;
            }
        }
        Mutation::Insert(f, b) => bytes.insert(at(f, bytes.len()), b),
        Mutation::Delete(f, n) => {
            let i = at(f, bytes.len());
            bytes.drain(i..(i + n).min(bytes.len()));
        }
        Mutation::Duplicate(f, n) => {
            let i = at(f, bytes.len());
            let piece: Vec<u8> = bytes[i..(i + n).min(bytes.len())].to_vec();
            bytes.splice(i..i, piece);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    /// Random edits and truncations of a real file: the reader and everything downstream of
    /// it return a value or a one-line error, never a panic.
    #[test]
    fn mutated_real_files_never_panic(mutations in prop::collection::vec(mutation(), 1..6)) {
        let mut bytes = std::fs::read(BUNDLED).unwrap();
        for m in &mutations {
            apply(&mut bytes, m);
        }
        let text = String::from_utf8_lossy(&bytes);
        match parse_bvh(&text) {
            Ok(motion) => {
                let last = motion.frames.len().saturating_sub(1);
                for frame in [0, last, last + 1] {
                    let positions = motion.global_positions(frame);
                    prop_assert!(positions.is_empty() || positions.len() == motion.joints.len() + motion.end_sites.len());
                    let _ = skeleton_positions(&motion, frame);
                }
                let _ = motion.rest_pose();
                if let Err(error) = SkeletonMapping::detect(&motion) {
                    prop_assert!(!error.to_string().contains('\n'));
                }
            }
            Err(error) => {
                let message = error.to_string();
                prop_assert!(message.starts_with("line "), "{}", message);
                prop_assert!(!message.contains('\n'), "{}", message);
            }
        }
    }
}

/// An edit that keeps the file's shape, so that most edited files still parse and the
/// forward kinematics and the mapping run on strange skeletons.
#[derive(Debug, Clone)]
enum Edit {
    /// Drop a whole line.
    DropLine(f64),
    /// Cut the file after a line.
    CutAfterLine(f64),
    /// Replace a number on a line with another (any f64, NaN and infinities included).
    SetNumber(f64, f64, f64),
    /// Rename the joint of a `JOINT` line.
    Rename(f64, usize),
    /// Replace the channel names on a `CHANNELS` line, in a new order.
    Channels(f64, [usize; 3]),
}

const NAMES: [&str; 10] = [
    "Head",
    "LeftHip",
    "Neck",
    "LeftUpLeg",
    "lowerneck",
    "LeftToes",
    "RightHand",
    "Hips",
    "X",
    "LeftHandIndex1",
];

fn edit() -> impl Strategy<Value = Edit> {
    let number = prop_oneof![-400.0..400.0f64, any::<f64>()];
    prop_oneof![
        (0.0..1.0f64).prop_map(Edit::DropLine),
        (0.0..1.0f64).prop_map(Edit::CutAfterLine),
        (0.0..1.0f64, 0.0..1.0f64, number).prop_map(|(l, t, v)| Edit::SetNumber(l, t, v)),
        (0.0..1.0f64, 0..NAMES.len()).prop_map(|(l, n)| Edit::Rename(l, n)),
        (0.0..1.0f64, [0..6usize, 0..6usize, 0..6usize]).prop_map(|(l, c)| Edit::Channels(l, c)),
    ]
}

fn edit_lines(lines: &mut Vec<String>, edit: &Edit) {
    let pick =
        |fraction: f64, len: usize| ((fraction * len as f64) as usize).min(len.saturating_sub(1));
    let (header, _) = lines
        .iter()
        .enumerate()
        .find(|(_, l)| l.trim_start().starts_with("MOTION"))
        .unwrap_or((lines.len(), &String::new()));
    match *edit {
        Edit::DropLine(f) if !lines.is_empty() => {
            lines.remove(pick(f, lines.len()));
        }
        Edit::CutAfterLine(f) => lines.truncate(pick(f, lines.len()) + 1),
        Edit::SetNumber(l, t, value) if !lines.is_empty() => {
            let i = pick(l, lines.len());
            let mut words: Vec<String> = lines[i].split_whitespace().map(String::from).collect();
            if !words.is_empty() {
                let k = pick(t, words.len());
                if words[k].parse::<f64>().is_ok() {
                    words[k] = format!("{value}");
                    lines[i] = words.join(" ");
                }
            }
        }
        Edit::Rename(l, n) => {
            let joints: Vec<usize> = (0..header.min(lines.len()))
                .filter(|&i| lines[i].trim_start().starts_with("JOINT"))
                .collect();
            if !joints.is_empty() {
                lines[joints[pick(l, joints.len())]] = format!("JOINT {}", NAMES[n]);
            }
        }
        Edit::Channels(l, c) => {
            let lines_with: Vec<usize> = (0..header.min(lines.len()))
                .filter(|&i| lines[i].trim_start().starts_with("CHANNELS 3"))
                .collect();
            if !lines_with.is_empty() {
                let names = c.map(|k| Channel::ALL[k].name());
                lines[lines_with[pick(l, lines_with.len())]] =
                    format!("CHANNELS 3 {} {} {}", names[0], names[1], names[2]);
            }
        }
        _ => {}
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    /// Edits that keep the shape of a real file (most still parse): forward kinematics and
    /// the mapping to our skeleton run on whatever comes out, and never panic.
    #[test]
    fn edited_real_files_never_panic(edits in prop::collection::vec(edit(), 1..5)) {
        let text = std::fs::read_to_string(BUNDLED).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        for e in &edits {
            edit_lines(&mut lines, e);
        }
        let text = lines.join("\r\n");
        match parse_bvh(&text) {
            Ok(motion) => {
                for frame in 0..motion.frames.len().min(5) {
                    let _ = skeleton_positions(&motion, frame);
                }
                match SkeletonMapping::detect(&motion) {
                    Ok(mapping) => {
                        let _ = mapping.positions_in_pose(&motion.rest_pose());
                        let last = motion.frames.len().saturating_sub(1);
                        let _ = mapping.positions(&motion, last);
                    }
                    Err(error) => prop_assert!(!error.to_string().contains('\n')),
                }
            }
            Err(error) => prop_assert!(!error.to_string().contains('\n')),
        }
    }
}
