//! The cameras JSON of `solve --cameras` (spec "Outputs of solve"): one entry per frame with
//! the focal length, principal point, row-major `rotation` and `translation_m` that map
//! world to camera, and where the camera came from. Non-square pixels (the project's or the
//! video's pixel aspect ≠ 1) add two optional fields: `pixel_aspect` (width / height of a
//! pixel) and `focal_px_x` (fx); `focal_px` is then fy, the focal length in pixels of the
//! image's height. A project with several views adds each other view's cameras, one entry
//! per frame of that view, each with its `"view"` (absent for the first view).

use serde::Serialize;

use crate::motion::{FrameCamera, ViewCameras};

#[derive(Serialize)]
struct CamerasFile<'a> {
    frames: Vec<CameraEntry<'a>>,
}

#[derive(Serialize)]
struct CameraEntry<'a> {
    #[serde(skip_serializing_if = "Option::is_none")]
    view: Option<&'a str>,
    frame: u64,
    focal_px: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    focal_px_x: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pixel_aspect: Option<f64>,
    principal_point: [f64; 2],
    rotation: [[f64; 3]; 3],
    translation_m: [f64; 3],
    source: &'a str,
}

/// The cameras JSON text for a clip's cameras and those of its other views.
pub fn cameras_json(
    cameras: &[FrameCamera],
    views: &[ViewCameras],
) -> Result<String, serde_json::Error> {
    let first = cameras.iter().map(|c| (None, c));
    let others = views
        .iter()
        .flat_map(|v| v.cameras.iter().map(move |c| (Some(v.id.as_str()), c)));
    let frames = first
        .chain(others)
        .map(|(view, c)| {
            let m = c.camera.rotation.matrix();
            let square = c.camera.pixel_aspect == 1.0;
            CameraEntry {
                view,
                frame: c.frame,
                focal_px: c.camera.focal_px,
                focal_px_x: (!square).then(|| c.camera.fx()),
                pixel_aspect: (!square).then_some(c.camera.pixel_aspect),
                principal_point: [c.camera.principal_point.x, c.camera.principal_point.y],
                rotation: [
                    [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
                    [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
                    [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
                ],
                translation_m: [
                    c.camera.translation.x,
                    c.camera.translation.y,
                    c.camera.translation.z,
                ],
                source: c.source.name(),
            }
        })
        .collect();
    let mut text = serde_json::to_string_pretty(&CamerasFile { frames })?;
    text.push('\n');
    Ok(text)
}
