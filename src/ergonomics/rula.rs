//! RULA, the Rapid Upper Limb Assessment.
//!
//! After L. McAtamney and E. N. Corlett (1993), "RULA: a survey method for the investigation
//! of work-related upper limb disorders", *Applied Ergonomics* 24(2), 91–99,
//! doi:10.1016/0003-6870(93)90080-S.
//!
//! # Steps (one side at a time, as the paper assesses)
//!
//! Group A, the arm and wrist of the scored side:
//! 1. upper arm 1–6: 20° extension to 20° flexion 1; more than 20° extension or 20–45°
//!    flexion 2; 45–90° 3; more than 90° 4; +1 shoulder raised, +1 upper arm abducted,
//!    −1 arm supported or person leaning (never below 1);
//! 2. lower arm 1–3: elbow flexion 60–100° 1, otherwise 2; +1 if the arm works across the
//!    midline of the body or out to the side (one +1 for either);
//! 3. wrist 1–4: neutral (0°) 1; 0–15° flexion or extension 2; more than 15° 3; +1 if the
//!    wrist is bent from the midline (radial or ulnar deviation);
//! 4. wrist twist 1–2: mainly in the mid-range of twist 1, at or near the end of range 2;
//! 5. Table A → posture score A (1–9); + muscle use (0–1) + force/load (0–3) → score C.
//!
//! Group B, shared by both sides:
//! 6. neck 1–6: 0–10° flexion 1; 10–20° 2; more than 20° 3; in extension 4; +1 twisted,
//!    +1 side-bent;
//! 7. trunk 1–6: upright, or seated and well supported (hip–trunk angle 90° or more) 1;
//!    0–20° flexion 2; 20–60° 3; more than 60° 4; +1 twisted, +1 side-bent. The paper gives
//!    no band for trunk *extension*; it is scored here as upright (1), as the worksheet's 0°
//!    picture is;
//! 8. legs 1–2: legs and feet supported and weight evenly balanced 1, otherwise 2;
//! 9. Table B → posture score B (1–9); + muscle use (0–1) + force/load (0–3) → score D.
//!
//! Then Table C (score C read as 8 when above 8, score D as 7 when above 7) gives the grand
//! score 1–7, and the grand score the action level: 1–2 → 1, 3–4 → 2, 5–6 → 3, 7 → 4.
//!
//! Muscle use is the paper's "1 if the posture is mainly static (e.g. held for longer than
//! 1 min) or repeated more than 4 times per minute", so it is 0 or 1. Force/load: 0 no
//! resistance or less than 2 kg intermittent; 1 2–10 kg intermittent; 2 2–10 kg static or
//! repeated, or 10 kg or more intermittent; 3 10 kg or more static or repeated, or shock or
//! forces with a rapid build-up.
//!
//! Angle conventions, band edges and input checks are those of the [parent
//! module](super): degrees, flexion positive, a value on a band edge in the less severe band,
//! NaN or beyond ±360° an error naming the field.
//!
//! # Sources of the tables
//!
//! Tables A, B and C are transcribed from the paper's score tables as reproduced on the
//! RULA Employee Assessment Worksheet (Middlesworth, ergo-plus.com), which matches the paper.
//! They were cross-checked cell by cell against independent public implementations found in
//! public GitHub code: a Python one keyed by `(upper arm, lower arm)`, a Persian JavaScript
//! port citing the paper, a Japanese JavaScript one, and several ROS/Python RULA nodes. Tables
//! B and C agree in all of them. Table A has two known disagreements, both kept as in the
//! paper/worksheet here:
//! - upper arm 5, lower arm 2, wrist 3, wrist twist 2: the paper/worksheet and most
//!   implementations give **7**; a family of JavaScript/PHP implementations (Portuguese and
//!   French three.js ports, apparently copied from one another) gives 6.
//! - the Cornell University variant of the worksheet (upper arm "−15° to 15°", separate +1
//!   for "across midline" and "out to side") prints a different Table A (e.g. upper arm 1,
//!   lower arm 3 reads `2 3 2 3 3 3 4 4`, upper arm 6, lower arm 2 starts with 7); that
//!   variant is not the published method and is not followed.

