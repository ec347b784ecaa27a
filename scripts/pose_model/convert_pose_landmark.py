#!/usr/bin/env python3
"""Makes assets/pose/pose_landmark_full_fp32.tflite from PyPI's mediapipe==0.10.14 wheel.

Why: MediaPipe's BlazePose GHUM 3D landmark model ("full") is shipped with its weights
stored as float16 constant tensors, each turned into float32 at run time by one of 192
DEQUANTIZE ops. tract-tflite (0.23) refuses that file. Every float16 value is exactly
representable in float32, so the conversion can be folded offline without changing a
single weight.

What it does:
1. takes the wheel (--wheel PATH) or gets it with `pip download`, checks the sha256 of
   the wheel (a warning if it differs: another platform's wheel may hold the same model)
   and of mediapipe/modules/pose_landmark/pose_landmark_full.tflite inside it (an error);
2. for each DEQUANTIZE whose input is a constant FLOAT16 tensor, gives its FLOAT32 output
   tensor (the tensor every consumer already reads) a buffer holding the float32 values,
   so the consumers now read an fp32 constant; then drops the DEQUANTIZE ops, the float16
   tensors, and every tensor, buffer and operator code left unused (indices renumbered);
   nothing else (names, shapes, metadata, other ops) changes;
3. writes assets/pose/pose_landmark_full_fp32.tflite (tensor buffers 16-byte aligned, as
   TFLite's converter writes them);
4. runs both files under LiteRT (ai-edge-litert) on a few random inputs and on one real
   crop, and prints the max abs difference of every output (expected: 0, bit-identical).

Usage: scripts/pose_model/convert_pose_landmark.py [--wheel PATH] [--out PATH]
Needs scripts/pose_model/requirements.txt (a virtualenv) and, for the real crop, ffmpeg.
"""
import argparse
import hashlib
import pathlib
import subprocess
import sys
import tempfile
import zipfile

import flatbuffers
import numpy as np
from ai_edge_litert import schema_py_generated as schema
from ai_edge_litert.interpreter import Interpreter, OpResolverType

REPO = pathlib.Path(__file__).resolve().parents[2]
WHEEL_NAME = "mediapipe-0.10.14-cp311-cp311-manylinux_2_17_x86_64.manylinux2014_x86_64.whl"
WHEEL_SHA256 = "a807328339e7356fda0bb14df12fedbf1d33bdf81649c5f8666b0026b1cc30b4"
MODEL_IN_WHEEL = "mediapipe/modules/pose_landmark/pose_landmark_full.tflite"
MODEL_SHA256 = "e9a5c5cb17f736fafd4c2ec1da3b3d331d6edbe8a0d32395855aeb2cdfd64b9f"
REAL_CROP = REPO / "tests/data/pose/crop_cam01.png"
DEMO_VIDEO = REPO / "assets/demo/cam01.mp4"


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def get_wheel(path, workdir):
    if path is None:
        subprocess.run([sys.executable, "-m", "pip", "download", "--no-deps", "--only-binary=:all:",
                        "--platform", "manylinux2014_x86_64", "--python-version", "3.11",
                        "--implementation", "cp", "--abi", "cp311", "mediapipe==0.10.14",
                        "-d", str(workdir)], check=True)
        path = pathlib.Path(workdir) / WHEEL_NAME
    path = pathlib.Path(path)
    digest = sha256(path.read_bytes())
    if digest != WHEEL_SHA256:
        print(f"warning: {path.name} sha256 {digest} is not the expected {WHEEL_NAME}")
    return path


class AlignedBuilder(flatbuffers.Builder):
    """Starts every byte vector (tensor buffers) on a 16-byte boundary (schema: force_align 16)."""

    def CreateNumpyVector(self, x):
        if x.dtype != np.uint8:
            return super().CreateNumpyVector(x)
        self.StartVector(1, x.size, 16)
        self.head -= x.size
        self.Bytes[self.head:self.head + x.size] = x.tobytes()
        self.vectorNumElems = x.size
        return self.EndVector()


def fold_fp16(model_bytes: bytes) -> bytes:
    model = schema.ModelT.InitFromPackedBuf(bytearray(model_bytes), 0)
    assert len(model.subgraphs) == 1, "expected a single subgraph"
    graph = model.subgraphs[0]
    deq = [i for i, c in enumerate(model.operatorCodes)
           if max(c.builtinCode, c.deprecatedBuiltinCode) == schema.BuiltinOperator.DEQUANTIZE]
    kept_ops, folded = [], 0
    for op in graph.operators:
        if op.opcodeIndex in deq:
            src, dst = graph.tensors[op.inputs[0]], graph.tensors[op.outputs[0]]
            data = model.buffers[src.buffer].data
            assert src.type == schema.TensorType.FLOAT16 and data is not None and len(data), \
                f"DEQUANTIZE of a non-constant or non-fp16 tensor: {src.name}"
            assert dst.type == schema.TensorType.FLOAT32
            values = np.frombuffer(np.asarray(data, np.uint8).tobytes(), "<f2").astype("<f4")
            model.buffers.append(schema.BufferT())
            model.buffers[-1].data = np.frombuffer(values.tobytes(), np.uint8)
            dst.buffer = len(model.buffers) - 1
            folded += 1
        else:
            kept_ops.append(op)
    graph.operators = kept_ops
    assert not any(t.type == schema.TensorType.FLOAT16 and i in _used_tensors(graph)
                   for i, t in enumerate(graph.tensors)), "a float16 tensor is still used"
    _drop_unused(model)
    print(f"folded {folded} fp16 constants; {len(graph.operators)} ops, "
          f"{len(graph.tensors)} tensors, {len(model.buffers)} buffers left")
    builder = AlignedBuilder(16 * 1024 * 1024)
    builder.Finish(model.Pack(builder), file_identifier=b"TFL3")
    return bytes(builder.Output())


