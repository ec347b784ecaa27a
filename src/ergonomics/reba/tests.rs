//! Tests of [`super`] (reba).

use super::*;

// ---------------------------------------------------------------------------------
// Every table cell against an independent copy typed in another layout.
// ---------------------------------------------------------------------------------

/// Table A as printed on the "Technical note" REBA worksheet: one row per neck and legs
/// score, the trunk scores 1–5 across.
#[rustfmt::skip]
const PUBLISHED_TABLE_A_ROWS: [(u8, u8, [u8; 5]); 12] = [
    // neck, legs, trunk 1..=5
    (1, 1, [1, 2, 2, 3, 4]),
    (1, 2, [2, 3, 4, 5, 6]),
    (1, 3, [3, 4, 5, 6, 7]),
    (1, 4, [4, 5, 6, 7, 8]),
    (2, 1, [1, 3, 4, 5, 6]),
    (2, 2, [2, 4, 5, 6, 7]),
    (2, 3, [3, 5, 6, 7, 8]),
    (2, 4, [4, 6, 7, 8, 9]),
    (3, 1, [3, 4, 5, 6, 7]),
    (3, 2, [3, 5, 6, 7, 8]),
    (3, 3, [5, 6, 7, 8, 9]),
    (3, 4, [6, 7, 8, 9, 9]),
];

/// Table B as printed on the same worksheet: one row per lower arm and wrist score, the
/// upper arm scores 1–6 across.
#[rustfmt::skip]
const PUBLISHED_TABLE_B_ROWS: [(u8, u8, [u8; 6]); 6] = [
    // lower arm, wrist, upper arm 1..=6
    (1, 1, [1, 1, 3, 4, 6, 7]),
    (1, 2, [2, 2, 4, 5, 7, 8]),
    (1, 3, [2, 3, 5, 5, 8, 8]),
    (2, 1, [1, 2, 4, 5, 7, 8]),
    (2, 2, [2, 3, 5, 6, 8, 9]),
    (2, 3, [3, 4, 5, 7, 8, 9]),
];

/// Table C column by column (transposed from print): score B, then the Table C scores
/// for score A = 1, 2, …, 12.
#[rustfmt::skip]
const PUBLISHED_TABLE_C_COLUMNS: [(u8, [u8; 12]); 12] = [
    ( 1, [1, 1, 2, 3, 4, 6, 7,  8,  9, 10, 11, 12]),
    ( 2, [1, 2, 3, 4, 4, 6, 7,  8,  9, 10, 11, 12]),
    ( 3, [1, 2, 3, 4, 4, 6, 7,  8,  9, 10, 11, 12]),
    ( 4, [2, 3, 3, 4, 5, 7, 8,  9, 10, 11, 11, 12]),
    ( 5, [3, 4, 4, 5, 6, 8, 9, 10, 10, 11, 12, 12]),
    ( 6, [3, 4, 5, 6, 7, 8, 9, 10, 10, 11, 12, 12]),
    ( 7, [4, 5, 6, 7, 8, 9, 9, 10, 11, 11, 12, 12]),
    ( 8, [5, 6, 7, 8, 8, 9, 10, 10, 11, 12, 12, 12]),
    ( 9, [6, 6, 7, 8, 9, 10, 10, 10, 11, 12, 12, 12]),
    (10, [7, 7, 8, 9, 9, 10, 11, 11, 12, 12, 12, 12]),
    (11, [7, 7, 8, 9, 9, 10, 11, 11, 12, 12, 12, 12]),
    (12, [7, 8, 8, 9, 9, 10, 11, 11, 12, 12, 12, 12]),
];

#[test]
fn table_a_every_cell_matches_the_published_table() {
    let mut cells = 0;
    for (neck, legs, trunk_row) in PUBLISHED_TABLE_A_ROWS {
        for (trunk_index, &expected) in trunk_row.iter().enumerate() {
            let trunk = trunk_index as u8 + 1;
            assert_eq!(
                table_a(trunk, neck, legs),
                Some(expected),
                "Table A trunk {trunk}, neck {neck}, legs {legs}"
            );
            cells += 1;
        }
    }
    assert_eq!(cells, 5 * 3 * 4);
}

