//! What the overlay shows on a frame of the video: the floor references as marked, a metric
//! grid on the calibrated floor, and each actor's skeleton in its colour, every joint marked
//! by where its value came from: a white ring where clicked (grey where occluded), a cyan
//! centre where it follows a 2D track, smaller where it is only interpolated. The same
//! primitives are drawn in the window and into the overlay video.

use nalgebra::Point3;

use crate::body::{Bone, Joint};
use crate::geometry::PinholeCamera;
use crate::motion::{JointOrigin, PoseSource, Solution};
use crate::project::Project;

use super::Primitive;

/// A distinct colour per actor (Sasha Trubetskoy's 20 distinct colours, the first ones).
const PALETTE: [[f32; 3]; 8] = [
    [0.902, 0.098, 0.294],
    [0.235, 0.706, 0.294],
    [0.0, 0.510, 0.784],
    [0.961, 0.510, 0.188],
    [0.569, 0.118, 0.706],
    [0.275, 0.941, 0.941],
    [0.941, 0.196, 0.902],
    [0.824, 0.961, 0.235],
];

pub const FLOOR_COLOR: [f32; 4] = [1.0, 0.85, 0.1, 1.0];
pub const GRID_COLOR: [f32; 4] = [1.0, 1.0, 1.0, 0.35];
pub const CLICKED_COLOR: [f32; 4] = [1.0, 1.0, 1.0, 1.0];
pub const OCCLUDED_COLOR: [f32; 4] = [0.6, 0.6, 0.6, 1.0];
pub const TRACKED_COLOR: [f32; 4] = [0.3, 0.95, 1.0, 1.0];
pub const HIGHLIGHT_COLOR: [f32; 4] = [1.0, 1.0, 0.0, 1.0];

/// An actor's colour: its `color` field ("#rrggbb") or the palette's.
pub fn actor_color(project: &Project, actor_index: usize) -> [f32; 4] {
    let parsed = project
        .actors
        .get(actor_index)
        .and_then(|a| a.color.as_deref())
        .and_then(parse_hex_color);
    let [r, g, b] = parsed.unwrap_or(PALETTE[actor_index % PALETTE.len()]);
    [r, g, b, 1.0]
}

/// "#rrggbb" → RGB 0..1.
pub fn parse_hex_color(text: &str) -> Option<[f32; 3]> {
    let hex = text.strip_prefix('#')?;
    if hex.len() != 6 || !hex.is_ascii() {
        return None;
    }
    let channel = |i: usize| {
        u8::from_str_radix(&hex[i..i + 2], 16)
            .ok()
            .map(|v| f32::from(v) / 255.0)
    };
    Some([channel(0)?, channel(2)?, channel(4)?])
}

/// What to draw and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverlayStyle {
    pub bone_width_px: f32,
    pub joint_diameter_px: f32,
    pub show_grid: bool,
    /// Half-size of the grid around the references, metres.
    pub grid_extent_m: f64,
}

impl Default for OverlayStyle {
    fn default() -> Self {
        OverlayStyle {
            bone_width_px: 3.0,
            joint_diameter_px: 9.0,
            show_grid: true,
            grid_extent_m: 4.0,
        }
    }
}

fn to_f32(p: nalgebra::Point2<f64>) -> [f32; 2] {
    [p.x as f32, p.y as f32]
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

/// The overlay of `frame`: floor marks, grid, skeletons and clicked joints.
pub fn overlay_primitives(
    project: &Project,
    solution: Option<&Solution>,
    frame: u64,
    style: &OverlayStyle,
) -> Vec<Primitive> {
    let mut out = Vec::new();
    let keyframe = project.keyframes.iter().find(|k| k.frame == frame);
    let camera = solution
        .and_then(|s| s.cameras.get(frame as usize))
        .map(|c| c.camera);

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
    if let (Some(solution), Some(camera)) = (solution, &camera) {
        for actor in &solution.actors {
            let index = project
                .actors
                .iter()
                .position(|a| a.id == actor.actor_id)
                .unwrap_or(0);
            let color = actor_color(project, index);
            let Some(joints) = actor.joints(frame as usize) else {
                continue;
            };
            let interpolated = actor
                .poses
                .get(frame as usize)
                .is_some_and(|(_, source)| *source == PoseSource::Inbetween);
            for bone in Bone::ALL {
                let (p, c) = bone.joints();
                if let Some((a, b)) =
                    project_segment(camera, &joints[p.index()], &joints[c.index()])
                {
                    out.push(Primitive::line(a, b, style.bone_width_px, color));
                }
            }
            let traces = actor.traces.get(frame as usize);
            for joint in Joint::ALL {
                if let Some(p) = camera.project(&joints[joint.index()]) {
                    // Without traces (no tracking), the pose's source says it.
                    let origin = traces.map(|t| t[joint.index()].origin);
                    let small = match origin {
                        Some(origin) => origin == JointOrigin::Interpolated,
                        None => interpolated,
                    };
                    let diameter = if small {
                        0.7 * style.joint_diameter_px
                    } else {
                        style.joint_diameter_px
                    };
                    out.push(Primitive::disc(to_f32(p), diameter, color));
                    if origin == Some(JointOrigin::Tracked) {
                        out.push(Primitive::disc(
                            to_f32(p),
                            0.45 * style.joint_diameter_px,
                            TRACKED_COLOR,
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
                let centre = [mark.px[0] as f32, mark.px[1] as f32];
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hex_colours_parse_and_bad_ones_fall_back() {
        assert_eq!(parse_hex_color("#ff0000"), Some([1.0, 0.0, 0.0]));
        assert_eq!(parse_hex_color("ff0000"), None);
        assert_eq!(parse_hex_color("#ff00"), None);
        assert_eq!(parse_hex_color("#gg0000"), None);
        assert_eq!(parse_hex_color("#ééé"), None);
    }
}