use serde::Serialize;

use super::{
    PostureInputError, Side, adjusted_upper_arm_score, check_angle, check_score,
    lower_arm_position_score, table_index,
};

/// Largest muscle use score on the worksheet (+1 for static or repeated).
pub const MAX_MUSCLE_USE_SCORE: u8 = 1;
/// Largest force/load score on the worksheet.
pub const MAX_FORCE_LOAD_SCORE: u8 = 3;

/// Table A: posture score A, indexed `[upper arm − 1][lower arm − 1][wrist − 1][wrist twist − 1]`.
#[rustfmt::skip]
const TABLE_A: [[[[u8; 2]; 4]; 3]; 6] = [
    // upper arm 1
    [
        [[1, 2], [2, 2], [2, 3], [3, 3]],
        [[2, 2], [2, 2], [3, 3], [3, 3]],
        [[2, 3], [3, 3], [3, 3], [4, 4]],
    ],
    // upper arm 2
    [
        [[2, 3], [3, 3], [3, 4], [4, 4]],
        [[3, 3], [3, 3], [3, 4], [4, 4]],
        [[3, 4], [4, 4], [4, 4], [5, 5]],
    ],
    // upper arm 3
    [
        [[3, 3], [4, 4], [4, 4], [5, 5]],
        [[3, 4], [4, 4], [4, 4], [5, 5]],
        [[4, 4], [4, 4], [4, 5], [5, 5]],
    ],
    // upper arm 4
    [
        [[4, 4], [4, 4], [4, 5], [5, 5]],
        [[4, 4], [4, 4], [4, 5], [5, 5]],
        [[4, 4], [4, 5], [5, 5], [6, 6]],
    ],
    // upper arm 5
    [
        [[5, 5], [5, 5], [5, 6], [6, 7]],
        // Wrist 3, twist 2 is 7 in the paper and worksheet; some public ports print 6.
        [[5, 6], [6, 6], [6, 7], [7, 7]],
        [[6, 6], [6, 7], [7, 7], [7, 8]],
    ],
    // upper arm 6
    [
        [[7, 7], [7, 7], [7, 8], [8, 9]],
        [[8, 8], [8, 8], [8, 9], [9, 9]],
        [[9, 9], [9, 9], [9, 9], [9, 9]],
    ],
];

/// Table B: posture score B, indexed `[neck − 1][trunk − 1][legs − 1]`.
#[rustfmt::skip]
const TABLE_B: [[[u8; 2]; 6]; 6] = [
    [[1, 3], [2, 3], [3, 4], [5, 5], [6, 6], [7, 7]],
    [[2, 3], [2, 3], [4, 5], [5, 5], [6, 7], [7, 7]],
    [[3, 3], [3, 4], [4, 5], [5, 6], [6, 7], [7, 7]],
    [[5, 5], [5, 6], [6, 7], [7, 7], [7, 7], [8, 8]],
    [[7, 7], [7, 7], [7, 8], [8, 8], [8, 8], [8, 8]],
    [[8, 8], [8, 8], [8, 8], [8, 9], [9, 9], [9, 9]],
];

/// Table C: grand score, indexed `[min(score C, 8) − 1][min(score D, 7) − 1]`.
#[rustfmt::skip]
const TABLE_C: [[u8; 7]; 8] = [
    [1, 2, 3, 3, 4, 5, 5],
    [2, 2, 3, 4, 4, 5, 5],
    [3, 3, 3, 4, 4, 5, 6],
    [3, 3, 3, 4, 5, 6, 6],
    [4, 4, 4, 5, 6, 7, 7],
    [4, 4, 5, 6, 6, 7, 7],
    [5, 5, 6, 6, 7, 7, 7],
    [5, 5, 6, 7, 7, 7, 7],
];

