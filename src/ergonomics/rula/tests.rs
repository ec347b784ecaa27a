//! Tests of [`super`] (rula).

use super::*;

// ---------------------------------------------------------------------------------
// Every table cell against an independent copy typed in another layout.
// ---------------------------------------------------------------------------------

/// Table A row by row as printed on the paper's/worksheet's Table A: upper arm, lower
/// arm, then wrist 1 (twist 1, twist 2), wrist 2 (…), wrist 3 (…), wrist 4 (…).
#[rustfmt::skip]
const PUBLISHED_TABLE_A_ROWS: [(u8, u8, [u8; 8]); 18] = [
    (1, 1, [1, 2,  2, 2,  2, 3,  3, 3]),
    (1, 2, [2, 2,  2, 2,  3, 3,  3, 3]),
    (1, 3, [2, 3,  3, 3,  3, 3,  4, 4]),
    (2, 1, [2, 3,  3, 3,  3, 4,  4, 4]),
    (2, 2, [3, 3,  3, 3,  3, 4,  4, 4]),
    (2, 3, [3, 4,  4, 4,  4, 4,  5, 5]),
    (3, 1, [3, 3,  4, 4,  4, 4,  5, 5]),
    (3, 2, [3, 4,  4, 4,  4, 4,  5, 5]),
    (3, 3, [4, 4,  4, 4,  4, 5,  5, 5]),
    (4, 1, [4, 4,  4, 4,  4, 5,  5, 5]),
    (4, 2, [4, 4,  4, 4,  4, 5,  5, 5]),
    (4, 3, [4, 4,  4, 5,  5, 5,  6, 6]),
    (5, 1, [5, 5,  5, 5,  5, 6,  6, 7]),
    (5, 2, [5, 6,  6, 6,  6, 7,  7, 7]),
    (5, 3, [6, 6,  6, 7,  7, 7,  7, 8]),
    (6, 1, [7, 7,  7, 7,  7, 8,  8, 9]),
    (6, 2, [8, 8,  8, 8,  8, 9,  9, 9]),
    (6, 3, [9, 9,  9, 9,  9, 9,  9, 9]),
];

/// Table B row by row as printed: neck, then trunk 1 (legs 1, legs 2) … trunk 6 (…).
#[rustfmt::skip]
const PUBLISHED_TABLE_B_ROWS: [(u8, [u8; 12]); 6] = [
    (1, [1, 3,  2, 3,  3, 4,  5, 5,  6, 6,  7, 7]),
    (2, [2, 3,  2, 3,  4, 5,  5, 5,  6, 7,  7, 7]),
    (3, [3, 3,  3, 4,  4, 5,  5, 6,  6, 7,  7, 7]),
    (4, [5, 5,  5, 6,  6, 7,  7, 7,  7, 7,  8, 8]),
    (5, [7, 7,  7, 7,  7, 8,  8, 8,  8, 8,  8, 8]),
    (6, [8, 8,  8, 8,  8, 8,  8, 9,  9, 9,  9, 9]),
];

/// Table C column by column (transposed from print): score D, then the grand scores for
/// score C = 1, 2, …, 8+.
#[rustfmt::skip]
const PUBLISHED_TABLE_C_COLUMNS: [(u8, [u8; 8]); 7] = [
    (1, [1, 2, 3, 3, 4, 4, 5, 5]),
    (2, [2, 2, 3, 3, 4, 4, 5, 5]),
    (3, [3, 3, 3, 3, 4, 5, 6, 6]),
    (4, [3, 4, 4, 4, 5, 6, 6, 7]),
    (5, [4, 4, 4, 5, 6, 6, 7, 7]),
    (6, [5, 5, 5, 6, 7, 7, 7, 7]),
    (7, [5, 5, 6, 6, 7, 7, 7, 7]),
];

