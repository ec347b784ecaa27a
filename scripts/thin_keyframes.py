#!/usr/bin/env python3
"""Writes a copy of a project that keeps only the key-frames whose frame is a multiple of STEP
(for the in-between experiments: the other frames' marks become the held-out truth), with the
video path made absolute so that the copy can live anywhere.

Usage: scripts/thin_keyframes.py PROJECT.mocap.json STEP OUT.mocap.json
Standard library only.
"""
import json
import os
import sys


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    source, step, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    with open(source) as f:
        project = json.load(f)
    project["keyframes"] = [k for k in project["keyframes"] if k["frame"] % step == 0]
    video = project.get("video") or {}
    if video.get("path") and not os.path.isabs(video["path"]):
        video["path"] = os.path.abspath(os.path.join(os.path.dirname(source), video["path"]))
    with open(out, "w") as f:
        json.dump(project, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
