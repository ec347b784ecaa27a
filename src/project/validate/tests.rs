//! Tests of [`super`] (validate).

use std::path::Path;

use serde_json::{Value, json};

use super::super::test_files::{
    FILE, assert_error, error_after, parse, rich_project, spec_example,
};
use super::*;

fn corners(document: &mut Value, corners: Value) {
    document["keyframes"][0]["floor"][0]["corners_px"] = corners;
}

#[test]
fn the_spec_example_and_the_rich_project_are_valid() {
    assert!(parse(&spec_example().to_string()).is_ok());
    assert!(parse(&rich_project().to_string()).is_ok());
}

#[test]
fn unknown_joint_names_the_joint_and_the_actor() {
    let error = error_after(spec_example(), |document| {
        document["keyframes"][0]["actors"]["p1"]["joints"]["left_elbw"] = json!({"px": [1, 2]});
    });
    assert_error(
        &error,
        Some(0),
        "actors.p1.joints.left_elbw",
        &["\"left_elbw\"", "actor \"p1\"", "not a joint", "left_elbow"],
    );
}

#[test]
fn actor_id_not_listed_in_actors() {
    let error = error_after(rich_project(), |document| {
        document["keyframes"][2]["actors"]["helpr"] = json!({"joints": {}});
    });
    assert_error(
        &error,
        Some(30),
        "actors.helpr",
        &["\"helpr\" is not listed", "\"helper\", \"worker\""],
    );
}

#[test]
fn actor_id_that_is_not_a_plain_name_is_quoted_in_the_path() {
    let error = error_after(spec_example(), |document| {
        document["keyframes"][0]["actors"]["player 2"] = json!({"joints": {}});
    });
    assert_error(&error, Some(0), "actors[\"player 2\"]", &["not listed"]);
}

#[test]
fn floor_reference_not_in_references() {
    let error = error_after(spec_example(), |document| {
        document["keyframes"][0]["floor"][0]["reference"] = json!("cort");
    });
    assert_error(
        &error,
        Some(0),
        "floor[0].reference",
        &["\"cort\"", "\"court\""],
    );
}

#[test]
fn the_same_reference_twice_in_one_keyframe() {
    let error = error_after(spec_example(), |document| {
        let mark = document["keyframes"][0]["floor"][0].clone();
        document["keyframes"][0]["floor"] = json!([mark.clone(), mark]);
    });
    assert_error(
        &error,
        Some(0),
        "floor[1].reference",
        &["already marked", "floor[0]"],
    );
}

#[test]
fn duplicate_and_empty_ids() {
    let error = error_after(rich_project(), |document| {
        document["actors"][1]["id"] = json!("worker");
    });
    assert_error(&error, None, "actors[1].id", &["\"worker\"", "unique"]);
    let error = error_after(rich_project(), |document| {
        document["references"][1]["id"] = json!("tape");
    });
    assert_error(&error, None, "references[1].id", &["\"tape\"", "unique"]);
    let error = error_after(rich_project(), |document| {
        document["actors"][0]["id"] = json!("");
    });
    assert_error(&error, None, "actors[0].id", &["empty"]);
    let error = error_after(rich_project(), |document| {
        document["references"][0]["id"] = json!("  ");
    });
    assert_error(&error, None, "references[0].id", &["empty"]);
}

#[test]
fn floor_marks_need_exactly_four_corners() {
    let error = error_after(spec_example(), |document| {
        corners(
            document,
            json!([[812.5, 640.0], [1320.0, 655.5], [1410.0, 905.0]]),
        );
    });
    assert_error(
        &error,
        Some(0),
        "floor[0].corners_px",
        &["3 corners", "exactly 4"],
    );
    let error = error_after(spec_example(), |document| {
        corners(
            document,
            json!([
                [812.5, 640.0],
                [1320.0, 655.5],
                [1410.0, 905.0],
                [700.0, 880.0],
                [1, 1]
            ]),
        );
    });
    assert_error(&error, Some(0), "floor[0].corners_px", &["5 corners"]);
}

#[test]
fn repeated_corners() {
    let error = error_after(spec_example(), |document| {
        document["keyframes"][0]["frame"] = json!(40);
        corners(
            document,
            json!([
                [1320.0, 655.5],
                [812.5, 640.0],
                [812.9, 640.3],
                [700.0, 880.0]
            ]),
        );
    });
    assert_eq!(
        error.to_string(),
        "clip.mocap.json: key-frame 40: floor[0].corners_px: corners 1 and 2 are the same \
         point (812.5, 640.0)"
    );
}

