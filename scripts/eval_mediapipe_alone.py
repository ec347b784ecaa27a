#!/usr/bin/env python3
"""Baseline "MediaPipe alone": MediaPipe's own Python Pose solution on each camera of the
Pose2Sim balancing trial, against the lab's 4-camera triangulation (the TRC).

For cam01..cam04 (shared/data/pose2sim_demo/balancing), every video frame (decoded by ffmpeg,
rgb24) goes through mp.solutions.pose.Pose(model_complexity=1, static_image_mode=False), i.e.
BlazePose GHUM 3D "full", tracking from frame to frame as in a video, with its default
smoothing and thresholds (0.5 / 0.5). Its world landmarks (metres, camera-aligned axes: x right,
y down, z away from the camera, origin near mid-hip) are turned into the lab frame with the
true camera rotation (Calib_qualisys.toml: world -> camera, p_cam = R p_world + t, so
p_world = R^T p_cam) and compared with the TRC (Y-up: lab = (trc_Z, trc_X, trc_Y)), both made
relative to their own mid-hip, over the 12 limb joints (shoulders, elbows, wrists, hips, knees,
ankles):
- root-relative MPJPE (mm), over all frames with a pose, over the frames without a left/right
  swap, and over the swapped frames alone;
- left/right swaps: frames where exchanging MediaPipe's left and right labels brings its 12
  joints closer to the truth (root-relative mean error);
- depth order: over the limb bones parent -> child (upper arm, forearm, thigh, shank on each
  side), in the frames where the truth's child is nearer or farther than its parent along the
  camera's optical axis by more than 5 cm, the share of bone-frames where MediaPipe's child is
  on the same side (its z against the truth's camera z); also with the two trunk sides
  (hip -> shoulder) added;
- which person MediaPipe follows: its 2D mid-hip against the TRC mid-hip projected into the
  video (distortion ignored; the 1080-wide videos are the calibration's 1088-wide frames
  resampled horizontally) - "subject" if within 150 px.

Frames: the videos run one frame behind the keypoint / TRC files: video frame f shows what the
TRC's row f-1 shows (TRC "Frame#" n is row n-1 and is the keypoint file n-1). So by default
video frame f is compared with TRC row f + OFFSET, OFFSET = -1 (99 frames: 1..99); --offset N
changes it, --all-offsets prints -1, 0 and +1.

Measured (mediapipe 0.10.14, offset -1, deterministic): root-relative MPJPE 118 / 241 / 131 /
124 mm for cam01..04; cam02 has 33 L/R-swapped frames (41-63, 65, 67-74, 81; 91 mm without
them, 542 mm on them); limb depth order right 87 / 75 / 96 / 76 %; MediaPipe follows the
subject (not the person in the background of cam01 and cam02) in all 99 frames of every camera.
Notes: the solution feeds timestamps of a 30 fps stream (its smoothing assumes that), and it
refines landmarks with a heatmap kernel of 9 instead of the graph's 7 (assets/pose/MODEL.md);
neither changes the world landmarks' model output.

Usage: scripts/eval_mediapipe_alone.py [--cameras cam01,...] [--offset N] [--all-offsets]
                                        [--cache FILE.npz]
Needs the virtualenv of scripts/pose_model/requirements.txt (mediapipe 0.10.14) and ffmpeg.
"""
import argparse
import math
import pathlib
import subprocess
import tomllib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared/data/pose2sim_demo"
TRC = DATA / "balancing/pose3d/S00_P00_T01_BalancingTrial_0-100.trc"
CALIB = DATA / "calibration/Calib_qualisys.toml"
CAMERAS = ["cam01", "cam02", "cam03", "cam04"]
CALIB_WIDTH = 1088

# MediaPipe landmark index -> TRC marker, the 12 limb joints.
JOINTS = {11: "LShoulder", 12: "RShoulder", 13: "LElbow", 14: "RElbow", 15: "LWrist", 16: "RWrist",
          23: "LHip", 24: "RHip", 25: "LKnee", 26: "RKnee", 27: "LAnkle", 28: "RAnkle"}