#[test]
fn table_b_every_cell_matches_the_published_table() {
    let mut cells = 0;
    for (lower_arm, wrist, upper_arm_row) in PUBLISHED_TABLE_B_ROWS {
        for (upper_arm_index, &expected) in upper_arm_row.iter().enumerate() {
            let upper_arm = upper_arm_index as u8 + 1;
            assert_eq!(
                table_b(upper_arm, lower_arm, wrist),
                Some(expected),
                "Table B upper arm {upper_arm}, lower arm {lower_arm}, wrist {wrist}"
            );
            cells += 1;
        }
    }
    assert_eq!(cells, 6 * 2 * 3);
}

#[test]
fn table_c_every_cell_matches_the_published_table() {
    let mut cells = 0;
    for (score_b, column) in PUBLISHED_TABLE_C_COLUMNS {
        for (row, &expected) in column.iter().enumerate() {
            let score_a = row as u8 + 1;
            assert_eq!(
                table_c(score_a, score_b),
                Some(expected),
                "Table C score A {score_a}, score B {score_b}"
            );
            cells += 1;
        }
    }
    assert_eq!(cells, 12 * 12);
}

#[test]
fn table_accessors_refuse_scores_outside_their_range() {
    assert_eq!(table_a(0, 1, 1), None);
    assert_eq!(table_a(6, 1, 1), None);
    assert_eq!(table_a(1, 4, 1), None);
    assert_eq!(table_a(1, 1, 5), None);
    assert_eq!(table_b(0, 1, 1), None);
    assert_eq!(table_b(7, 1, 1), None);
    assert_eq!(table_b(1, 3, 1), None);
    assert_eq!(table_b(1, 1, 4), None);
    assert_eq!(table_c(0, 1), None);
    assert_eq!(table_c(13, 1), None);
    assert_eq!(table_c(1, 13), None);
}

#[test]
fn tables_never_decrease_when_a_score_rises() {
    for trunk in 1..=5u8 {
        for neck in 1..=3u8 {
            for legs in 1..=4u8 {
                let here = table_a(trunk, neck, legs);
                for next in [
                    table_a(trunk + 1, neck, legs),
                    table_a(trunk, neck + 1, legs),
                    table_a(trunk, neck, legs + 1),
                ]
                .into_iter()
                .flatten()
                {
                    assert!(Some(next) >= here, "Table A at {trunk} {neck} {legs}");
                }
            }
        }
    }
    for ua in 1..=6u8 {
        for la in 1..=2u8 {
            for w in 1..=3u8 {
                let here = table_b(ua, la, w);
                for next in [
                    table_b(ua + 1, la, w),
                    table_b(ua, la + 1, w),
                    table_b(ua, la, w + 1),
                ]
                .into_iter()
                .flatten()
                {
                    assert!(Some(next) >= here, "Table B at {ua} {la} {w}");
                }
            }
        }
    }
    for a in 1..=12u8 {
        for b in 1..=12u8 {
            let here = table_c(a, b);
            for next in [table_c(a + 1, b), table_c(a, b + 1)].into_iter().flatten() {
                assert!(Some(next) >= here, "Table C at {a} {b}");
            }
        }
    }
}

// ---------------------------------------------------------------------------------
// Body-part scores at their band edges.
// ---------------------------------------------------------------------------------

fn posture_with(change: impl FnOnce(&mut RebaPosture)) -> RebaPosture {
    let mut posture = RebaPosture::default();
    change(&mut posture);
    posture
}

fn arm_with(change: impl FnOnce(&mut RebaArmPosture)) -> RebaArmPosture {
    let mut arm = RebaArmPosture::default();
    change(&mut arm);
    arm
}

#[test]
fn trunk_bands_in_flexion_and_extension_and_the_single_adjustment() {
    for (flexion, expected) in [
        (0.0, 1),
        (0.01, 2),
        (-0.01, 2),
        (20.0, 2),
        (-20.0, 2),
        (20.01, 3),
        (-20.01, 3),
        (60.0, 3),
        (60.01, 4),
        (110.0, 4),
        (-80.0, 3),
    ] {
        let posture = posture_with(|p| p.trunk_flexion_deg = flexion);
        assert_eq!(trunk_score(&posture), expected, "{flexion}°");
    }
    let twisted = posture_with(|p| {
        p.trunk_flexion_deg = 70.0;
        p.trunk_twisted = true;
    });
    assert_eq!(trunk_score(&twisted), 5);
    let twisted_and_side_flexed = posture_with(|p| {
        p.trunk_flexion_deg = 70.0;
        p.trunk_twisted = true;
        p.trunk_side_flexed = true;
    });
    assert_eq!(trunk_score(&twisted_and_side_flexed), 5, "one +1 for both");
}

