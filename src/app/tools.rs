//! The editing operations of the window's tools, on the project itself, without any window:
//! placing and moving floor corners and joints, toggling a joint occluded, flipping its depth
//! hint, deleting it, adding and removing key-frames, and copying the previous key-frame's
//! marks. The window maps clicks and keys onto these; the tests call them directly.
//!
//! Each works on one frame of one view ([`ViewFrame`]; a frame number alone is the first
//! view's): the key-frames of the other views are kept as they are.

use crate::body::Joint;
use crate::project::{ActorMarks, DepthHint, FloorMark, JointMark, Keyframe, Project, ViewFrame};

/// The order in which the joint tool asks for the joints: the 14 posing features top down,
/// right side first, then the optional markers.
pub const CLICK_ORDER: [Joint; 19] = [
    Joint::Head,
    Joint::RightShoulder,
    Joint::RightElbow,
    Joint::RightWrist,
    Joint::LeftShoulder,
    Joint::LeftElbow,
    Joint::LeftWrist,
    Joint::Pelvis,
    Joint::RightHip,
    Joint::RightKnee,
    Joint::RightAnkle,
    Joint::LeftHip,
    Joint::LeftKnee,
    Joint::LeftAnkle,
    Joint::Neck,
    Joint::RightHand,
    Joint::LeftHand,
    Joint::RightToe,
    Joint::LeftToe,
];

/// A mark in the image that can be picked and dragged.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MarkRef {
    Corner { reference: String, index: usize },
    Joint { actor: String, joint: Joint },
}

fn keyframe_mut<'p>(project: &'p mut Project, at: ViewFrame<'_>) -> &'p mut Keyframe {
    let of_frame = |k: &Keyframe| k.is_at(at);
    if let Some(i) = project.keyframes.iter().position(of_frame) {
        return &mut project.keyframes[i];
    }
    project.keyframes.push(Keyframe::new_at(at));
    project.keyframes.sort_by_key(|k| k.frame);
    let i = project
        .keyframes
        .iter()
        .position(of_frame)
        .unwrap_or(project.keyframes.len() - 1);
    &mut project.keyframes[i]
}

/// Whether that frame is a key-frame.
pub fn is_keyframe<'a>(project: &Project, at: impl Into<ViewFrame<'a>>) -> bool {
    project.keyframe_at(at.into()).is_some()
}

/// Makes that frame a key-frame (empty).
pub fn add_keyframe<'a>(project: &mut Project, at: impl Into<ViewFrame<'a>>) {
    keyframe_mut(project, at.into());
}

/// Removes that frame's key-frame with all its marks.
pub fn remove_keyframe<'a>(project: &mut Project, at: impl Into<ViewFrame<'a>>) {
    let at = at.into();
    project.keyframes.retain(|k| !k.is_at(at));
}

/// The view's key-frames before and after the frame (not the frame itself), as frames of
/// that view.
pub fn neighbouring_keyframes<'a>(
    project: &Project,
    at: impl Into<ViewFrame<'a>>,
) -> (Option<u64>, Option<u64>) {
    let at = at.into();
    let frames = || {
        project
            .keyframes
            .iter()
            .filter(|k| k.view_id() == at.view)
            .map(|k| k.frame)
    };
    let previous = frames().filter(|f| *f < at.frame).max();
    let next = frames().filter(|f| *f > at.frame).min();
    (previous, next)
}

fn keyframe_at_mut<'p>(project: &'p mut Project, at: ViewFrame<'_>) -> Option<&'p mut Keyframe> {
    project.keyframes.iter_mut().find(|k| k.is_at(at))
}

/// Sets the four corners of `reference` on that frame.
pub fn set_floor<'a>(
    project: &mut Project,
    at: impl Into<ViewFrame<'a>>,
    reference: &str,
    corners: [[f64; 2]; 4],
) {
    let keyframe = keyframe_mut(project, at.into());
    keyframe.floor.retain(|m| m.reference != reference);
    keyframe.floor.push(FloorMark::new(reference, corners));
}