#[test]
fn table_a_every_cell_matches_the_published_table() {
    let mut cells = 0;
    for (upper_arm, lower_arm, row) in PUBLISHED_TABLE_A_ROWS {
        for wrist in 1..=4u8 {
            for wrist_twist in 1..=2u8 {
                let expected = row[usize::from((wrist - 1) * 2 + (wrist_twist - 1))];
                assert_eq!(
                    table_a(upper_arm, lower_arm, wrist, wrist_twist),
                    Some(expected),
                    "Table A upper arm {upper_arm}, lower arm {lower_arm}, \
                     wrist {wrist}, twist {wrist_twist}"
                );
                cells += 1;
            }
        }
    }
    assert_eq!(cells, 6 * 3 * 4 * 2);
}

#[test]
fn table_a_disputed_cell_follows_the_paper() {
    // Upper arm 5, lower arm 2, wrist 3, wrist twist 2: 7 in the paper and worksheet,
    // 6 in some public ports.
    assert_eq!(table_a(5, 2, 3, 2), Some(7));
}

#[test]
fn table_b_every_cell_matches_the_published_table() {
    let mut cells = 0;
    for (neck, row) in PUBLISHED_TABLE_B_ROWS {
        for trunk in 1..=6u8 {
            for legs in 1..=2u8 {
                let expected = row[usize::from((trunk - 1) * 2 + (legs - 1))];
                assert_eq!(
                    table_b(neck, trunk, legs),
                    Some(expected),
                    "Table B neck {neck}, trunk {trunk}, legs {legs}"
                );
                cells += 1;
            }
        }
    }
    assert_eq!(cells, 6 * 6 * 2);
}

#[test]
fn table_c_every_cell_matches_the_published_table() {
    let mut cells = 0;
    for (score_d, column) in PUBLISHED_TABLE_C_COLUMNS {
        for (row, &expected) in column.iter().enumerate() {
            let score_c = row as u8 + 1;
            assert_eq!(
                table_c(score_c, score_d),
                Some(expected),
                "Table C score C {score_c}, score D {score_d}"
            );
            cells += 1;
        }
    }
    assert_eq!(cells, 8 * 7);
}

#[test]
fn table_c_reads_scores_past_its_edges_as_eight_plus_and_seven_plus() {
    for score_c in 8..=13 {
        for score_d in 7..=13 {
            assert_eq!(table_c(score_c, score_d), Some(7));
        }
    }
    assert_eq!(table_c(13, 1), table_c(8, 1));
    assert_eq!(table_c(1, 13), table_c(1, 7));
    assert_eq!(table_c(3, 9), table_c(3, 7));
    assert_eq!(table_c(0, 1), None);
    assert_eq!(table_c(1, 0), None);
}

#[test]
fn table_accessors_refuse_body_part_scores_outside_their_range() {
    assert_eq!(table_a(0, 1, 1, 1), None);
    assert_eq!(table_a(7, 1, 1, 1), None);
    assert_eq!(table_a(1, 4, 1, 1), None);
    assert_eq!(table_a(1, 1, 5, 1), None);
    assert_eq!(table_a(1, 1, 1, 3), None);
    assert_eq!(table_b(0, 1, 1), None);
    assert_eq!(table_b(7, 1, 1), None);
    assert_eq!(table_b(1, 7, 1), None);
    assert_eq!(table_b(1, 1, 3), None);
}

