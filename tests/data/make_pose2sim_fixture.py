#!/usr/bin/env python3
"""Build tests/data/pose2sim_plate.json from the Pose2Sim demo calibration.

Input (default /work/shared/data/pose2sim_demo, override with argv[1] or $POSE2SIM_DEMO_DIR):
  calibration/Calib_qualisys.toml  -- K, Rodrigues rotation, translation (world -> camera, OpenCV)
  Config.toml                      -- [calibration.calculate.extrinsics.scene] object_coords_3d
Both are unmodified copies from perfanalytics/pose2sim commit
a948c205cfe4ea5c22d6941929e8efaba591a59d (BSD-3-Clause, Copyright (c) 2022, perfanalytics).

Output: pose2sim_plate.json next to this script: the 2.0 m x 0.6 m floor rectangle (force
plate) in the lab's Z-up world frame, and for each of the 4 cameras K, R (from the Rodrigues
vector), t, the camera centre -R^T t, the integer corner pixels published in the demo's
SOURCE.md, and our own float projection of the corners (pinhole, distortion ignored).

Needs only Python >= 3.11 (tomllib) and numpy (tested with Python 3.11.7, numpy 2.4.6).
If OpenCV is importable, the Rodrigues conversion is cross-checked against cv2.Rodrigues.
Deterministic (no randomness).
"""

import json
import math
import os
import sys
import tomllib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT_JSON = os.path.join(HERE, "pose2sim_plate.json")
DEMO_DIR = (sys.argv[1] if len(sys.argv) > 1
            else os.environ.get("POSE2SIM_DEMO_DIR", "/work/shared/data/pose2sim_demo"))
CALIB = os.path.join(DEMO_DIR, "calibration", "Calib_qualisys.toml")
CONFIG = os.path.join(DEMO_DIR, "Config.toml")

SOURCE_COMMIT = "a948c205cfe4ea5c22d6941929e8efaba591a59d"

# Corner order required by the tests: width 2.0 m is corner 0 -> 1, length 0.6 m is 1 -> 2.
CORNERS_WORLD = [[-2.0, -0.3, 0.0], [0.0, -0.3, 0.0], [0.0, 0.3, 0.0], [-2.0, 0.3, 0.0]]
# Index of each corner in Config.toml's object_coords_3d (8 points).
CORNER_FROM_CONFIG = [3, 7, 4, 0]

# Published pixels, from the demo's SOURCE.md ("Pixel positions projected here (not
# hand-clicked; distortion ignored), point order as in the config"), 8 points per camera.
PUBLISHED_8 = {
    "cam01": [(329, 974), (226, 982), (229, 965), (115, 991), (841, 1462), (720, 1504), (727, 1482), (582, 1552)],
    "cam02": [(733, 1016), (630, 1013), (630, 997), (530, 1010), (636, 1399), (474, 1387), (472, 1363), (318, 1375)],
    "cam03": [(794, 1492), (885, 1403), (887, 1381), (965, 1324), (111, 1127), (207, 1080), (204, 1063), (294, 1037)],
    "cam04": [(379, 1613), (531, 1598), (519, 1577), (699, 1582), (629, 1009), (731, 983), (724, 967), (840, 955)],
}


def rodrigues(rvec):
    """Rotation vector -> 3x3 rotation matrix (same convention as cv2.Rodrigues)."""
    r = np.asarray(rvec, dtype=float)
    theta = float(np.linalg.norm(r))
    if theta < 1e-15:
        return np.eye(3)
    k = r / theta
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(theta) * kx + (1.0 - math.cos(theta)) * (kx @ kx)


def project(k, r, t, pts, dist=None):
    """Pinhole projection; optional OpenCV [k1, k2, p1, p2] distortion."""
    cam = np.asarray(pts) @ r.T + t
    assert np.all(cam[:, 2] > 0), "point behind camera"
    x, y = cam[:, 0] / cam[:, 2], cam[:, 1] / cam[:, 2]
    if dist is not None:
        k1, k2, p1, p2 = dist
        r2 = x * x + y * y
        radial = 1 + k1 * r2 + k2 * r2 * r2
        x, y = (x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
                y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y)
    u = k[0, 0] * x + k[0, 1] * y + k[0, 2]
    v = k[1, 1] * y + k[1, 2]
    return np.column_stack([u, v])


def check_published_against_source_md():
    """The hard-coded PUBLISHED_8 must appear verbatim in the demo's SOURCE.md."""
    path = os.path.join(DEMO_DIR, "SOURCE.md")
    if not os.path.exists(path):
        print(f"note: {path} not found, published pixels not re-checked")
        return
    text = open(path, encoding="utf-8").read()
    for cam, pts in PUBLISHED_8.items():
        line = f"- {cam}: " + " ".join(f"({u},{v})" for u, v in pts)
        assert line in text, f"published pixels for {cam} not found in SOURCE.md: {line}"


