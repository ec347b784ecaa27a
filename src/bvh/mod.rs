//! Reading BVH motion capture: the reader ([`parse_bvh`]), forward kinematics
//! ([`BvhMotion::global_positions`], [`BvhMotion::pose`]) and the mapping of a real capture's
//! skeleton to the default skeleton's 19 joints in metres and world axes
//! ([`skeleton_positions`], [`SkeletonMapping`]). The evaluation films real motion capture
//! with a synthetic camera and compares what the solver finds with these joints.
//!
//! # Reading
//!
//! [`parse_bvh`] reads HIERARCHY (ROOT / JOINT / End Site, OFFSET, CHANNELS with any of the six
//! channels in any order on any joint) and MOTION (`Frames:`, `Frame Time:`, data lines). It
//! tolerates CRLF, LF and CR line endings mixed, tabs, braces on the keyword's line or their
//! own, and a `Frames:` count that disagrees with the data lines present (every line present is
//! kept, the header's count is [`BvhMotion::declared_frames`]). Other faults are a [`BvhError`]
//! naming the line and what was expected. It never panics.
//!
//! # Positions
//!
//! [`BvhMotion::global_positions`] gives, in the file's own axes and units, every joint's
//! position and then every End Site's (entry `joints.len() + k` is End Site `k`). Rotations are
//! composed in the order the channels are written (`Zrotation Xrotation Yrotation`:
//! R = Rz·Rx·Ry), and `p_child = p_parent + R_parent_global · offset_child` (see [`pose`]).
//!
//! # Our joints
//!
//! [`skeleton_positions`] returns our joints indexed by [`Joint::index`](crate::body::Joint),
//! in metres, in the world frame: `world = unit · (bvh_x, −bvh_z, bvh_y)` ([`bvh_to_world`]), a
//! rotation by +90° about X (determinant +1), the inverse of our BVH export's axes. BVH files
//! from CMU are right-handed and Y-up, like the world is right-handed and Z-up, so nothing is
//! mirrored: the performer's left (the BVH `Left*` joints) stays the performer's left.
//! In the rest pose of all three naming schemes the toes point +Z in BVH, so the performer
//! faces −Y in the world, with up +Z their right is forward × up = −X, and the `Left*` joints
//! are indeed at +X (BVH and world). The origin is kept: the capture floor (BVH Y = 0) is
//! world Z = 0.
//!
//! Which BVH point is which of our joints (spec, "Joint names of the default skeleton"):
//!
//! | ours | CMU MotionBuilder-friendly | CMU 3dsMax-friendly (131_*) | Hips/Ab/Chest (Boxing) |
//! |---|---|---|---|
//! | `pelvis` | midpoint of `LeftUpLeg`, `RightUpLeg` | midpoint of `LeftHip`, `RightHip` | midpoint of `LeftHip`, `RightHip` |
//! | `left_hip` | `LeftUpLeg` | `LeftHip` | `LeftHip` |
//! | `left_knee` | `LeftLeg` | `LeftKnee` | `LeftKnee` |
//! | `left_ankle` | `LeftFoot` | `LeftAnkle` | `LeftAnkle` |
//! | `left_toe` | `LeftToeBase` | `LeftToe` | `LeftToes` |
//! | `left_shoulder` | `LeftArm` | `LeftShoulder` | `LeftShoulder` |
//! | `left_elbow` | `LeftForeArm` | `LeftElbow` | `LeftElbow` |
//! | `left_wrist` | `LeftHand` | `LeftWrist` | `LeftWrist` |
//! | `left_hand` | End Site of `LeftHandIndex1` (`LFingers` in the assimp 01_* files) | End Site of `LFingers` | End Site of `LeftWrist` |
//! | `neck` | `Neck` | `lowerneck` | `Neck` |
//! | `head` | midpoint of `Head` and its End Site | the same | the same |
//!
//! and the same with `Right`/`R`/`rhand` for the right side. Why (offsets of CMU 02_03, in CMU
//! units of 5.64 cm, and of Boxing_Toes, in cm):
//!
//! - **Pelvis** is the midpoint of the hip joint centres, as the spec defines it, not the
//!   `Hips` root: in the CMU files the root sits 1.80 units (10 cm) above the hip joints (the
//!   hip joints hang from it through the zero-offset `LHipJoint` / `RHipJoint`).
//! - **Hips, knees, ankles** are the joints where the thigh, shank and foot rotate
//!   (`LeftUpLeg` is the start of the thigh bone, `LeftLeg` of the shank, `LeftFoot` of the
//!   foot; 3dsMax names them by the joint). **Toe** (ball of the foot) is the joint where the
//!   toes bend, `LeftToeBase` / `LeftToe(s)`; its End Site is the toe tip.
//! - **Shoulder** is the glenohumeral joint, where the upper arm starts. In MotionBuilder
//!   naming `LeftShoulder` is the clavicle: it has a zero offset from `Spine1`, i.e. it sits
//!   on the midline at the top of the thorax, and `LeftArm`, 3.54 units (20 cm) to the side
//!   and 0.90 up from it, is the shoulder joint. In 3dsMax naming the clavicle is
//!   `LeftCollar` (zero offset) and `LeftShoulder` is 3.05 units to the side and 1.47 up: the
//!   shoulder joint. In Boxing, `LeftCollar` sits at the neck and `LeftShoulder` 20 cm to the
//!   side.
//! - **Elbow** and **wrist**: `LeftForeArm` / `LeftElbow` (4.87 units, 27 cm, from the
//!   shoulder) and `LeftHand` / `LeftWrist` (3.36 units, 19 cm, further).
//! - **Hand** (knuckles): `LeftFingerBase` / `lhand` have a **zero offset** from the wrist, so
//!   they are the wrist itself. The finger chain beyond them is `LeftHandIndex1` / `LFingers`
//!   at 0.66 units (3.7 cm) from the wrist, mid-palm, and its End Site at 1.19 units (6.7 cm),
//!   the end of CMU's short hand model. The knuckles (metacarpal heads) are some 8–10 cm from
//!   the wrist in an adult, so that End Site is the nearest point of the model to them, and
//!   the hand is that End Site. Boxing has no hand joint: the hand is the wrist's End Site,
//!   15 cm beyond the wrist along the forearm (somewhat beyond the knuckles: the end of that
//!   skeleton's hand). A skeleton with neither a finger joint nor an End Site on the
//!   wrist gets the hand at `wrist + 0.4 · (wrist − elbow)` ([`HAND_EXTRAPOLATION`]).
//! - **Neck** (base of the neck, C7) is the joint where the neck segment starts, at the top
//!   of the thorax where the clavicles start too: MotionBuilder `Neck` (zero offset from
//!   `Spine1`, the same point as `LeftShoulder` / `RightShoulder`; `Neck1`, 1.57 units up,
//!   is mid-neck), 3dsMax `lowerneck` (zero offset from `Chest2`, with the collars; its
//!   `Neck` is mid-neck), Boxing `Neck` (at the top of `Chest`, with the collars). In the
//!   CMU T-pose it lies at 0.82 of the head-top height, the usual height of C7.
//! - **Head** (centre of the head): the `Head` joint is where the head segment starts, at the
//!   top of the neck, and its End Site is the top of the head; the midpoint of the two is
//!   used for every scheme. In Boxing (`Head` 17 cm below the top) that is 8.5 cm below the
//!   top, about the centre of a head. In the CMU files (`Head` about 1.6 units, 9 cm, below
//!   its End Site) it is 4.5 cm below the End Site; the `Head` joint itself sits at 0.94 of
//!   the head-top height there, so a CMU head centre could also be argued to be nearer the
//!   `Head` joint.
//!
//! **Units** ([`detect_unit_m`]): the rest pose's stature ([`rest_stature_units`]: the `Head`
//! End Site's height above the lowest point, in file units) decides among CMU units
//! (1/0.45 inch = 0.056444 m), metres, centimetres and inches: the one that puts the stature
//! within 1.2–2.2 m. [`SkeletonMapping::with_unit`] overrides it.

pub mod parse;
pub mod pose;
pub mod skeleton;

pub use parse::{BvhEndSite, BvhError, BvhJoint, BvhMotion, Channel, parse_bvh};
pub use pose::{BvhPose, axis_rotation};
pub use skeleton::{
    CMU_UNIT_M, HAND_EXTRAPOLATION, JointSource, MappingError, NamingScheme, PointRef,
    STATURE_RANGE_M, SkeletonMapping, UNIT_CANDIDATES, bvh_to_world, detect_unit_m,
    rest_stature_units, skeleton_positions,
};