#[test]
fn tables_never_decrease_when_a_body_part_score_rises() {
    for ua in 1..=6u8 {
        for la in 1..=3u8 {
            for w in 1..=4u8 {
                for t in 1..=2u8 {
                    let here = table_a(ua, la, w, t);
                    for next in [
                        table_a(ua + 1, la, w, t),
                        table_a(ua, la + 1, w, t),
                        table_a(ua, la, w + 1, t),
                        table_a(ua, la, w, t + 1),
                    ]
                    .into_iter()
                    .flatten()
                    {
                        assert!(Some(next) >= here, "Table A at {ua} {la} {w} {t}");
                    }
                }
            }
        }
    }
    for neck in 1..=6u8 {
        for trunk in 1..=6u8 {
            for legs in 1..=2u8 {
                let here = table_b(neck, trunk, legs);
                for next in [
                    table_b(neck + 1, trunk, legs),
                    table_b(neck, trunk + 1, legs),
                    table_b(neck, trunk, legs + 1),
                ]
                .into_iter()
                .flatten()
                {
                    assert!(Some(next) >= here, "Table B at {neck} {trunk} {legs}");
                }
            }
        }
    }
    for c in 1..=8u8 {
        for d in 1..=7u8 {
            assert!(table_c(c + 1, d) >= table_c(c, d), "Table C at {c} {d}");
            assert!(table_c(c, d + 1) >= table_c(c, d), "Table C at {c} {d}");
        }
    }
}

// ---------------------------------------------------------------------------------
// Body-part scores at their band edges.
// ---------------------------------------------------------------------------------

fn arm_with(change: impl FnOnce(&mut RulaArmPosture)) -> RulaArmPosture {
    let mut arm = RulaArmPosture::default();
    change(&mut arm);
    arm
}

fn posture_with(change: impl FnOnce(&mut RulaPosture)) -> RulaPosture {
    let mut posture = RulaPosture::default();
    change(&mut posture);
    posture
}

#[test]
fn upper_arm_bands_and_adjustments() {
    for (flexion, expected) in [
        (-45.0, 2),
        (-20.01, 2),
        (-20.0, 1),
        (20.0, 1),
        (20.01, 2),
        (45.0, 2),
        (45.01, 3),
        (90.0, 3),
        (90.01, 4),
        (150.0, 4),
    ] {
        let arm = arm_with(|a| a.upper_arm_flexion_deg = flexion);
        assert_eq!(upper_arm_score(&arm), expected, "{flexion}°");
    }
    let raised = arm_with(|a| {
        a.upper_arm_flexion_deg = 30.0;
        a.shoulder_raised = true;
    });
    assert_eq!(upper_arm_score(&raised), 3);
    let raised_abducted_overhead = arm_with(|a| {
        a.upper_arm_flexion_deg = 120.0;
        a.shoulder_raised = true;
        a.upper_arm_abducted = true;
    });
    assert_eq!(upper_arm_score(&raised_abducted_overhead), 6);
    let supported_neutral = arm_with(|a| a.arm_supported_or_leaning = true);
    assert_eq!(upper_arm_score(&supported_neutral), 1, "never below 1");
    let supported_forward = arm_with(|a| {
        a.upper_arm_flexion_deg = 60.0;
        a.arm_supported_or_leaning = true;
    });
    assert_eq!(upper_arm_score(&supported_forward), 2);
}

#[test]
fn lower_arm_bands_and_midline_adjustment() {
    for (elbow, expected) in [
        (0.0, 2),
        (59.99, 2),
        (60.0, 1),
        (100.0, 1),
        (100.01, 2),
        (150.0, 2),
    ] {
        let arm = arm_with(|a| a.elbow_flexion_deg = elbow);
        assert_eq!(lower_arm_score(&arm), expected, "{elbow}°");
    }
    let across = arm_with(|a| a.lower_arm_across_midline_or_out_to_side = true);
    assert_eq!(lower_arm_score(&across), 2);
    let straight_across = arm_with(|a| {
        a.elbow_flexion_deg = 10.0;
        a.lower_arm_across_midline_or_out_to_side = true;
    });
    assert_eq!(lower_arm_score(&straight_across), 3);
}

