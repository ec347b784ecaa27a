//! A moving camera's in-between cameras from the floor corners tracked in the video: frames
//! rendered of a textured floor with a painted 4 m × 3 m rectangle, seen by a broadcast-like
//! camera that pans and zooms at an uneven pace between two key-frames (so that interpolating
//! the camera is far off in the middle), are tracked, and the tracked cameras see the floor
//! where the true ones do.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use std::path::Path;

use mocap_annotator::geometry::PinholeCamera;
use mocap_annotator::motion::{
    GrayFrames, GrayImage, InbetweenSettings, TrackCache, TrackingStats, solve_project,
    track_solution,
};
use mocap_annotator::project::{ClipInfo, parse_project};
use nalgebra::{Point2, Point3, Rotation3, Vector3};
use serde_json::json;

const WIDTH: u32 = 960;
const HEIGHT: u32 = 540;
const SPAN: u64 = 40;

/// The true camera of frame `t`: on a fixed tripod, panning 9° and zooming 25 % and back
/// between frames 0 and 40 (a sine: nothing a linear interpolation follows).
fn truth(t: u64) -> PinholeCamera {
    let phase = (std::f64::consts::PI * t as f64 / SPAN as f64).sin();
    let centre = Point3::new(2.0, -9.0, 4.5);
    let target = Point3::new(2.0, 1.5, 0.0);
    let yaw = Rotation3::from_axis_angle(&Vector3::z_axis(), 9f64.to_radians() * phase);
    let turned = centre + yaw * (target - centre);
    PinholeCamera::looking_at(
        900.0 * (1.0 + 0.25 * phase),
        Point2::new(f64::from(WIDTH) / 2.0, f64::from(HEIGHT) / 2.0),
        centre,
        turned,
    )
    .unwrap()
}

/// The floor's luminance at (x, y) metres: a smooth random texture and the rectangle's
/// painted lines (6 cm wide, soft-edged).
fn floor(x: f64, y: f64) -> f64 {
    let texture = 120.0
        + 30.0 * (2.1 * x + 0.7 * y).sin()
        + 22.0 * (-1.3 * x + 2.9 * y + 1.0).sin()
        + 16.0 * (5.3 * x - 3.1 * y + 2.0).sin()
        + 10.0 * (9.7 * x + 7.9 * y).sin();
    let on_segment = |along: f64, across: f64, length: f64| {
        if (-0.03..=length + 0.03).contains(&along) {
            (-(across / 0.03).powi(2)).exp()
        } else {
            0.0
        }
    };
    let line = on_segment(x, y, 4.0)
        .max(on_segment(x, y - 3.0, 4.0))
        .max(on_segment(y, x, 3.0))
        .max(on_segment(y, x - 4.0, 3.0));
    texture * (1.0 - line) + 245.0 * line
}

/// Frames rendered by ray casting each pixel centre onto the floor (the sky is plain); in the
/// frames `occluded`, a dark disc (a player) hides corner 2 of the rectangle.
struct RenderedFloor {
    occluded: std::ops::Range<u64>,
}

impl GrayFrames for RenderedFloor {
    fn gray_frame(&mut self, index: u64) -> Result<GrayImage, String> {
        let camera = truth(index);
        let hidden = self.occluded.contains(&index);
        let centre = camera.centre_in_world();
        let mut pixels = Vec::with_capacity((WIDTH * HEIGHT) as usize);
        for row in 0..HEIGHT {
            for column in 0..WIDTH {
                let ray = camera
                    .ray_in_world(&Point2::new(f64::from(column) + 0.5, f64::from(row) + 0.5));
                let value = if ray.z < -1e-6 {
                    let s = -centre.z / ray.z;
                    let (x, y) = (centre.x + s * ray.x, centre.y + s * ray.y);
                    if hidden && (x - 4.0).hypot(y - 3.0) < 0.5 {
                        40.0
                    } else {
                        floor(x, y)
                    }
                } else {
                    200.0
                };
                pixels.push(value.clamp(0.0, 255.0) as u8);
            }
        }
        Ok(GrayImage {
            width: WIDTH,
            height: HEIGHT,
            pixels,
        })
    }
}

fn corners_seen_by(camera: &PinholeCamera) -> Vec<[f64; 2]> {
    [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)]
        .iter()
        .map(|&(x, y)| {
            let p = camera.project(&Point3::new(x, y, 0.0)).unwrap();
            [p.x, p.y]
        })
        .collect()
}