/// Moves one corner of a floor mark.
pub fn move_corner<'a>(
    project: &mut Project,
    at: impl Into<ViewFrame<'a>>,
    reference: &str,
    index: usize,
    px: [f64; 2],
) {
    if let Some(keyframe) = keyframe_at_mut(project, at.into())
        && let Some(mark) = keyframe.floor.iter_mut().find(|m| m.reference == reference)
        && let Some(corner) = mark.corners_px.get_mut(index)
    {
        *corner = px;
    }
}

/// Removes the floor mark of `reference` on that frame.
pub fn remove_floor<'a>(project: &mut Project, at: impl Into<ViewFrame<'a>>, reference: &str) {
    if let Some(keyframe) = keyframe_at_mut(project, at.into()) {
        keyframe.floor.retain(|m| m.reference != reference);
    }
}

/// The marks of `actor` on that frame, if any.
pub fn actor_marks<'p, 'a>(
    project: &'p Project,
    at: impl Into<ViewFrame<'a>>,
    actor: &str,
) -> Option<&'p ActorMarks> {
    project
        .keyframe_at(at.into())
        .and_then(|k| k.actors.get(actor))
}

/// The next joint the joint tool asks for on `frame`: the first of [`CLICK_ORDER`] not yet
/// marked (None when all 19 are).
pub fn next_joint_to_place<'a>(
    project: &Project,
    at: impl Into<ViewFrame<'a>>,
    actor: &str,
) -> Option<Joint> {
    let marks = actor_marks(project, at, actor);
    CLICK_ORDER
        .iter()
        .copied()
        .find(|j| marks.is_none_or(|m| !m.joints.contains_key(j.name())))
}

/// Places (or moves) `joint` of `actor` on `frame`, keeping its occluded flag and hint.
pub fn place_joint<'a>(
    project: &mut Project,
    at: impl Into<ViewFrame<'a>>,
    actor: &str,
    joint: Joint,
    px: [f64; 2],
) {
    let keyframe = keyframe_mut(project, at.into());
    let marks = keyframe.actors.entry(actor.to_string()).or_default();
    match marks.joints.get_mut(joint.name()) {
        Some(mark) => mark.px = Some(px),
        None => {
            marks
                .joints
                .insert(joint.name().to_string(), JointMark::at(px));
        }
    }
}

/// Places the joint in 3D (`position_m`) on the key-frame `frame`, where it is clicked;
/// `None` clears the placement. False when the joint has no mark there.
pub fn place_joint_in_3d<'a>(
    project: &mut Project,
    at: impl Into<ViewFrame<'a>>,
    actor: &str,
    joint: Joint,
    position_m: Option<[f64; 3]>,
) -> bool {
    match joint_mark_mut(project, at.into(), actor, joint) {
        Some(mark) => {
            mark.position_m = position_m;
            true
        }
        None => false,
    }
}

fn joint_mark_mut<'p>(
    project: &'p mut Project,
    at: ViewFrame<'_>,
    actor: &str,
    joint: Joint,
) -> Option<&'p mut JointMark> {
    keyframe_at_mut(project, at)?
        .actors
        .get_mut(actor)?
        .joints
        .get_mut(joint.name())
}

/// Toggles whether the joint was placed by guessing.
pub fn toggle_occluded<'a>(
    project: &mut Project,
    at: impl Into<ViewFrame<'a>>,
    actor: &str,
    joint: Joint,
) {
    if let Some(mark) = joint_mark_mut(project, at.into(), actor, joint) {
        mark.occluded = !mark.occluded;
    }
}

/// Cycles the joint's depth hint: none → nearer → farther → none. The pelvis has no parent
/// and takes no hint.
pub fn cycle_depth<'a>(
    project: &mut Project,
    at: impl Into<ViewFrame<'a>>,
    actor: &str,
    joint: Joint,
) {
    if joint == Joint::Pelvis {
        return;
    }
    if let Some(mark) = joint_mark_mut(project, at.into(), actor, joint) {
        mark.depth = match mark.depth {
            None => Some(DepthHint::Nearer),
            Some(DepthHint::Nearer) => Some(DepthHint::Farther),
            Some(DepthHint::Farther) => None,
        };
    }
}