#[test]
fn wrist_bands_deviation_and_twist() {
    for (bend, expected) in [
        (0.0, 1),
        (0.01, 2),
        (-0.01, 2),
        (15.0, 2),
        (-15.0, 2),
        (15.01, 3),
        (-15.01, 3),
        (70.0, 3),
    ] {
        let arm = arm_with(|a| a.wrist_flexion_deg = bend);
        assert_eq!(wrist_score(&arm), expected, "{bend}°");
    }
    let deviated_neutral = arm_with(|a| a.wrist_deviated = true);
    assert_eq!(wrist_score(&deviated_neutral), 2);
    let deviated_extended = arm_with(|a| {
        a.wrist_flexion_deg = -40.0;
        a.wrist_deviated = true;
    });
    assert_eq!(wrist_score(&deviated_extended), 4);
    assert_eq!(wrist_twist_score(WristTwist::MidRange), 1);
    assert_eq!(wrist_twist_score(WristTwist::AtOrNearEndOfRange), 2);
}

#[test]
fn neck_bands_and_adjustments() {
    for (flexion, expected) in [
        (-0.01, 4),
        (-30.0, 4),
        (0.0, 1),
        (10.0, 1),
        (10.01, 2),
        (20.0, 2),
        (20.01, 3),
        (60.0, 3),
    ] {
        let posture = posture_with(|p| p.neck_flexion_deg = flexion);
        assert_eq!(neck_score(&posture), expected, "{flexion}°");
    }
    let twisted_bent_flexed = posture_with(|p| {
        p.neck_flexion_deg = 30.0;
        p.neck_twisted = true;
        p.neck_side_bent = true;
    });
    assert_eq!(neck_score(&twisted_bent_flexed), 5);
    let twisted_bent_extended = posture_with(|p| {
        p.neck_flexion_deg = -10.0;
        p.neck_twisted = true;
        p.neck_side_bent = true;
    });
    assert_eq!(neck_score(&twisted_bent_extended), 6);
}

#[test]
fn trunk_bands_support_and_adjustments() {
    for (flexion, expected) in [
        (-15.0, 1),
        (0.0, 1),
        (0.01, 2),
        (20.0, 2),
        (20.01, 3),
        (60.0, 3),
        (60.01, 4),
        (100.0, 4),
    ] {
        let posture = posture_with(|p| p.trunk_flexion_deg = flexion);
        assert_eq!(trunk_score(&posture), expected, "{flexion}°");
    }
    let seated_supported = posture_with(|p| {
        p.trunk_flexion_deg = 10.0;
        p.trunk_well_supported_seated = true;
    });
    assert_eq!(trunk_score(&seated_supported), 1);
    let deep_twisted_bent = posture_with(|p| {
        p.trunk_flexion_deg = 70.0;
        p.trunk_twisted = true;
        p.trunk_side_bent = true;
    });
    assert_eq!(trunk_score(&deep_twisted_bent), 6);
}

#[test]
fn legs_supported_or_not() {
    assert_eq!(legs_score(&RulaPosture::default()), 1);
    let unbalanced = posture_with(|p| p.legs_and_feet_supported_and_balanced = false);
    assert_eq!(legs_score(&unbalanced), 2);
}

#[test]
fn action_levels_of_every_grand_score() {
    let expected = [(1, 1), (2, 1), (3, 2), (4, 2), (5, 3), (6, 3), (7, 4)];
    for (grand, level) in expected {
        assert_eq!(
            RulaActionLevel::from_grand_score(grand).map(RulaActionLevel::number),
            Some(level),
            "grand score {grand}"
        );
    }
    assert_eq!(RulaActionLevel::from_grand_score(0), None);
    assert_eq!(RulaActionLevel::from_grand_score(8), None);
    let numbers: Vec<u8> = RulaActionLevel::ALL.iter().map(|l| l.number()).collect();
    assert_eq!(numbers, [1, 2, 3, 4]);
}

#[test]
fn muscle_use_and_force_add_to_scores_c_and_d() {
    let mut posture = RulaPosture::default();
    posture.right_arm.muscle_use_score = 1;
    posture.right_arm.force_load_score = 3;
    posture.neck_trunk_legs_muscle_use_score = 1;
    posture.neck_trunk_legs_force_load_score = 2;
    let score = score_side(&posture, Side::Right).unwrap();
    assert_eq!((score.posture_score_a, score.score_c), (1, 5));
    assert_eq!((score.posture_score_b, score.score_d), (1, 4));
    // Table C, score C 5, score D 4 → 5.
    assert_eq!(score.grand_score, 5);
    // The left arm carries no load.
    assert_eq!(score_side(&posture, Side::Left).unwrap().score_c, 1);
}