#[test]
fn neck_bands_and_the_single_adjustment() {
    for (flexion, expected) in [
        (0.0, 1),
        (20.0, 1),
        (20.01, 2),
        (45.0, 2),
        (-0.01, 2),
        (-30.0, 2),
    ] {
        let posture = posture_with(|p| p.neck_flexion_deg = flexion);
        assert_eq!(neck_score(&posture), expected, "{flexion}°");
    }
    let side_flexed = posture_with(|p| p.neck_side_flexed = true);
    assert_eq!(neck_score(&side_flexed), 2);
    let extended_twisted_side_flexed = posture_with(|p| {
        p.neck_flexion_deg = -10.0;
        p.neck_twisted = true;
        p.neck_side_flexed = true;
    });
    assert_eq!(neck_score(&extended_twisted_side_flexed), 3);
}

#[test]
fn legs_support_and_knee_bands() {
    for (knee, expected) in [
        (-5.0, 1),
        (0.0, 1),
        (30.0, 1),
        (30.01, 2),
        (60.0, 2),
        (60.01, 3),
        (140.0, 3),
    ] {
        let standing = posture_with(|p| p.knee_flexion_deg = knee);
        assert_eq!(legs_score(&standing), expected, "bilateral, knee {knee}°");
        let one_leg = posture_with(|p| {
            p.knee_flexion_deg = knee;
            p.leg_support = RebaLegSupport::UnilateralOrUnstable;
        });
        assert_eq!(
            legs_score(&one_leg),
            expected + 1,
            "unilateral, knee {knee}°"
        );
        let sitting = posture_with(|p| {
            p.knee_flexion_deg = knee;
            p.leg_support = RebaLegSupport::Sitting;
        });
        assert_eq!(legs_score(&sitting), 1, "sitting, knee {knee}°");
    }
}

#[test]
fn load_force_with_and_without_shock() {
    for (load, shock, expected) in [
        (0, false, 0),
        (1, false, 1),
        (2, false, 2),
        (0, true, 1),
        (2, true, 3),
    ] {
        let posture = posture_with(|p| {
            p.load_force_score = load;
            p.shock_or_rapid_force_buildup = shock;
        });
        assert_eq!(load_force_score(&posture), expected);
    }
}

#[test]
fn upper_arm_bands_and_adjustments() {
    for (flexion, expected) in [
        (-20.01, 2),
        (-20.0, 1),
        (20.0, 1),
        (20.01, 2),
        (45.0, 2),
        (45.01, 3),
        (90.0, 3),
        (90.01, 4),
    ] {
        let arm = arm_with(|a| a.upper_arm_flexion_deg = flexion);
        assert_eq!(upper_arm_score(&arm), expected, "{flexion}°");
    }
    let all_up = arm_with(|a| {
        a.upper_arm_flexion_deg = 100.0;
        a.shoulder_raised = true;
        a.upper_arm_abducted_or_rotated = true;
    });
    assert_eq!(upper_arm_score(&all_up), 6);
    let supported = arm_with(|a| a.arm_supported_or_gravity_assisted = true);
    assert_eq!(upper_arm_score(&supported), 1, "never below 1");
}

#[test]
fn lower_arm_and_wrist_bands() {
    for (elbow, expected) in [(59.99, 2), (60.0, 1), (100.0, 1), (100.01, 2), (0.0, 2)] {
        assert_eq!(lower_arm_position_score(elbow), expected, "{elbow}°");
    }
    for (bend, expected) in [
        (0.0, 1),
        (15.0, 1),
        (-15.0, 1),
        (15.01, 2),
        (-15.01, 2),
        (60.0, 2),
    ] {
        let arm = arm_with(|a| a.wrist_flexion_deg = bend);
        assert_eq!(wrist_score(&arm), expected, "{bend}°");
    }
    let bent_twisted = arm_with(|a| {
        a.wrist_flexion_deg = 30.0;
        a.wrist_deviated_or_twisted = true;
    });
    assert_eq!(wrist_score(&bent_twisted), 3);
}