/// How far the wrist is twisted (pronation/supination), the RULA wrist twist score.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum WristTwist {
    /// Mainly in the mid-range of twist: score 1.
    #[default]
    MidRange,
    /// At or near the end of the range of twist: score 2.
    AtOrNearEndOfRange,
}

/// The group A inputs of one arm. Angles in degrees, signs as in the [parent module](super).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RulaArmPosture {
    /// Upper-arm flexion against the trunk: 0 = hanging along the trunk, positive = flexion
    /// (forward), negative = extension (behind the trunk).
    pub upper_arm_flexion_deg: f64,
    /// The shoulder is raised (shrugged): +1.
    pub shoulder_raised: bool,
    /// The upper arm is abducted (out to the side): +1.
    pub upper_arm_abducted: bool,
    /// The arm is supported, or the person is leaning on it: −1.
    pub arm_supported_or_leaning: bool,
    /// Elbow flexion, the angle between the upper-arm and forearm axes: 0 = straight arm.
    pub elbow_flexion_deg: f64,
    /// The forearm works across the midline of the body or out to the side: +1.
    pub lower_arm_across_midline_or_out_to_side: bool,
    /// Wrist flexion (positive) or extension (negative): 0 = hand in line with the forearm.
    pub wrist_flexion_deg: f64,
    /// The wrist is bent from the midline (radial or ulnar deviation): +1.
    pub wrist_deviated: bool,
    /// How far the wrist is twisted.
    pub wrist_twist: WristTwist,
    /// Group A muscle use score, 0 or 1: 1 if the posture is mainly static (held longer than
    /// 1 min) or the action is repeated more than 4 times a minute.
    pub muscle_use_score: u8,
    /// Group A force/load score, 0–3 (see the [module docs](self)).
    pub force_load_score: u8,
}

impl Default for RulaArmPosture {
    /// The lowest-scoring arm: hanging along the trunk with the elbow at 80° (inside the
    /// 60–100° band), straight wrist twisted mid-range, no muscle use score, no load.
    fn default() -> Self {
        Self {
            upper_arm_flexion_deg: 0.0,
            shoulder_raised: false,
            upper_arm_abducted: false,
            arm_supported_or_leaning: false,
            elbow_flexion_deg: 80.0,
            lower_arm_across_midline_or_out_to_side: false,
            wrist_flexion_deg: 0.0,
            wrist_deviated: false,
            wrist_twist: WristTwist::MidRange,
            muscle_use_score: 0,
            force_load_score: 0,
        }
    }
}

/// The whole RULA input of one frame: both arms (group A, scored one side at a time) and the
/// neck, trunk and legs (group B). Angles in degrees, signs as in the [parent module](super).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RulaPosture {
    pub left_arm: RulaArmPosture,
    pub right_arm: RulaArmPosture,
    /// Neck flexion against the trunk: positive = flexion, negative = extension.
    pub neck_flexion_deg: f64,
    /// The neck is twisted: +1.
    pub neck_twisted: bool,
    /// The neck is side-bent: +1.
    pub neck_side_bent: bool,
    /// Trunk flexion from upright: positive = flexion, negative = extension (scored as
    /// upright, see the [module docs](self)).
    pub trunk_flexion_deg: f64,
    /// The trunk is twisted: +1.
    pub trunk_twisted: bool,
    /// The trunk is side-bent: +1.
    pub trunk_side_bent: bool,
    /// Seated with the trunk well supported (hip–trunk angle 90° or more): the trunk position
    /// scores 1 whatever `trunk_flexion_deg` is.
    pub trunk_well_supported_seated: bool,
    /// Legs and feet supported and the weight evenly balanced (1); `false` scores 2.
    pub legs_and_feet_supported_and_balanced: bool,
    /// Group B muscle use score, 0 or 1 (as for the arm).
    pub neck_trunk_legs_muscle_use_score: u8,
    /// Group B force/load score, 0–3 (as for the arm).
    pub neck_trunk_legs_force_load_score: u8,
}