// ---------------------------------------------------------------------------------
// Input checks.
// ---------------------------------------------------------------------------------

#[test]
fn nan_in_any_angle_is_an_error_naming_the_field() {
    type Setter = fn(&mut RulaPosture);
    let cases: [(Setter, &str); 5] = [
        (
            |p| p.right_arm.upper_arm_flexion_deg = f64::NAN,
            "right_arm.upper_arm_flexion_deg",
        ),
        (
            |p| p.right_arm.elbow_flexion_deg = f64::NAN,
            "right_arm.elbow_flexion_deg",
        ),
        (
            |p| p.right_arm.wrist_flexion_deg = f64::NAN,
            "right_arm.wrist_flexion_deg",
        ),
        (|p| p.neck_flexion_deg = f64::NAN, "neck_flexion_deg"),
        (|p| p.trunk_flexion_deg = f64::NAN, "trunk_flexion_deg"),
    ];
    for (set, field) in cases {
        let posture = posture_with(set);
        assert_eq!(
            score_side(&posture, Side::Right),
            Err(PostureInputError::NotANumber {
                field: field.into()
            })
        );
        assert!(score_worse_side(&posture).is_err(), "{field}");
    }
}

#[test]
fn absurd_angles_and_scores_out_of_range_are_errors() {
    let twisted_past_a_turn = posture_with(|p| p.left_arm.wrist_flexion_deg = 400.0);
    assert_eq!(
        score_side(&twisted_past_a_turn, Side::Left),
        Err(PostureInputError::AngleOutOfRange {
            field: "left_arm.wrist_flexion_deg".into(),
            value: 400.0
        })
    );
    let infinite = posture_with(|p| p.trunk_flexion_deg = f64::INFINITY);
    assert!(matches!(
        score_side(&infinite, Side::Left),
        Err(PostureInputError::AngleOutOfRange { .. })
    ));
    let muscle_two = posture_with(|p| p.left_arm.muscle_use_score = 2);
    assert_eq!(
        score_side(&muscle_two, Side::Left),
        Err(PostureInputError::ScoreOutOfRange {
            field: "left_arm.muscle_use_score".into(),
            value: 2,
            max: 1
        })
    );
    let force_four = posture_with(|p| p.neck_trunk_legs_force_load_score = 4);
    assert_eq!(
        score_side(&force_four, Side::Right),
        Err(PostureInputError::ScoreOutOfRange {
            field: "neck_trunk_legs_force_load_score".into(),
            value: 4,
            max: 3
        })
    );
}

#[test]
fn the_other_arm_is_not_needed_to_score_one_side() {
    let left_occluded = posture_with(|p| p.left_arm.upper_arm_flexion_deg = f64::NAN);
    assert!(score_side(&left_occluded, Side::Right).is_ok());
    assert!(score_side(&left_occluded, Side::Left).is_err());
}

