#!/usr/bin/env python3
"""Makes the reference data for the Rust pose-network test: tests/data/pose/crop_cam01.png
and tests/data/pose/crop_cam01_reference.json.

1. Decodes frame 10 of assets/demo/cam01.mp4 with ffmpeg (rgb24).
2. Runs MediaPipe's own pose graph (mediapipe 0.10.14 pose_landmark_cpu.binarypb,
   model_complexity=1, tracking mode, no smoothing) on that frame twice. Pass 1: the
   detector's ROI -> landmarks -> the tracking ROI computed from those landmarks
   (PoseLandmarksToRoi). Pass 2 (same frame): landmarks inside that tracking ROI.
3. Cuts the 256x256 crop of the tracking ROI exactly as MediaPipe's ImageToTensorCalculator
   does on CPU (cv2.boxPoints -> getPerspectiveTransform -> warpPerspective, INTER_LINEAR,
   BORDER_REPLICATE, uint8) and saves it as PNG; the model input is PNG / 255.
4. Runs assets/pose/pose_landmark_full_fp32.tflite under LiteRT on the PNG, stores every
   raw output, and checks the decoding documented in assets/pose/MODEL.md against MediaPipe:
   (a) pass-2 landmarks and world landmarks from our raw outputs + affine; (b) the tracking
   ROI from the aux landmarks of a crop of the detector's ROI.

Usage: scripts/pose_model/make_reference.py  (venv of scripts/pose_model/requirements.txt)
"""
import json
import math
import pathlib
import subprocess
import types

import cv2
import mediapipe as mp
import numpy as np
from ai_edge_litert.interpreter import Interpreter
from mediapipe.framework import calculator_pb2
from mediapipe.python import packet_creator, packet_getter
from mediapipe.python._framework_bindings import calculator_graph, image_frame, resource_util

REPO = pathlib.Path(__file__).resolve().parents[2]
VIDEO = REPO / "assets/demo/cam01.mp4"
FRAME = 10
MODEL = REPO / "assets/pose/pose_landmark_full_fp32.tflite"
OUT = REPO / "tests/data/pose"
GRAPH = "mediapipe/modules/pose_landmark/pose_landmark_cpu.binarypb"
SIZE = 256  # model input side


