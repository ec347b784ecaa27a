#!/usr/bin/env python3
"""Generate EPnP reference fixtures with OpenCV's solvePnP(SOLVEPNP_EPNP).

Writes, next to this script:
  * epnp_opencv.json         -- list of PnP cases with ground truth and OpenCV's EPnP answer
  * epnp_opencv_summary.md   -- median / 90th-percentile error table per group

Generated with (see requirements-fixtures.txt):
  Python 3.11.7, numpy==2.4.6, opencv-python-headless==5.1.0.95 (OpenCV 5.1.0)

Usage:
  python3 -m venv /tmp/fixvenv && /tmp/fixvenv/bin/pip install -r tests/data/requirements-fixtures.txt
  /tmp/fixvenv/bin/python tests/data/make_epnp_fixtures.py

Deterministic: every case uses its own numpy Generator seeded from
(MASTER_SEED, noise index, planar flag, case index), so the output is
byte-identical for the same numpy / OpenCV versions.

Conventions (OpenCV pinhole, no distortion):
  x_cam = R @ X_world + t,  [u, v, 1]^T ~ K @ x_cam,  R row-major 3x3.
  K = [[f, 0, cx], [0, f, cy], [0, 0, 1]], image 1920 x 1080, (cx, cy) = (960, 540).
  "points_world" are in object coordinates: a body-sized box centred at the origin,
  x in [-0.5, 0.5], y in [-0.3, 0.3], z in [-0.9, 0.9] m (non-planar), or the plane
  z = 0 with x in [-0.5, 0.5], y in [-0.9, 0.9] m (planar; randomly oriented through R).
  The object centre lies at 3-30 m (log-uniform) in front of the camera, inside the
  field of view; f is log-uniform in [800, 4000] px. Cases are rejection-sampled
  until every point has z_cam > 0 and every (noisy) image point lies inside the
  image with a 10 px margin.
  Noise: i.i.d. Gaussian with sigma = noise_px on u and v, added after projection.

Metrics (stored in "opencv"):
  rotation_error_deg    = angle of R_est @ R_true^T (degrees)
  translation_error_rel = |t_est - t_true| / |t_true|
  reprojection_rms_px   = sqrt(mean_i |proj(K, R_est, t_est, X_i) - points_image_i|^2)
                          (per-point Euclidean residual, against the noisy points_image)
  failure               = rotation_error_deg > 10
  (rotation angle computed as atan2(|skew part|, (trace-1)/2), see rotation_angle_deg)
Extra per-case fields: planar, n, image_size [w, h], distance_m (|t_true|), image_extent_px
(diagonal of the bounding box of points_image), seed, plane_view_angle_deg (planar only:
angle between the plane normal and the line of sight; ~90 = seen edge-on), opencv.ok,
opencv.failure, and for planar cases "opencv_ippe" (SOLVEPNP_IPPE metrics, no pose).

All floats are rounded to 10 significant digits BEFORE OpenCV is run, so the stored
inputs reproduce the stored OpenCV outputs (truth R is therefore orthonormal only to ~1e-10).
"""

import json
import math
import os
import sys

import cv2
import numpy as np

MASTER_SEED = 20240611
WIDTH, HEIGHT = 1920, 1080
CX, CY = WIDTH / 2.0, HEIGHT / 2.0
F_RANGE = (800.0, 4000.0)
DIST_RANGE = (3.0, 30.0)
MARGIN_PX = 10.0
N_VALUES = [4, 5, 6, 8, 10, 14, 20]
CASES_PER_N = 8  # 7 N values x 8 = 56 cases per (noise, planar) combination
NOISES = [0.0, 1.0, 2.0]
BOX_HALF = np.array([0.5, 0.3, 0.9])      # non-planar: 1.0 x 0.6 x 1.8 m
PLANE_HALF = np.array([0.5, 0.9])         # planar: 1.0 x 1.8 m at z = 0
FAILURE_DEG = 10.0
N_BUCKETS = [("4", (4, 4)), ("5-6", (5, 6)), ("8-10", (8, 10)), ("14-20", (14, 20))]