#[test]
fn extreme_but_valid_inputs_score_within_the_published_ranges() {
    let mut worst = RulaPosture {
        neck_flexion_deg: -40.0,
        neck_twisted: true,
        neck_side_bent: true,
        trunk_flexion_deg: 90.0,
        trunk_twisted: true,
        trunk_side_bent: true,
        legs_and_feet_supported_and_balanced: false,
        neck_trunk_legs_muscle_use_score: 1,
        neck_trunk_legs_force_load_score: 3,
        ..Default::default()
    };
    worst.left_arm = RulaArmPosture {
        upper_arm_flexion_deg: 180.0,
        shoulder_raised: true,
        upper_arm_abducted: true,
        arm_supported_or_leaning: false,
        elbow_flexion_deg: 0.0,
        lower_arm_across_midline_or_out_to_side: true,
        wrist_flexion_deg: 80.0,
        wrist_deviated: true,
        wrist_twist: WristTwist::AtOrNearEndOfRange,
        muscle_use_score: 1,
        force_load_score: 3,
    };
    let score = score_side(&worst, Side::Left).unwrap();
    assert_eq!(
        (
            score.upper_arm,
            score.lower_arm,
            score.wrist,
            score.wrist_twist
        ),
        (6, 3, 4, 2)
    );
    assert_eq!((score.posture_score_a, score.score_c), (9, 13));
    assert_eq!((score.neck, score.trunk, score.legs), (6, 6, 2));
    assert_eq!((score.posture_score_b, score.score_d), (9, 13));
    assert_eq!(score.grand_score, 7);
    assert_eq!(score.action_level, RulaActionLevel::InvestigateAndChangeNow);

    for angle in [-360.0, -179.9, 0.0, 179.9, 360.0] {
        let mut posture = RulaPosture {
            neck_flexion_deg: angle,
            trunk_flexion_deg: angle,
            ..Default::default()
        };
        posture.right_arm.upper_arm_flexion_deg = angle;
        posture.right_arm.elbow_flexion_deg = angle;
        posture.right_arm.wrist_flexion_deg = angle;
        let score = score_side(&posture, Side::Right).unwrap();
        assert!((1..=7).contains(&score.grand_score), "{angle}°");
    }
}

// ---------------------------------------------------------------------------------
// Known postures scored by hand, step by step as on the worksheet.
// ---------------------------------------------------------------------------------

#[test]
fn default_posture_scores_grand_score_one() {
    let score = score_worse_side(&RulaPosture::default()).unwrap();
    assert_eq!(score.grand_score, 1);
    assert_eq!(
        score.action_level,
        RulaActionLevel::AcceptableIfNotProlonged
    );
}

#[test]
fn upright_neutral_standing_with_arms_hanging() {
    // Standing upright, arms hanging along the trunk, elbows nearly straight (5°),
    // wrists straight, head level, weight on both feet, no load.
    let mut posture = RulaPosture::default();
    posture.left_arm.elbow_flexion_deg = 5.0;
    posture.right_arm.elbow_flexion_deg = 5.0;
    // Step 1 upper arm 0° → 1. Step 2 lower arm 5° (0–60°) → 2. Step 3 wrist 0° → 1.
    // Step 4 twist mid-range → 1. Step 5 Table A (1, 2, 1, 1) → 2. Steps 6–7 +0 +0 →
    // score C 2. Step 9 neck 0° → 1. Step 10 trunk 0° → 1. Step 11 legs balanced → 1.
    // Step 12 Table B (1, 1, 1) → 1. Steps 13–14 +0 +0 → score D 1.
    // Table C (2, 1) → 2 → action level 1.
    let score = score_worse_side(&posture).unwrap();
    assert_eq!(
        (
            score.upper_arm,
            score.lower_arm,
            score.wrist,
            score.wrist_twist
        ),
        (1, 2, 1, 1)
    );
    assert_eq!((score.posture_score_a, score.score_c), (2, 2));
    assert_eq!((score.neck, score.trunk, score.legs), (1, 1, 1));
    assert_eq!((score.posture_score_b, score.score_d), (1, 1));
    assert_eq!(score.grand_score, 2);
    assert_eq!(score.action_level.number(), 1);
}

fn deep_trunk_flexion_straight_legs() -> RulaPosture {
    // Bending to the floor with straight legs: trunk 75° flexed, neck 15° flexed on the
    // trunk, arms hanging (70° flexion against the flexed trunk), elbows 10°, wrists 10°
    // flexed, twist mid-range, weight on both feet.
    let mut posture = RulaPosture {
        trunk_flexion_deg: 75.0,
        neck_flexion_deg: 15.0,
        ..Default::default()
    };
    posture.right_arm = RulaArmPosture {
        upper_arm_flexion_deg: 70.0,
        elbow_flexion_deg: 10.0,
        wrist_flexion_deg: 10.0,
        ..Default::default()
    };
    posture.left_arm = posture.right_arm;
    posture
}

