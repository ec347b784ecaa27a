//! The sides in depth the fit could not settle (issue 15: "show the user where a side is
//! still uncertain"): measured by the mirror pass, drawn as an amber ring on the bone in the
//! window's overlay (not in the exported overlay video), and settled by a depth hint.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use std::path::Path;

use mocap_annotator::motion::{Solution, solve_project};
use mocap_annotator::project::{DepthHint, Project, load_project};
use mocap_annotator::scene::colors::UNCERTAIN_COLOR;
use mocap_annotator::scene::{OverlayStyle, overlay_primitives};

fn demo() -> Project {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/demo/balancing.mocap.json"
    ));
    load_project(path).unwrap()
}

fn amber_rings(project: &Project, solution: &Solution, frame: u64, style: &OverlayStyle) -> usize {
    overlay_primitives(project, Some(solution), frame, frame, style)
        .iter()
        .filter(|p| p.color == UNCERTAIN_COLOR)
        .count()
}

#[test]
fn uncertain_sides_are_marked_in_the_window_and_a_hint_settles_them() {
    // The demo has no depth hints: one camera leaves some sides open.
    let mut project = demo();
    let solution = solve_project(&project, &project.clip().unwrap()).unwrap();
    let actor = &solution.actors[0];
    // A key-frame with an uncertain side that a hint can settle (its child joint clicked:
    // the demo clicks no hands).
    let clicked = |frame: u64, joint: &str| {
        project.keyframes.iter().any(|k| {
            k.is_main_view()
                && k.frame == frame
                && k.actors
                    .get(&actor.actor_id)
                    .is_some_and(|m| m.joints.contains_key(joint))
        })
    };
    let keyframe = actor
        .fit
        .keyframes
        .iter()
        .find(|k| {
            k.guessed
                .iter()
                .any(|b| clicked(k.frame, b.joints().1.name()))
        })
        .expect("a key-frame of the demo with an uncertain side on a clicked joint");
    let frame = keyframe.frame;
    let bones = keyframe.guessed.clone();

    let window = OverlayStyle::default();
    assert_eq!(
        amber_rings(&project, &solution, frame, &window),
        bones.len()
    );
    let video = OverlayStyle {
        mark_uncertain_sides: false,
        ..OverlayStyle::default()
    };
    assert_eq!(amber_rings(&project, &solution, frame, &video), 0);

    // A hint on each uncertain bone's child joint settles that bone.
    let marks = project
        .keyframes
        .iter_mut()
        .find(|k| k.is_main_view() && k.frame == frame)
        .unwrap()
        .actors
        .get_mut(&actor.actor_id)
        .unwrap();
    // (A bone whose child joint is not clicked cannot take a hint.)
    let mut hinted_bones = Vec::new();
    for bone in &bones {
        if let Some(mark) = marks.joints.get_mut(bone.joints().1.name()) {
            mark.depth = Some(DepthHint::Nearer);
            hinted_bones.push(*bone);
        }
    }
    assert!(!hinted_bones.is_empty(), "{bones:?}");
    let hinted = solve_project(&project, &project.clip().unwrap()).unwrap();
    let after = hinted.actors[0]
        .fit
        .keyframes
        .iter()
        .find(|k| k.frame == frame)
        .unwrap();
    for bone in &hinted_bones {
        assert!(
            !after.guessed.contains(bone),
            "{bone:?} still uncertain after its hint"
        );
    }
}