def decode_frame(path, index):
    """Frame `index` of a video as HxWx3 RGB uint8, decoded by ffmpeg."""
    w, h = (int(v) for v in subprocess.run(
        ["ffprobe", "-v", "error", "-select_streams", "v:0", "-show_entries", "stream=width,height",
         "-of", "csv=p=0", str(path)], check=True, capture_output=True, text=True).stdout.split(","))
    raw = subprocess.run(["ffmpeg", "-v", "error", "-i", str(path), "-vf", f"select=eq(n\\,{index})",
                          "-frames:v", "1", "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                         check=True, capture_output=True).stdout
    return np.frombuffer(raw, np.uint8).reshape(h, w, 3)


class PoseGraph:
    """MediaPipe's pose_landmark_cpu graph run directly, tracking on, smoothing off, giving its
    landmarks and the ROIs it used. Not mp.solutions.pose.Pose: its Python config round trip
    drops some subgraph options (heatmap kernel_size 7 becomes the default 9; see MODEL.md)."""

    STREAMS = ["pose_landmarks", "pose_world_landmarks", "pose_rect_from_landmarks",
               "pose_rect_from_detection"]

    def __init__(self):
        resource_util.set_resource_dir(str(pathlib.Path(mp.__file__).parents[1]))
        config = calculator_pb2.CalculatorGraphConfig()
        config.ParseFromString((pathlib.Path(mp.__file__).parents[1] / GRAPH).read_bytes())
        self.graph = calculator_graph.CalculatorGraph(graph_config=config)
        self.out, self.t = {}, 0
        for name in self.STREAMS:
            self.graph.observe_output_stream(
                name, lambda n, p: self.out.__setitem__(n, packet_getter.get_proto(p)), False)
        self.graph.start_run({k: packet_creator.create_bool(v) for k, v in [
            ("smooth_landmarks", False), ("enable_segmentation", False),
            ("smooth_segmentation", False), ("use_prev_landmarks", True)]}
            | {"model_complexity": packet_creator.create_int(1)})

    def process(self, image):
        self.out = {}
        frame = packet_creator.create_image_frame(image_format=image_frame.ImageFormat.SRGB, data=image)
        self.graph.add_packet_to_input_stream("image", frame.at(self.t))
        self.t += 1
        self.graph.wait_until_idle()
        return types.SimpleNamespace(**self.out)

    def close(self):
        self.graph.close()


def rect_px(rect, w, h):
    """A NormalizedRect as (centre x, centre y, width, height) in pixels and rotation (rad)."""
    return rect.x_center * w, rect.y_center * h, rect.width * w, rect.height * h, rect.rotation


def crop(image, roi):
    """MediaPipe's CPU crop of a rotated ROI to SIZE x SIZE; returns (crop, image_from_crop 2x3)."""
    cx, cy, rw, rh, rot = roi
    src = cv2.boxPoints(((cx, cy), (rw, rh), rot * 180.0 / math.pi))
    dst = np.array([[0, SIZE], [0, 0], [SIZE, 0], [SIZE, SIZE]], np.float32)
    m = cv2.getPerspectiveTransform(src, dst)
    out = cv2.warpPerspective(image, m, (SIZE, SIZE), flags=cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_REPLICATE)
    c, s = math.cos(rot), math.sin(rot)  # image = centre + R(rot) * (crop/SIZE - 0.5) * size
    image_from_crop = np.array([[c * rw / SIZE, -s * rh / SIZE, cx - 0.5 * (c * rw - s * rh)],
                                [s * rw / SIZE, c * rh / SIZE, cy - 0.5 * (s * rw + c * rh)]])
    check = np.linalg.inv(m)[:2] / np.linalg.inv(m)[2, 2]
    assert np.allclose(check, image_from_crop, atol=1e-3), (check, image_from_crop)
    return out, image_from_crop


def run_model(crop_rgb):
    it = Interpreter(model_path=str(MODEL))
    it.allocate_tensors()
    it.set_tensor(it.get_input_details()[0]["index"], crop_rgb[None].astype(np.float32) / 255.0)
    it.invoke()
    return [(d["name"], it.get_tensor(d["index"]).copy()) for d in it.get_output_details()]


def sigmoid(x):
    return 1.0 / (1.0 + np.exp(-x))


def decode(outputs, image_from_crop, rotation):
    """Landmarks (39 x [x px, y px, z px, visibility, presence]) in the image and world
    landmarks (39 x 3, m, rotated by the ROI rotation) as MediaPipe's graph computes them."""
    raw = outputs[0][1].reshape(39, 5).astype(np.float64)
    heat = outputs[3][1][0]  # 64 x 64 x 39, logits
    hm = heat.shape[0]
    xy = raw[:, :2] / SIZE  # normalised to the crop
    for i in range(39):  # RefineLandmarksFromHeatmapCalculator, kernel_size 7
        col, row = int(xy[i, 0] * hm), int(xy[i, 1] * hm)
        if not (0 <= col < hm and 0 <= row < hm):
            continue
        r0, r1, c0, c1 = max(0, row - 3), min(hm, row + 4), max(0, col - 3), min(hm, col + 4)
        conf = sigmoid(heat[r0:r1, c0:c1, i].astype(np.float64))
        if conf.max() >= 0.5 and conf.sum() > 0:
            rows, cols = np.mgrid[r0:r1, c0:c1]
            xy[i] = [(cols * conf).sum() / hm / conf.sum(), (rows * conf).sum() / hm / conf.sum()]
    pts = np.c_[xy * SIZE, np.ones(39)] @ image_from_crop.T
    scale = math.hypot(image_from_crop[0, 0], image_from_crop[1, 0])  # image px per crop px
    z = raw[:, 2] * scale
    lms = np.c_[pts, z, sigmoid(raw[:, 3]), sigmoid(raw[:, 4])]
    world = outputs[4][1].reshape(39, 3).astype(np.float64)
    c, s = math.cos(rotation), math.sin(rotation)
    world = np.c_[c * world[:, 0] - s * world[:, 1], s * world[:, 0] + c * world[:, 1], world[:, 2]]
    return lms, world


def roi_from_aux(lms):
    """PoseLandmarksToRoi: hip centre (33) and body-scale point (34) -> square, x1.25 ROI (px)."""
    (x0, y0), (x1, y1) = lms[33, :2], lms[34, :2]
    side = 2.0 * math.hypot(x1 - x0, y1 - y0) * 1.25
    rot = math.pi / 2 - math.atan2(-(y1 - y0), x1 - x0)
    rot -= 2 * math.pi * math.floor((rot + math.pi) / (2 * math.pi))
    return x0, y0, side, side, rot


def main():
    image = decode_frame(VIDEO, FRAME)
    h, w = image.shape[:2]
    graph = PoseGraph()
    first = graph.process(image)
    second = graph.process(image)  # same frame again: now tracked from pass 1's landmarks
    graph.close()
    det_roi = rect_px(first.pose_rect_from_detection, w, h)
    roi = rect_px(first.pose_rect_from_landmarks, w, h)
    print("detector ROI (px):", np.round(det_roi, 3))
    print("tracking ROI (px):", np.round(roi, 3))

    # (b) the tracking ROI from the aux landmarks of the detector-ROI crop
    det_crop, det_affine = crop(image, det_roi)
    det_lms, _ = decode(run_model(det_crop), det_affine, det_roi[4])
    ours = roi_from_aux(det_lms)
    print("tracking ROI from our decoding:", np.round(ours, 3))
    roi_err = max(abs(a - b) for a, b in zip(ours[:4], roi[:4]))

    # (a) landmarks of pass 2 vs our decoding of the tracking-ROI crop
    crop_rgb, affine = crop(image, roi)
    OUT.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(OUT / "crop_cam01.png"), cv2.cvtColor(crop_rgb, cv2.COLOR_RGB2BGR),
                [cv2.IMWRITE_PNG_COMPRESSION, 9])
    reread = cv2.cvtColor(cv2.imread(str(OUT / "crop_cam01.png")), cv2.COLOR_BGR2RGB)
    assert np.array_equal(reread, crop_rgb)
    outputs = run_model(reread)
    lms, world = decode(outputs, affine, roi[4])
    mp_lms = np.array([[p.x * w, p.y * h, p.z * w, p.visibility] for p in second.pose_landmarks.landmark])
    mp_world = np.array([[p.x, p.y, p.z] for p in second.pose_world_landmarks.landmark])
    d_xy = float(np.abs(lms[:33, :2] - mp_lms[:, :2]).max())
    d_z = float(np.abs(lms[:33, 2] - mp_lms[:, 2]).max())
    d_vis = float(np.abs(lms[:33, 3] - mp_lms[:, 3]).max())
    d_world = float(np.abs(world[:33] - mp_world).max())
    print(f"ours vs MediaPipe pass 2: x,y {d_xy:.4f} px, z {d_z:.4f} px, visibility {d_vis:.2e}, "
          f"world {d_world * 1000:.4f} mm; tracking ROI {roi_err:.4f} px")

    out = dict(outputs)
    ref = {
        "description": "LiteRT outputs of assets/pose/pose_landmark_full_fp32.tflite for crop_cam01.png "
                       "(frame 10 of assets/demo/cam01.mp4, MediaPipe tracking ROI). Made by "
                       "scripts/pose_model/make_reference.py.",
        "source_video": "assets/demo/cam01.mp4", "frame": FRAME, "image_size": [w, h],
        "roi_px": dict(zip(["x_center", "y_center", "width", "height", "rotation_rad"], map(float, roi))),
        "roi_normalized": {k: float(getattr(first.pose_rect_from_landmarks, k))
                           for k in ["x_center", "y_center", "width", "height", "rotation"]},
        "detector_roi_px": dict(zip(["x_center", "y_center", "width", "height", "rotation_rad"],
                                    map(float, det_roi))),
        "image_from_crop": affine.tolist(),
        "image_from_crop_note": "[x_img, y_img] = M @ [u, v, 1] with (u, v) crop pixel coordinates in "
                                "0..256 (landmark x, y units); OpenCV pixel-index convention, same as the crop.",
        "crop_method": "cv2.getPerspectiveTransform(cv2.boxPoints(roi), [(0,256),(0,0),(256,0),(256,256)]) "
                       "+ cv2.warpPerspective INTER_LINEAR BORDER_REPLICATE on the uint8 RGB frame",
        "input": {"name": "input_1", "shape": [1, 256, 256, 3], "layout": "NHWC, RGB", "dtype": "float32",
                  "normalisation": "pixel / 255.0 (range [0, 1])"},
        "interpreter": {"name": "ai-edge-litert (LiteRT) Python Interpreter, default XNNPACK delegate",
                        "version": _version("ai-edge-litert")},
        "outputs": {
            "Identity": {"shape": [1, 195], "values": out["Identity"].ravel().tolist()},
            "Identity_1": {"shape": [1, 1], "values": out["Identity_1"].ravel().tolist()},
            "Identity_2": {"shape": [1, 256, 256, 1], "first_16": out["Identity_2"].ravel()[:16].tolist(),
                           "sum": float(out["Identity_2"].astype(np.float64).sum())},
            "Identity_3": {"shape": [1, 64, 64, 39], "first_16": out["Identity_3"].ravel()[:16].tolist(),
                           "sum": float(out["Identity_3"].astype(np.float64).sum())},
            "Identity_4": {"shape": [1, 117], "values": out["Identity_4"].ravel().tolist()},
        },
        "output_order": [n for n, _ in outputs],
        "decoded": {
            "note": "'outputs' decoded as assets/pose/MODEL.md says (sigmoid of visibility and presence, "
                    "heatmap refinement kernel 7, image_from_crop, world rotated by the ROI rotation): "
                    "39 x [x px, y px, z px (x scale), visibility, presence] in the 1080x1920 frame, and "
                    "39 x [x, y, z] world metres (camera-aligned axes, origin mid-hip).",
            "image_landmarks": np.round(lms, 4).tolist(),
            "world_landmarks_m": np.round(world, 6).tolist(),
        },
        "decoded_check": {
            "note": "MediaPipe 0.10.14 graph (pass 2, tracked in this ROI, unsmoothed): 33 landmarks in image "
                    "pixels [x, y, z (x-scale px), visibility] and world landmarks [m]; the decoding of "
                    "MODEL.md applied to 'outputs' reproduces them within max_abs_diff.",
            "mediapipe_version": mp.__version__,
            "image_landmarks_px": np.round(mp_lms, 4).tolist(),
            "world_landmarks_m": np.round(mp_world, 6).tolist(),
            "max_abs_diff": {"xy_px": d_xy, "z_px": d_z, "visibility": d_vis, "world_m": d_world},
        },
    }
    (OUT / "crop_cam01_reference.json").write_text(json.dumps(ref, indent=1) + "\n")
    print("wrote", OUT / "crop_cam01.png", "and", OUT / "crop_cam01_reference.json")


def _version(dist):
    from importlib.metadata import version
    return version(dist)


if __name__ == "__main__":
    main()
