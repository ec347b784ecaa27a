#!/usr/bin/env python3
"""Builds the 4,400-frame benchmark of issue 4 from the demo: the demo's 100-frame video
looped 44 times (re-encoded as 1080x1920 H.264 by the ffmpeg command line) and a project with
110 key-frames, every 40th frame, each carrying the demo's marks of frame (n mod 100) (the demo
has marks on every 10th frame, so every 40th frame of the loop has some).

Usage: scripts/make_long_clip.py OUT_DIR
Writes OUT_DIR/long.mp4 and OUT_DIR/long.mocap.json. Standard library and ffmpeg only.
"""
import copy
import json
import os
import subprocess
import sys

LOOPS = 44
STEP = 40


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out_dir = sys.argv[1]
    os.makedirs(out_dir, exist_ok=True)
    demo_dir = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "assets", "demo")
    with open(os.path.join(demo_dir, "balancing.mocap.json")) as f:
        demo = json.load(f)
    source_video = os.path.join(demo_dir, demo["video"]["path"])
    video = os.path.join(out_dir, "long.mp4")
    subprocess.run(
        ["ffmpeg", "-y", "-loglevel", "error", "-stream_loop", str(LOOPS - 1), "-i", source_video,
         "-an", "-c:v", "libx264", "-preset", "ultrafast", "-pix_fmt", "yuv420p", video],
        check=True,
    )
    by_frame = {k["frame"]: k for k in demo["keyframes"]}
    period = demo["video"]["frame_count"]
    frame_count = LOOPS * period
    keyframes = []
    for frame in range(0, frame_count, STEP):
        marks = by_frame.get(frame % period)
        if marks is None:
            continue
        keyframe = copy.deepcopy(marks)
        keyframe["frame"] = frame
        keyframes.append(keyframe)
    project = demo
    project["video"] = dict(demo["video"], path="long.mp4", frame_count=frame_count)
    project["keyframes"] = keyframes
    with open(os.path.join(out_dir, "long.mocap.json"), "w") as f:
        json.dump(project, f, indent=1)
        f.write("\n")
    print(f"{video}: {frame_count} frames, {len(keyframes)} key-frames")


if __name__ == "__main__":
    main()
