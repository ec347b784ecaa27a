//! Incremental solving after an edit (`motion::incremental`): the demo solved with its video,
//! one joint moved on one key-frame, and only the spans that key-frame bounds change; every
//! other frame keeps its tracked pose and its trace.

use std::path::Path;

use mocap_annotator::motion::incremental::refit_edited_keyframe;
use mocap_annotator::motion::{InbetweenSettings, JointOrigin, solve_project_tracked};
use mocap_annotator::project::load_project;
use mocap_annotator::video::FrameSource;

#[test]
fn an_edit_resolves_only_the_spans_of_its_keyframe() {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/demo/balancing.mocap.json"
    ));
    let mut project = load_project(path).unwrap();
    let clip = project.clip().unwrap();
    let video = path.with_file_name("cam01.mp4");
    let mut frames = FrameSource::open(&video, clip.fps).unwrap();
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
    wrist.px[0] += 6.0;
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
