#!/usr/bin/env python3
"""Write assets/demo/balancing.mocap.json, the bundled demo project.

The demo is camera 1 of the Pose2Sim balancing trial (perfanalytics/pose2sim,
BSD-3-Clause, see SOURCE.md). Nothing in the project is clicked by hand:

* the 2D joints of every key-frame are the authors' published OpenPose
  BODY_25B keypoints (pose/cam01_json/cam01.00NN.json, file NN = video frame NN);
* the floor rectangle (the 2.0 m x 0.6 m plate) is given by its four corners
  projected through the lab's calibration (Calib_qualisys.toml) as listed in
  the demo data's SOURCE.md; they are also in tests/data/pose2sim_plate.json
  (`corners_px_published` of cam01), which this script cross-checks when
  it is present.

Python 3.11, standard library only, deterministic (same input, same bytes).

Usage:
    python3 make_demo_project.py [--pose-dir DIR] [--out FILE]
"""

import argparse
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_POSE_DIR = "/work/shared/data/pose2sim_demo/balancing/pose2d/cam01_json"
DEFAULT_OUT = os.path.join(HERE, "balancing.mocap.json")
FIXTURE = os.path.join(HERE, "..", "..", "tests", "data", "pose2sim_plate.json")

# Facts of cam01.mp4 (ffprobe -count_frames): h264, 1080x1920 (coded 1088x1920),
# 60/1 fps, 100 decoded frames, no rotation metadata.
VIDEO = {"path": "cam01.mp4", "width": 1080, "height": 1920, "fps": 60.0, "frame_count": 100}

KEYFRAMES = list(range(0, 100, 10))  # the JSON files used: cam01.0000 .. cam01.0090

# Video frame of JSON file NN = NN + JSON_FRAME_OFFSET. 0 by default (file
# number = frame index). Checked when this demo was made: the keypoints of
# moving joints match video frame NN+1 better than NN, in all four cameras of
# the trial (about one frame at 60 fps); pass --json-frame-offset 1 to place
# the key-frames at frames 1, 11, ..., 91 instead.
JSON_FRAME_OFFSET = 0

# Plate corners in cam01, in the project's corner order (world corners of
# Config.toml object_coords_3d): corner 0 = point 3 (-2.0,-0.3,0),
# corner 1 = point 7 (0,-0.3,0), corner 2 = point 4 (0,0.3,0),
# corner 3 = point 0 (-2.0,0.3,0). Width 2.0 m = corner 0->1, length 0.6 m = 1->2.
# These are pixels of the calibration's 1088x1920 frame. Checked when this demo
# was made: cam01.mp4 (1080 wide) is that frame resampled horizontally by
# 1080/1088 (registration against calibration/extrinsics_images/cam01_ext.png),
# so in the video the corners lie up to 6 px further left (x * 1080/1088).
PLATE_CORNERS_PX = [[115.0, 991.0], [582.0, 1552.0], [841.0, 1462.0], [329.0, 974.0]]

# BODY_25B index -> joint of the default skeleton (OpenPose L/R are the
# person's own, as in the project format). Order = the spec's skeleton table.
BODY25B = {
    "left_hip": 11, "right_hip": 12,
    "left_knee": 13, "right_knee": 14,
    "left_ankle": 15, "right_ankle": 16,
    "left_shoulder": 5, "right_shoulder": 6,
    "left_elbow": 7, "right_elbow": 8,
    "left_wrist": 9, "right_wrist": 10,
    "head": 18,
    "neck": 17,
    "left_toe": 19, "right_toe": 22,
}
JOINT_ORDER = ["pelvis"] + list(BODY25B)

OCCLUDED_BELOW = 0.3  # confidence below this: "occluded": true (weighs less)


def keypoints(person):
    k = person["pose_keypoints_2d"]
    if len(k) != 75:
        raise SystemExit(f"expected 25 BODY_25B keypoints, got {len(k) // 3}")
    return [(k[3 * i], k[3 * i + 1], k[3 * i + 2]) for i in range(25)]


def inside_convex(p, quad):
    """True if p lies inside the convex quadrilateral (either winding)."""
    signs = []
    for i in range(4):
        a, b = quad[i], quad[(i + 1) % 4]
        signs.append((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]))
    return all(s >= 0 for s in signs) or all(s <= 0 for s in signs)


def dist_to_segment(p, a, b):
    ax, ay = b[0] - a[0], b[1] - a[1]
    L2 = ax * ax + ay * ay
    t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * ax + (p[1] - a[1]) * ay) / L2))
    dx, dy = p[0] - (a[0] + t * ax), p[1] - (a[1] + t * ay)
    return (dx * dx + dy * dy) ** 0.5


def dist_to_quad(p, quad):
    if inside_convex(p, quad):
        return 0.0
    return min(dist_to_segment(p, quad[i], quad[(i + 1) % 4]) for i in range(4))


def feet_distance(kp):
    """Distance (px) from the person's feet to the plate quadrilateral:
    the smaller of the two ankles' distances (heels, then big toes, stand in
    for a missing ankle). Infinite when no foot point was detected."""
    best = float("inf")
    for candidates in ((15, 21, 19), (16, 24, 22)):  # left foot, right foot
        for i in candidates:
            x, y, c = kp[i]
            if c > 0:
                best = min(best, dist_to_quad((x, y), PLATE_CORNERS_PX))
                break
    return best


def bbox_height(kp):
    ys = [y for _, y, c in kp if c > 0]
    return max(ys) - min(ys) if ys else 0.0