/// Mean image distance, over the in-between frames, between where `cameras` and the true
/// cameras see a 7 × 5 grid of floor points spanning 6 m × 4 m around the rectangle.
fn mean_floor_error_px(cameras: &[PinholeCamera]) -> f64 {
    let mut total = 0.0;
    let mut count = 0.0;
    for t in 1..SPAN {
        let truth = truth(t);
        for i in 0..7 {
            for j in 0..5 {
                let point = Point3::new(-1.0 + f64::from(i), -0.5 + f64::from(j), 0.0);
                let (Some(a), Some(b)) =
                    (cameras[t as usize].project(&point), truth.project(&point))
                else {
                    continue;
                };
                total += (a - b).norm();
                count += 1.0;
            }
        }
    }
    total / count
}

fn project() -> (mocap_annotator::project::Project, ClipInfo) {
    let project = json!({
        "format": "mocap-annotator-project",
        "version": 1,
        "video": { "width": WIDTH, "height": HEIGHT, "fps": 25.0, "frame_count": SPAN + 1 },
        "camera": { "motion": "moving" },
        "references": [ { "id": "court", "width_m": 4.0, "length_m": 3.0 } ],
        "actors": [],
        "keyframes": [
            { "frame": 0, "floor": [ { "reference": "court", "corners_px": corners_seen_by(&truth(0)) } ] },
            { "frame": SPAN, "floor": [ { "reference": "court", "corners_px": corners_seen_by(&truth(SPAN)) } ] }
        ]
    });
    let project = parse_project(&project.to_string(), Path::new("floor.mocap.json")).unwrap();
    let clip: ClipInfo = project.clip().unwrap();
    (project, clip)
}

/// The interpolated and the tracked cameras of every frame, and the tracking's stats.
fn interpolated_and_tracked(
    occluded: std::ops::Range<u64>,
) -> (Vec<PinholeCamera>, Vec<PinholeCamera>, TrackingStats) {
    let (project, clip) = project();
    let mut solution = solve_project(&project, &clip).unwrap();
    let interpolated: Vec<PinholeCamera> = solution.cameras.iter().map(|c| c.camera).collect();
    let stats = track_solution(
        &project,
        &clip,
        &mut solution,
        &mut RenderedFloor { occluded },
        &InbetweenSettings::default(),
        &mut TrackCache::default(),
        &mut |_, _| true,
    )
    .unwrap();
    let tracked: Vec<PinholeCamera> = solution.cameras.iter().map(|c| c.camera).collect();
    (interpolated, tracked, stats)
}

#[test]
fn a_panning_zooming_camera_is_followed_by_its_tracked_floor_corners() {
    let (interpolated, tracked, stats) = interpolated_and_tracked(0..0);
    let (before, after) = (
        mean_floor_error_px(&interpolated),
        mean_floor_error_px(&tracked),
    );
    println!(
        "floor points: interpolated cameras {before:.2} px, tracked {after:.2} px; \
         {} frames tracked, {} interpolated",
        stats.camera_frames_tracked, stats.camera_frames_interpolated
    );
    assert!(
        before > 40.0,
        "the test's camera is too easy: {before:.1} px"
    );
    assert!(after < 1.5, "tracked cameras {after:.2} px off");
    assert_eq!(stats.camera_frames_tracked, SPAN - 1);
    // The key-frames keep their own cameras.
    assert_eq!(tracked[0], interpolated[0]);
    assert_eq!(tracked[SPAN as usize], interpolated[SPAN as usize]);
}

/// A corner hidden by a player for 11 frames: its tracks stop there, those frames have three
/// corners and take the camera interpolated between the tracked ones around them.
#[test]
fn frames_where_a_corner_is_hidden_are_interpolated_between_tracked_cameras() {
    let (interpolated, tracked, stats) = interpolated_and_tracked(15..26);
    let (before, after) = (
        mean_floor_error_px(&interpolated),
        mean_floor_error_px(&tracked),
    );
    println!(
        "floor points with a hidden corner: interpolated cameras {before:.2} px, tracked \
         {after:.2} px; {} frames tracked, {} interpolated",
        stats.camera_frames_tracked, stats.camera_frames_interpolated
    );
    assert!(stats.camera_frames_interpolated >= 11, "{stats:?}");
    assert!(after < 5.0, "{after:.2} px");
}