HERE = os.path.dirname(os.path.abspath(__file__))
OUT_JSON = os.path.join(HERE, "epnp_opencv.json")
OUT_MD = os.path.join(HERE, "epnp_opencv_summary.md")


def r10(x):
    """Round to 10 significant digits (returns a Python float)."""
    return float(f"{float(x):.10g}")


def r10_arr(a):
    return np.vectorize(r10, otypes=[float])(np.asarray(a, dtype=float))


def random_rotation(rng):
    """Uniformly distributed rotation matrix (from a normalised Gaussian quaternion)."""
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def project(k, r, t, pts):
    cam = pts @ r.T + t
    uvw = cam @ k.T
    return uvw[:, :2] / uvw[:, 2:3], cam[:, 2]


def rotation_angle_deg(a):
    """Rotation angle of a (near-)rotation matrix a, robust for small angles.

    Uses atan2(|skew part|, (trace - 1) / 2) instead of acos((trace - 1) / 2): the stored
    truth rotations are rounded to 10 significant digits, so they are orthonormal only to
    ~1e-10, and acos would then report a spurious floor of ~1e-5 rad (~5e-4 deg).
    """
    s = 0.5 * math.sqrt((a[2, 1] - a[1, 2]) ** 2 + (a[0, 2] - a[2, 0]) ** 2 + (a[1, 0] - a[0, 1]) ** 2)
    c = 0.5 * (np.trace(a) - 1.0)
    return math.degrees(math.atan2(s, c))


def solve(method, pts, uv, k, truth_r, truth_t, with_pose=True):
    """Run cv2.solvePnP with the given flag; return the metrics dict."""
    out = {}
    try:
        ok, rvec, tvec = cv2.solvePnP(
            pts.reshape(-1, 1, 3).astype(np.float64),
            uv.reshape(-1, 1, 2).astype(np.float64),
            k, np.zeros(5), flags=method)
        ok = bool(ok)
    except cv2.error as e:  # keep the case, record the error
        ok, rvec, tvec = False, None, None
        out["error"] = str(e).strip().splitlines()[-1]
    if ok and rvec is not None and np.all(np.isfinite(rvec)) and np.all(np.isfinite(tvec)):
        r_est, _ = cv2.Rodrigues(rvec)
        t_est = tvec.reshape(3)
        rot_err = rotation_angle_deg(r_est @ truth_r.T)
        tr_err = float(np.linalg.norm(t_est - truth_t) / np.linalg.norm(truth_t))
        uv_est, _ = project(k, r_est, t_est, pts)
        rms = float(np.sqrt(np.mean(np.sum((uv_est - uv) ** 2, axis=1))))
        out["ok"] = True
        if with_pose:
            out["rotation"] = r10_arr(r_est).tolist()
            out["translation"] = r10_arr(t_est).tolist()
        out.update({
            "rotation_error_deg": r10(rot_err),
            "translation_error_rel": r10(tr_err),
            "reprojection_rms_px": r10(rms),
            "failure": bool(rot_err > FAILURE_DEG),
        })
    else:
        out["ok"] = False
        if with_pose:
            out.update({"rotation": None, "translation": None})
        out.update({"rotation_error_deg": None, "translation_error_rel": None,
                    "reprojection_rms_px": None, "failure": True})
    return out