impl Default for RulaPosture {
    /// The lowest-scoring posture: standing upright, balanced on both feet, both arms as
    /// [`RulaArmPosture::default`], no muscle use score, no load. It scores grand score 1.
    fn default() -> Self {
        Self {
            left_arm: RulaArmPosture::default(),
            right_arm: RulaArmPosture::default(),
            neck_flexion_deg: 0.0,
            neck_twisted: false,
            neck_side_bent: false,
            trunk_flexion_deg: 0.0,
            trunk_twisted: false,
            trunk_side_bent: false,
            trunk_well_supported_seated: false,
            legs_and_feet_supported_and_balanced: true,
            neck_trunk_legs_muscle_use_score: 0,
            neck_trunk_legs_force_load_score: 0,
        }
    }
}

impl RulaPosture {
    /// The arm of `side`.
    pub fn arm(&self, side: Side) -> &RulaArmPosture {
        match side {
            Side::Left => &self.left_arm,
            Side::Right => &self.right_arm,
        }
    }
}

/// The RULA action level of a grand score.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum RulaActionLevel {
    /// Action level 1 (grand score 1–2): acceptable if not maintained or repeated for long
    /// periods.
    AcceptableIfNotProlonged,
    /// Action level 2 (3–4): further investigation is needed and changes may be required.
    InvestigateChangesMayBeNeeded,
    /// Action level 3 (5–6): investigation and changes are required soon.
    InvestigateAndChangeSoon,
    /// Action level 4 (7): investigation and changes are required immediately.
    InvestigateAndChangeNow,
}

impl RulaActionLevel {
    /// The four levels, 1 to 4.
    pub const ALL: [RulaActionLevel; 4] = [
        RulaActionLevel::AcceptableIfNotProlonged,
        RulaActionLevel::InvestigateChangesMayBeNeeded,
        RulaActionLevel::InvestigateAndChangeSoon,
        RulaActionLevel::InvestigateAndChangeNow,
    ];

    /// The level of a grand score 1–7, `None` outside it.
    pub fn from_grand_score(grand_score: u8) -> Option<Self> {
        match grand_score {
            1 | 2 => Some(Self::AcceptableIfNotProlonged),
            3 | 4 => Some(Self::InvestigateChangesMayBeNeeded),
            5 | 6 => Some(Self::InvestigateAndChangeSoon),
            7 => Some(Self::InvestigateAndChangeNow),
            _ => None,
        }
    }

    /// The action level's number, 1–4.
    pub fn number(self) -> u8 {
        match self {
            Self::AcceptableIfNotProlonged => 1,
            Self::InvestigateChangesMayBeNeeded => 2,
            Self::InvestigateAndChangeSoon => 3,
            Self::InvestigateAndChangeNow => 4,
        }
    }

    /// The paper's wording of the level.
    pub fn description(self) -> &'static str {
        match self {
            Self::AcceptableIfNotProlonged => {
                "acceptable if not maintained or repeated for long periods"
            }
            Self::InvestigateChangesMayBeNeeded => {
                "further investigation is needed and changes may be required"
            }
            Self::InvestigateAndChangeSoon => "investigation and changes are required soon",
            Self::InvestigateAndChangeNow => "investigation and changes are required immediately",
        }
    }
}

/// One side's RULA score with every intermediate step, as a filled-in worksheet shows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub struct RulaScore {
    /// The arm scored in group A.
    pub side: Side,
    /// Upper arm score, 1–6.
    pub upper_arm: u8,
    /// Lower arm score, 1–3.
    pub lower_arm: u8,
    /// Wrist score, 1–4.
    pub wrist: u8,
    /// Wrist twist score, 1–2.
    pub wrist_twist: u8,
    /// Table A, 1–9.
    pub posture_score_a: u8,
    /// Posture score A + muscle use + force/load, 1–13 (Table C reads it as 8 above 8).
    pub score_c: u8,
    /// Neck score, 1–6.
    pub neck: u8,
    /// Trunk score, 1–6.
    pub trunk: u8,
    /// Legs score, 1–2.
    pub legs: u8,
    /// Table B, 1–9.
    pub posture_score_b: u8,
    /// Posture score B + muscle use + force/load, 1–13 (Table C reads it as 7 above 7).
    pub score_d: u8,
    /// Table C, 1–7.
    pub grand_score: u8,
    /// The action level of the grand score.
    pub action_level: RulaActionLevel,
}