NAMES = list(JOINTS.values())
MP_INDEX = list(JOINTS)
SWAP = [NAMES.index(n.replace("L", "#").replace("R", "L").replace("#", "R")) for n in NAMES]
LIMB_BONES = [("LShoulder", "LElbow"), ("LElbow", "LWrist"), ("RShoulder", "RElbow"), ("RElbow", "RWrist"),
              ("LHip", "LKnee"), ("LKnee", "LAnkle"), ("RHip", "RKnee"), ("RKnee", "RAnkle")]
TRUNK_BONES = [("LHip", "LShoulder"), ("RHip", "RShoulder")]
DEPTH_MIN = 0.05  # m
SUBJECT_PX = 150.0


def read_trc(path):
    """{row: (12, 3) lab coordinates of NAMES}, row = Frame# - 1."""
    lines = path.read_text().splitlines()
    names = [n.strip() for n in lines[3].split("\t")[2::3]]
    rows = {}
    for line in lines[5:]:
        parts = line.split("\t")
        if len(parts) < 2 or not parts[0].strip():
            continue
        v = np.array([float(x) for x in parts[2:2 + 3 * len(names)]]).reshape(-1, 3)
        lab = v[:, [2, 0, 1]]  # lab = (Z, X, Y)
        rows[int(parts[0]) - 1] = np.array([lab[names.index(n)] for n in NAMES])
    return rows


def read_calibration(path, camera):
    import cv2
    cal = tomllib.loads(path.read_text())[camera.replace("cam", "cam_")]
    rot, _ = cv2.Rodrigues(np.array(cal["rotation"], float))
    return np.array(cal["matrix"], float), rot, np.array(cal["translation"], float)


def video_size(video):
    return tuple(int(v) for v in subprocess.run(
        ["ffprobe", "-v", "error", "-select_streams", "v:0", "-show_entries", "stream=width,height",
         "-of", "csv=p=0", str(video)], check=True, capture_output=True, text=True).stdout.split(","))


def frames(video):
    w, h = video_size(video)
    proc = subprocess.Popen(["ffmpeg", "-v", "error", "-i", str(video), "-f", "rawvideo",
                             "-pix_fmt", "rgb24", "-"], stdout=subprocess.PIPE)
    while raw := proc.stdout.read(w * h * 3):
        yield np.frombuffer(raw, np.uint8).reshape(h, w, 3)
    proc.wait()


def run_mediapipe(video):
    """Per frame: (33, 3) world landmarks, (33, 2) image pixels, or NaN when no pose."""
    import mediapipe as mp
    world, image = [], []
    with mp.solutions.pose.Pose(static_image_mode=False, model_complexity=1) as pose:
        for rgb in frames(video):
            h, w = rgb.shape[:2]
            r = pose.process(rgb)
            if r.pose_world_landmarks is None:
                world.append(np.full((33, 3), np.nan))
                image.append(np.full((33, 2), np.nan))
                continue
            world.append([[p.x, p.y, p.z] for p in r.pose_world_landmarks.landmark])
            image.append([[p.x * w, p.y * h] for p in r.pose_landmarks.landmark])
    return np.array(world), np.array(image)


def mid_hip(points):
    return 0.5 * (points[..., NAMES.index("LHip"), :] + points[..., NAMES.index("RHip"), :])


