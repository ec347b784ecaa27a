//! The real lab capture (Pose2Sim demo, BSD-3-Clause; see tests/data/SOURCE.md): each of the 4
//! cameras is calibrated alone from the 2.0 m × 0.6 m floor plate's four corners (pixels
//! published in shared/data/pose2sim_demo/SOURCE.md, projected through the lab's calibration
//! and rounded) and compared with the lab's Qualisys-derived calibration. The README's table
//! comes from this test's output (`cargo test --release --test pose2sim_plate -- --nocapture`).

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use std::path::Path;

use mocap_annotator::geometry::rotation::angle_between_deg;
use mocap_annotator::motion::solve_project;
use mocap_annotator::project::parse_project;
use nalgebra::{Matrix3, Point3, Rotation3, Vector3};
use serde_json::{Value, json};

struct LabCamera {
    name: String,
    size: [u32; 2],
    k: Matrix3<f64>,
    rotation: Rotation3<f64>,
    centre: Point3<f64>,
    corners_px: Vec<[f64; 2]>,
}

fn matrix(v: &Value) -> Matrix3<f64> {
    let m = |i: usize, j: usize| v[i][j].as_f64().unwrap();
    Matrix3::new(
        m(0, 0),
        m(0, 1),
        m(0, 2),
        m(1, 0),
        m(1, 1),
        m(1, 2),
        m(2, 0),
        m(2, 1),
        m(2, 2),
    )
}

fn lab_cameras() -> Vec<LabCamera> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/pose2sim_plate.json"
    );
    let fixture: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    fixture["cameras"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| LabCamera {
            name: c["name"].as_str().unwrap().to_string(),
            size: [
                c["image_size"][0].as_f64().unwrap() as u32,
                c["image_size"][1].as_f64().unwrap() as u32,
            ],
            k: matrix(&c["k"]),
            rotation: Rotation3::from_matrix_unchecked(matrix(&c["rotation"])),
            centre: Point3::new(
                c["centre_world"][0].as_f64().unwrap(),
                c["centre_world"][1].as_f64().unwrap(),
                c["centre_world"][2].as_f64().unwrap(),
            ),
            corners_px: c["corners_px_published"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
                .collect(),
        })
        .collect()
}

struct Errors {
    focal_pct: f64,
    centre_m: f64,
    rotation_deg: f64,
}

/// Calibrates one lab camera from the plate through a project file; the plate's corner 0 is
/// the project's origin, at (−2.0, −0.3, 0) in the lab's frame (axes parallel).
fn calibrate(camera: &LabCamera, principal_point: Option<[f64; 2]>) -> Errors {
    let project = json!({
        "format": "mocap-annotator-project",
        "version": 1,
        "video": { "path": null, "width": camera.size[0], "height": camera.size[1], "fps": 60.0, "frame_count": 1 },
        "camera": { "motion": "static", "principal_point": principal_point, "focal_px": null },
        "references": [ { "id": "plate", "width_m": 2.0, "length_m": 0.6 } ],
        "actors": [],
        "keyframes": [ { "frame": 0, "floor": [ { "reference": "plate", "corners_px": camera.corners_px } ] } ]
    });
    let project = parse_project(&project.to_string(), Path::new("pose2sim.mocap.json")).unwrap();
    let clip = project.clip().unwrap();
    let solution = solve_project(&project, &clip).unwrap();
    let estimate = solution.cameras[0].camera;
    let origin_in_lab = Vector3::new(-2.0, -0.3, 0.0);
    let centre_in_lab = estimate.centre_in_world() + origin_in_lab;
    let focal_lab = 0.5 * (camera.k[(0, 0)] + camera.k[(1, 1)]);
    Errors {
        focal_pct: 100.0 * (estimate.focal_px - focal_lab) / focal_lab,
        centre_m: (centre_in_lab - camera.centre).norm(),
        rotation_deg: angle_between_deg(&estimate.rotation, &camera.rotation),
    }
}

#[test]
fn each_lab_camera_calibrates_alone_from_the_plate() {
    println!(
        "| camera | distance to plate | principal point | focal error | camera position error | rotation error |"
    );
    println!("|---|---:|---|---:|---:|---:|");
    let mut worst_centre: f64 = 0.0;
    let mut worst_focal: f64 = 0.0;
    for camera in lab_cameras() {
        let distance = (camera.centre - Point3::new(-1.0, 0.0, 0.0)).norm();
        for (label, pp) in [
            ("image centre (default)", None),
            ("lab's (cx, cy)", Some([camera.k[(0, 2)], camera.k[(1, 2)]])),
        ] {
            let e = calibrate(&camera, pp);
            println!(
                "| {} | {distance:.2} m | {label} | {:+.2} % | {:.3} m | {:.2}° |",
                camera.name, e.focal_pct, e.centre_m, e.rotation_deg
            );
            worst_centre = worst_centre.max(e.centre_m);
            worst_focal = worst_focal.max(e.focal_pct.abs());
        }
    }
    // Regression bounds around the figures the README reports.
    assert!(worst_focal < 2.5, "worst focal error {worst_focal} %");
    assert!(
        worst_centre < 0.1,
        "worst camera position error {worst_centre} m"
    );
}