/// Table A: posture score A of the group A body-part scores, `None` when one is outside
/// its range (upper arm 1–6, lower arm 1–3, wrist 1–4, wrist twist 1–2).
pub fn table_a(upper_arm: u8, lower_arm: u8, wrist: u8, wrist_twist: u8) -> Option<u8> {
    let in_range = (1..=6).contains(&upper_arm)
        && (1..=3).contains(&lower_arm)
        && (1..=4).contains(&wrist)
        && (1..=2).contains(&wrist_twist);
    in_range.then(|| lookup_table_a(upper_arm, lower_arm, wrist, wrist_twist))
}

/// Table B: posture score B of the group B body-part scores, `None` when one is outside its
/// range (neck 1–6, trunk 1–6, legs 1–2).
pub fn table_b(neck: u8, trunk: u8, legs: u8) -> Option<u8> {
    let in_range = (1..=6).contains(&neck) && (1..=6).contains(&trunk) && (1..=2).contains(&legs);
    in_range.then(|| lookup_table_b(neck, trunk, legs))
}

/// Table C: the grand score of score C and score D. As in the paper, a score C above 8 reads
/// the "8+" row and a score D above 7 the "7+" column; `None` when either is 0.
pub fn table_c(score_c: u8, score_d: u8) -> Option<u8> {
    (score_c >= 1 && score_d >= 1).then(|| lookup_table_c(score_c, score_d))
}

fn lookup_table_a(upper_arm: u8, lower_arm: u8, wrist: u8, wrist_twist: u8) -> u8 {
    TABLE_A[table_index(upper_arm, 6)][table_index(lower_arm, 3)][table_index(wrist, 4)]
        [table_index(wrist_twist, 2)]
}

fn lookup_table_b(neck: u8, trunk: u8, legs: u8) -> u8 {
    TABLE_B[table_index(neck, 6)][table_index(trunk, 6)][table_index(legs, 2)]
}

fn lookup_table_c(score_c: u8, score_d: u8) -> u8 {
    TABLE_C[table_index(score_c, 8)][table_index(score_d, 7)]
}

fn upper_arm_score(arm: &RulaArmPosture) -> u8 {
    adjusted_upper_arm_score(
        arm.upper_arm_flexion_deg,
        arm.shoulder_raised,
        arm.upper_arm_abducted,
        arm.arm_supported_or_leaning,
    )
}

fn lower_arm_score(arm: &RulaArmPosture) -> u8 {
    lower_arm_position_score(arm.elbow_flexion_deg)
        + u8::from(arm.lower_arm_across_midline_or_out_to_side)
}

fn wrist_score(arm: &RulaArmPosture) -> u8 {
    let bend = arm.wrist_flexion_deg.abs();
    let position = if bend == 0.0 {
        1
    } else if bend <= 15.0 {
        2
    } else {
        3
    };
    position + u8::from(arm.wrist_deviated)
}

fn wrist_twist_score(twist: WristTwist) -> u8 {
    match twist {
        WristTwist::MidRange => 1,
        WristTwist::AtOrNearEndOfRange => 2,
    }
}

fn neck_score(posture: &RulaPosture) -> u8 {
    let flexion = posture.neck_flexion_deg;
    let position = if flexion < 0.0 {
        4
    } else if flexion <= 10.0 {
        1
    } else if flexion <= 20.0 {
        2
    } else {
        3
    };
    position + u8::from(posture.neck_twisted) + u8::from(posture.neck_side_bent)
}

fn trunk_score(posture: &RulaPosture) -> u8 {
    let flexion = posture.trunk_flexion_deg;
    let position = if posture.trunk_well_supported_seated || flexion <= 0.0 {
        1
    } else if flexion <= 20.0 {
        2
    } else if flexion <= 60.0 {
        3
    } else {
        4
    };
    position + u8::from(posture.trunk_twisted) + u8::from(posture.trunk_side_bent)
}

