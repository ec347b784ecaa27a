//! Several views tracked in their videos (`motion::view_tracking`): the demo (the lab's
//! camera 1) with camera 2's first 40 frames as a second view, clicked on its frames 0, 10,
//! 20 and 30 with OpenPose's keypoints (`tests/data/pose2sim/balancing_cam02_subject.json`).
//! Once camera 2's in-betweens are tracked and every frame fitted to both views' tracks, the
//! in-betweens land on what camera 2 saw (OpenPose's keypoints of the frames between, which
//! the solve never sees); with one view nothing changes; a view whose video cannot be read
//! stops `solve` with a message that names the view, and nothing is written.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use std::path::Path;

use mocap_annotator::body::Joint;
use mocap_annotator::motion::view_tracking::{ViewTrackCaches, ViewVideo, track_views};
use mocap_annotator::motion::{InbetweenSettings, Solution, solve_project_tracked};
use mocap_annotator::project::{ClipInfo, Project, load_project};
use mocap_annotator::video::{FrameSource, SourceOptions};
use nalgebra::Point2;

mod support;

use support::{VIEW, ViewFixture, project_with_view, view_fixture, view_video};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn open(path: &Path, fps: f64) -> FrameSource {
    FrameSource::open(path, SourceOptions::frame_rate(fps)).unwrap()
}

/// The project solved with the first view's video tracked.
fn solved(project: &Project, clip: &ClipInfo) -> Solution {
    let mut frames = open(&Path::new(ROOT).join("assets/demo/cam01.mp4"), clip.fps);
    solve_project_tracked(
        project,
        clip,
        &mut frames,
        &InbetweenSettings::default(),
        &mut |_, _| true,
    )
    .unwrap()
    .0
}

/// The mean distance (px) in camera 2 between the solution's joints and OpenPose's confident
/// keypoints, over camera 2's frames that are not its key-frames.
fn distance_in_view(solution: &Solution, fixture: &ViewFixture) -> f64 {
    let view = &solution.views[0];
    let actor = &solution.actors[0];
    let (mut sum, mut count) = (0.0, 0usize);
    for (&frame, keypoints) in &fixture.frames {
        if frame % 10 == 0 {
            continue;
        }
        let joints = actor.joints(frame as usize).unwrap();
        let camera = view.cameras[frame as usize].camera;
        for (name, [x, y, confidence]) in keypoints {
            let Some(joint) = Joint::from_name(name) else {
                continue;
            };
            if *confidence < 0.5 {
                continue;
            }
            let p = camera.project(&joints[joint.index()]).unwrap();
            sum += (p - Point2::new(*x, *y)).norm();
            count += 1;
        }
    }
    sum / count as f64
}

#[test]
fn the_second_views_tracks_bring_the_inbetweens_to_what_it_saw() {
    let dir = tempfile::tempdir().unwrap();
    let path = project_with_view(dir.path(), Some(&view_video()));
    let project = load_project(&path).unwrap();
    let clip = project.clip().unwrap();
    let fixture = view_fixture();
    let first_view_tracked = solved(&project, &clip);
    let mut solution = first_view_tracked.clone();
    let mut frames = open(&view_video(), 60.0);
    let mut videos = [ViewVideo {
        view: VIEW.to_owned(),
        frames: &mut frames,
    }];
    let stats = track_views(
        &project,
        &clip,
        &mut solution,
        &mut videos,
        &InbetweenSettings::default(),
        &mut ViewTrackCaches::default(),
        &mut |_, _| true,
    )
    .unwrap();
    assert!(stats.tracked_joint_frames > 300, "{stats:?}");
    let tracks = solution
        .tracks
        .as_ref()
        .expect("the views' tracks are kept");
    let in_view = tracks.view(VIEW).unwrap()["subject"].len();
    assert!(in_view >= 30, "camera 2's frames with tracks: {in_view}");
    let before = distance_in_view(&first_view_tracked, &fixture);
    let after = distance_in_view(&solution, &fixture);
    eprintln!("camera 2, frames between its key-frames: {before:.1} px -> {after:.1} px");
    assert!(
        after < 0.7 * before && after < 20.0,
        "{before:.1} px -> {after:.1} px"
    );
}

#[test]
fn with_one_view_tracking_the_views_changes_nothing() {
    let path = Path::new(ROOT).join("assets/demo/balancing.mocap.json");
    let project = load_project(&path).unwrap();
    let clip = project.clip().unwrap();
    let before = solved(&project, &clip);
    let mut after = before.clone();
    let stats = track_views(
        &project,
        &clip,
        &mut after,
        &mut [],
        &InbetweenSettings::default(),
        &mut ViewTrackCaches::default(),
        &mut |_, _| true,
    )
    .unwrap();
    assert_eq!(stats.tracked_joint_frames, 0);
    assert_eq!(before, after);
}

#[test]
fn a_view_whose_video_cannot_be_read_stops_the_solve_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no such camera.mp4");
    let path = project_with_view(dir.path(), Some(&missing));
    let joints = dir.path().join("joints.csv");
    let before = std::fs::read(&path).unwrap();
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_mocap-annotator"))
        .arg("solve")
        .arg(&path)
        .arg("--joints")
        .arg(&joints)
        .arg("--no-network")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("view \"cam02\"") && stderr.contains("no such camera.mp4"),
        "{stderr}"
    );
    assert!(stderr.contains("--no-tracking"), "{stderr}");
    assert!(!joints.exists());
    assert_eq!(std::fs::read(&path).unwrap(), before);
}