def select_subject(people, frame):  # frame = JSON file number
    """The subject is the person standing on the plate: the person whose
    feet are nearest the plate's image quadrilateral. As a consistency check
    that person must also be the tallest detection (keypoint bounding box).
    (Not so in cam01.0037.json, where OpenPose split the subject into an upper
    and a lower body: the lower body is nearest the plate, the background
    person is the tallest. 0037 is not a key-frame.)"""
    if not people:
        raise SystemExit(f"JSON {frame:04d}: no person detected")
    kps = [keypoints(p) for p in people]
    by_feet = min(range(len(kps)), key=lambda i: (feet_distance(kps[i]), -bbox_height(kps[i]), i))
    by_size = max(range(len(kps)), key=lambda i: (bbox_height(kps[i]), -i))
    if by_feet != by_size:
        raise SystemExit(f"JSON {frame:04d}: the person nearest the plate (#{by_feet}) "
                         f"is not the tallest (#{by_size}); check the selection")
    return kps[by_feet]


def px(x, y):
    return [round(x, 1), round(y, 1)]


def joint(x, y, conf):
    j = {"px": px(x, y)}
    if conf < OCCLUDED_BELOW:
        j["occluded"] = True
    return j


def joints_of(kp):
    out = {}
    (lx, ly, lc), (rx, ry, rc) = kp[11], kp[12]
    if lc > 0 and rc > 0:  # pelvis = midway between the hip joint centres
        out["pelvis"] = joint((lx + rx) / 2, (ly + ry) / 2, min(lc, rc))
    for name, i in BODY25B.items():
        x, y, c = kp[i]
        if c > 0:  # confidence 0 = not detected: not marked
            out[name] = joint(x, y, c)
    return {name: out[name] for name in JOINT_ORDER if name in out}


def dumps(value, indent=0):
    """JSON, 2-space indentation; a list of numbers stays on one line
    (`"px": [434.2, 731.2]`), like the format's example."""
    pad, inner = "  " * indent, "  " * (indent + 1)
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f"{inner}{json.dumps(k, ensure_ascii=False)}: {dumps(v, indent + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(value, list):
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            return "[" + ", ".join(json.dumps(v) for v in value) + "]"
        return "[\n" + ",\n".join(inner + dumps(v, indent + 1) for v in value) + "\n" + pad + "]"
    return json.dumps(value, ensure_ascii=False)


def check_fixture():
    if not os.path.exists(FIXTURE):
        return
    with open(FIXTURE, encoding="utf-8") as f:
        fx = json.load(f)
    cam = next(c for c in fx["cameras"] if c["name"] == "cam01")
    if cam["corners_px_published"] != PLATE_CORNERS_PX:
        raise SystemExit(f"plate corners disagree with {FIXTURE}: {cam['corners_px_published']}")
    if [fx["plate"]["width_m"], fx["plate"]["length_m"]] != [2.0, 0.6]:
        raise SystemExit(f"plate size disagrees with {FIXTURE}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pose-dir", default=os.environ.get("POSE2SIM_CAM01_JSON", DEFAULT_POSE_DIR),
                    help="folder of cam01.00NN.json (OpenPose BODY_25B)")
    ap.add_argument("--out", default=DEFAULT_OUT)
    ap.add_argument("--json-frame-offset", type=int, default=JSON_FRAME_OFFSET,
                    help="video frame of JSON file NN is NN + this (default %(default)s)")
    args = ap.parse_args()

    check_fixture()
    files = sorted(n for n in os.listdir(args.pose_dir) if n.endswith(".json"))
    expected = [f"cam01.{i:04d}.json" for i in range(VIDEO["frame_count"])]
    if files != expected:
        raise SystemExit(f"{args.pose_dir}: expected {expected[0]} .. {expected[-1]} "
                         f"(one file per video frame), found {len(files)} files")

    keyframes = []
    for number in KEYFRAMES:
        with open(os.path.join(args.pose_dir, f"cam01.{number:04d}.json"), encoding="utf-8") as f:
            people = json.load(f)["people"]
        frame = number + args.json_frame_offset
        if not 0 <= frame < VIDEO["frame_count"]:
            raise SystemExit(f"cam01.{number:04d}.json: frame {frame} is outside the video")
        kf = {"frame": frame}
        if number == KEYFRAMES[0]:  # the plate is marked on the first key-frame only
            kf["floor"] = [{"reference": "plate", "corners_px": [list(c) for c in PLATE_CORNERS_PX]}]
        kf["actors"] = {"subject": {"joints": joints_of(select_subject(people, number))}}
        keyframes.append(kf)

    project = {
        "format": "mocap-annotator-project",
        "version": 1,
        "video": dict(VIDEO),
        "camera": {"motion": "static", "principal_point": None, "focal_px": None},
        "references": [{"id": "plate", "width_m": 2.0, "length_m": 0.6}],
        "actors": [{"id": "subject", "name": "Balancing subject", "color": "#e6194b"}],
        "keyframes": keyframes,
    }
    text = dumps(project) + "\n"
    if json.loads(text) != project:
        raise SystemExit("internal error: the JSON writer does not round-trip")
    with open(args.out, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)
    for kf in keyframes:
        j = kf["actors"]["subject"]["joints"]
        occ = sum(1 for v in j.values() if v.get("occluded"))
        print(f"frame {kf['frame']:3d}: {len(j)} joints, {occ} occluded", file=sys.stderr)
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
