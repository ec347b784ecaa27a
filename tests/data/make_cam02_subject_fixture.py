#!/usr/bin/env python3
"""Writes tests/data/pose2sim/balancing_cam02_subject.json: camera 2's view of the Pose2Sim
balancing trial for the tests of several views tracked in their videos (tests/view_tracking.rs):
the subject's OpenPose BODY_25B keypoints on the first 40 keypoint files (the frames of
tests/data/video/lab_balancing_cam02_first40.mp4), chosen and named as
assets/demo/make_demo_project.py does for camera 1, and the plate's corners as
tests/data/pose2sim_plate.json publishes them for camera 2, scaled to the 1080-pixel-wide video.

Usage: tests/data/make_cam02_subject_fixture.py [PATH/TO/pose2sim_demo]
(default: $MOCAP_SHARED_DATA/pose2sim_demo, else ../shared/data/pose2sim_demo). Standard
library only; deterministic.
"""

import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "assets", "demo"))
import make_demo_project as demo  # noqa: E402

FRAMES = 40
VIDEO_WIDTH = 1080
CALIBRATION_WIDTH = 1088


def main():
    shared = os.environ.get("MOCAP_SHARED_DATA", os.path.join(ROOT, "..", "shared", "data"))
    data = sys.argv[1] if len(sys.argv) > 1 else os.path.join(shared, "pose2sim_demo")
    folder = os.path.join(data, "balancing", "pose2d", "cam02_json")
    if not os.path.isdir(folder):
        raise SystemExit(f"{folder}: not found; this script rebuilds the fixture from the "
                         "shared Pose2Sim data (give its pose2sim_demo folder, or set "
                         "MOCAP_SHARED_DATA); the tests read the committed fixture only")
    with open(os.path.join(HERE, "pose2sim_plate.json"), encoding="utf-8") as f:
        camera = {c["name"]: c for c in json.load(f)["cameras"]}["cam02"]
    scale = VIDEO_WIDTH / CALIBRATION_WIDTH
    corners = [[round(x * scale, 1), y] for x, y in camera["corners_px_published"]]
    demo.PLATE_CORNERS_PX = corners  # select_subject looks for the feet near the plate
    frames = {}
    for number in range(FRAMES):
        with open(os.path.join(folder, f"cam02.{number:04d}.json"), encoding="utf-8") as f:
            people = json.load(f)["people"]
        kp = demo.select_subject(people, number)
        frames[str(number)] = {
            name: [round(kp[i][0], 1), round(kp[i][1], 1), round(min(kp[i][2], 1.0), 3)]
            for name, i in demo.BODY25B.items()
            if kp[i][2] > 0
        }
    out = {
        "source": "Pose2Sim demo (perfanalytics/pose2sim, commit "
                  "a948c205cfe4ea5c22d6941929e8efaba591a59d, BSD-3-Clause), balancing trial, "
                  "pose/cam02_json/cam02.0000-0039.json; made by "
                  "tests/data/make_cam02_subject_fixture.py",
        "plate_corners_px": corners,
        "frames": frames,
    }
    path = os.path.join(HERE, "pose2sim", "balancing_cam02_subject.json")
    with open(path, "w", encoding="utf-8") as f:
        json.dump(out, f, separators=(",", ":"), sort_keys=True)
        f.write("\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
