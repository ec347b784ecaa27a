#!/usr/bin/env python3
"""The annotator on the Pose2Sim lab clip (balancing trial) against the lab's 4-camera
triangulation, each camera alone or several together (issues 14, 15 and 16).

For each set-up a project is built from the lab's data as the demo's is
(assets/demo/make_demo_project.py): the subject's published OpenPose BODY_25B keypoints as
the clicks on the key-frames, the 2.0 m x 0.6 m plate's four corners (tests/data/
pose2sim_plate.json, scaled to the video's width) as the floor rectangle on the first
key-frame; solved by `mocap-annotator solve --joints --cameras` and compared with the TRC.

The videos run one frame behind the keypoint files: video frame f shows what the keypoint
files and the TRC call frame f - 1. With the video (--video), keypoint file k is put on video
frame k + 1 and video frame f is compared with TRC frame f - 1; without it, key-frame k is
keypoint file k and is compared with TRC frame k.

Figures (millimetres): key-frame MPJPE and root-relative MPJPE over every frame of the clip
(the 16 joints of scripts/eval_pose2sim_demo.py's PAIRS; root = the hips' midpoint), the
root-relative MPJPE of the 12 limb joints (shoulders, elbows, wrists, hips, knees, ankles) as
MediaPipe alone is measured (scripts/eval_mediapipe_alone.py), and the frames whose left and
right limbs are swapped against the truth.

Usage: scripts/eval_lab.py [--binary PATH] [--cameras cam01,cam02,...] [--every N]
                           [--first-last] [--video] [--no-network] [--no-tracking]
                           [--detections] [--views] [--keep DIR] [--extra ARG ...]
Without --views each camera is solved alone; with --views the cameras given are the views of
one project (the first is the main view). Standard library only.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import csv

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "assets", "demo"))
sys.path.insert(0, HERE)

import eval_pose2sim_demo as evaluation  # noqa: E402
import make_demo_project as demo  # noqa: E402

SHARED = os.environ.get("MOCAP_SHARED_DATA", os.path.join(ROOT, "..", "shared", "data"))
DATA = os.path.join(SHARED, "pose2sim_demo", "balancing")
TRC = os.path.join(DATA, "pose3d", "S00_P00_T01_BalancingTrial_0-100.trc")
FIXTURE = os.path.join(ROOT, "tests", "data", "pose2sim_plate.json")
VIDEO_WIDTH = {"cam01": 1080, "cam02": 1080, "cam03": 1088, "cam04": 1088}
CALIBRATION_WIDTH = 1088
FRAMES = 100
LIMBS = ["left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist",
         "right_wrist", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle",
         "right_ankle"]


def keypoint_people(camera, number):
    path = os.path.join(DATA, "pose2d", f"{camera}_json", f"{camera}.{number:04d}.json")
    with open(path, encoding="utf-8") as f:
        return json.load(f)["people"]


def plate_corners(camera):
    with open(FIXTURE, encoding="utf-8") as f:
        cameras = {c["name"]: c for c in json.load(f)["cameras"]}
    scale = VIDEO_WIDTH[camera] / CALIBRATION_WIDTH
    return [[round(x * scale, 1), y] for x, y in cameras[camera]["corners_px_published"]]


def keyframe_numbers(args):
    if args.first_last:
        return [0, FRAMES - 2] if args.video else [0, FRAMES - 1]
    return list(range(0, FRAMES - (1 if args.video else 0), args.every))


TRC_OF = {"left_hip": "LHip", "right_hip": "RHip", "left_knee": "LKnee", "right_knee": "RKnee",
          "left_ankle": "LAnkle", "right_ankle": "RAnkle", "left_shoulder": "LShoulder",
          "right_shoulder": "RShoulder", "left_elbow": "LElbow", "right_elbow": "RElbow",
          "left_wrist": "LWrist", "right_wrist": "RWrist", "neck": "Neck", "head": "Head",
          "left_toe": "LBigToe", "right_toe": "RBigToe"}
PARENT = {"left_hip": "pelvis", "right_hip": "pelvis", "left_knee": "left_hip",
          "right_knee": "right_hip", "left_ankle": "left_knee", "right_ankle": "right_knee",
          "left_shoulder": "neck", "right_shoulder": "neck", "left_elbow": "left_shoulder",
          "right_elbow": "right_shoulder", "left_wrist": "left_elbow", "right_wrist": "right_elbow",
          "head": "neck", "neck": "pelvis", "left_toe": "left_ankle", "right_toe": "right_ankle"}


def oracle_hints(camera, number, joints):
    """Depth hints from the triangulation itself (an experiment: how far the depth order
    alone carries): a joint 5 cm nearer or farther than its parent in the lab's camera."""
    with open(FIXTURE, encoding="utf-8") as f:
        cam = {c["name"]: c for c in json.load(f)["cameras"]}[camera]
    truth = evaluation.read_trc(TRC).get(number)
    if truth is None:
        return
    truth = dict(truth)
    truth["pelvis"] = mid(truth, "LHip", "RHip")
    depth = lambda p: sum(r * v for r, v in zip(cam["rotation"][2], p)) + cam["translation"][2]
    for name, mark in joints.items():
        parent = PARENT.get(name)
        if parent is None or name not in TRC_OF:
            continue
        pt = truth["pelvis"] if parent == "pelvis" else truth[TRC_OF[parent]]
        d = depth(truth[TRC_OF[name]]) - depth(pt)
        if abs(d) > 0.05:
            mark["depth"] = "nearer" if d < 0 else "farther"


