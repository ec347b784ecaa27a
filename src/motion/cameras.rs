//! A camera for every frame of the clip: the key-frames' floor marks calibrate the camera
//! ([`crate::geometry::calibration`]); a static camera is the same in every frame; a moving
//! camera is interpolated between key-frames (slerp of the rotation, linear centre and
//! focal length) and held before the first and after the last calibrated key-frame. Each
//! shot of an edited clip ([`super::shots`]) has its own cameras: a static camera is
//! calibrated per shot, and a moving one is never interpolated across a cut.

use nalgebra::{Point2, Rotation3, Vector3};

use crate::geometry::PinholeCamera;
use crate::geometry::calibration::{
    CalibrationError, FloorView, Intrinsics, MovingCameraPriors, calibrate_moving, calibrate_static,
};
use crate::geometry::rotation::slerp_rotation;
use crate::project::{CameraMotion, ClipInfo, Project, Reference};

use super::SolveError;
use super::shots::{KeyedFrom, Shots, keyed_from};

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
    // The calibration works in square pixels: image x times the pixel aspect, and back.
    let aspect = if clip.pixel_aspect.is_finite() && clip.pixel_aspect > 0.0 {
        clip.pixel_aspect
    } else {
        1.0
    };
    let pp = project.principal_point(clip);
    let intrinsics = Intrinsics {
        principal_point: Point2::new(pp[0] * aspect, pp[1]),
        known_focal_px: project.camera.focal_px,
    };
    let mut views = floor_views(project);
    for view in &mut views {
        for point in &mut view.points_in_image {
            point.x *= aspect;
        }
    }
    let stored_pixels = |square: PinholeCamera| PinholeCamera::from_square_pixels(&square, aspect);
    let at_fault = |error: CalibrationError| SolveError::Calibration { source: error };
    let shots = Shots::of_project(project, clip.frame_count);
    match project.camera.motion {
        CameraMotion::Static => {
            // One camera per shot, from the floor marks of that shot's key-frames; a shot
            // without any holds the camera of the nearest shot that has them.
            let mut per_shot: Vec<Option<PinholeCamera>> = vec![None; shots.count()];
            for (shot, camera) in per_shot.iter_mut().enumerate() {
                let in_shot: Vec<FloorView> = views
                    .iter()
                    .filter(|v| shots.shot_of(v.frame) == shot)
                    .cloned()
                    .collect();
                if !in_shot.is_empty() {
                    *camera = Some(stored_pixels(
                        calibrate_static(&in_shot, &intrinsics).map_err(at_fault)?,
                    ));
                }
            }
            if per_shot.iter().all(Option::is_none) {
                // No floor marks at all: the calibration says so.
                calibrate_static(&views, &intrinsics).map_err(at_fault)?;
            }
            let calibrated: Vec<(usize, PinholeCamera)> = per_shot
                .iter()
                .enumerate()
                .filter_map(|(shot, camera)| camera.map(|c| (shot, c)))
                .collect();
            let keyframes: std::collections::BTreeSet<u64> =
                project.keyframes.iter().map(|k| k.frame).collect();
            Ok((0..clip.frame_count)
                .filter_map(|frame| {
                    let shot = shots.shot_of(frame);
                    let camera = match per_shot[shot] {
                        Some(camera) => camera,
                        None => calibrated.iter().min_by_key(|(s, _)| s.abs_diff(shot))?.1,
                    };
                    Some(FrameCamera {
                        frame,
                        camera,
                        source: if keyframes.contains(&frame) {
                            CameraSource::Keyframe
                        } else {
                            CameraSource::Inbetween
                        },
                    })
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
            let keyed: Vec<(u64, PinholeCamera)> = views
                .iter()
                .map(|v| v.frame)
                .zip(cameras.into_iter().map(stored_pixels))
                .collect();
            Ok(interpolate_cameras(&keyed, &shots))
        }
    }
}

/// One camera per frame of `shots`' clip from cameras at sorted key-frames: interpolated
/// between the key-frames of a shot, held before its first and after its last, never across
/// a cut ([`keyed_from`]).
pub fn interpolate_cameras(keyed: &[(u64, PinholeCamera)], shots: &Shots) -> Vec<FrameCamera> {
    let frames: Vec<u64> = keyed.iter().map(|(frame, _)| *frame).collect();
    keyed_from(&frames, shots)
        .into_iter()
        .enumerate()
        .map(|(frame, from)| {
            let (camera, source) = match from {
                KeyedFrom::Key(i) => (keyed[i].1, CameraSource::Keyframe),
                KeyedFrom::Between(a, b, s) => (
                    interpolate_camera(&keyed[a].1, &keyed[b].1, s),
                    CameraSource::Inbetween,
                ),
                KeyedFrom::Held(i) => (keyed[i].1, CameraSource::Inbetween),
            };
            FrameCamera {
                frame: frame as u64,
                camera,
                source,
            }
        })
        .collect()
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
        pixel_aspect: a.pixel_aspect,
    }
}