def evaluate(camera, world_cam, image_px, trc, offset, width):
    k, rot, t = read_calibration(CALIB, camera)
    rows = []
    for f in range(len(world_cam)):
        if f + offset in trc and not np.isnan(world_cam[f, 0, 0]):
            rows.append((f, trc[f + offset]))
    n_frames = sum(1 for f in range(len(world_cam)) if f + offset in trc)
    errors, swapped, depth, subject = [], [], [], 0
    for f, truth in rows:
        ours_cam = world_cam[f, MP_INDEX]  # camera-aligned axes
        ours = ours_cam @ rot  # rows: R^T p
        ours_rel, truth_rel = ours - mid_hip(ours), truth - mid_hip(truth)
        err = np.linalg.norm(ours_rel - truth_rel, axis=1)
        err_swapped = np.linalg.norm(ours_rel[SWAP] - truth_rel, axis=1)
        errors.append(err.mean())
        swapped.append(err_swapped.mean() < err.mean())
        truth_z = (truth @ rot.T + t)[:, 2]
        ours_z = ours_cam[:, 2]
        for parent, child in LIMB_BONES + TRUNK_BONES:
            i, j = NAMES.index(parent), NAMES.index(child)
            if abs(truth_z[j] - truth_z[i]) > DEPTH_MIN:
                depth.append((f, (parent, child) in TRUNK_BONES,
                              np.sign(truth_z[j] - truth_z[i]) == np.sign(ours_z[j] - ours_z[i])))
        hip_px = mid_hip(image_px[f, MP_INDEX])
        p = k @ (mid_hip(truth) @ rot.T + t)
        truth_px = np.array([p[0] / p[2] * width / CALIB_WIDTH, p[1] / p[2]])
        subject += np.linalg.norm(hip_px - truth_px) < SUBJECT_PX
    errors, swapped = np.array(errors), np.array(swapped, bool)
    swapped_frames = {f for (f, _), s in zip(rows, swapped) if s}
    depth_all = [ok for _, trunk, ok in depth if not trunk]
    depth_clean = [ok for f, trunk, ok in depth if not trunk and f not in swapped_frames]
    depth_trunk = [ok for _, _, ok in depth]
    mean = lambda a: float(np.mean(a)) if len(a) else float("nan")
    return {
        "frames": n_frames, "with_pose": len(rows), "subject": subject,
        "mpjpe_all": 1000 * mean(errors), "mpjpe_clean": 1000 * mean(errors[~swapped]),
        "mpjpe_swapped": 1000 * mean(errors[swapped]), "swapped": int(swapped.sum()),
        "swapped_list": sorted(swapped_frames),
        "depth_all": 100 * mean(depth_all), "depth_clean": 100 * mean(depth_clean), "bones": len(depth_all),
        "depth_trunk": 100 * mean(depth_trunk),
    }


def table(camera, results):
    print(f"\n### {camera}\n")
    print("| TRC row for video frame f | frames | with pose | follows subject | root-rel. MPJPE, all (mm) "
          "| without L/R swaps (mm) | swapped frames only (mm) | L/R-swapped frames "
          "| depth order right (limb bones) | without swaps | limb bone-frames | with trunk sides |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for offset, r in results:
        r = {k: ("-" if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()}
        print(f"| f{offset:+d} | {r['frames']} | {r['with_pose']} | {r['subject']} | {_f(r['mpjpe_all'])} "
              f"| {_f(r['mpjpe_clean'])} | {_f(r['mpjpe_swapped'])} | {r['swapped']} "
              f"| {_f(r['depth_all'])} % | {_f(r['depth_clean'])} % | {r['bones']} | {_f(r['depth_trunk'])} % |")
    swaps = results[0][1]["swapped_list"]
    if swaps:
        print(f"\nL/R-swapped video frames (TRC row f{results[0][0]:+d}): {swaps}")


def _f(value):
    return value if isinstance(value, str) else f"{value:.0f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cameras", default=",".join(CAMERAS))
    ap.add_argument("--offset", type=int, default=-1)
    ap.add_argument("--all-offsets", action="store_true")
    ap.add_argument("--cache", help="npz file keeping MediaPipe's results between runs")
    args = ap.parse_args()
    trc = read_trc(TRC)
    cache = dict(np.load(args.cache)) if args.cache and pathlib.Path(args.cache).exists() else {}
    offsets = [-1, 0, 1] if args.all_offsets else [args.offset]
    for camera in args.cameras.split(","):
        video = DATA / "balancing/videos" / f"{camera}.mp4"
        if f"{camera}_world" not in cache:
            cache[f"{camera}_world"], cache[f"{camera}_image"] = run_mediapipe(video)
            if args.cache:
                np.savez(args.cache, **cache)
        width = video_size(video)[0]
        results = [(o, evaluate(camera, cache[f"{camera}_world"], cache[f"{camera}_image"], trc, o, width))
                   for o in offsets]
        table(camera, results)


if __name__ == "__main__":
    main()