def make_case(noise_idx, noise, planar, idx, n):
    rng = np.random.default_rng([MASTER_SEED, noise_idx, int(planar), idx])
    for attempt in range(10000):
        f = math.exp(rng.uniform(math.log(F_RANGE[0]), math.log(F_RANGE[1])))
        d = math.exp(rng.uniform(math.log(DIST_RANGE[0]), math.log(DIST_RANGE[1])))
        # direction of the object centre: a random pixel in the inner part of the image
        pu = rng.uniform(0.2 * WIDTH, 0.8 * WIDTH)
        pv = rng.uniform(0.2 * HEIGHT, 0.8 * HEIGHT)
        ray = np.array([(pu - CX) / f, (pv - CY) / f, 1.0])
        centre_cam = d * ray / np.linalg.norm(ray)
        r = random_rotation(rng)
        if planar:
            xy = rng.uniform(-PLANE_HALF, PLANE_HALF, size=(n, 2))
            pts = np.column_stack([xy, np.zeros(n)])
        else:
            pts = rng.uniform(-BOX_HALF, BOX_HALF, size=(n, 3))
        t = centre_cam  # object origin = box centre, so t = centre in camera coords
        k = np.array([[f, 0.0, CX], [0.0, f, CY], [0.0, 0.0, 1.0]])

        # round inputs first, so that stored values reproduce everything
        k, r, t, pts = r10_arr(k), r10_arr(r), r10_arr(t), r10_arr(pts)
        uv, zc = project(k, r, t, pts)
        if np.any(zc <= 0.1):
            continue
        uv = uv + rng.normal(scale=noise, size=uv.shape) if noise > 0 else uv
        uv = r10_arr(uv)
        if (np.any(uv[:, 0] < MARGIN_PX) or np.any(uv[:, 0] > WIDTH - MARGIN_PX)
                or np.any(uv[:, 1] < MARGIN_PX) or np.any(uv[:, 1] > HEIGHT - MARGIN_PX)):
            continue
        break
    else:
        raise RuntimeError("could not sample a valid case")

    extra = {}
    if planar:
        # angle between the plane normal (object z axis) and the line of sight to the centre
        normal_cam = r[:, 2]
        los = t / np.linalg.norm(t)
        extra["plane_view_angle_deg"] = r10(math.degrees(math.acos(min(1.0, abs(float(normal_cam @ los))))))

    # --- OpenCV EPnP (the reference asked for) ---
    opencv = solve(cv2.SOLVEPNP_EPNP, pts, uv, k, r, t)
    if planar:
        # OpenCV's EPnP has no planar special case and often fails on planar sets even
        # without noise; IPPE (planar-specific) is stored as a second, stronger reference.
        extra_ref = {"opencv_ippe": solve(cv2.SOLVEPNP_IPPE, pts, uv, k, r, t, with_pose=False)}
    else:
        extra_ref = {}

    name = f"{'planar' if planar else 'nonplanar'}_noise{noise:g}_n{n:02d}_{idx:03d}"
    case = {
        "name": name,
        "planar": bool(planar),
        "n": int(n),
        "image_size": [WIDTH, HEIGHT],
        "distance_m": r10(np.linalg.norm(t)),
        # diagonal of the bounding box of points_image: how big the object is in the image
        "image_extent_px": r10(np.linalg.norm(np.ptp(uv, axis=0))),
        "k": k.tolist(),
        "points_world": pts.tolist(),
        "points_image": uv.tolist(),
        "noise_px": float(noise),
        "seed": [MASTER_SEED, noise_idx, int(planar), idx],
        **extra,
        "truth": {"rotation": r.tolist(), "translation": t.tolist()},
        "opencv": opencv,
        **extra_ref,
    }
    return case


def group_rows(cases, key, planar_values):
    rows = []
    for noise in NOISES:
        for planar in planar_values:
            for label, (lo, hi) in N_BUCKETS:
                g = [c for c in cases if c["noise_px"] == noise and c["planar"] == planar
                     and lo <= c["n"] <= hi]
                okc = [c for c in g if c[key]["ok"]]
                nfail = sum(1 for c in g if c[key]["failure"])
                if okc:
                    re = np.array([c[key]["rotation_error_deg"] for c in okc])
                    te = np.array([c[key]["translation_error_rel"] for c in okc])
                    cells = [f"{np.median(re):.3g}", f"{np.percentile(re, 90):.3g}",
                             f"{np.median(te):.3g}", f"{np.percentile(te, 90):.3g}"]
                else:
                    cells = ["-"] * 4
                rows.append(f"| {noise:g} | {'yes' if planar else 'no'} | {label} | {len(g)} | {nfail} | "
                            + " | ".join(cells) + " |")
    return rows