/// Removes the joint's mark.
pub fn delete_joint<'a>(
    project: &mut Project,
    at: impl Into<ViewFrame<'a>>,
    actor: &str,
    joint: Joint,
) {
    if let Some(keyframe) = keyframe_at_mut(project, at.into())
        && let Some(marks) = keyframe.actors.get_mut(actor)
    {
        marks.joints.remove(joint.name());
        if marks.joints.is_empty() {
            keyframe.actors.remove(actor);
        }
    }
}

/// Copies the marks of `actor` from the view's previous key-frame to that frame (replacing
/// its own), as a starting point to drag from. Returns whether there was a previous
/// key-frame with marks of that actor.
pub fn copy_previous_pose<'a>(
    project: &mut Project,
    at: impl Into<ViewFrame<'a>>,
    actor: &str,
) -> bool {
    let at = at.into();
    let source = project
        .keyframes
        .iter()
        .filter(|k| k.view_id() == at.view && k.frame < at.frame)
        .filter_map(|k| k.actors.get(actor).map(|m| (k.frame, m.clone())))
        .max_by_key(|(f, _)| *f);
    let Some((_, marks)) = source else {
        return false;
    };
    keyframe_mut(project, at)
        .actors
        .insert(actor.to_string(), marks);
    true
}

/// The mark nearest to `px` on that frame within `radius` image pixels.
/// (`radius` is in the image's vertical pixels; pixels `pixel_aspect` times as wide as high
/// count that much more across, as the frame is shown.)
pub fn nearest_mark<'a>(
    project: &Project,
    at: impl Into<ViewFrame<'a>>,
    px: [f64; 2],
    radius: f64,
    pixel_aspect: f64,
) -> Option<MarkRef> {
    let keyframe = project.keyframe_at(at.into())?;
    let distance =
        |p: [f64; 2]| (((p[0] - px[0]) * pixel_aspect).powi(2) + (p[1] - px[1]).powi(2)).sqrt();
    let mut best: Option<(f64, MarkRef)> = None;
    let mut consider = |d: f64, mark: MarkRef| {
        if d <= radius && best.as_ref().is_none_or(|(b, _)| d < *b) {
            best = Some((d, mark));
        }
    };
    for (actor, marks) in &keyframe.actors {
        for (name, mark) in &marks.joints {
            if let (Some(joint), Some(px)) = (Joint::from_name(name), mark.px) {
                consider(
                    distance(px),
                    MarkRef::Joint {
                        actor: actor.clone(),
                        joint,
                    },
                );
            }
        }
    }
    for mark in &keyframe.floor {
        for (index, corner) in mark.corners_px.iter().enumerate() {
            consider(
                distance(*corner),
                MarkRef::Corner {
                    reference: mark.reference.clone(),
                    index,
                },
            );
        }
    }
    best.map(|(_, mark)| mark)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn project() -> Project {
        Project::new_for_clip(640, 480, 25.0, 100)
    }

    #[test]
    fn the_joint_tool_asks_for_every_joint_once_in_order() {
        let mut p = project();
        let mut placed = Vec::new();
        while let Some(joint) = next_joint_to_place(&p, 5, "a") {
            place_joint(&mut p, 5, "a", joint, [10.0 * placed.len() as f64, 20.0]);
            placed.push(joint);
        }
        assert_eq!(placed, CLICK_ORDER);
        assert_eq!(actor_marks(&p, 5, "a").unwrap().joints.len(), 19);
        // Deleting one makes it the next asked for.
        delete_joint(&mut p, 5, "a", Joint::LeftKnee);
        assert_eq!(next_joint_to_place(&p, 5, "a"), Some(Joint::LeftKnee));
    }

    #[test]
    fn occluded_and_depth_toggle_and_the_pelvis_takes_no_hint() {
        let mut p = project();
        place_joint(&mut p, 0, "a", Joint::LeftElbow, [1.0, 2.0]);
        place_joint(&mut p, 0, "a", Joint::Pelvis, [1.0, 2.0]);
        toggle_occluded(&mut p, 0, "a", Joint::LeftElbow);
        let mark = |p: &Project, j: Joint| actor_marks(p, 0, "a").unwrap().joints[j.name()].clone();
        assert!(mark(&p, Joint::LeftElbow).occluded);
        let hints: Vec<Option<DepthHint>> = (0..3)
            .map(|_| {
                cycle_depth(&mut p, 0, "a", Joint::LeftElbow);
                mark(&p, Joint::LeftElbow).depth
            })
            .collect();
        assert_eq!(
            hints,
            [Some(DepthHint::Nearer), Some(DepthHint::Farther), None]
        );
        cycle_depth(&mut p, 0, "a", Joint::Pelvis);
        assert_eq!(mark(&p, Joint::Pelvis).depth, None);
        // Moving keeps the flags.
        place_joint(&mut p, 0, "a", Joint::LeftElbow, [5.0, 6.0]);
        assert!(mark(&p, Joint::LeftElbow).occluded);
        assert_eq!(mark(&p, Joint::LeftElbow).px, Some([5.0, 6.0]));
    }

    #[test]
    fn copying_the_previous_pose_and_picking_marks() {
        let mut p = project();
        place_joint(&mut p, 10, "a", Joint::Head, [100.0, 50.0]);
        assert!(!copy_previous_pose(&mut p, 5, "a"));
        assert!(copy_previous_pose(&mut p, 20, "a"));
        assert_eq!(
            actor_marks(&p, 20, "a").unwrap().joints["head"].px,
            Some([100.0, 50.0])
        );
        set_floor(
            &mut p,
            20,
            "floor",
            [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]],
        );
        assert_eq!(
            nearest_mark(&p, 20, [9.0, 1.0], 3.0, 1.0),
            Some(MarkRef::Corner {
                reference: "floor".into(),
                index: 1
            })
        );
        assert_eq!(
            nearest_mark(&p, 20, [98.0, 52.0], 5.0, 1.0),
            Some(MarkRef::Joint {
                actor: "a".into(),
                joint: Joint::Head
            })
        );
        assert_eq!(nearest_mark(&p, 20, [50.0, 50.0], 5.0, 1.0), None);
        move_corner(&mut p, 20, "floor", 1, [12.0, 1.0]);
        assert_eq!(p.keyframes[1].floor[0].corners_px[1], [12.0, 1.0]);
        assert_eq!(neighbouring_keyframes(&p, 15), (Some(10), Some(20)));
        remove_keyframe(&mut p, 10);
        assert!(!is_keyframe(&p, 10));
    }

    #[test]
    fn each_view_has_key_frames_of_its_own() {
        let mut p = project();
        let side = ViewFrame::new("side", 5);
        place_joint(&mut p, 5, "a", Joint::Head, [1.0, 1.0]);
        place_joint(&mut p, side, "a", Joint::Head, [2.0, 2.0]);
        place_joint(&mut p, side, "a", Joint::Neck, [3.0, 3.0]);
        assert_eq!(p.keyframes.len(), 2);
        assert_eq!(actor_marks(&p, 5, "a").unwrap().joints.len(), 1);
        assert_eq!(actor_marks(&p, side, "a").unwrap().joints.len(), 2);
        assert_eq!(p.keyframe_at(side).unwrap().view.as_deref(), Some("side"));
        assert_eq!(
            nearest_mark(&p, 5, [2.0, 2.0], 1.5, 1.0),
            Some(MarkRef::Joint {
                actor: "a".into(),
                joint: Joint::Head
            })
        );
        assert_eq!(nearest_mark(&p, 5, [3.0, 3.0], 0.5, 1.0), None);
        assert_eq!(
            neighbouring_keyframes(&p, ViewFrame::new("side", 9)),
            (Some(5), None)
        );
        // The side view's key-frame goes; the first view's of the same number stays.
        remove_keyframe(&mut p, side);
        assert!(is_keyframe(&p, 5));
        assert!(!is_keyframe(&p, side));
        assert!(!copy_previous_pose(&mut p, ViewFrame::new("side", 9), "a"));
    }
}