#[test]
fn deep_trunk_flexion_with_straight_legs() {
    let posture = deep_trunk_flexion_straight_legs();
    // Step 1 upper arm 70° (45–90°) → 3. Step 2 lower arm 10° (0–60°) → 2.
    // Step 3 wrist 10° (0–15°) → 2. Step 4 twist → 1. Table A (3, 2, 2, 1) → 4.
    // No muscle use, no load → score C 4.
    // Step 9 neck 15° (10–20°) → 2. Step 10 trunk 75° (60°+) → 4. Step 11 legs → 1.
    // Table B (2, 4, 1) → 5 → score D 5.
    // Table C (4, 5) → 5 → action level 3.
    let score = score_side(&posture, Side::Right).unwrap();
    assert_eq!(
        (
            score.upper_arm,
            score.lower_arm,
            score.wrist,
            score.wrist_twist
        ),
        (3, 2, 2, 1)
    );
    assert_eq!((score.posture_score_a, score.score_c), (4, 4));
    assert_eq!((score.neck, score.trunk, score.legs), (2, 4, 1));
    assert_eq!((score.posture_score_b, score.score_d), (5, 5));
    assert_eq!(score.grand_score, 5);
    assert_eq!(
        score.action_level,
        RulaActionLevel::InvestigateAndChangeSoon
    );
}

#[test]
fn deep_trunk_flexion_lifting_more_than_ten_kilograms() {
    // The same posture lifting a box of more than 10 kg now and then with both hands:
    // force/load 2 ("10 kg or more intermittent") on both groups.
    let mut posture = deep_trunk_flexion_straight_legs();
    posture.right_arm.force_load_score = 2;
    posture.left_arm.force_load_score = 2;
    posture.neck_trunk_legs_force_load_score = 2;
    // Score C = 4 + 0 + 2 = 6; score D = 5 + 0 + 2 = 7; Table C (6, 7) → 7 → level 4.
    let score = score_worse_side(&posture).unwrap();
    assert_eq!((score.score_c, score.score_d), (6, 7));
    assert_eq!(score.grand_score, 7);
    assert_eq!(score.action_level, RulaActionLevel::InvestigateAndChangeNow);
}

#[test]
fn arms_overhead_with_shoulders_raised() {
    // Working overhead, held for minutes: upper arms 120° flexed, shoulders raised,
    // elbows 30°, wrists 20° extended, twist mid-range, neck 15° extended (looking up),
    // trunk upright, weight on both feet, no load; static, so muscle use 1 in both groups.
    let arm = RulaArmPosture {
        upper_arm_flexion_deg: 120.0,
        shoulder_raised: true,
        elbow_flexion_deg: 30.0,
        wrist_flexion_deg: -20.0,
        muscle_use_score: 1,
        ..Default::default()
    };
    let posture = RulaPosture {
        left_arm: arm,
        right_arm: arm,
        neck_flexion_deg: -15.0,
        neck_trunk_legs_muscle_use_score: 1,
        ..Default::default()
    };
    // Step 1 upper arm 120° (90°+) → 4, +1 shoulder raised → 5.
    // Step 2 lower arm 30° (0–60°) → 2. Step 3 wrist 20° extension (15°+) → 3.
    // Step 4 twist → 1. Table A (5, 2, 3, 1) → 6. + muscle 1 + force 0 → score C 7.
    // Step 9 neck in extension → 4. Step 10 trunk 0° → 1. Step 11 legs → 1.
    // Table B (4, 1, 1) → 5. + muscle 1 + force 0 → score D 6.
    // Table C (7, 6) → 7 → action level 4.
    let score = score_worse_side(&posture).unwrap();
    assert_eq!(
        (
            score.upper_arm,
            score.lower_arm,
            score.wrist,
            score.wrist_twist
        ),
        (5, 2, 3, 1)
    );
    assert_eq!((score.posture_score_a, score.score_c), (6, 7));
    assert_eq!((score.neck, score.trunk, score.legs), (4, 1, 1));
    assert_eq!((score.posture_score_b, score.score_d), (5, 6));
    assert_eq!(score.grand_score, 7);
    assert_eq!(score.action_level, RulaActionLevel::InvestigateAndChangeNow);
}

