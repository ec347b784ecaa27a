//! Incremental solving after an edit (`motion::incremental`): the demo solved with its video,
//! one joint moved on one key-frame, and only the spans that key-frame bounds change; every
//! other frame keeps its tracked pose and its trace.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a failed unwrap is a failed test

use std::path::Path;

use mocap_annotator::motion::incremental::refit_edited_keyframe;
use mocap_annotator::motion::{InbetweenSettings, JointOrigin, solve_project_tracked};
use mocap_annotator::project::{ClipInfo, Project, load_project};
use mocap_annotator::video::{FrameSource, SourceOptions};

/// The demo project, its clip and its video.
fn demo() -> (Project, ClipInfo, FrameSource) {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/demo/balancing.mocap.json"
    ));
    let project = load_project(path).unwrap();
    let clip = project.clip().unwrap();
    let frames = FrameSource::open(
        &path.with_file_name("cam01.mp4"),
        SourceOptions::frame_rate(clip.fps),
    )
    .unwrap();
    (project, clip, frames)
}

#[test]
fn an_edit_resolves_only_the_spans_of_its_keyframe() {
    let (mut project, clip, mut frames) = demo();
    let (solution, stats) = solve_project_tracked(
        &project,
        &clip,
        &mut frames,
        &InbetweenSettings::default(),
        &mut |_, _| true,
    )
    .unwrap();
    assert!(stats.tracked_joint_frames > 0, "{stats:?}");
    let actor_id = solution.actors[0].actor_id.clone();
    let tracked_frames = |s: &mocap_annotator::motion::Solution| -> Vec<u64> {
        s.actors[0]
            .traces
            .iter()
            .enumerate()
            .filter(|(_, t)| t.iter().any(|j| j.origin == JointOrigin::Tracked))
            .map(|(f, _)| f as u64)
            .collect()
    };
    let before = tracked_frames(&solution);
    assert!(before.iter().any(|&f| f < 40) && before.iter().any(|&f| f > 60));

    // Move the right wrist on key-frame 50 by 6 px.
    let keyframe = project
        .keyframes
        .iter_mut()
        .find(|k| k.frame == 50)
        .unwrap();
    let marks = keyframe.actors.get_mut(&actor_id).unwrap();
    let wrist = marks.joints.get_mut("right_wrist").unwrap();
    if let Some(px) = wrist.px.as_mut() {
        px[0] += 6.0;
    }
    let edited = refit_edited_keyframe(&project, &solution, 50, &actor_id).unwrap();

    let old = &solution.actors[0];
    let new = &edited.actors[0];
    for frame in 0..100usize {
        let inside = (41..60).contains(&frame) || frame == 50;
        if inside {
            assert!(
                new.traces[frame]
                    .iter()
                    .all(|j| j.origin != JointOrigin::Tracked),
                "frame {frame} still carries a track the edit made stale"
            );
        } else {
            assert_eq!(
                new.poses[frame].0, old.poses[frame].0,
                "frame {frame} changed"
            );
            assert_eq!(
                new.traces[frame], old.traces[frame],
                "frame {frame} changed"
            );
        }
    }
    assert_ne!(
        new.poses[50].0, old.poses[50].0,
        "the edited key-frame did not move"
    );
    assert_ne!(
        new.poses[45].0, old.poses[45].0,
        "its span was not re-solved"
    );
}

/// The window's re-solves after an edit: the spans whose end clicks did not change keep their
/// 2D tracks (nothing decoded again for them): the same result as before without an edit,
/// and after one within millimetres of tracking everything afresh (a fresh track starts its
/// searches from the new prediction).
#[test]
fn a_track_cache_tracks_again_only_the_spans_an_edit_touched() {
    use mocap_annotator::motion::{TrackCache, solve_project, track_solution};
    let (mut project, clip, mut frames) = demo();
    let settings = InbetweenSettings::default();
    let mut cache = TrackCache::default();
    let mut tracked = |project: &Project, cache: &mut TrackCache| {
        let mut solution = solve_project(project, &clip).unwrap();
        let stats = track_solution(
            project,
            &clip,
            &mut solution,
            &mut frames,
            &settings,
            cache,
            &mut |_, _| true,
        )
        .unwrap();
        (solution, stats)
    };
    let (first, first_stats) = tracked(&project, &mut cache);
    // Key-frames every 10th frame of 100: 9 spans between them and the tail after 90.
    assert_eq!(cache.len(), 10);
    assert_eq!(first_stats.spans_from_cache, 0);
    assert!(first_stats.frames_decoded >= 99, "{first_stats:?}");
    let (again, again_stats) = tracked(&project, &mut cache);
    assert_eq!(again_stats.spans_from_cache, 10);
    assert_eq!(again_stats.frames_decoded, 0);
    assert_eq!(again, first);
    // Move one click of key-frame 50: the spans 40–50 and 50–60 are tracked again.
    let keyframe = project
        .keyframes
        .iter_mut()
        .find(|k| k.frame == 50)
        .unwrap();
    let marks = keyframe.actors.values_mut().next().unwrap();
    marks
        .joints
        .get_mut("left_wrist")
        .unwrap()
        .px
        .as_mut()
        .unwrap()[0] += 3.0;
    let (_, edited_stats) = tracked(&project, &mut cache);
    assert_eq!(edited_stats.spans_from_cache, 8, "{edited_stats:?}");
    assert_eq!(edited_stats.frames_decoded, 21, "{edited_stats:?}");
    // The stale spans were dropped.
    assert_eq!(cache.len(), 10);
    // And a fresh cache gives the same as the kept one.
    let mut fresh = TrackCache::default();
    let (cached, _) = tracked(&project, &mut cache);
    let (uncached, _) = tracked(&project, &mut fresh);
    // Not bit for bit: a fresh track starts each search from the new prediction. Close.
    let (a, b) = (&cached.actors[0], &uncached.actors[0]);
    let mut total = 0.0;
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for f in 0..a.poses.len() {
        let (ja, jb) = (a.joints(f).unwrap(), b.joints(f).unwrap());
        for j in 0..ja.len() {
            let d = (ja[j] - jb[j]).norm();
            total += d;
            worst = worst.max(d);
            count += 1;
        }
    }
    let mean = total / count as f64;
    eprintln!(
        "kept against fresh tracks: mean {:.2} mm, worst {:.1} mm",
        1e3 * mean,
        1e3 * worst
    );
    assert!(mean < 0.01, "mean {mean} m");
}