#[test]
fn coupling_and_activity_scores() {
    let couplings = [
        RebaCoupling::Good,
        RebaCoupling::Fair,
        RebaCoupling::Poor,
        RebaCoupling::Unacceptable,
    ];
    let scores: Vec<u8> = couplings.iter().map(|c| c.score()).collect();
    assert_eq!(scores, [0, 1, 2, 3]);

    assert_eq!(activity_score(&RebaPosture::default()), 0);
    let static_only = posture_with(|p| p.static_posture_over_one_minute = true);
    assert_eq!(activity_score(&static_only), 1);
    let all_three = posture_with(|p| {
        p.static_posture_over_one_minute = true;
        p.repeated_small_range_actions = true;
        p.rapid_large_range_changes_or_unstable_base = true;
    });
    assert_eq!(activity_score(&all_three), 3);
}

#[test]
fn risk_levels_of_every_reba_score() {
    let expected = [
        (1, RebaRiskLevel::Negligible, 0),
        (2, RebaRiskLevel::Low, 1),
        (3, RebaRiskLevel::Low, 1),
        (4, RebaRiskLevel::Medium, 2),
        (5, RebaRiskLevel::Medium, 2),
        (6, RebaRiskLevel::Medium, 2),
        (7, RebaRiskLevel::Medium, 2),
        (8, RebaRiskLevel::High, 3),
        (9, RebaRiskLevel::High, 3),
        (10, RebaRiskLevel::High, 3),
        (11, RebaRiskLevel::VeryHigh, 4),
        (12, RebaRiskLevel::VeryHigh, 4),
        (13, RebaRiskLevel::VeryHigh, 4),
        (14, RebaRiskLevel::VeryHigh, 4),
        (15, RebaRiskLevel::VeryHigh, 4),
    ];
    for (score, level, action) in expected {
        assert_eq!(
            RebaRiskLevel::from_reba_score(score),
            Some(level),
            "{score}"
        );
        assert_eq!(level.action_level(), action);
    }
    assert_eq!(RebaRiskLevel::from_reba_score(0), None);
    assert_eq!(RebaRiskLevel::from_reba_score(16), None);
}

// ---------------------------------------------------------------------------------
// Input checks.
// ---------------------------------------------------------------------------------

#[test]
fn nan_in_any_angle_is_an_error_naming_the_field() {
    type Setter = fn(&mut RebaPosture);
    let cases: [(Setter, &str); 6] = [
        (|p| p.trunk_flexion_deg = f64::NAN, "trunk_flexion_deg"),
        (|p| p.neck_flexion_deg = f64::NAN, "neck_flexion_deg"),
        (|p| p.knee_flexion_deg = f64::NAN, "knee_flexion_deg"),
        (
            |p| p.left_arm.upper_arm_flexion_deg = f64::NAN,
            "left_arm.upper_arm_flexion_deg",
        ),
        (
            |p| p.left_arm.elbow_flexion_deg = f64::NAN,
            "left_arm.elbow_flexion_deg",
        ),
        (
            |p| p.left_arm.wrist_flexion_deg = f64::NAN,
            "left_arm.wrist_flexion_deg",
        ),
    ];
    for (set, field) in cases {
        let posture = posture_with(set);
        assert_eq!(
            score_side(&posture, Side::Left),
            Err(PostureInputError::NotANumber {
                field: field.into()
            })
        );
        assert!(score_worse_side(&posture).is_err(), "{field}");
    }
    let sitting_nan_knee = posture_with(|p| {
        p.leg_support = RebaLegSupport::Sitting;
        p.knee_flexion_deg = f64::NAN;
    });
    assert!(score_side(&sitting_nan_knee, Side::Right).is_err());
}

#[test]
fn absurd_angles_and_load_out_of_range_are_errors() {
    let absurd = posture_with(|p| p.right_arm.elbow_flexion_deg = -720.0);
    assert_eq!(
        score_side(&absurd, Side::Right),
        Err(PostureInputError::AngleOutOfRange {
            field: "right_arm.elbow_flexion_deg".into(),
            value: -720.0
        })
    );
    assert!(score_side(&absurd, Side::Left).is_ok(), "left arm is fine");
    let load_three = posture_with(|p| p.load_force_score = 3);
    assert_eq!(
        score_side(&load_three, Side::Left),
        Err(PostureInputError::ScoreOutOfRange {
            field: "load_force_score".into(),
            value: 3,
            max: 2
        })
    );
}