def truth_clicks(camera, number, joints, noise_px, offset):
    """An experiment on what limits the error: each clicked joint moved to the TRC joint's
    projection through the lab's calibration (no distortion), plus Gaussian noise."""
    import random
    rng = random.Random(1000 * number + sum(map(ord, camera)))
    with open(FIXTURE, encoding="utf-8") as f:
        cam = {c["name"]: c for c in json.load(f)["cameras"]}[camera]
    truth = evaluation.read_trc(TRC).get(number)
    if truth is None:
        return
    truth = dict(truth)
    truth["pelvis"] = mid(truth, "LHip", "RHip")
    scale = VIDEO_WIDTH[camera] / CALIBRATION_WIDTH
    k = cam["k"]
    for name, mark in joints.items():
        point = truth["pelvis"] if name == "pelvis" else truth.get(TRC_OF.get(name))
        if point is None:
            continue
        p = [sum(r * v for r, v in zip(cam["rotation"][i], point)) + cam["translation"][i]
             for i in range(3)]
        x = (k[0][0] * p[0] / p[2] + k[0][2]) * scale + rng.gauss(0, noise_px)
        y = k[1][1] * p[1] / p[2] + k[1][2] + rng.gauss(0, noise_px)
        mark["px"] = [round(x, 2), round(y, 2)]
        mark.pop("occluded", None)


def view_keyframes(camera, args, view=None):
    offset = 1 if args.video else 0
    corners = plate_corners(camera)
    demo.PLATE_CORNERS_PX = corners  # select_subject looks for the feet near the plate
    keyframes = []
    for i, number in enumerate(keyframe_numbers(args)):
        kf = {"frame": number + offset}
        if view:
            kf["view"] = view
        if i == 0:
            kf["floor"] = [{"reference": "plate", "corners_px": corners}]
        joints = demo.joints_of(demo.select_subject(keypoint_people(camera, number), number))
        if args.truth_clicks is not None and (
                not args.truth_clicks_in or camera in args.truth_clicks_in.split(",")):
            truth_clicks(camera, number, joints, args.truth_clicks, offset)
        if args.oracle_hints:
            oracle_hints(camera, number, joints)
        kf["actors"] = {"subject": {"joints": joints}}
        keyframes.append(kf)
    return keyframes


def detections_of(camera, args, view=None):
    """OpenPose's keypoints of the subject on every frame, as the spec's detections."""
    offset = 1 if args.video else 0
    demo.PLATE_CORNERS_PX = plate_corners(camera)
    frames = {}
    for number in range(FRAMES - offset):
        try:
            kp = demo.select_subject(keypoint_people(camera, number), number)
        except SystemExit:
            continue
        joints = {}
        for name, i in demo.BODY25B.items():
            x, y, c = kp[i]
            if c > 0:
                joints[name] = [round(x, 2), round(y, 2), round(min(c, 1.0), 3)]
        frames[str(number + offset)] = joints
    entry = {"actor": "subject", "source": "openpose-body25b", "frames": frames}
    if view:
        entry["view"] = view
    return entry


def video_of(camera, args):
    video = {"width": VIDEO_WIDTH[camera], "height": 1920, "fps": 60.0, "frame_count": FRAMES}
    if args.video:
        video["path"] = os.path.abspath(os.path.join(DATA, "videos", f"{camera}.mp4"))
    return video


def project_for(cameras, args):
    main = cameras[0]
    project = {
        "format": "mocap-annotator-project",
        "version": 1,
        "video": video_of(main, args),
        "camera": {"motion": "static", "principal_point": None, "focal_px": None},
        "references": [{"id": "plate", "width_m": 2.0, "length_m": 0.6}],
        "actors": [{"id": "subject", "name": "Balancing subject", "color": "#e6194b"}],
        "keyframes": view_keyframes(main, args),
    }
    detections = [detections_of(main, args)] if args.detections else []
    views = []
    for camera in cameras[1:]:
        views.append({"id": camera, "video": video_of(camera, args),
                      "camera": {"motion": "static"}, "time_offset_s": 0.0})
        project["keyframes"] += view_keyframes(camera, args, view=camera)
        if args.detections:
            detections.append(detections_of(camera, args, view=camera))
    if views:
        project["views"] = views
    if detections:
        project["detections"] = detections
    return project


