//! What the overlay shows on a frame of the video: the floor references as marked, a metric
//! grid on the calibrated floor, and each actor's skeleton in its colour, every joint marked
//! by where its value came from: a white ring where clicked (grey where occluded), a cyan
//! centre where it follows a 2D track, smaller where it is only interpolated; an amber ring
//! on a bone whose side in depth the fit could not settle (a depth hint there would). The
//! same primitives are drawn in the window and into the overlay video.
//!
//! Each view's overlay shows that view's marks, through that view's camera, over the
//! skeletons of the same instant (the first view's frame nearest to it).

use nalgebra::Point3;

use crate::body::{Bone, Joint};
use crate::geometry::PinholeCamera;
use crate::motion::{JointOrigin, Solution};
use crate::project::{Project, ViewFrame};
use crate::render::Primitive;

use super::colors::{
    CLICKED_COLOR, DETECTED_COLOR, FLOOR_COLOR, GRID_COLOR, OCCLUDED_COLOR, PROPOSED_COLOR,
    TRACKED_COLOR, UNCERTAIN_COLOR, actor_color,
};
use super::skeletons::skeletons_at;

/// What to draw and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverlayStyle {
    pub bone_width_px: f32,
    pub joint_diameter_px: f32,
    pub show_grid: bool,
    /// Half-size of the grid around the references, metres.
    pub grid_extent_m: f64,
    /// Mark the bones whose side in depth is uncertain (an annotation aid: the window has
    /// them, the exported overlay video not).
    pub mark_uncertain_sides: bool,
}

impl Default for OverlayStyle {
    fn default() -> Self {
        OverlayStyle {
            bone_width_px: 3.0,
            joint_diameter_px: 9.0,
            show_grid: true,
            grid_extent_m: 4.0,
            mark_uncertain_sides: true,
        }
    }
}

pub(super) fn to_f32(p: nalgebra::Point2<f64>) -> [f32; 2] {
    [p.x as f32, p.y as f32]
}

/// The camera of a frame of a view, as the solution has it.
pub fn view_camera(solution: &Solution, at: ViewFrame<'_>) -> Option<PinholeCamera> {
    let cameras = if at.is_main_view() {
        &solution.cameras
    } else {
        &solution.views.iter().find(|v| v.id == at.view)?.cameras
    };
    cameras.get(at.frame as usize).map(|c| c.camera)
}

/// Projects a world segment, clipped to the part in front of the camera.
pub fn project_segment(
    camera: &PinholeCamera,
    a: &Point3<f64>,
    b: &Point3<f64>,
) -> Option<([f32; 2], [f32; 2])> {
    let near = 0.05;
    let (ca, cb) = (camera.point_in_camera(a), camera.point_in_camera(b));
    if ca.z < near && cb.z < near {
        return None;
    }
    let clip = |inside: Point3<f64>, outside: Point3<f64>| {
        let t = (near - inside.z) / (outside.z - inside.z);
        inside + (outside - inside) * t
    };
    let (ca, cb) = match (ca.z >= near, cb.z >= near) {
        (true, true) => (ca, cb),
        (true, false) => (ca, clip(ca, cb)),
        (false, true) => (clip(cb, ca), cb),
        (false, false) => return None,
    };
    Some((
        to_f32(camera.project_camera_point(&ca)),
        to_f32(camera.project_camera_point(&cb)),
    ))
}