#[test]
fn three_corners_in_a_line() {
    // Corner 1 lies 0.5 px off the line from corner 0 to corner 2.
    let error = error_after(spec_example(), |document| {
        corners(
            document,
            json!([
                [800.0, 640.0],
                [1100.0, 640.5],
                [1400.0, 640.0],
                [700.0, 880.0]
            ]),
        );
    });
    assert_error(
        &error,
        Some(0),
        "floor[0].corners_px",
        &["corners 0, 1 and 2", "in a line", "corner 1 is 0.50 px"],
    );
    // 5 px off the line is still too thin for a 900 px wide mark (1% is about 9 px).
    let error = error_after(spec_example(), |document| {
        corners(
            document,
            json!([
                [500.0, 640.0],
                [1400.0, 645.0],
                [1400.0, 650.0],
                [500.0, 655.0]
            ]),
        );
    });
    assert_error(
        &error,
        Some(0),
        "floor[0].corners_px",
        &["in a line", "1% of the diagonal"],
    );
}

#[test]
fn self_crossing_quadrilateral() {
    // Corners 2 and 3 swapped: a bow tie.
    let error = error_after(spec_example(), |document| {
        corners(
            document,
            json!([
                [812.5, 640.0],
                [1320.0, 655.5],
                [700.0, 880.0],
                [1410.0, 905.0]
            ]),
        );
    });
    assert_error(
        &error,
        Some(0),
        "floor[0].corners_px",
        &["crosses itself", "sides 1-2 and 3-0", "in order around"],
    );
}

#[test]
fn non_convex_quadrilateral() {
    // Corner 2 pushed inside the triangle of the other three.
    let error = error_after(spec_example(), |document| {
        corners(
            document,
            json!([
                [800.0, 600.0],
                [1400.0, 600.0],
                [1000.0, 700.0],
                [800.0, 900.0]
            ]),
        );
    });
    assert_error(
        &error,
        Some(0),
        "floor[0].corners_px",
        &["not convex", "at corner 2"],
    );
}

#[test]
fn either_winding_of_the_corners_is_accepted() {
    let mut document = spec_example();
    corners(
        &mut document,
        json!([
            [700.0, 880.0],
            [1410.0, 905.0],
            [1320.0, 655.5],
            [812.5, 640.0]
        ]),
    );
    assert!(parse(&document.to_string()).is_ok());
}

#[test]
fn pixels_far_outside_the_image() {
    let error = error_after(spec_example(), |document| {
        document["keyframes"][0]["actors"]["p1"]["joints"]["head"]["px"] = json!([1012.0, 1e7]);
    });
    assert_error(
        &error,
        Some(0),
        "actors.p1.joints.head.px",
        &[
            "(1012.0, 10000000.0)",
            "10 image sizes outside",
            "1920 x 1080",
        ],
    );
    let error = error_after(spec_example(), |document| {
        document["keyframes"][0]["floor"][0]["corners_px"][3] = json!([-20000.0, 880.0]);
    });
    assert_error(
        &error,
        Some(0),
        "floor[0].corners_px",
        &["corner 3:", "(-20000.0, 880.0)"],
    );
    // Off-screen but plausible (a court corner out of the picture) is fine.
    let mut document = spec_example();
    document["keyframes"][0]["floor"][0]["corners_px"][3] = json!([-3000.0, 1500.0]);
    assert!(parse(&document.to_string()).is_ok());
}

#[test]
fn implausible_reference_sizes_and_placement() {
    for (size, field) in [(0.0, "width_m"), (-1.0, "length_m"), (10_001.0, "width_m")] {
        let error = error_after(spec_example(), |document| {
            document["references"][0][field] = json!(size);
        });
        assert_error(
            &error,
            None,
            &format!("references[0].{field}"),
            &["not a rectangle side"],
        );
    }
    let error = error_after(rich_project(), |document| {
        document["references"][1]["origin_m"] = json!([3.0, 20000.0]);
    });
    assert_error(
        &error,
        None,
        "references[1].origin_m",
        &["not a floor position"],
    );
    let error = error_after(rich_project(), |document| {
        document["references"][0]["origin_m"] = json!([1.0, 0.0]);
    });
    assert_error(
        &error,
        None,
        "references[0].origin_m",
        &["first reference defines"],
    );
    let error = error_after(rich_project(), |document| {
        document["references"][0]["yaw_deg"] = json!(10.0);
    });
    assert_error(
        &error,
        None,
        "references[0].yaw_deg",
        &["first reference defines"],
    );
}

