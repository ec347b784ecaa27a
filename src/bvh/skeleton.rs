//! From a BVH skeleton to the default skeleton's 19 joints ([`Joint`]), in metres and in the
//! world frame. The table of which BVH joint stands for which of ours, and why, is in the
//! [module documentation](super).

use nalgebra::Point3;
use thiserror::Error;

use super::parse::BvhMotion;
use super::pose::BvhPose;
use crate::body::Joint;

/// One CMU unit in metres: the CMU skeletons are written with `length 0.45`, i.e. one unit
/// is 1/0.45 inch = 0.056444 m.
pub const CMU_UNIT_M: f64 = 0.0254 / 0.45;

/// The units [`detect_unit_m`] chooses among, in metres per file unit, with their names.
pub const UNIT_CANDIDATES: [(f64, &str); 4] = [
    (CMU_UNIT_M, "CMU units (1/0.45 inch)"),
    (1.0, "metres"),
    (0.01, "centimetres"),
    (0.0254, "inches"),
];

/// The range (metres) a rest-pose stature must land in for a unit to be chosen.
pub const STATURE_RANGE_M: (f64, f64) = (1.2, 2.2);

/// Where a file has neither a hand joint nor an End Site on the wrist, the hand (knuckles)
/// is put this fraction of the forearm's length beyond the wrist, along the forearm.
pub const HAND_EXTRAPOLATION: f64 = 0.4;

/// The joint naming schemes that [`SkeletonMapping::detect`] recognizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NamingScheme {
    /// cgspeed's "MotionBuilder-friendly" conversion of the CMU database: `Hips LHipJoint
    /// LeftUpLeg LeftLeg LeftFoot LeftToeBase … LowerBack Spine Spine1 Neck Neck1 Head
    /// LeftShoulder LeftArm LeftForeArm LeftHand LeftFingerBase LeftHandIndex1 (or LFingers)
    /// LThumb …`.
    CmuMotionBuilder,
    /// cgspeed's "3dsMax-friendly" conversion of the CMU database (the bvh11 131_* files):
    /// `Hips LHipJoint LeftHip LeftKnee LeftAnkle LeftToe … lowerback Chest Chest2 lowerneck
    /// Neck Head LeftCollar LeftShoulder LeftElbow LeftWrist lhand LFingers LThumb …`.
    CmuThreeDsMax,
    /// `Hips Ab Chest Neck Head LeftCollar LeftShoulder LeftElbow LeftWrist … LeftHip
    /// LeftKnee LeftAnkle LeftToes …`, no hand joints (assimp's Boxing_Toes.bvh).
    HipsAbChest,
}

impl NamingScheme {
    /// A short description for messages and reports.
    pub const fn description(self) -> &'static str {
        match self {
            NamingScheme::CmuMotionBuilder => "CMU MotionBuilder-friendly",
            NamingScheme::CmuThreeDsMax => "CMU 3dsMax-friendly",
            NamingScheme::HipsAbChest => "Hips/Ab/Chest (no hand joints)",
        }
    }
}

/// A point of the posed BVH skeleton.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointRef {
    /// A joint, by index into [`BvhMotion::joints`].
    Joint(usize),
    /// An End Site, by index into [`BvhMotion::end_sites`].
    EndSite(usize),
}

/// How one of our joints is obtained from the posed BVH skeleton.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointSource {
    /// That point.
    At(PointRef),
    /// The midpoint of the two points.
    Midpoint(PointRef, PointRef),
    /// `to + fraction · (to − from)`: beyond `to`, along the line from `from`.
    Beyond {
        from: PointRef,
        to: PointRef,
        fraction: f64,
    },
}

/// Why a BVH skeleton could not be mapped to ours.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MappingError {
    #[error(
        "the BVH joint names match none of the known naming schemes (CMU MotionBuilder-friendly, CMU 3dsMax-friendly, Hips/Ab/Chest); for the closest one ({closest}) these joints are missing: {missing}"
    )]
    UnknownNaming {
        closest: &'static str,
        missing: String,
    },
    #[error(
        "cannot tell the BVH file's unit: its rest pose is {stature_units} units tall, which is {min}–{max} m in none of CMU units, metres, centimetres or inches; give the unit",
        min = STATURE_RANGE_M.0,
        max = STATURE_RANGE_M.1
    )]
    UnknownUnit { stature_units: f64 },
    #[error("the unit must be a positive, finite number of metres per file unit, not {0}")]
    BadUnit(f64),
}

