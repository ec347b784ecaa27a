//! The 3D view: an orbiting virtual camera around the actors, showing the floor grid, the
//! reference rectangles, every actor's skeleton of the current frame and every view's
//! camera frustum. It is drawn by the same overlay pipeline as the video view: the world is
//! projected by the virtual camera into a virtual image the size of the viewport.

use nalgebra::{Point2, Point3, Vector3};

use crate::body::Bone;
use crate::geometry::PinholeCamera;
use crate::motion::Solution;
use crate::motion::cameras::reference_corners_on_floor;
use crate::project::Project;
use crate::render::Primitive;

use super::colors::FLOOR_COLOR;
use super::overlay::{project_segment, to_f32};
use super::skeletons::skeletons_at;

/// Where the 3D view looks from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    /// The point orbited, world metres.
    pub target: Point3<f64>,
    /// Angle about the vertical, radians (0: looking along +Y).
    pub azimuth: f64,
    /// Angle above the floor, radians.
    pub elevation: f64,
    pub distance_m: f64,
}

impl Default for Orbit {
    fn default() -> Self {
        Orbit {
            target: Point3::new(1.0, 1.0, 0.8),
            azimuth: -0.6,
            elevation: 0.35,
            distance_m: 5.5,
        }
    }
}

impl Orbit {
    /// Turns by a drag of `dx`, `dy` viewport points.
    pub fn rotate(&mut self, dx: f64, dy: f64) {
        self.azimuth -= dx * 0.008;
        self.elevation = (self.elevation + dy * 0.008).clamp(-0.2, 1.5);
    }

    /// Moves the target sideways and up by a drag.
    pub fn pan(&mut self, dx: f64, dy: f64) {
        let scale = self.distance_m * 0.0015;
        let right = Vector3::new(self.azimuth.cos(), -self.azimuth.sin(), 0.0);
        self.target += right * (-dx * scale) + Vector3::z() * (dy * scale);
    }

    /// Zooms by a factor (< 1 comes closer).
    pub fn zoom(&mut self, factor: f64) {
        self.distance_m = (self.distance_m * factor).clamp(0.5, 200.0);
    }

    /// The virtual camera for a viewport of `size` pixels.
    pub fn camera(&self, size: [f64; 2]) -> Option<PinholeCamera> {
        let (ce, se) = (self.elevation.cos(), self.elevation.sin());
        let (ca, sa) = (self.azimuth.cos(), self.azimuth.sin());
        let eye = self.target + Vector3::new(-sa * ce, -ca * ce, se) * self.distance_m;
        let focal = 0.9 * size[0].max(size[1]);
        PinholeCamera::looking_at(
            focal,
            Point2::new(size[0] / 2.0, size[1] / 2.0),
            eye,
            self.target,
        )
    }
}

const GRID_COLOR: [f32; 4] = [0.55, 0.6, 0.65, 0.6];
const FRUSTUM_COLOR: [f32; 4] = [0.95, 0.95, 0.95, 0.9];

/// The 3D view's primitives for `frame` (of the first view, at `main_fps`), in the
/// viewport's pixels.
pub fn view3d_primitives(
    orbit: &Orbit,
    size: [f64; 2],
    project: &Project,
    solution: Option<&Solution>,
    frame: u64,
    image_size: [f64; 2],
    main_fps: f64,
) -> Vec<Primitive> {
    let Some(view) = orbit.camera(size) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut discs = Vec::new();
    let mut segment = |a: Point3<f64>, b: Point3<f64>, width: f32, color: [f32; 4]| {
        if let Some((pa, pb)) = project_segment(&view, &a, &b) {
            out.push(Primitive::line(pa, pb, width, color));
        }
    };
    // A 1 m grid, 10 m around the target.
    let (cx, cy) = (orbit.target.x.round(), orbit.target.y.round());
    for i in -10..=10 {
        let d = f64::from(i);
        segment(
            Point3::new(cx + d, cy - 10.0, 0.0),
            Point3::new(cx + d, cy + 10.0, 0.0),
            1.0,
            GRID_COLOR,
        );
        segment(
            Point3::new(cx - 10.0, cy + d, 0.0),
            Point3::new(cx + 10.0, cy + d, 0.0),
            1.0,
            GRID_COLOR,
        );
    }
    // World axes at the origin: X red, Y green, Z blue.
    let origin = Point3::origin();
    segment(
        origin,
        Point3::new(1.0, 0.0, 0.0),
        3.0,
        [0.9, 0.2, 0.2, 1.0],
    );
    segment(
        origin,
        Point3::new(0.0, 1.0, 0.0),
        3.0,
        [0.2, 0.85, 0.2, 1.0],
    );
    segment(
        origin,
        Point3::new(0.0, 0.0, 1.0),
        3.0,
        [0.3, 0.4, 1.0, 1.0],
    );
    for (i, reference) in project.references.iter().enumerate() {
        let corners = reference_corners_on_floor(reference, i == 0);
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            segment(
                Point3::new(a.x, a.y, 0.0),
                Point3::new(b.x, b.y, 0.0),
                2.0,
                FLOOR_COLOR,
            );
        }
    }
    if let Some(solution) = solution {
        let mut frustum = |camera: &PinholeCamera, size: [f64; 2]| {
            let centre = camera.centre_in_world();
            let depth = 0.6;
            let corners = [
                [0.0, 0.0],
                [size[0], 0.0],
                [size[0], size[1]],
                [0.0, size[1]],
            ]
            .map(|c| centre + camera.ray_in_world(&Point2::new(c[0], c[1])) * depth);
            for k in 0..4 {
                segment(centre, corners[k], 1.5, FRUSTUM_COLOR);
                segment(corners[k], corners[(k + 1) % 4], 1.5, FRUSTUM_COLOR);
            }
        };
        if let Some(camera) = solution.cameras.get(frame as usize).map(|c| c.camera) {
            frustum(&camera, image_size);
        }
        for view in &solution.views {
            if let Some(camera) = view.camera_at(frame, main_fps) {
                frustum(
                    &camera,
                    [f64::from(view.clip.width), f64::from(view.clip.height)],
                );
            }
        }
    }
    for skeleton in skeletons_at(project, solution, frame) {
        let joints = &skeleton.joints;
        for bone in Bone::ALL {
            let (p, c) = bone.joints();
            segment(joints[p.index()], joints[c.index()], 3.0, skeleton.color);
        }
        for joint in joints {
            if let Some(p) = view.project(joint) {
                discs.push(Primitive::disc(to_f32(p), 7.0, skeleton.color));
            }
        }
    }
    out.extend(discs);
    out
}