#[test]
fn worst_possible_posture_scores_fifteen() {
    let arm = RebaArmPosture {
        upper_arm_flexion_deg: 150.0,
        shoulder_raised: true,
        upper_arm_abducted_or_rotated: true,
        arm_supported_or_gravity_assisted: false,
        elbow_flexion_deg: 150.0,
        wrist_flexion_deg: 50.0,
        wrist_deviated_or_twisted: true,
        coupling: RebaCoupling::Unacceptable,
    };
    let posture = RebaPosture {
        left_arm: arm,
        right_arm: arm,
        trunk_flexion_deg: 90.0,
        trunk_twisted: true,
        trunk_side_flexed: true,
        neck_flexion_deg: -30.0,
        neck_twisted: true,
        neck_side_flexed: true,
        leg_support: RebaLegSupport::UnilateralOrUnstable,
        knee_flexion_deg: 100.0,
        load_force_score: 2,
        shock_or_rapid_force_buildup: true,
        static_posture_over_one_minute: true,
        repeated_small_range_actions: true,
        rapid_large_range_changes_or_unstable_base: true,
    };
    // Trunk 4+1 = 5, neck 2+1 = 3, legs 2+2 = 4: Table A 9, + load 3 → score A 12.
    // Upper arm 4+2 = 6, lower arm 2, wrist 2+1 = 3: Table B 9, + coupling 3 → 12.
    // Table C (12, 12) → 12, + activity 3 → 15.
    let score = score_worse_side(&posture).unwrap();
    assert_eq!((score.trunk, score.neck, score.legs), (5, 3, 4));
    assert_eq!((score.posture_score_a, score.score_a), (9, 12));
    assert_eq!((score.upper_arm, score.lower_arm, score.wrist), (6, 2, 3));
    assert_eq!((score.posture_score_b, score.score_b), (9, 12));
    assert_eq!((score.table_c_score, score.reba_score), (12, 15));
    assert_eq!(score.risk_level, RebaRiskLevel::VeryHigh);
}

// ---------------------------------------------------------------------------------
// Known postures scored by hand, step by step as on the worksheet.
// ---------------------------------------------------------------------------------

#[test]
fn default_posture_scores_one() {
    let score = score_worse_side(&RebaPosture::default()).unwrap();
    assert_eq!(score.reba_score, 1);
    assert_eq!(score.risk_level, RebaRiskLevel::Negligible);
}

#[test]
fn upright_neutral_standing_with_arms_hanging() {
    // Standing upright on both straight legs, arms hanging, elbows nearly straight (5°),
    // wrists straight, head level, no load, good grip, no activity score.
    let mut posture = RebaPosture::default();
    posture.left_arm.elbow_flexion_deg = 5.0;
    posture.right_arm.elbow_flexion_deg = 5.0;
    // Step 1 neck 0° (0–20°) → 1. Step 2 trunk upright → 1. Step 3 legs bilateral,
    // knees straight → 1. Step 4 Table A (trunk 1, neck 1, legs 1) → 1. Step 5 load 0 →
    // score A 1. Step 7 upper arm 0° → 1. Step 8 lower arm 5° (<60°) → 2. Step 9 wrist
    // 0° → 1. Step 10 Table B (1, 2, 1) → 1. Step 11 coupling good 0 → score B 1.
    // Table C (1, 1) → 1, + activity 0 → REBA 1, negligible.
    let score = score_worse_side(&posture).unwrap();
    assert_eq!((score.trunk, score.neck, score.legs), (1, 1, 1));
    assert_eq!((score.posture_score_a, score.score_a), (1, 1));
    assert_eq!((score.upper_arm, score.lower_arm, score.wrist), (1, 2, 1));
    assert_eq!((score.posture_score_b, score.score_b), (1, 1));
    assert_eq!(score.reba_score, 1);
    assert_eq!(score.risk_level.action_level(), 0);
}