#[test]
fn deep_squat() {
    // Squatting to work near the floor: trunk 30° flexed, neck 20° flexed, weight not
    // evenly balanced on supported legs (squat), upper arms 30° flexed, elbows 90°,
    // wrists 5° flexed, twist mid-range, no load.
    let arm = RulaArmPosture {
        upper_arm_flexion_deg: 30.0,
        elbow_flexion_deg: 90.0,
        wrist_flexion_deg: 5.0,
        ..Default::default()
    };
    let posture = RulaPosture {
        left_arm: arm,
        right_arm: arm,
        trunk_flexion_deg: 30.0,
        neck_flexion_deg: 20.0,
        legs_and_feet_supported_and_balanced: false,
        ..Default::default()
    };
    // Step 1 upper arm 30° (20–45°) → 2. Step 2 lower arm 90° (60–100°) → 1.
    // Step 3 wrist 5° (0–15°) → 2. Step 4 twist → 1. Table A (2, 1, 2, 1) → 3 → score C 3.
    // Step 9 neck 20° (10–20°, edge in the lower band) → 2. Step 10 trunk 30° → 3.
    // Step 11 legs not balanced → 2. Table B (2, 3, 2) → 5 → score D 5.
    // Table C (3, 5) → 4 → action level 2.
    let score = score_worse_side(&posture).unwrap();
    assert_eq!(
        (
            score.upper_arm,
            score.lower_arm,
            score.wrist,
            score.wrist_twist
        ),
        (2, 1, 2, 1)
    );
    assert_eq!((score.posture_score_a, score.score_c), (3, 3));
    assert_eq!((score.neck, score.trunk, score.legs), (2, 3, 2));
    assert_eq!((score.posture_score_b, score.score_d), (5, 5));
    assert_eq!(score.grand_score, 4);
    assert_eq!(score.action_level.number(), 2);
}

#[test]
fn worse_side_is_the_arm_reaching_overhead() {
    let mut posture = RulaPosture::default();
    posture.left_arm.upper_arm_flexion_deg = 120.0;
    posture.left_arm.shoulder_raised = true;
    let left = score_side(&posture, Side::Left).unwrap();
    let right = score_side(&posture, Side::Right).unwrap();
    assert!(left.grand_score > right.grand_score);
    assert_eq!(score_worse_side(&posture).unwrap(), left);

    // A full tie keeps the right side.
    assert_eq!(
        score_worse_side(&RulaPosture::default()).unwrap().side,
        Side::Right
    );
    // Same grand score, higher score C on the left: the left is worse. Right: upper arm
    // 30° → 2, wrist 5° → 2, Table A (2, 1, 2, 1) → 3; left: upper arm 60° → 3, Table A
    // (3, 1, 2, 1) → 4; score D 1, and Table C (3, 1) = Table C (4, 1) = 3.
    let mut close = RulaPosture::default();
    close.right_arm.upper_arm_flexion_deg = 30.0;
    close.right_arm.wrist_flexion_deg = 5.0;
    close.left_arm.upper_arm_flexion_deg = 60.0;
    close.left_arm.wrist_flexion_deg = 5.0;
    let left = score_side(&close, Side::Left).unwrap();
    let right = score_side(&close, Side::Right).unwrap();
    assert_eq!((left.grand_score, right.grand_score), (3, 3));
    assert_eq!((left.score_c, right.score_c), (4, 3));
    assert_eq!(score_worse_side(&close).unwrap(), left);
}