/// Which BVH points stand for each of our joints, and the unit: built once per file with
/// [`SkeletonMapping::detect`] (or [`SkeletonMapping::with_unit`] to override the unit),
/// then [`SkeletonMapping::positions`] for each frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SkeletonMapping {
    /// The naming scheme recognized.
    pub scheme: NamingScheme,
    /// The source of each of our joints, indexed by [`Joint::index`].
    pub sources: [JointSource; Joint::COUNT],
    /// Stature of the rest pose in file units (see [`rest_stature_units`]).
    pub rest_stature_units: f64,
    /// The unit found by [`detect_unit_m`] (metres per file unit), `None` if none fits.
    pub detected_unit_m: Option<f64>,
    /// The unit used: the detected one, or the override.
    pub unit_m: f64,
}

/// Converts a point in BVH axes (Y up, right-handed) and file units to the world frame
/// (metres, Z up, right-handed): `world = unit_m · (x, −z, y)`. This is a proper rotation
/// (determinant +1) about X by +90°, the inverse of the BVH export's axes (spec: BVH X =
/// world X, Y = world Z, Z = −world Y), so handedness, left and right are kept. The origin
/// is kept: BVH Y = 0 (the floor of the capture volume) is world Z = 0.
pub fn bvh_to_world(point: &Point3<f64>, unit_m: f64) -> Point3<f64> {
    Point3::new(point.x, -point.z, point.y) * unit_m
}

/// The rest pose's stature in file units: the height (Y) of the End Site of the joint named
/// `Head` (any case; the highest point of the rest pose if there is none) above the lowest
/// joint or End Site (a toe tip). The rest pose is the offsets alone, every channel 0. `None`
/// for a skeleton without height.
pub fn rest_stature_units(motion: &BvhMotion) -> Option<f64> {
    let rest = motion.rest_pose();
    let heights = || rest.joints.iter().chain(rest.end_sites.iter()).map(|p| p.y);
    let lowest = heights().fold(f64::INFINITY, f64::min);
    let head_top = motion
        .joint_index("Head")
        .and_then(|head| motion.end_sites_of(head).next())
        .and_then(|site| rest.end_sites.get(site))
        .map(|p| p.y);
    let top = head_top.unwrap_or_else(|| heights().fold(f64::NEG_INFINITY, f64::max));
    let stature = top - lowest;
    (stature.is_finite() && stature > 0.0).then_some(stature)
}

/// The file's unit in metres: the first of [`UNIT_CANDIDATES`] (CMU units, metres,
/// centimetres, inches) that puts [`rest_stature_units`] within [`STATURE_RANGE_M`]
/// (1.2–2.2 m; the four ranges do not overlap). `None` if none does.
pub fn detect_unit_m(motion: &BvhMotion) -> Option<f64> {
    let stature = rest_stature_units(motion)?;
    unit_for_stature(stature)
}

fn unit_for_stature(stature_units: f64) -> Option<f64> {
    UNIT_CANDIDATES.iter().map(|(unit, _)| *unit).find(|unit| {
        let metres = stature_units * unit;
        metres >= STATURE_RANGE_M.0 && metres <= STATURE_RANGE_M.1
    })
}

/// Our 19 joints in a frame of the motion, indexed by [`Joint::index`], in metres and in the
/// world frame ([`bvh_to_world`]), with the unit detected from the rest pose. `None` if the
/// naming scheme or the unit is not recognized or `frame` is past the last frame. For many
/// frames, build a [`SkeletonMapping`] once.
pub fn skeleton_positions(motion: &BvhMotion, frame: usize) -> Option<[Point3<f64>; 19]> {
    SkeletonMapping::detect(motion)
        .ok()?
        .positions(motion, frame)
}