#[test]
fn implausible_camera_settings() {
    for focal in [0.0, -5.0, 2e6] {
        let error = error_after(spec_example(), |document| {
            document["camera"]["focal_px"] = json!(focal);
        });
        assert_error(&error, None, "camera.focal_px", &["not a focal length"]);
    }
    for point in [json!([-1.0, 540.0]), json!([960.0, 1081.0])] {
        let error = error_after(spec_example(), |document| {
            document["camera"]["principal_point"] = point;
        });
        assert_error(
            &error,
            None,
            "camera.principal_point",
            &["outside the 1920 x 1080 image"],
        );
    }
}

#[test]
fn implausible_video_dimensions() {
    let cases = [
        ("fps", json!(0.0), "not a frame rate"),
        ("fps", json!(-25.0), "not a frame rate"),
        ("fps", json!(20000.0), "not a frame rate"),
        ("width", json!(0), "not an image size"),
        ("width", json!(70000), "not an image size"),
        ("height", json!(0), "not an image size"),
        ("frame_count", json!(0), "at least one frame"),
        ("pixel_aspect", json!(0.0), "not a pixel aspect"),
        ("pixel_aspect", json!(9.0), "not a pixel aspect"),
    ];
    for (field, value, words) in cases {
        let error = error_after(spec_example(), |document| {
            document["video"][field] = value;
        });
        assert_error(&error, None, &format!("video.{field}"), &[words]);
    }
    let error = error_after(spec_example(), |document| {
        document["video"]["path"] = json!("");
    });
    assert_error(&error, None, "video.path", &["empty"]);
}

#[test]
fn shot_cuts_must_be_increasing_frames_inside_the_clip() {
    // The spec example's clip has 250 frames.
    for (cuts, field, words) in [
        (json!([0]), "video.shot_cuts[0]", "frame 0 begins the first"),
        (json!([50, 50]), "video.shot_cuts[1]", "must be increasing"),
        (json!([90, 40]), "video.shot_cuts[1]", "40 after 90"),
        (
            json!([10, 250]),
            "video.shot_cuts[1]",
            "past the end of the clip",
        ),
    ] {
        let error = error_after(spec_example(), |document| {
            document["video"]["shot_cuts"] = cuts;
        });
        assert_error(&error, None, field, &[words]);
    }
    let mut document = spec_example();
    document["video"]["shot_cuts"] = json!([1, 120, 249]);
    let project = parse(&document.to_string()).unwrap();
    assert_eq!(project.shot_cuts(), [1, 120, 249]);
}

#[test]
fn implausible_statures_and_unknown_skeletons() {
    for height in [0.2, 3.5] {
        let error = error_after(rich_project(), |document| {
            document["actors"][0]["height_m"] = json!(height);
        });
        assert_error(&error, None, "actors[0].height_m", &["not a human stature"]);
    }
    let error = error_after(rich_project(), |document| {
        document["actors"][1]["skeleton"] = json!("horse");
    });
    assert_error(
        &error,
        None,
        "actors[1].skeleton",
        &["\"horse\"", "\"default\""],
    );
}

#[test]
fn keyframe_frames_past_the_end_and_duplicates() {
    let error = error_after(spec_example(), |document| {
        document["keyframes"][0]["frame"] = json!(250);
    });
    assert_error(
        &error,
        Some(250),
        "frame",
        &["past the end", "250 frames: 0 to 249"],
    );
    let error = error_after(rich_project(), |document| {
        document["keyframes"][2]["frame"] = json!(60);
    });
    assert_error(
        &error,
        Some(60),
        "frame",
        &["keyframes[0] and keyframes[2]", "at most one"],
    );
}

/// A second view, a key-frame of it, detections and measured bone lengths: valid, and
/// kept through a load (the spec's optional sections).
fn with_view_and_detections() -> Value {
    let mut document = spec_example();
    document["views"] = json!([{
        "id": "side",
        "video": {"width": 1080, "height": 1920, "fps": 50.0, "frame_count": 100},
        "camera": {"motion": "static"},
        "time_offset_s": 0.25
    }]);
    if let Some(keyframes) = document["keyframes"].as_array_mut() {
        keyframes.push(json!({"frame": 0, "view": "side",
            "actors": {"p1": {"joints": {"head": {"px": [500.0, 300.0]}}}}}));
    }
    document["detections"] = json!([{"actor": "p1", "view": "side", "source": "openpose",
        "frames": {"3": {"left_knee": [512.0, 1210.5, 0.91]}}}]);
    document["actors"][0]["bone_lengths_m"] = json!({"left_thigh": 0.42});
    document
}