fn deep_trunk_flexion_straight_legs() -> RebaPosture {
    // Bending to the floor with straight legs: trunk 75° flexed, neck 15° flexed on the
    // trunk, knees 5°, both feet down; arms hanging (70° against the trunk), elbows 10°,
    // wrists 10° flexed.
    let arm = RebaArmPosture {
        upper_arm_flexion_deg: 70.0,
        elbow_flexion_deg: 10.0,
        wrist_flexion_deg: 10.0,
        ..Default::default()
    };
    RebaPosture {
        left_arm: arm,
        right_arm: arm,
        trunk_flexion_deg: 75.0,
        neck_flexion_deg: 15.0,
        knee_flexion_deg: 5.0,
        ..Default::default()
    }
}

#[test]
fn deep_trunk_flexion_with_straight_legs() {
    let posture = deep_trunk_flexion_straight_legs();
    // Neck 15° → 1. Trunk 75° (>60°) → 4. Legs bilateral, knee 5° → 1.
    // Table A (trunk 4, neck 1, legs 1) → 3; load 0 → score A 3.
    // Upper arm 70° (45–90°) → 3. Lower arm 10° → 2. Wrist 10° → 1.
    // Table B (3, 2, 1) → 4; coupling good → score B 4.
    // Table C (3, 4) → 3; activity 0 → REBA 3, low risk.
    let score = score_side(&posture, Side::Right).unwrap();
    assert_eq!((score.trunk, score.neck, score.legs), (4, 1, 1));
    assert_eq!((score.posture_score_a, score.score_a), (3, 3));
    assert_eq!((score.upper_arm, score.lower_arm, score.wrist), (3, 2, 1));
    assert_eq!((score.posture_score_b, score.score_b), (4, 4));
    assert_eq!(score.reba_score, 3);
    assert_eq!(score.risk_level, RebaRiskLevel::Low);
}

#[test]
fn deep_trunk_flexion_lifting_more_than_ten_kilograms_with_a_fair_grip() {
    let mut posture = deep_trunk_flexion_straight_legs();
    posture.load_force_score = 2;
    posture.left_arm.coupling = RebaCoupling::Fair;
    posture.right_arm.coupling = RebaCoupling::Fair;
    // Score A = Table A 3 + load 2 = 5. Score B = Table B 4 + coupling 1 = 5.
    // Table C (5, 5) → 6; activity 0 → REBA 6, medium risk.
    let score = score_worse_side(&posture).unwrap();
    assert_eq!((score.score_a, score.score_b), (5, 5));
    assert_eq!(score.table_c_score, 6);
    assert_eq!(score.reba_score, 6);
    assert_eq!(score.risk_level, RebaRiskLevel::Medium);
}

#[test]
fn arms_overhead_with_shoulders_raised() {
    // Working overhead, held for minutes: upper arms 120° flexed, shoulders raised,
    // elbows 30°, wrists 20° extended, neck 15° extended (looking up), trunk upright,
    // both feet down with straight knees, no load, good grip.
    let arm = RebaArmPosture {
        upper_arm_flexion_deg: 120.0,
        shoulder_raised: true,
        elbow_flexion_deg: 30.0,
        wrist_flexion_deg: -20.0,
        ..Default::default()
    };
    let posture = RebaPosture {
        left_arm: arm,
        right_arm: arm,
        neck_flexion_deg: -15.0,
        static_posture_over_one_minute: true,
        ..Default::default()
    };
    // Neck in extension → 2. Trunk upright → 1. Legs → 1.
    // Table A (trunk 1, neck 2, legs 1) → 1; load 0 → score A 1.
    // Upper arm 120° (>90°) → 4, +1 shoulder raised → 5. Lower arm 30° → 2.
    // Wrist 20° extension (>15°) → 2. Table B (5, 2, 2) → 8; coupling good → score B 8.
    // Table C (1, 8) → 5; activity: static → +1 → REBA 6, medium risk.
    let score = score_worse_side(&posture).unwrap();
    assert_eq!((score.trunk, score.neck, score.legs), (1, 2, 1));
    assert_eq!((score.posture_score_a, score.score_a), (1, 1));
    assert_eq!((score.upper_arm, score.lower_arm, score.wrist), (5, 2, 2));
    assert_eq!((score.posture_score_b, score.score_b), (8, 8));
    assert_eq!((score.table_c_score, score.activity), (5, 1));
    assert_eq!(score.reba_score, 6);
    assert_eq!(score.risk_level, RebaRiskLevel::Medium);
}

