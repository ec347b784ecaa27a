#!/usr/bin/env python3
"""The key-frame fit on each camera of the Pose2Sim balancing trial alone, against the lab's
4-camera triangulation (issue: "each of the 4 cameras alone").

For each of cam01..cam04: a project like the demo's (assets/demo/make_demo_project.py: the
subject's published OpenPose BODY_25B keypoints on every Nth frame as key-frames, the plate's
four corners from tests/data/pose2sim_plate.json as the floor rectangle), solved by
`mocap-annotator solve --joints`, compared by scripts/eval_pose2sim_demo.py.

The plate corners of the fixture are pixels of the calibration's 1088-pixel-wide frames;
cam01.mp4 and cam02.mp4 are 1080 wide (that frame resampled horizontally, see the demo
script), so their corners are scaled by 1080/1088 here (the demo project keeps them as
published; pass --published-corners for the same).

Usage: scripts/eval_pose2sim_cameras.py [--binary PATH] [--every N] [--tracking]
                                        [--published-corners] [--keep DIR]
With --tracking the solve decodes the video and tracks, and the in-between frames are
reported too, beside the same frames from a solve without the video (interpolation of the
key-frames alone): in 3D against the triangulation, and in the image, the solved joints
projected by the solved camera against OpenPose's own detections on those frames (which
the solve never saw; joints detected with a confidence of at least 0.3). Standard library
only.
"""

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "assets", "demo"))
sys.path.insert(0, HERE)

import eval_pose2sim_demo as evaluation  # noqa: E402
import make_demo_project as demo  # noqa: E402

DATA = os.path.join(ROOT, "..", "shared", "data", "pose2sim_demo", "balancing")
TRC = os.path.join(DATA, "pose3d", "S00_P00_T01_BalancingTrial_0-100.trc")
FIXTURE = os.path.join(ROOT, "tests", "data", "pose2sim_plate.json")
# Widths of the videos (ffprobe): cam01, cam02 1080; cam03, cam04 1088; all 1920 high,
# 60 fps, 100 frames.
VIDEO_WIDTH = {"cam01": 1080, "cam02": 1080, "cam03": 1088, "cam04": 1088}
CALIBRATION_WIDTH = 1088


def project_for(camera, corners, every):
    pose_dir = os.path.join(DATA, "pose2d", f"{camera}_json")
    demo.PLATE_CORNERS_PX = corners  # select_subject looks for the feet near the plate
    keyframes = []
    for number in range(0, demo.VIDEO["frame_count"], every):
        with open(os.path.join(pose_dir, f"{camera}.{number:04d}.json"), encoding="utf-8") as f:
            people = json.load(f)["people"]
        kf = {"frame": number}
        if number == 0:
            kf["floor"] = [{"reference": "plate", "corners_px": corners}]
        kf["actors"] = {"subject": {"joints": demo.joints_of(demo.select_subject(people, number))}}
        keyframes.append(kf)
    video = dict(demo.VIDEO)
    video["path"] = os.path.abspath(os.path.join(DATA, "videos", f"{camera}.mp4"))
    video["width"] = VIDEO_WIDTH[camera]
    return {
        "format": "mocap-annotator-project",
        "version": 1,
        "video": video,
        "camera": {"motion": "static", "principal_point": None, "focal_px": None},
        "references": [{"id": "plate", "width_m": 2.0, "length_m": 0.6}],
        "actors": [{"id": "subject", "name": "Balancing subject", "color": "#e6194b"}],
        "keyframes": keyframes,
    }