/// The (left, right) names of one limb joint in one scheme.
type Sides = (&'static [&'static str], &'static [&'static str]);

/// The names one scheme uses; each list is tried in order.
struct SchemeNames {
    scheme: NamingScheme,
    hip: Sides,
    knee: Sides,
    ankle: Sides,
    toe: Sides,
    shoulder: Sides,
    elbow: Sides,
    wrist: Sides,
    /// The finger chain whose End Site is the knuckles (may be absent).
    fingers: Sides,
    neck: &'static [&'static str],
    head: &'static [&'static str],
}

const SCHEMES: [SchemeNames; 3] = [
    SchemeNames {
        scheme: NamingScheme::CmuMotionBuilder,
        hip: (&["LeftUpLeg"], &["RightUpLeg"]),
        knee: (&["LeftLeg"], &["RightLeg"]),
        ankle: (&["LeftFoot"], &["RightFoot"]),
        toe: (&["LeftToeBase"], &["RightToeBase"]),
        shoulder: (&["LeftArm"], &["RightArm"]),
        elbow: (&["LeftForeArm"], &["RightForeArm"]),
        wrist: (&["LeftHand"], &["RightHand"]),
        fingers: (
            &["LeftHandIndex1", "LFingers"],
            &["RightHandIndex1", "RFingers"],
        ),
        neck: &["Neck"],
        head: &["Head"],
    },
    SchemeNames {
        scheme: NamingScheme::CmuThreeDsMax,
        hip: (&["LeftHip"], &["RightHip"]),
        knee: (&["LeftKnee"], &["RightKnee"]),
        ankle: (&["LeftAnkle"], &["RightAnkle"]),
        toe: (&["LeftToe"], &["RightToe"]),
        shoulder: (&["LeftShoulder"], &["RightShoulder"]),
        elbow: (&["LeftElbow"], &["RightElbow"]),
        wrist: (&["LeftWrist"], &["RightWrist"]),
        fingers: (&["LFingers"], &["RFingers"]),
        neck: &["lowerneck"],
        head: &["Head"],
    },
    SchemeNames {
        scheme: NamingScheme::HipsAbChest,
        hip: (&["LeftHip"], &["RightHip"]),
        knee: (&["LeftKnee"], &["RightKnee"]),
        ankle: (&["LeftAnkle"], &["RightAnkle"]),
        toe: (&["LeftToes"], &["RightToes"]),
        shoulder: (&["LeftShoulder"], &["RightShoulder"]),
        elbow: (&["LeftElbow"], &["RightElbow"]),
        wrist: (&["LeftWrist"], &["RightWrist"]),
        fingers: (&[], &[]),
        neck: &["Neck"],
        head: &["Head"],
    },
];

/// Looks names up in a motion, collecting the ones that are missing.
struct Lookup<'m> {
    motion: &'m BvhMotion,
    missing: Vec<&'static str>,
}

impl Lookup<'_> {
    fn required(&mut self, names: &'static [&'static str]) -> usize {
        match self.optional(names) {
            Some(index) => index,
            None => {
                self.missing.push(names.first().copied().unwrap_or("?"));
                0
            }
        }
    }

    fn optional(&self, names: &[&str]) -> Option<usize> {
        names.iter().find_map(|name| self.motion.joint_index(name))
    }

    fn end_site(&self, joint: usize) -> Option<usize> {
        self.motion.end_sites_of(joint).next()
    }

    /// The hand (knuckles): the End Site of the finger chain, else the finger joint, else
    /// the wrist's End Site, else extrapolated along the forearm.
    fn hand(&self, fingers: &[&str], wrist: usize, elbow: usize) -> JointSource {
        if let Some(finger) = self.optional(fingers) {
            return match self.end_site(finger) {
                Some(site) => JointSource::At(PointRef::EndSite(site)),
                None => JointSource::At(PointRef::Joint(finger)),
            };
        }
        match self.end_site(wrist) {
            Some(site) => JointSource::At(PointRef::EndSite(site)),
            None => JointSource::Beyond {
                from: PointRef::Joint(elbow),
                to: PointRef::Joint(wrist),
                fraction: HAND_EXTRAPOLATION,
            },
        }
    }
}