/// The overlay of a frame of a view (`at`; a frame number alone is the first view's):
/// floor marks, grid, skeletons and clicked joints. `main_frame` is the first view's frame
/// of the same instant, whose skeletons are drawn.
pub fn overlay_primitives<'a>(
    project: &Project,
    solution: Option<&Solution>,
    at: impl Into<ViewFrame<'a>>,
    main_frame: u64,
    style: &OverlayStyle,
) -> Vec<Primitive> {
    let at = at.into();
    let mut out = Vec::new();
    let keyframe = project.keyframe_at(at);
    let camera = solution.and_then(|s| view_camera(s, at));

    // The metric grid on the floor around the references.
    if style.show_grid
        && let Some(camera) = &camera
        && let Some(first) = project.references.first()
    {
        let e = style.grid_extent_m;
        let (x0, x1) = (-e, first.width_m + e);
        let (y0, y1) = (-e, first.length_m + e);
        let mut x = x0.ceil();
        while x <= x1 {
            if let Some((a, b)) =
                project_segment(camera, &Point3::new(x, y0, 0.0), &Point3::new(x, y1, 0.0))
            {
                out.push(Primitive::line(a, b, 1.0, GRID_COLOR));
            }
            x += 1.0;
        }
        let mut y = y0.ceil();
        while y <= y1 {
            if let Some((a, b)) =
                project_segment(camera, &Point3::new(x0, y, 0.0), &Point3::new(x1, y, 0.0))
            {
                out.push(Primitive::line(a, b, 1.0, GRID_COLOR));
            }
            y += 1.0;
        }
    }

    // The floor references as marked in this frame (or, for a static camera, as the
    // calibrated camera sees them).
    if let Some(keyframe) = keyframe {
        for mark in &keyframe.floor {
            let corners: Vec<[f32; 2]> = mark
                .corners_px
                .iter()
                .map(|c| [c[0] as f32, c[1] as f32])
                .collect();
            for (i, c) in corners.iter().enumerate() {
                if let Some(next) = corners.get((i + 1) % corners.len())
                    && corners.len() == 4
                {
                    out.push(Primitive::line(*c, *next, 2.0, FLOOR_COLOR));
                }
                out.push(Primitive::disc(*c, 8.0, FLOOR_COLOR));
            }
        }
    }

    // Each actor's skeleton.
    if let Some(camera) = &camera {
        for skeleton in skeletons_at(project, solution, main_frame) {
            let joints = &skeleton.joints;
            for bone in Bone::ALL {
                let (p, c) = bone.joints();
                if let Some((a, b)) =
                    project_segment(camera, &joints[p.index()], &joints[c.index()])
                {
                    out.push(Primitive::line(a, b, style.bone_width_px, skeleton.color));
                }
            }
            // A bone whose side in depth is uncertain: an amber ring at its middle.
            let uncertain = if style.mark_uncertain_sides {
                skeleton.uncertain.as_slice()
            } else {
                &[]
            };
            for bone in uncertain {
                let (p, c) = bone.joints();
                let middle =
                    Point3::from((joints[p.index()].coords + joints[c.index()].coords) / 2.0);
                if let Some(centre) = camera.project(&middle) {
                    out.push(Primitive::ring(
                        to_f32(centre),
                        style.joint_diameter_px + 4.0,
                        UNCERTAIN_COLOR,
                    ));
                }
            }
            for joint in Joint::ALL {
                if let Some(p) = camera.project(&joints[joint.index()]) {
                    let origin = skeleton.origin(joint);
                    let diameter = if origin == JointOrigin::Interpolated {
                        0.7 * style.joint_diameter_px
                    } else {
                        style.joint_diameter_px
                    };
                    out.push(Primitive::disc(to_f32(p), diameter, skeleton.color));
                    // Where the joint's value came from, as its centre's colour.
                    let centre = match origin {
                        JointOrigin::Tracked => Some(TRACKED_COLOR),
                        JointOrigin::Proposed => Some(PROPOSED_COLOR),
                        JointOrigin::Detected => Some(DETECTED_COLOR),
                        _ => None,
                    };
                    if let Some(color) = centre {
                        out.push(Primitive::disc(
                            to_f32(p),
                            0.45 * style.joint_diameter_px,
                            color,
                        ));
                    }
                }
            }
        }
    }

    // The clicks of this key-frame, as rings (grey where occluded).
    if let Some(keyframe) = keyframe {
        for (id, marks) in &keyframe.actors {
            let index = project.actors.iter().position(|a| &a.id == id).unwrap_or(0);
            let color = actor_color(project, index);
            for mark in marks.joints.values() {
                let Some(px) = mark.px else { continue };
                let centre = [px[0] as f32, px[1] as f32];
                let ring = if mark.occluded {
                    OCCLUDED_COLOR
                } else {
                    CLICKED_COLOR
                };
                out.push(Primitive::ring(centre, style.joint_diameter_px + 6.0, ring));
                if solution.is_none() {
                    out.push(Primitive::disc(
                        centre,
                        style.joint_diameter_px * 0.6,
                        color,
                    ));
                }
            }
        }
    }
    out
}