#[test]
fn views_detections_and_bone_lengths_are_read_and_checked() {
    let project = parse(&with_view_and_detections().to_string()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(project.views[0].id, "side");
    assert_eq!(project.keyframes[1].view_id(), "side");
    assert_eq!(project.detections[0].frames().count(), 1);
    assert_eq!(project.actors[0].bone_lengths_m["left_thigh"], 0.42);
    // A key-frame of an unknown view, or two of one view's frame.
    let error = error_after(with_view_and_detections(), |d| {
        d["keyframes"][1]["view"] = json!("top")
    });
    assert_error(&error, Some(0), "view", &["\"top\"", "\"main\", \"side\""]);
    let error = error_after(with_view_and_detections(), |d| {
        d["keyframes"][1]["view"] = json!("main");
    });
    assert_error(&error, Some(0), "frame", &["keyframes[0] and keyframes[1]"]);
    let error = error_after(with_view_and_detections(), |d| {
        d["views"][0]["id"] = json!("main")
    });
    assert_error(&error, None, "views[0].id", &["first view"]);
    let error = error_after(with_view_and_detections(), |d| {
        d["views"][0]["video"]["fps"] = json!(-1.0);
    });
    assert_error(&error, None, "views[0].video.fps", &["not a frame rate"]);
    let error = error_after(with_view_and_detections(), |d| {
        d["views"][0]["time_offset_s"] = json!(1e9);
    });
    assert_error(
        &error,
        None,
        "views[0].time_offset_s",
        &["not a time offset"],
    );
    // The view's own size bounds its key-frames' pixels.
    let error = error_after(with_view_and_detections(), |d| {
        d["keyframes"][1]["actors"]["p1"]["joints"]["head"]["px"] = json!([500.0, 50000.0]);
    });
    assert_error(
        &error,
        Some(0),
        "actors.p1.joints.head.px",
        &["1080 x 1920", "key-frame 0 of view \"side\""],
    );
    // Detections: actor, view, frame, joint, confidence.
    for (change, field, words) in [
        (
            json!({"actor": "p9"}),
            "detections[0].actor",
            &["\"p9\""][..],
        ),
        (
            json!({"view": "top"}),
            "detections[0].view",
            &["\"top\""][..],
        ),
        (
            json!({"frames": {"x": {}}}),
            "detections[0].frames.x",
            &["not a frame number"][..],
        ),
        (
            json!({"frames": {"100": {}}}),
            "detections[0].frames.100",
            &["past the end"][..],
        ),
        (
            json!({"frames": {"3": {"elbow": [1.0, 2.0, 0.5]}}}),
            "detections[0].frames.3.elbow",
            &["not a joint"][..],
        ),
        (
            json!({"frames": {"3": {"head": [1.0, 2.0, 1.5]}}}),
            "detections[0].frames.3.head",
            &["not in 0…1"][..],
        ),
    ] {
        let error = error_after(with_view_and_detections(), |d| {
            for (key, value) in change.as_object().into_iter().flatten() {
                d["detections"][0][key] = value.clone();
            }
        });
        assert_error(&error, None, field, words);
    }
    let error = error_after(with_view_and_detections(), |d| {
        d["actors"][0]["bone_lengths_m"] = json!({"left_tibia": 0.4});
    });
    assert_error(
        &error,
        None,
        "actors[0].bone_lengths_m.left_tibia",
        &["not a bone", "left_shank"],
    );
    let error = error_after(with_view_and_detections(), |d| {
        d["actors"][0]["bone_lengths_m"] = json!({"left_shank": 4.0});
    });
    assert_error(
        &error,
        None,
        "actors[0].bone_lengths_m.left_shank",
        &["not a bone length"],
    );
}

#[test]
fn a_project_without_video_must_give_the_clip_dimensions() {
    let error = error_after(rich_project(), |document| {
        if let Some(video) = document["video"].as_object_mut() {
            video.remove("fps");
        }
    });
    assert_error(
        &error,
        None,
        "video.fps",
        &["missing", "without a video file"],
    );
    let error = error_after(rich_project(), |document| {
        document["video"]["frame_count"] = Value::Null;
    });
    assert_error(&error, None, "video.frame_count", &["missing"]);
    let error = error_after(rich_project(), |document| {
        if let Some(top) = document.as_object_mut() {
            top.remove("video");
        }
    });
    assert_error(&error, None, "video", &["missing", "video.width"]);
}

#[test]
fn a_depth_hint_on_the_root_means_nothing() {
    let error = error_after(rich_project(), |document| {
        document["keyframes"][0]["actors"]["worker"]["joints"]["pelvis"]["depth"] = json!("nearer");
    });
    assert_error(
        &error,
        Some(60),
        "actors.worker.joints.pelvis.depth",
        &["no parent"],
    );
}

#[test]
fn a_moving_camera_keyframe_without_floor_mark_loads() {
    let mut document = spec_example();
    document["keyframes"][0]["floor"] = json!([]);
    if let Some(keyframes) = document["keyframes"].as_array_mut() {
        keyframes.push(json!({"frame": 7}));
    }
    assert!(parse(&document.to_string()).is_ok());
}

#[test]
fn non_finite_numbers_of_a_project_built_in_memory() {
    let file = Path::new(FILE);
    let valid = || parse(&rich_project().to_string()).unwrap();
    let mut project = valid();
    project.keyframes[0].floor[0].corners_px[2][0] = f64::NAN;
    let error = validate_project(&project, file).unwrap_err();
    assert_error(
        &error,
        Some(60),
        "floor[0].corners_px",
        &["corner 2", "not a finite"],
    );
    let mut project = valid();
    if let Some(marks) = project.keyframes[0].actors.get_mut("worker")
        && let Some(mark) = marks.joints.get_mut("neck")
    {
        mark.px = Some([100.0, f64::INFINITY]);
    }
    let error = validate_project(&project, file).unwrap_err();
    assert_error(
        &error,
        Some(60),
        "actors.worker.joints.neck.px",
        &["not a finite"],
    );
    let mut project = valid();
    project.references[1].yaw_deg = Some(f64::NAN);
    let error = validate_project(&project, file).unwrap_err();
    assert_error(
        &error,
        None,
        "references[1].yaw_deg",
        &["NaN is not an angle"],
    );
    let mut project = valid();
    project.references[1].origin_m = Some([f64::NEG_INFINITY, 0.0]);
    let error = validate_project(&project, file).unwrap_err();
    assert_error(
        &error,
        None,
        "references[1].origin_m",
        &["not a floor position"],
    );
    let mut project = valid();
    project.camera.focal_px = Some(f64::INFINITY);
    let error = validate_project(&project, file).unwrap_err();
    assert_error(&error, None, "camera.focal_px", &["inf"]);
    let mut project = valid();
    project.camera.principal_point = Some([f64::NAN, 1.0]);
    let error = validate_project(&project, file).unwrap_err();
    assert_error(&error, None, "camera.principal_point", &["NaN"]);
    let mut project = valid();
    project.actors[0].height_m = Some(f64::NAN);
    let error = validate_project(&project, file).unwrap_err();
    assert_error(&error, None, "actors[0].height_m", &["NaN"]);
    let mut project = valid();
    if let Some(video) = project.video.as_mut() {
        video.fps = Some(f64::INFINITY);
    }
    let error = validate_project(&project, file).unwrap_err();
    assert_error(&error, None, "video.fps", &["inf"]);
}

#[test]
fn a_project_built_in_memory_must_say_format_and_version_1() {
    let mut project = Project::new_for_clip(640, 480, 25.0, 10);
    project.version = 2;
    let error = validate_project(&project, Path::new(FILE)).unwrap_err();
    assert_error(&error, None, "version", &["version 2"]);
    let mut project = Project::new_for_clip(640, 480, 25.0, 10);
    project.format = "other".to_owned();
    let error = validate_project(&project, Path::new(FILE)).unwrap_err();
    assert_error(&error, None, "format", &["\"other\""]);
}

#[test]
fn pixel_checks_without_a_known_image_size_use_the_largest_image() {
    let mut document = spec_example();
    if let Some(video) = document["video"].as_object_mut() {
        video.remove("width");
        video.remove("height");
    }
    assert!(parse(&document.to_string()).is_ok());
    document["keyframes"][0]["actors"]["p1"]["joints"]["head"]["px"] = json!([1e9, 0.0]);
    let error = parse(&document.to_string()).unwrap_err();
    assert_error(
        &error,
        Some(0),
        "actors.p1.joints.head.px",
        &["65536 x 65536"],
    );
}