fn resolve(
    motion: &BvhMotion,
    names: &SchemeNames,
) -> Result<[JointSource; Joint::COUNT], Vec<&'static str>> {
    let mut look = Lookup {
        motion,
        missing: Vec::new(),
    };
    let mut pair = |sides: Sides| (look.required(sides.0), look.required(sides.1));
    let hip = pair(names.hip);
    let knee = pair(names.knee);
    let ankle = pair(names.ankle);
    let toe = pair(names.toe);
    let shoulder = pair(names.shoulder);
    let elbow = pair(names.elbow);
    let wrist = pair(names.wrist);
    let neck = look.required(names.neck);
    let head = look.required(names.head);
    if !look.missing.is_empty() {
        return Err(look.missing);
    }
    let joint = |index: usize| JointSource::At(PointRef::Joint(index));
    let head_source = match look.end_site(head) {
        Some(site) => JointSource::Midpoint(PointRef::Joint(head), PointRef::EndSite(site)),
        None => joint(head),
    };
    let mut sources = [joint(0); Joint::COUNT];
    let mut set = |which: Joint, source: JointSource| {
        if let Some(slot) = sources.get_mut(which.index()) {
            *slot = source;
        }
    };
    set(
        Joint::Pelvis,
        JointSource::Midpoint(PointRef::Joint(hip.0), PointRef::Joint(hip.1)),
    );
    set(Joint::LeftHip, joint(hip.0));
    set(Joint::RightHip, joint(hip.1));
    set(Joint::LeftKnee, joint(knee.0));
    set(Joint::RightKnee, joint(knee.1));
    set(Joint::LeftAnkle, joint(ankle.0));
    set(Joint::RightAnkle, joint(ankle.1));
    set(Joint::LeftToe, joint(toe.0));
    set(Joint::RightToe, joint(toe.1));
    set(Joint::LeftShoulder, joint(shoulder.0));
    set(Joint::RightShoulder, joint(shoulder.1));
    set(Joint::LeftElbow, joint(elbow.0));
    set(Joint::RightElbow, joint(elbow.1));
    set(Joint::LeftWrist, joint(wrist.0));
    set(Joint::RightWrist, joint(wrist.1));
    set(
        Joint::LeftHand,
        look.hand(names.fingers.0, wrist.0, elbow.0),
    );
    set(
        Joint::RightHand,
        look.hand(names.fingers.1, wrist.1, elbow.1),
    );
    set(Joint::Neck, joint(neck));
    set(Joint::Head, head_source);
    Ok(sources)
}

impl SkeletonMapping {
    /// Recognizes the naming scheme and detects the unit ([`detect_unit_m`]).
    pub fn detect(motion: &BvhMotion) -> Result<SkeletonMapping, MappingError> {
        let mut mapping = Self::names_only(motion)?;
        match mapping.detected_unit_m {
            Some(unit) => {
                mapping.unit_m = unit;
                Ok(mapping)
            }
            None => Err(MappingError::UnknownUnit {
                stature_units: mapping.rest_stature_units,
            }),
        }
    }

    /// Recognizes the naming scheme and uses `unit_m` metres per file unit, whatever the
    /// detection says (it is still reported in `detected_unit_m`).
    pub fn with_unit(motion: &BvhMotion, unit_m: f64) -> Result<SkeletonMapping, MappingError> {
        if !(unit_m.is_finite() && unit_m > 0.0) {
            return Err(MappingError::BadUnit(unit_m));
        }
        let mut mapping = Self::names_only(motion)?;
        mapping.unit_m = unit_m;
        Ok(mapping)
    }