def main():
    with open(CALIB, "rb") as fh:
        calib = tomllib.load(fh)
    with open(CONFIG, "rb") as fh:
        config = tomllib.load(fh)
    obj8 = config["calibration"]["calculate"]["extrinsics"]["scene"]["object_coords_3d"]
    assert len(obj8) == 8
    for ci, pi in enumerate(CORNER_FROM_CONFIG):
        assert np.allclose(obj8[pi], CORNERS_WORLD[ci]), (ci, pi, obj8[pi])
    check_published_against_source_md()

    try:
        import cv2  # optional cross-check only
    except ImportError:
        cv2 = None

    cameras = []
    worst = 0.0
    print("corner  published(u,v)  projected(u,v)            diff(u,v)           |diff|")
    for sec in sorted(k for k in calib if k.startswith("cam_")):
        c = calib[sec]
        name = "cam" + sec.split("_")[1]                      # cam_01 -> cam01
        k = np.array(c["matrix"], dtype=float)
        rvec = np.array(c["rotation"], dtype=float)
        t = np.array(c["translation"], dtype=float)
        dist = [float(d) for d in c["distortions"]]
        size = [int(s) for s in c["size"]]                    # [width, height] = [1088, 1920]
        r = rodrigues(rvec)
        if cv2 is not None:
            r_cv, _ = cv2.Rodrigues(rvec)
            assert np.abs(r_cv - r).max() < 1e-12, "Rodrigues mismatch vs OpenCV"
        assert np.abs(r @ r.T - np.eye(3)).max() < 1e-12 and np.linalg.det(r) > 0
        centre = -r.T @ t

        proj8 = project(k, r, t, obj8)
        proj = proj8[CORNER_FROM_CONFIG]
        proj_dist = project(k, r, t, CORNERS_WORLD, dist)
        pub = np.array([PUBLISHED_8[name][i] for i in CORNER_FROM_CONFIG], dtype=float)
        diff = proj - pub
        for ci in range(4):
            d = diff[ci]
            print(f"{name} c{ci}  ({pub[ci,0]:4.0f},{pub[ci,1]:5.0f})   ({proj[ci,0]:9.3f},{proj[ci,1]:9.3f})"
                  f"   ({d[0]:+7.3f},{d[1]:+7.3f})   {np.hypot(*d):.3f}")
        worst = max(worst, float(np.abs(diff).max()))
        # also check the 4 non-corner points (rail midpoints)
        diff8 = proj8 - np.array(PUBLISHED_8[name], dtype=float)
        assert np.abs(diff8).max() < 1.0, (name, diff8)

        cx, cy = float(k[0, 2]), float(k[1, 2])
        cameras.append({
            "name": name,
            "toml_section": sec,
            "image_size": size,
            "k": k.tolist(),
            "principal_point_px": [cx, cy],
            "image_centre_px": [size[0] / 2.0, size[1] / 2.0],
            "principal_point_minus_centre_px": [cx - size[0] / 2.0, cy - size[1] / 2.0],
            "distortions_k1_k2_p1_p2": dist,
            "rotation_rodrigues": rvec.tolist(),
            "rotation": r.tolist(),
            "translation": t.tolist(),
            "centre_world": centre.tolist(),
            "corners_px_published": pub.tolist(),
            "corners_px_projected": proj.tolist(),
            "corners_px_projected_with_distortion": proj_dist.tolist(),
            "corners_px_projected_minus_published": diff.tolist(),
        })
    assert len(cameras) == 4
    assert worst < 1.0, f"projection differs from published integers by {worst} px"
    print(f"max |projected - published| over all corners and cameras: {worst:.3f} px (< 1 px)")

    out = {
        "source": ("Pose2Sim demo session (perfanalytics/pose2sim, https://github.com/perfanalytics/pose2sim), "
                   f"commit {SOURCE_COMMIT}: Pose2Sim/S00_Demo_Session/S00_Calibration/Calib_qualisys.toml "
                   "(cameras) and Pose2Sim/S00_Demo_Session/Config.toml (object_coords_3d). "
                   "BSD-3-Clause, Copyright (c) 2022, perfanalytics. "
                   "Generated by tests/data/make_pose2sim_fixture.py; corners_px_published are the integer pixels "
                   "listed in the demo data's SOURCE.md (projections, not hand clicks)."),
        "conventions": ("OpenCV pinhole: x_cam = R * X_world + t, [u,v,1] ~ K * x_cam; rotation row-major, "
                        "world -> camera, from the Rodrigues vector; world frame Z-up, floor/plate top at z = 0; "
                        "image_size is [width, height]; corners_px_projected ignore lens distortion "
                        "(corners_px_projected_with_distortion apply OpenCV k1,k2,p1,p2 for reference)."),
        "plate": {
            "width_m": 2.0,
            "length_m": 0.6,
            "corners_world": CORNERS_WORLD,
            "corner_order": ("corner 0 = (-2.0,-0.3,0), 1 = (0,-0.3,0), 2 = (0,0.3,0), 3 = (-2.0,0.3,0); "
                             "width 2.0 m is corner 0->1, length 0.6 m is corner 1->2; "
                             "= Config.toml object_coords_3d points 3, 7, 4, 0"),
        },
        "object_coords_3d_config": obj8,
        "cameras": cameras,
    }
    with open(OUT_JSON, "w", encoding="utf-8") as fh:
        json.dump(out, fh, indent=1)
        fh.write("\n")
    print(f"wrote {OUT_JSON} ({os.path.getsize(OUT_JSON)} bytes)")


if __name__ == "__main__":
    main()