def image_error_px(camera, joints_csv, cameras_json):
    """Mean and median distance (px) on the in-between frames between the solved joints,
    projected by the solved camera, and the subject's OpenPose detections there."""
    pose_dir = os.path.join(DATA, "pose2d", f"{camera}_json")
    with open(cameras_json, encoding="utf-8") as f:
        cams = {c["frame"]: c for c in json.load(f)["frames"]}
    names = {name: i for name, i in demo.BODY25B.items() if name in evaluation.PAIRS}
    distances = []
    with open(joints_csv) as f:
        rows = [r for r in csv.DictReader(f) if r["source"] == "inbetween" and r["joint"] in names]
    detections = {}
    for row in rows:
        frame = int(row["frame"])
        if frame not in detections:
            with open(os.path.join(pose_dir, f"{camera}.{frame:04d}.json"), encoding="utf-8") as f:
                try:
                    detections[frame] = demo.select_subject(json.load(f)["people"], frame)
                except SystemExit:  # the subject not found for sure (cam01.0037): left out
                    detections[frame] = None
        if detections[frame] is None:
            continue
        x, y, confidence = detections[frame][names[row["joint"]]]
        if confidence < demo.OCCLUDED_BELOW:
            continue
        c = cams[frame]
        p = [float(row[k]) for k in ("x_m", "y_m", "z_m")]
        q = [sum(r * v for r, v in zip(line, p)) + t for line, t in zip(c["rotation"], c["translation_m"])]
        u = c["focal_px"] * q[0] / q[2] + c["principal_point"][0]
        v = c["focal_px"] * q[1] / q[2] + c["principal_point"][1]
        distances.append(math.hypot(u - x, v - y))
    distances.sort()
    return sum(distances) / len(distances), distances[len(distances) // 2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "mocap-annotator"))
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--tracking", action="store_true")
    ap.add_argument("--published-corners", action="store_true")
    ap.add_argument("--keep", help="write the projects and joints CSVs here")
    args = ap.parse_args()

    with open(FIXTURE, encoding="utf-8") as f:
        cameras = {c["name"]: c for c in json.load(f)["cameras"]}
    out_dir = args.keep or tempfile.mkdtemp(prefix="pose2sim-cameras-")
    os.makedirs(out_dir, exist_ok=True)
    rows = []
    image = []
    for camera in sorted(VIDEO_WIDTH):
        scale = 1.0 if args.published_corners else VIDEO_WIDTH[camera] / CALIBRATION_WIDTH
        corners = [[round(x * scale, 1), y] for x, y in cameras[camera]["corners_px_published"]]
        project_path = os.path.join(out_dir, f"{camera}.mocap.json")
        with open(project_path, "w", encoding="utf-8") as f:
            f.write(demo.dumps(project_for(camera, corners, args.every)) + "\n")
        def solve(tracking):
            stem = os.path.join(out_dir, f"{camera}.{'tracked' if tracking else 'keyframes'}")
            command = [args.binary, "solve", project_path, "--joints", stem + ".csv",
                       "--cameras", stem + ".cameras.json"]
            if not tracking:
                command.insert(3, "--no-tracking")
            done = subprocess.run(command, capture_output=True, text=True)
            if done.returncode != 0:
                raise SystemExit(f"{camera}: solve failed: {done.stderr.strip()}")
            return stem + ".csv", stem + ".cameras.json"

        joints, cams = solve(args.tracking)
        row = [camera, *evaluation.evaluate(joints, TRC)]
        if args.tracking:
            untracked, untracked_cams = solve(False)
            row += evaluation.evaluate(joints, TRC, wanted="inbetween")[2:]
            row += evaluation.evaluate(untracked, TRC, wanted="inbetween")[2:]
            image.append((image_error_px(camera, joints, cams),
                          image_error_px(camera, untracked, untracked_cams)))
        rows.append(row)

    header = "| camera | key-frames | MPJPE | root-relative |"
    if args.tracking:
        header += (" in-betweens MPJPE | in-betweens root-relative |"
                   " interpolation alone: MPJPE | root-relative |")
    print(header)
    print("|" + "---|" * (header.count("|") - 1))
    for row in rows:
        cells = [row[0], str(row[1])] + [f"{1000 * v:.1f} mm" for v in row[3:]]
        print("| " + " | ".join(cells) + " |")
    if rows:
        means = [sum(r[i] for r in rows) / len(rows) for i in range(3, len(rows[0]))]
        print("| mean | | " + " | ".join(f"{1000 * v:.1f} mm" for v in means) + " |")
    if image:
        print()
        print("| camera | in-betweens in the image against OpenPose: tracked, mean / median | interpolation alone |")
        print("|---|---|---|")
        for camera, (tracked, alone) in zip(sorted(VIDEO_WIDTH), image):
            print(f"| {camera} | {tracked[0]:.1f} / {tracked[1]:.1f} px | {alone[0]:.1f} / {alone[1]:.1f} px |")
        n = len(image)
        t = [sum(i[0][k] for i in image) / n for k in (0, 1)]
        a = [sum(i[1][k] for i in image) / n for k in (0, 1)]
        print(f"| mean | {t[0]:.1f} / {t[1]:.1f} px | {a[0]:.1f} / {a[1]:.1f} px |")
    print(f"(projects and joints in {out_dir})", file=sys.stderr)


if __name__ == "__main__":
    main()