def _used_tensors(graph):
    used = set(graph.inputs) | set(graph.outputs)
    for op in graph.operators:
        used |= {i for i in list(op.inputs) + list(op.outputs) + list(op.intermediates or []) if i >= 0}
    return used


def _drop_unused(model):
    """Removes unused tensors, buffers (buffer 0, the empty sentinel, stays) and operator codes."""
    graph = model.subgraphs[0]
    assert not model.signatureDefs, "signature defs would need renumbering too"
    keep = sorted(_used_tensors(graph))
    new_t = {old: new for new, old in enumerate(keep)}
    renum = lambda ids: [new_t[i] if i >= 0 else i for i in ids] if ids is not None else None
    graph.tensors = [graph.tensors[i] for i in keep]
    graph.inputs, graph.outputs = renum(graph.inputs), renum(graph.outputs)
    for op in graph.operators:
        op.inputs, op.outputs, op.intermediates = renum(op.inputs), renum(op.outputs), renum(op.intermediates)

    used_b = sorted({0} | {t.buffer for t in graph.tensors} | {m.buffer for m in model.metadata or []})
    new_b = {old: new for new, old in enumerate(used_b)}
    model.buffers = [model.buffers[i] for i in used_b]
    for t in graph.tensors:
        t.buffer = new_b[t.buffer]
    for m in model.metadata or []:
        m.buffer = new_b[m.buffer]

    used_c = sorted({op.opcodeIndex for op in graph.operators})
    new_c = {old: new for new, old in enumerate(used_c)}
    model.operatorCodes = [model.operatorCodes[i] for i in used_c]
    for op in graph.operators:
        op.opcodeIndex = new_c[op.opcodeIndex]


def ffmpeg_rgb(path, vf=None, frame=None, size=256):
    """Decodes one picture (a PNG, or frame `frame` of a video) as size x size RGB uint8."""
    cmd = ["ffmpeg", "-v", "error", "-i", str(path)]
    filters = ([f"select=eq(n\\,{frame})"] if frame is not None else []) + ([vf] if vf else [])
    if filters:
        cmd += ["-vf", ",".join(filters)]
    cmd += ["-frames:v", "1", "-f", "rawvideo", "-pix_fmt", "rgb24", "-"]
    raw = subprocess.run(cmd, check=True, capture_output=True).stdout
    return np.frombuffer(raw, np.uint8).reshape(size, size, 3)


def real_input():
    """The reference crop if make_reference.py has made it, else a plain square crop of the demo."""
    if REAL_CROP.exists():
        return REAL_CROP.name, ffmpeg_rgb(REAL_CROP)
    return "cam01.mp4 frame 10, square crop", ffmpeg_rgb(
        DEMO_VIDEO, vf="crop=900:900:180:560,scale=256:256:flags=bilinear", frame=10)


def run(model_path, x, xnnpack=True):
    """All outputs by name; xnnpack=False uses TFLite's builtin kernels without the delegate."""
    resolver = OpResolverType.AUTO if xnnpack else OpResolverType.BUILTIN_WITHOUT_DEFAULT_DELEGATES
    it = Interpreter(model_path=str(model_path), experimental_op_resolver_type=resolver)
    it.allocate_tensors()
    it.set_tensor(it.get_input_details()[0]["index"], x)
    it.invoke()
    return {d["name"]: it.get_tensor(d["index"]).copy() for d in it.get_output_details()}


def verify(original, converted):
    rng = np.random.default_rng(0)
    name, rgb = real_input()
    inputs = [(f"random #{i}", rng.random((1, 256, 256, 3), dtype=np.float32)) for i in range(3)]
    inputs.append((f"real ({name}), [0,1]", (rgb[None].astype(np.float32) / 255.0)))
    worst = 0.0
    for (label, x), xnnpack in [(i, True) for i in inputs] + [(inputs[-1], False)]:
        a, b = run(original, x, xnnpack), run(converted, x, xnnpack)
        assert list(a) == list(b), f"outputs differ: {list(a)} vs {list(b)}"
        diffs = {k: float(np.max(np.abs(a[k] - b[k]))) for k in a}
        same = all(np.array_equal(a[k], b[k]) for k in a)
        worst = max(worst, *diffs.values())
        kernels = "XNNPACK" if xnnpack else "builtin kernels"
        print(f"{label}, {kernels}: {'bit-identical' if same else 'max abs diff ' + str(diffs)}")
    return worst


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--wheel", help="path to the mediapipe 0.10.14 wheel (default: pip download)")
    ap.add_argument("--out", default=str(REPO / "assets/pose/pose_landmark_full_fp32.tflite"))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        wheel = get_wheel(args.wheel, tmp)
        original = zipfile.ZipFile(wheel).read(MODEL_IN_WHEEL)
        if sha256(original) != MODEL_SHA256:
            sys.exit(f"{MODEL_IN_WHEEL}: sha256 {sha256(original)}, expected {MODEL_SHA256}")
        converted = fold_fp16(original)
        out = pathlib.Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(converted)
        print(f"wrote {out} ({len(converted)} bytes, sha256 {sha256(converted)})")
        original_path = pathlib.Path(tmp) / "pose_landmark_full.tflite"
        original_path.write_bytes(original)
        worst = verify(original_path, out)
    print(f"max abs difference over all outputs and inputs: {worst}")
    sys.exit(0 if worst == 0.0 else 1)


if __name__ == "__main__":
    main()