#[test]
fn deep_squat_with_knees_past_sixty_degrees() {
    // Squatting on both feet to work near the floor: knees 120° flexed, trunk 30°
    // flexed, neck 20° flexed, upper arms 30°, elbows 90°, wrists 5°, no load.
    let arm = RebaArmPosture {
        upper_arm_flexion_deg: 30.0,
        elbow_flexion_deg: 90.0,
        wrist_flexion_deg: 5.0,
        ..Default::default()
    };
    let posture = RebaPosture {
        left_arm: arm,
        right_arm: arm,
        trunk_flexion_deg: 30.0,
        neck_flexion_deg: 20.0,
        knee_flexion_deg: 120.0,
        ..Default::default()
    };
    // Neck 20° (0–20°, edge in the lower band) → 1. Trunk 30° (20–60°) → 3.
    // Legs bilateral 1, knees >60° +2 → 3. Table A (trunk 3, neck 1, legs 3) → 5;
    // load 0 → score A 5. Upper arm 30° (20–45°) → 2. Lower arm 90° → 1. Wrist 5° → 1.
    // Table B (2, 1, 1) → 1; coupling good → score B 1.
    // Table C (5, 1) → 4; activity 0 → REBA 4, medium risk.
    let score = score_worse_side(&posture).unwrap();
    assert_eq!((score.trunk, score.neck, score.legs), (3, 1, 3));
    assert_eq!((score.posture_score_a, score.score_a), (5, 5));
    assert_eq!((score.upper_arm, score.lower_arm, score.wrist), (2, 1, 1));
    assert_eq!((score.posture_score_b, score.score_b), (1, 1));
    assert_eq!(score.reba_score, 4);
    assert_eq!(score.risk_level, RebaRiskLevel::Medium);
}

#[test]
fn kneeling_on_one_knee() {
    // The same work kneeling on one knee: weight unevenly borne (unilateral), the
    // kneeling leg's knee 90° flexed.
    let arm = RebaArmPosture {
        upper_arm_flexion_deg: 30.0,
        elbow_flexion_deg: 90.0,
        wrist_flexion_deg: 5.0,
        ..Default::default()
    };
    let posture = RebaPosture {
        left_arm: arm,
        right_arm: arm,
        trunk_flexion_deg: 30.0,
        neck_flexion_deg: 20.0,
        leg_support: RebaLegSupport::UnilateralOrUnstable,
        knee_flexion_deg: 90.0,
        ..Default::default()
    };
    // Legs unilateral 2, knee >60° +2 → 4. Table A (trunk 3, neck 1, legs 4) → 6 →
    // score A 6. Score B 1 as in the squat. Table C (6, 1) → 6 → REBA 6, medium.
    let score = score_worse_side(&posture).unwrap();
    assert_eq!(score.legs, 4);
    assert_eq!(score.score_a, 6);
    assert_eq!(score.reba_score, 6);
    assert_eq!(score.risk_level, RebaRiskLevel::Medium);
}

#[test]
fn sitting_ignores_knee_flexion() {
    let posture = RebaPosture {
        leg_support: RebaLegSupport::Sitting,
        knee_flexion_deg: 90.0,
        ..Default::default()
    };
    let score = score_worse_side(&posture).unwrap();
    assert_eq!(score.legs, 1);
    assert_eq!(score.reba_score, 1);
}

#[test]
fn worse_side_is_the_arm_reaching_overhead() {
    let mut posture = RebaPosture::default();
    posture.right_arm.upper_arm_flexion_deg = 120.0;
    posture.right_arm.upper_arm_abducted_or_rotated = true;
    posture.left_arm.coupling = RebaCoupling::Fair;
    let left = score_side(&posture, Side::Left).unwrap();
    let right = score_side(&posture, Side::Right).unwrap();
    // Left: Table B (1, 1, 1) 1 + coupling 1 → 2, Table C (1, 2) → 1.
    // Right: upper arm 5, Table B (5, 1, 1) 6 → Table C (1, 6) → 3.
    assert_eq!((left.reba_score, right.reba_score), (1, 3));
    assert_eq!(score_worse_side(&posture).unwrap(), right);
    assert_eq!(
        score_worse_side(&RebaPosture::default()).unwrap().side,
        Side::Right
    );
}