    fn names_only(motion: &BvhMotion) -> Result<SkeletonMapping, MappingError> {
        let mut closest: Option<(NamingScheme, Vec<&'static str>)> = None;
        for names in &SCHEMES {
            match resolve(motion, names) {
                Ok(sources) => {
                    let rest_stature_units = rest_stature_units(motion).unwrap_or(0.0);
                    let detected_unit_m = unit_for_stature(rest_stature_units);
                    return Ok(SkeletonMapping {
                        scheme: names.scheme,
                        sources,
                        rest_stature_units,
                        detected_unit_m,
                        unit_m: detected_unit_m.unwrap_or(1.0),
                    });
                }
                Err(missing) => {
                    if closest
                        .as_ref()
                        .is_none_or(|(_, best)| missing.len() < best.len())
                    {
                        closest = Some((names.scheme, missing));
                    }
                }
            }
        }
        let (scheme, missing) = closest.unwrap_or((NamingScheme::CmuMotionBuilder, Vec::new()));
        Err(MappingError::UnknownNaming {
            closest: scheme.description(),
            missing: missing.join(", "),
        })
    }

    /// The source of one of our joints.
    pub fn source(&self, joint: Joint) -> JointSource {
        self.sources
            .get(joint.index())
            .copied()
            .unwrap_or(JointSource::At(PointRef::Joint(0)))
    }

    /// Our 19 joints in a frame, indexed by [`Joint::index`], metres, world frame. `None`
    /// past the last frame.
    pub fn positions(&self, motion: &BvhMotion, frame: usize) -> Option<[Point3<f64>; 19]> {
        self.positions_in_pose(&motion.pose(frame)?)
    }

    /// Our 19 joints in a posed BVH skeleton (e.g. [`BvhMotion::rest_pose`]). `None` if the
    /// pose lacks a point the mapping refers to (a pose of another motion).
    pub fn positions_in_pose(&self, pose: &BvhPose) -> Option<[Point3<f64>; 19]> {
        let point = |reference: PointRef| match reference {
            PointRef::Joint(index) => pose.joints.get(index).copied(),
            PointRef::EndSite(index) => pose.end_sites.get(index).copied(),
        };
        let mut out = [Point3::origin(); Joint::COUNT];
        for (slot, source) in out.iter_mut().zip(self.sources.iter()) {
            let bvh = match *source {
                JointSource::At(a) => point(a)?,
                JointSource::Midpoint(a, b) => nalgebra::center(&point(a)?, &point(b)?),
                JointSource::Beyond { from, to, fraction } => {
                    let (from, to) = (point(from)?, point(to)?);
                    to + (to - from) * fraction
                }
            };
            *slot = bvh_to_world(&bvh, self.unit_m);
        }
        Some(out)
    }

    /// A description of a joint's source with the BVH names, e.g. `midpoint of Head and
    /// Head's End Site`.
    pub fn describe(&self, motion: &BvhMotion, joint: Joint) -> String {
        let name = |reference: PointRef| match reference {
            PointRef::Joint(index) => motion
                .joints
                .get(index)
                .map_or_else(|| format!("joint {index}"), |j| j.name.clone()),
            PointRef::EndSite(index) => motion
                .end_sites
                .get(index)
                .and_then(|site| motion.joints.get(site.parent))
                .map_or_else(
                    || format!("End Site {index}"),
                    |j| format!("{}'s End Site", j.name),
                ),
        };
        match self.source(joint) {
            JointSource::At(a) => name(a),
            JointSource::Midpoint(a, b) => format!("midpoint of {} and {}", name(a), name(b)),
            JointSource::Beyond { from, to, fraction } => format!(
                "{} + {fraction} × ({} − {})",
                name(to),
                name(to),
                name(from)
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use crate::bvh::parse_bvh;

    const CMU_02_03: &str = include_str!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/bvh/cmu_02_03.bvh"
    ));

    /// A Hips/Ab/Chest skeleton in centimetres; the left wrist has no End Site.
    const BOXER: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 30 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Neck
    {
      OFFSET 0 22 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT Head
      {
        OFFSET 0 11 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        End Site
        {
          OFFSET 0 17 0
        }
      }
    }
    JOINT LeftShoulder
    {
      OFFSET 20 22 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT LeftElbow
      {
        OFFSET 25 0 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        JOINT LeftWrist
        {
          OFFSET 25 0 0
          CHANNELS 3 Zrotation Xrotation Yrotation
        }
      }
    }
    JOINT RightShoulder
    {
      OFFSET -20 22 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT RightElbow
      {
        OFFSET -25 0 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        JOINT RightWrist
        {
          OFFSET -25 0 0
          CHANNELS 3 Zrotation Xrotation Yrotation
          End Site
          {
            OFFSET -15 0 0
          }
        }
      }
    }
  }
  JOINT LeftHip
  {
    OFFSET 12 0 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT LeftKnee
    {
      OFFSET 0 -42 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT LeftAnkle
      {
        OFFSET 0 -43 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        JOINT LeftToes
        {
          OFFSET 0 -7 15
          CHANNELS 3 Zrotation Xrotation Yrotation
        }
      }
    }
  }
  JOINT RightHip
  {
    OFFSET -12 0 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT RightKnee
    {
      OFFSET 0 -42 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT RightAnkle
      {
        OFFSET 0 -43 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        JOINT RightToes
        {
          OFFSET 0 -7 15
          CHANNELS 3 Zrotation Xrotation Yrotation
        }
      }
    }
  }
}
MOTION
Frames: 1
Frame Time: 0.01
0 92 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0
";

