#!/usr/bin/env python3
"""Compares the demo's solved joints (solve --joints) with Pose2Sim's 4-camera triangulation.

Usage: scripts/eval_pose2sim_demo.py JOINTS.csv TRC [--offset N] [--inbetweens]

The demo (assets/demo) is camera 1 of the Pose2Sim balancing trial, its plate's corner 0 at
lab (-2.0, -0.3, 0), axes parallel, so lab = project + (-2.0, -0.3, 0). The TRC is Y-up:
lab = (trc_Z, trc_X, trc_Y). TRC frame numbers start at 1 for video frame 0; --offset shifts
the TRC by N frames (the demo's keypoints seem to lag the video by about one frame).
Reports the key-frame MPJPE and the root-relative MPJPE (root = midpoint of the hips) over
the joints both have, in millimetres; with --inbetweens, the same over the frames between
key-frames (source "inbetween") instead. Standard library only.
"""
import csv
import math
import sys

PAIRS = {  # ours -> TRC marker
    "right_hip": "RHip", "right_knee": "RKnee", "right_ankle": "RAnkle",
    "left_hip": "LHip", "left_knee": "LKnee", "left_ankle": "LAnkle",
    "neck": "Neck", "head": "Head",
    "right_shoulder": "RShoulder", "right_elbow": "RElbow", "right_wrist": "RWrist",
    "left_shoulder": "LShoulder", "left_elbow": "LElbow", "left_wrist": "LWrist",
    "right_toe": "RBigToe", "left_toe": "LBigToe",
}


def read_trc(path):
    with open(path) as f:
        lines = f.read().splitlines()
    names = lines[3].split("\t")[2::3]
    frames = {}
    for line in lines[5:]:
        parts = line.split("\t")
        if len(parts) < 2 or not parts[0].strip():
            continue
        index = int(parts[0]) - 1  # TRC frame 1 = video frame 0
        values = [float(v) for v in parts[2:2 + 3 * len(names)]]
        frames[index] = {
            n.strip(): (values[3 * i + 2], values[3 * i], values[3 * i + 1])  # lab = (Z, X, Y)
            for i, n in enumerate(names) if n.strip()
        }
    return frames


def evaluate(joints_csv, trc_path, offset=0, wanted="keyframe"):
    """(frames, joints, MPJPE m, root-relative MPJPE m) of a joints CSV's rows of the given
    source against the TRC."""
    trc = read_trc(trc_path)
    ours = {}
    with open(joints_csv) as f:
        for row in csv.DictReader(f):
            if row["source"] != wanted:
                continue
            p = (float(row["x_m"]) - 2.0, float(row["y_m"]) - 0.3, float(row["z_m"]))
            ours.setdefault(int(row["frame"]), {})[row["joint"]] = p
    errors, relative = [], []
    for frame, joints in sorted(ours.items()):
        truth = trc.get(frame + offset)
        if truth is None:
            continue
        def root(d, left, right):
            return tuple((a + b) / 2 for a, b in zip(d[left], d[right]))
        root_ours = root(joints, "left_hip", "right_hip")
        root_truth = root(truth, "LHip", "RHip")
        for ours_name, trc_name in PAIRS.items():
            a, b = joints[ours_name], truth[trc_name]
            errors.append(math.dist(a, b))
            ra = [x - r for x, r in zip(a, root_ours)]
            rb = [x - r for x, r in zip(b, root_truth)]
            relative.append(math.dist(ra, rb))
    if not errors:
        raise SystemExit(f"{joints_csv}: no {wanted} rows with a TRC frame")
    return len(ours), len(errors), sum(errors) / len(errors), sum(relative) / len(relative)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    offset = int(sys.argv[sys.argv.index("--offset") + 1]) if "--offset" in sys.argv else 0
    wanted = "inbetween" if "--inbetweens" in sys.argv else "keyframe"
    frames, joints, mpjpe, rr = evaluate(sys.argv[1], sys.argv[2], offset, wanted)
    print(f"{wanted} frames {frames}, joints {joints}: MPJPE {1000 * mpjpe:.1f} mm, "
          f"root-relative {1000 * rr:.1f} mm")


if __name__ == "__main__":
    main()