def read_joints(path):
    frames = {}
    with open(path, newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            p = (float(row["x_m"]) - 2.0, float(row["y_m"]) - 0.3, float(row["z_m"]))
            frames.setdefault(int(row["frame"]), {})[row["joint"]] = (p, row["source"])
    return frames


def mid(d, a, b):
    return tuple((x + y) / 2 for x, y in zip(d[a], d[b]))


def figures(joints_csv, args):
    trc = evaluation.read_trc(TRC)
    ours = read_joints(joints_csv)
    offset = 1 if args.video else 0
    key, every, rel, limbs, swapped, frames = [], [], [], [], 0, 0
    for frame, joints in sorted(ours.items()):
        truth = trc.get(frame - offset)
        if truth is None or frame - offset < 0:
            continue
        frames += 1
        pos = {n: p for n, (p, _) in joints.items()}
        is_key = any(s == "keyframe" for _, s in joints.values())
        root_o, root_t = mid(pos, "left_hip", "right_hip"), mid(truth, "LHip", "RHip")
        for ours_name, trc_name in evaluation.PAIRS.items():
            a, b = pos[ours_name], truth[trc_name]
            every.append(math.dist(a, b))
            if is_key:
                key.append(math.dist(a, b))
            ra = [x - r for x, r in zip(a, root_o)]
            rb = [x - r for x, r in zip(b, root_t)]
            rel.append(math.dist(ra, rb))
            if ours_name in LIMBS:
                limbs.append(math.dist(ra, rb))
        # Left and right swapped: our left limbs nearer the truth's right ones.
        same = cross = 0.0
        for side in ["elbow", "wrist", "knee", "ankle"]:
            l, r = pos[f"left_{side}"], pos[f"right_{side}"]
            tl, tr = truth["L" + side.capitalize()], truth["R" + side.capitalize()]
            same += math.dist(l, tl) + math.dist(r, tr)
            cross += math.dist(l, tr) + math.dist(r, tl)
        swapped += cross < same
    mean = lambda v: 1000 * sum(v) / len(v) if v else float("nan")
    return {"keyframe": mean(key), "all_frames": mean(every), "root_relative": mean(rel), "limbs": mean(limbs),
            "swapped": swapped, "frames": frames}


def solve(project_path, stem, args):
    command = [args.binary, "solve", project_path, "--joints", stem + ".csv",
               "--cameras", stem + ".cameras.json"]
    if not args.video or args.no_tracking:
        command.append("--no-tracking")
    if args.no_network:
        command.append("--no-network")
    command += args.extra
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{project_path}: solve failed: {done.stderr.strip()}")
    return stem + ".csv", done.stderr


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "mocap-annotator"))
    ap.add_argument("--cameras", default="cam01,cam02,cam03,cam04")
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--first-last", action="store_true")
    ap.add_argument("--video", action="store_true")
    ap.add_argument("--no-network", action="store_true")
    ap.add_argument("--no-tracking", action="store_true")
    ap.add_argument("--detections", action="store_true")
    ap.add_argument("--views", action="store_true")
    ap.add_argument("--oracle-hints", action="store_true",
                    help="depth hints from the triangulation (an experiment, not a use)")
    ap.add_argument("--truth-clicks", type=float, metavar="NOISE_PX",
                    help="an experiment: the clicks on the TRC's projections plus this noise")
    ap.add_argument("--truth-clicks-in", metavar="CAMERAS",
                    help="with --truth-clicks: only in these cameras (comma-separated)")
    ap.add_argument("--keep")
    ap.add_argument("--extra", nargs="*", default=[])
    args = ap.parse_args()
    cameras = args.cameras.split(",")
    out_dir = args.keep or tempfile.mkdtemp(prefix="eval-lab-")
    os.makedirs(out_dir, exist_ok=True)
    setups = [cameras] if args.views else [[c] for c in cameras]
    print("| set-up | frames | key-frame MPJPE | MPJPE, all frames | root-relative, all frames | 12 limb joints root-relative | swapped frames | solve time |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    rows = []
    for setup in setups:
        name = "+".join(setup)
        project_path = os.path.join(out_dir, f"{name}.mocap.json")
        with open(project_path, "w", encoding="utf-8") as f:
            f.write(demo.dumps(project_for(setup, args)) + "\n")
        started = time.monotonic()
        joints, stderr = solve(project_path, os.path.join(out_dir, name), args)
        seconds = time.monotonic() - started
        r = figures(joints, args)
        r["seconds"] = seconds
        rows.append(r)
        print(f"| {name} | {r['frames']} | {r['keyframe']:.1f} mm | {r['all_frames']:.1f} mm | "
              f"{r['root_relative']:.1f} mm | {r['limbs']:.1f} mm | {r['swapped']} | "
              f"{seconds:.2f} s |", flush=True)
        for line in stderr.splitlines():
            if "warning" in line or "swapped" in line or "view" in line:
                print(f"  ({name}: {line.strip()})", file=sys.stderr)
    if len(rows) > 1:
        m = lambda k: sum(r[k] for r in rows) / len(rows)
        print(f"| mean | | {m('keyframe'):.1f} mm | {m('all_frames'):.1f} mm | "
              f"{m('root_relative'):.1f} mm | {m('limbs'):.1f} mm | "
              f"{sum(r['swapped'] for r in rows)} | {m('seconds'):.2f} s |")
    print(f"(projects and outputs in {out_dir})", file=sys.stderr)


if __name__ == "__main__":
    main()