    fn close(a: &Point3<f64>, b: [f64; 3], tolerance: f64) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < tolerance)
    }

    #[test]
    fn cmu_motionbuilder_names_units_and_sources() {
        let motion = parse_bvh(CMU_02_03).unwrap();
        let mapping = SkeletonMapping::detect(&motion).unwrap();
        assert_eq!(mapping.scheme, NamingScheme::CmuMotionBuilder);
        assert_eq!(mapping.detected_unit_m, Some(CMU_UNIT_M));
        assert_eq!(mapping.unit_m, CMU_UNIT_M);
        // Head End Site at 0+2.05450+2.06436+1.56711+1.56041+1.62560 = 8.87198, the lowest
        // point the right toe at −1.80282−7.12977−6.78024−0.63258 = −16.34541 (its End Site
        // has no Y offset): 25.21739 units.
        assert!((mapping.rest_stature_units - 25.217_39).abs() < 1e-9);
        let describe = |joint| mapping.describe(&motion, joint);
        assert_eq!(
            describe(Joint::Pelvis),
            "midpoint of LeftUpLeg and RightUpLeg"
        );
        assert_eq!(describe(Joint::LeftShoulder), "LeftArm");
        assert_eq!(describe(Joint::RightWrist), "RightHand");
        assert_eq!(describe(Joint::LeftHand), "LeftHandIndex1's End Site");
        assert_eq!(describe(Joint::Neck), "Neck");
        assert_eq!(
            describe(Joint::Head),
            "midpoint of Head and Head's End Site"
        );
        assert_eq!(describe(Joint::RightToe), "RightToeBase");
    }

    #[test]
    fn world_axes_keep_the_performers_left_on_the_left() {
        let motion = parse_bvh(CMU_02_03).unwrap();
        let mapping = SkeletonMapping::detect(&motion).unwrap();
        let rest = mapping.positions_in_pose(&motion.rest_pose()).unwrap();
        let at = |joint: Joint| rest[joint.index()];
        // The toes point forward: −Y in the world (+Z in BVH).
        let forward = (at(Joint::LeftToe) - at(Joint::LeftAnkle))
            + (at(Joint::RightToe) - at(Joint::RightAnkle));
        assert!(forward.y < 0.0 && forward.y.abs() > 5.0 * forward.x.abs());
        let up = nalgebra::Vector3::z();
        let right = forward.cross(&up);
        assert!((at(Joint::LeftHip) - at(Joint::RightHip)).dot(&right) < 0.0);
        assert!((at(Joint::LeftHand) - at(Joint::RightHand)).dot(&right) < 0.0);
        assert!(at(Joint::LeftHip).x > 0.0);
        // The head is up.
        assert!(at(Joint::Head).z > at(Joint::Neck).z && at(Joint::Neck).z > at(Joint::Pelvis).z);
        // The pelvis is the hips' midpoint, 1.80282 units below the Hips root (at the origin).
        assert!(close(
            &at(Joint::Pelvis),
            [
                0.02302 * CMU_UNIT_M,
                -0.624765 * CMU_UNIT_M,
                -1.80282 * CMU_UNIT_M
            ],
            1e-9
        ));
    }

    #[test]
    fn the_world_is_the_bvh_turned_about_x() {
        let p = bvh_to_world(&Point3::new(1.0, 2.0, 3.0), 0.5);
        assert_eq!(p, Point3::new(0.5, -1.5, 1.0));
    }

    #[test]
    fn a_unit_override_is_used_and_the_detection_still_reported() {
        let motion = parse_bvh(CMU_02_03).unwrap();
        let mapping = SkeletonMapping::with_unit(&motion, 0.05).unwrap();
        assert_eq!(mapping.unit_m, 0.05);
        assert_eq!(mapping.detected_unit_m, Some(CMU_UNIT_M));
        let detected = skeleton_positions(&motion, 3).unwrap();
        let overridden = mapping.positions(&motion, 3).unwrap();
        let ratio = overridden[Joint::Head.index()].z / detected[Joint::Head.index()].z;
        assert!((ratio - 0.05 / CMU_UNIT_M).abs() < 1e-12);
        assert!(matches!(
            SkeletonMapping::with_unit(&motion, f64::NAN),
            Err(MappingError::BadUnit(_))
        ));
        assert!(mapping.positions(&motion, motion.frames.len()).is_none());
    }

    #[test]
    fn hips_ab_chest_in_centimetres_with_and_without_a_wrist_end_site() {
        let motion = parse_bvh(BOXER).unwrap();
        let mapping = SkeletonMapping::detect(&motion).unwrap();
        assert_eq!(mapping.scheme, NamingScheme::HipsAbChest);
        // Stature 30+22+11+17 + 42+43+7 = 172 cm.
        assert!((mapping.rest_stature_units - 172.0).abs() < 1e-9);
        assert_eq!(mapping.detected_unit_m, Some(0.01));
        let joints = mapping.positions(&motion, 0).unwrap();
        let at = |joint: Joint| joints[joint.index()];
        // Left hand: no End Site, so wrist + 0.4 · forearm (25 cm): x = 0.70 + 0.10 m.
        assert!(close(&at(Joint::LeftHand), [0.80, 0.0, 1.44], 1e-12));
        // Right hand: the wrist's End Site, 15 cm beyond the wrist.
        assert!(close(&at(Joint::RightHand), [-0.85, 0.0, 1.44], 1e-12));
        // Head: midway between Head (92+63 cm) and its End Site (17 cm higher).
        assert!(close(&at(Joint::Head), [0.0, 0.0, 1.635], 1e-12));
        assert!(close(&at(Joint::Neck), [0.0, 0.0, 1.44], 1e-12));
        assert!(close(&at(Joint::Pelvis), [0.0, 0.0, 0.92], 1e-12));
        // Toes forward (BVH +Z, world −Y), on the floor.
        assert!(close(&at(Joint::LeftToe), [0.12, -0.15, 0.0], 1e-12));
        assert_eq!(
            mapping.describe(&motion, Joint::LeftHand),
            "LeftWrist + 0.4 × (LeftWrist − LeftElbow)"
        );
    }

    #[test]
    fn unknown_names_and_units_are_errors() {
        let renamed = BOXER.replace("LeftKnee", "LeftKnie");
        let error = SkeletonMapping::detect(&parse_bvh(&renamed).unwrap()).unwrap_err();
        assert_eq!(
            error,
            MappingError::UnknownNaming {
                closest: "Hips/Ab/Chest (no hand joints)",
                missing: "LeftKnee".into()
            }
        );
        assert!(skeleton_positions(&parse_bvh(&renamed).unwrap(), 0).is_none());
        // Millimetres: 1720 units is 1.72 m in none of the candidates.
        let scaled = BOXER.replace("OFFSET 0 -42 0", "OFFSET 0 -42000 0");
        let motion = parse_bvh(&scaled).unwrap();
        assert!(matches!(
            SkeletonMapping::detect(&motion),
            Err(MappingError::UnknownUnit { .. })
        ));
        assert_eq!(detect_unit_m(&motion), None);
        let mapping = SkeletonMapping::with_unit(&motion, 0.001).unwrap();
        assert_eq!(mapping.detected_unit_m, None);
    }
}