TABLE_HEAD = ("| noise_px | planar | N | cases | failures (>10°) | rot err median (°) | rot err p90 (°) "
              "| trans err rel median | trans err rel p90 |\n"
              "|---:|:---:|:---:|---:|---:|---:|---:|---:|---:|")


def summarise(cases):
    return TABLE_HEAD + "\n" + "\n".join(group_rows(cases, "opencv", (False, True)))


def summarise_ippe(cases):
    return TABLE_HEAD + "\n" + "\n".join(group_rows(cases, "opencv_ippe", (True,)))


def main():
    cases = []
    for ni, noise in enumerate(NOISES):
        for planar in (False, True):
            idx = 0
            for n in N_VALUES:
                for _ in range(CASES_PER_N):
                    cases.append(make_case(ni, noise, planar, idx, n))
                    idx += 1

    # one case per line: compact but diff-friendly
    with open(OUT_JSON, "w", encoding="utf-8") as fh:
        fh.write("[\n")
        fh.write(",\n".join(json.dumps(c, separators=(",", ":"), ensure_ascii=False) for c in cases))
        fh.write("\n]\n")

    table = summarise(cases)
    table_ippe = summarise_ippe(cases)
    nfail = sum(1 for c in cases if c["opencv"]["failure"])
    nerr = sum(1 for c in cases if not c["opencv"]["ok"])
    md = f"""# OpenCV EPnP reference errors

Generated by `make_epnp_fixtures.py` (OpenCV {cv2.__version__}, numpy {np.__version__},
`cv2.solvePnP(..., flags=cv2.SOLVEPNP_EPNP)`, zero distortion, then `cv2.Rodrigues`).
{len(cases)} cases in `epnp_opencv.json`; {nfail} "failures" (rotation error > {FAILURE_DEG:g}°),
{nerr} of which returned no solution. Statistics are over cases where OpenCV returned a
solution; percentiles use numpy's default linear interpolation.
Rotation error = angle of R_est·R_trueᵀ; translation error = ‖t_est − t_true‖/‖t_true‖.
Image 1920x1080, principal point at the centre, f log-uniform 800-4000 px, object centre
at 3-30 m (log-uniform); non-planar points uniform in a 1.0 × 0.6 × 1.8 m box, planar points
uniform in a 1.0 × 1.8 m rectangle (z = 0 in object coordinates) of random orientation.
Rotation angles are computed as atan2(‖skew part‖, (trace − 1)/2), which stays accurate for
tiny angles even though the stored rotations are rounded to 10 significant digits (the usual
acos((trace − 1)/2) gives a spurious floor of ~5e-4° on these rounded matrices).
Note: many of the failures, especially with noise, are cases where the object is small in
the image (see `image_extent_px` in each case) — they are not all EPnP's fault.

## `opencv` = SOLVEPNP_EPNP (all cases)

{table}

## `opencv_ippe` = SOLVEPNP_IPPE (planar cases only, for comparison)

OpenCV's EPnP has no planar special case (4 PCA control points, one of them degenerate for
planar input), so it often fails on planar sets even without noise. IPPE is stored as a
second reference for the planar cases (metrics only, no pose).

{table_ippe}
"""
    with open(OUT_MD, "w", encoding="utf-8") as fh:
        fh.write(md)
    print(md)
    print(f"wrote {OUT_JSON} ({os.path.getsize(OUT_JSON)} bytes), {OUT_MD}", file=sys.stderr)


if __name__ == "__main__":
    main()
