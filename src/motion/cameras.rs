//! A camera for every frame of the clip: the key-frames' floor marks calibrate the camera
//! ([`crate::geometry::calibration`]); a static camera is the same in every frame; a moving
//! camera is interpolated between key-frames (slerp of the rotation, linear centre and
//! focal length) and held before the first and after the last calibrated key-frame.

use nalgebra::{Point2, Rotation3, Vector3};

use crate::geometry::PinholeCamera;
use crate::geometry::calibration::{
    CalibrationError, FloorView, Intrinsics, MovingCameraPriors, calibrate_moving, calibrate_static,
};
use crate::geometry::rotation::slerp_rotation;
use crate::project::{CameraMotion, ClipInfo, Project, Reference};

use super::SolveError;

/// Where a frame's camera came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CameraSource {
    /// Calibrated from this frame's own floor marks (or, for a static camera, from all).
    Keyframe,
    /// Interpolated or held from the calibrated key-frames.
    Inbetween,
}

impl CameraSource {
    /// The name used in the cameras JSON.
    pub const fn name(self) -> &'static str {
        match self {
            CameraSource::Keyframe => "keyframe",
            CameraSource::Inbetween => "inbetween",
        }
    }
}

/// The camera of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameCamera {
    pub frame: u64,
    pub camera: PinholeCamera,
    pub source: CameraSource,
}

/// The four corners of a reference on the floor, in world metres (X, Y), in corner order.
/// The first reference defines the world; the others are placed by `origin_m` and `yaw_deg`.
pub fn reference_corners_on_floor(reference: &Reference, is_first: bool) -> [Point2<f64>; 4] {
    let local = [
        Point2::new(0.0, 0.0),
        Point2::new(reference.width_m, 0.0),
        Point2::new(reference.width_m, reference.length_m),
        Point2::new(0.0, reference.length_m),
    ];
    if is_first {
        return local;
    }
    let origin = reference.origin_m.unwrap_or([0.0, 0.0]);
    let yaw = reference.yaw_deg.unwrap_or(0.0).to_radians();
    let (s, c) = yaw.sin_cos();
    local.map(|p| Point2::new(origin[0] + c * p.x - s * p.y, origin[1] + s * p.x + c * p.y))
}

/// The floor views of every key-frame that has floor marks, sorted by frame.
pub fn floor_views(project: &Project) -> Vec<FloorView> {
    let mut views: Vec<FloorView> = project
        .keyframes
        .iter()
        .filter(|k| !k.floor.is_empty())
        .map(|keyframe| {
            let mut view = FloorView {
                frame: keyframe.frame,
                points_on_floor: Vec::new(),
                points_in_image: Vec::new(),
            };
            for mark in &keyframe.floor {
                let Some(index) = project
                    .references
                    .iter()
                    .position(|r| r.id == mark.reference)
                else {
                    continue; // validation rejects unknown references before this
                };
                let corners = reference_corners_on_floor(&project.references[index], index == 0);
                for (floor, image) in corners.iter().zip(&mark.corners_px) {
                    view.points_on_floor.push(*floor);
                    view.points_in_image.push(Point2::new(image[0], image[1]));
                }
            }
            view
        })
        .collect();
    views.sort_by_key(|v| v.frame);
    views
}

/// Calibrates the project's camera and gives one camera per frame of the clip.
pub fn solve_cameras(project: &Project, clip: &ClipInfo) -> Result<Vec<FrameCamera>, SolveError> {
    let pp = project.principal_point(clip);
    let intrinsics = Intrinsics {
        principal_point: Point2::new(pp[0], pp[1]),
        known_focal_px: project.camera.focal_px,
    };
    let views = floor_views(project);
    let at_fault = |error: CalibrationError| SolveError::Calibration { source: error };
    match project.camera.motion {
        CameraMotion::Static => {
            let camera = calibrate_static(&views, &intrinsics).map_err(at_fault)?;
            let keyframes: std::collections::BTreeSet<u64> =
                project.keyframes.iter().map(|k| k.frame).collect();
            Ok((0..clip.frame_count)
                .map(|frame| FrameCamera {
                    frame,
                    camera,
                    source: if keyframes.contains(&frame) {
                        CameraSource::Keyframe
                    } else {
                        CameraSource::Inbetween
                    },
                })
                .collect())
        }
        CameraMotion::Moving => {
            if let Some(keyframe) = project.keyframes.iter().find(|k| k.floor.is_empty()) {
                return Err(SolveError::MissingFloor {
                    frame: keyframe.frame,
                });
            }
            let cameras = calibrate_moving(&views, &intrinsics, &MovingCameraPriors::default())
                .map_err(at_fault)?;
            let keyed: Vec<(u64, PinholeCamera)> =
                views.iter().map(|v| v.frame).zip(cameras).collect();
            Ok(interpolate_cameras(&keyed, clip.frame_count))
        }
    }
}

/// One camera per frame from cameras at sorted key-frames: held outside them, interpolated
/// between them.
pub fn interpolate_cameras(keyed: &[(u64, PinholeCamera)], frame_count: u64) -> Vec<FrameCamera> {
    let mut out = Vec::with_capacity(frame_count as usize);
    let mut next = 0usize;
    for frame in 0..frame_count {
        while next < keyed.len() && keyed[next].0 < frame {
            next += 1;
        }
        let (camera, source) = match (next.checked_sub(1).map(|i| &keyed[i]), keyed.get(next)) {
            (_, Some((f, camera))) if *f == frame => (*camera, CameraSource::Keyframe),
            (Some((f0, c0)), Some((f1, c1))) => {
                let s = (frame - f0) as f64 / (f1 - f0) as f64;
                (interpolate_camera(c0, c1, s), CameraSource::Inbetween)
            }
            (Some((_, c)), None) | (None, Some((_, c))) => (*c, CameraSource::Inbetween),
            (None, None) => break,
        };
        out.push(FrameCamera {
            frame,
            camera,
            source,
        });
    }
    out
}

/// The camera a fraction `s` of the way from `a` to `b`.
pub fn interpolate_camera(a: &PinholeCamera, b: &PinholeCamera, s: f64) -> PinholeCamera {
    let rotation: Rotation3<f64> = slerp_rotation(&a.rotation, &b.rotation, s);
    let centre: Vector3<f64> = a
        .centre_in_world()
        .coords
        .lerp(&b.centre_in_world().coords, s);
    PinholeCamera {
        focal_px: a.focal_px + (b.focal_px - a.focal_px) * s,
        principal_point: a.principal_point + (b.principal_point - a.principal_point) * s,
        rotation,
        translation: -(rotation * centre),
    }
}