fn legs_score(posture: &RulaPosture) -> u8 {
    if posture.legs_and_feet_supported_and_balanced {
        1
    } else {
        2
    }
}

fn validate_arm(arm: &RulaArmPosture, side: Side) -> Result<(), PostureInputError> {
    let prefix = side.arm_field();
    check_angle(prefix, "upper_arm_flexion_deg", arm.upper_arm_flexion_deg)?;
    check_angle(prefix, "elbow_flexion_deg", arm.elbow_flexion_deg)?;
    check_angle(prefix, "wrist_flexion_deg", arm.wrist_flexion_deg)?;
    check_score(
        prefix,
        "muscle_use_score",
        arm.muscle_use_score,
        MAX_MUSCLE_USE_SCORE,
    )?;
    check_score(
        prefix,
        "force_load_score",
        arm.force_load_score,
        MAX_FORCE_LOAD_SCORE,
    )
}

fn validate_neck_trunk_legs(posture: &RulaPosture) -> Result<(), PostureInputError> {
    check_angle("", "neck_flexion_deg", posture.neck_flexion_deg)?;
    check_angle("", "trunk_flexion_deg", posture.trunk_flexion_deg)?;
    check_score(
        "",
        "neck_trunk_legs_muscle_use_score",
        posture.neck_trunk_legs_muscle_use_score,
        MAX_MUSCLE_USE_SCORE,
    )?;
    check_score(
        "",
        "neck_trunk_legs_force_load_score",
        posture.neck_trunk_legs_force_load_score,
        MAX_FORCE_LOAD_SCORE,
    )
}

/// Scores one side: the arm of `side` in group A, the shared neck, trunk and legs in group B.
///
/// Only the inputs this side reads are checked (the other arm may be NaN, e.g. occluded).
pub fn score_side(posture: &RulaPosture, side: Side) -> Result<RulaScore, PostureInputError> {
    let arm = posture.arm(side);
    validate_arm(arm, side)?;
    validate_neck_trunk_legs(posture)?;

    let upper_arm = upper_arm_score(arm);
    let lower_arm = lower_arm_score(arm);
    let wrist = wrist_score(arm);
    let wrist_twist = wrist_twist_score(arm.wrist_twist);
    let posture_score_a = lookup_table_a(upper_arm, lower_arm, wrist, wrist_twist);
    let score_c = posture_score_a + arm.muscle_use_score + arm.force_load_score;

    let neck = neck_score(posture);
    let trunk = trunk_score(posture);
    let legs = legs_score(posture);
    let posture_score_b = lookup_table_b(neck, trunk, legs);
    let score_d = posture_score_b
        + posture.neck_trunk_legs_muscle_use_score
        + posture.neck_trunk_legs_force_load_score;

    let grand_score = lookup_table_c(score_c, score_d);
    let action_level = match RulaActionLevel::from_grand_score(grand_score) {
        Some(level) => level,
        // Table C holds only 1–7.
        None => RulaActionLevel::InvestigateAndChangeNow,
    };
    Ok(RulaScore {
        side,
        upper_arm,
        lower_arm,
        wrist,
        wrist_twist,
        posture_score_a,
        score_c,
        neck,
        trunk,
        legs,
        posture_score_b,
        score_d,
        grand_score,
        action_level,
    })
}

/// Scores both sides and returns the worse: the higher grand score, then the higher score C,
/// then the higher posture score A; on a full tie the right side. Both arms are checked.
pub fn score_worse_side(posture: &RulaPosture) -> Result<RulaScore, PostureInputError> {
    let left = score_side(posture, Side::Left)?;
    let right = score_side(posture, Side::Right)?;
    let severity = |score: &RulaScore| (score.grand_score, score.score_c, score.posture_score_a);
    Ok(if severity(&left) > severity(&right) {
        left
    } else {
        right
    })
}

#[cfg(test)]
mod tests;
