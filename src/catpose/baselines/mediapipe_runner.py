"""Run MediaPipe's legacy Objectron solution on a list of images; write its 2D landmarks as JSONL.

This file is a **standalone script** run with the python of the MediaPipe virtual environment
(``make baseline-mediapipe`` builds ``.venv-mediapipe``), never imported into catpose's own
environment: mediapipe 0.10.21 pins numpy<2 and protobuf<5. It imports nothing from catpose; the
catpose side (:mod:`catpose.baselines.mediapipe`) hands it a frame list and lifts the landmarks.

Input (``--frames LIST``): JSON Lines, one frame per line, in processing order::

    {"index": 0, "path": "/abs/frame.png", "sequence": "cup/batch-0/3"}

``sequence`` matters in ``--mode tracking``: the graph is rebuilt (tracking reset) whenever it
changes. Output (``--out OUT``, written atomically): a header line, then one line per frame in
input order::

    {"format": "catpose-mediapipe-runner/1", "mediapipe_version": "0.10.21", "model": "Cup",
     "mode": "static", "min_detection_confidence": 0.5, "min_tracking_confidence": 0.99}
    {"index": 0, "image_size": [W, H], "time_ms": 31.2,
     "objects": [{"landmarks_2d_px": [[u, v] x 9], "score": 0.83, "score_source": "detector"}]}

``landmarks_2d_px``: MediaPipe's nine 2D box landmarks (``BoxLandmark`` order: centre, then
back/front bottom/top left/right corners) in **pixels of the image**: ``u = x·W``, ``v = y·H``
from MediaPipe's normalised ``x, y``, which span the image's full extent (0 = left/top edge) —
the pixel-corner model catpose's ``Camera`` uses (``resized``, ``flipped_horizontally``
``u ↦ W − u``). MediaPipe's own 3D landmarks are not
written: they assume its own focal length. ``score``: the 2D detector's confidence of the
detection whose box overlaps the landmarks most (``score_source: "detector"``); in tracking mode
a tracked object without a detection this frame keeps the score of the object it overlaps most
in the previous frame (``"tracked"``), else ``min_detection_confidence`` (``"none"``).
``time_ms``: wall time of MediaPipe's ``process`` on the frame (image decoding excluded).

Exit status: 0 on success, 2 on bad input or a missing/incomplete MediaPipe install (message on
stderr, one line, naming the file).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

# This script lives next to catpose's ``mediapipe.py``; Python puts the script's folder first on
# sys.path, where that file would shadow the real ``mediapipe`` package. Drop the folder (catpose
# runs the script with ``python -I``, which does the same on Python >= 3.11).
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE]

FORMAT = "catpose-mediapipe-runner/1"
MODELS = ("Shoe", "Chair", "Cup", "Camera")
NUM_LANDMARKS = 9
#: Minimum IoU between a detector box and an object's landmark box to take the detector's score.
MATCH_IOU = 0.1


class RunnerError(Exception):
    """A problem meant for the user (bad frame list, unreadable image, no mediapipe)."""


def landmarks_to_pixels(landmarks_xy, width: int, height: int) -> list[list[float]]:
    """MediaPipe normalised landmarks [(x, y)] → pixels (pixel-corner model: 0 = left/top edge)."""
    return [[float(x) * width, float(y) * height] for x, y in landmarks_xy]


def box_of(points) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) of 2D points."""
    xs = [p[0] for p in points]
    ys = [p[1] for p in points]
    return min(xs), min(ys), max(xs), max(ys)


def iou_2d(a, b) -> float:
    """IoU of two (x0, y0, x1, y1) boxes."""
    iw = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    ih = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = iw * ih
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def assign_scores(objects_px, detections, previous, default: float) -> list[tuple[float, str]]:
    """(score, source) of each object: best-overlapping detection, else previous frame, else default.

    Args:
        objects_px: per object, its 9 landmarks in pixels.
        detections: [(score, (x0, y0, x1, y1) pixels)] of the 2D detector on this frame.
        previous: [(score, (x0, y0, x1, y1))] of the previous frame's objects (tracking), or [].
        default: score when neither overlaps (``min_detection_confidence``).
    """
    out = []
    for pts in objects_px:
        box = box_of(pts[1:])
        best = max(detections, key=lambda d: iou_2d(box, d[1]), default=None)
        if best is not None and iou_2d(box, best[1]) >= MATCH_IOU:
            out.append((float(best[0]), "detector"))
            continue
        prev = max(previous, key=lambda d: iou_2d(box, d[1]), default=None)
        if prev is not None and iou_2d(box, prev[1]) >= MATCH_IOU:
            out.append((float(prev[0]), "tracked"))
            continue
        out.append((float(default), "none"))
    return out


def frame_line(index: int, width: int, height: int, time_ms: float, objects_px, scores) -> dict:
    """One output line (see the module docstring)."""
    return {
        "index": int(index),
        "image_size": [int(width), int(height)],
        "time_ms": round(float(time_ms), 3),
        "objects": [
            {
                "landmarks_2d_px": [[round(u, 3), round(v, 3)] for u, v in pts],
                "score": round(s, 6),
                "score_source": src,
            }
            for pts, (s, src) in zip(objects_px, scores, strict=True)
        ],
    }


def read_frame_list(path: str) -> list[dict]:
    """Parse ``--frames``: [{"index", "path", "sequence"}] with a clear error for bad lines."""
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError as exc:
        raise RunnerError(f"{path}: cannot read the frame list ({exc.strerror})") from None
    frames = []
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            d = json.loads(line)
        except json.JSONDecodeError as exc:
            raise RunnerError(f"{path}:{n}: invalid JSON: {exc}") from None
        if not isinstance(d, dict) or not isinstance(d.get("index"), int):
            raise RunnerError(f"{path}:{n}: field 'index': expected an integer")
        if not isinstance(d.get("path"), str):
            raise RunnerError(f"{path}:{n}: field 'path': expected a string (an image file)")
        frames.append({"index": d["index"], "path": d["path"], "sequence": str(d.get("sequence", ""))})
    return frames


class _Objectron:
    """MediaPipe's Objectron graph, also exposing the 2D detector's ``detections`` stream.

    Same side inputs and calculator options as ``mediapipe.solutions.objectron.Objectron`` (the
    camera options are irrelevant here: its 3D output is not used).
    """

    def __init__(self, model: str, tracking: bool, max_num_objects: int, min_det: float, min_track: float):
        import mediapipe as mp
        from mediapipe.framework import calculator_pb2
        from mediapipe.python.solution_base import PacketDataType, SolutionBase
        from mediapipe.python.solutions import objectron as mp_objectron

        root = os.path.dirname(mp.__file__)
        spec = mp_objectron._MODEL_DICT[model]
        for rel in (spec.model_path, "mediapipe/modules/objectron/object_detection_ssd_mobilenetv2_oidv4_fp16.tflite"):
            full = os.path.join(os.path.dirname(root), rel)
            if not os.path.isfile(full):
                raise RunnerError(
                    f"{full}: missing; the MediaPipe venv is incomplete (run `make baseline-mediapipe`)"
                )
        graph = calculator_pb2.CalculatorGraphConfig()
        with open(os.path.join(os.path.dirname(root), mp_objectron._BINARYPB_FILE_PATH), "rb") as f:
            graph.ParseFromString(f.read())
        graph.output_stream.append("DETECTIONS:detections")
        self._solution = SolutionBase(
            graph_config=graph,
            side_inputs={
                "box_landmark_model_path": spec.model_path,
                "allowed_labels": spec.label_name,
                "max_num_objects": max_num_objects,
                "use_prev_landmarks": tracking,
            },
            calculator_params={
                "objectdetectionoidv4subgraph__TensorsToDetectionsCalculator.min_score_thresh": min_det,
                "boxlandmarksubgraph__ThresholdingCalculator.threshold": min_track,
            },
            outputs=["detected_objects", "detections"],
            stream_type_hints={"detections": PacketDataType.PROTO_LIST},
        )

    def process(self, image_rgb):
        """(objects [[(x, y)] x 9 normalised], detections [(score, (x0, y0, x1, y1) normalised)])."""
        res = self._solution.process({"image": image_rgb})
        objects = []
        if res.detected_objects is not None:
            for ann in res.detected_objects.annotations:
                objects.append([(k.point_2d.x, k.point_2d.y) for k in ann.keypoints])
        dets = []
        for d in res.detections or ():
            b = d.location_data.relative_bounding_box
            dets.append((max(d.score, default=0.0), (b.xmin, b.ymin, b.xmin + b.width, b.ymin + b.height)))
        return objects, dets

    def close(self) -> None:
        self._solution.close()


def run(args: argparse.Namespace) -> int:
    frames = read_frame_list(args.frames)
    try:
        import cv2
        import mediapipe as mp
    except ImportError as exc:
        raise RunnerError(
            f"{sys.executable}: cannot import mediapipe/cv2 ({exc}); run this script with the "
            "MediaPipe venv's python (`make baseline-mediapipe` builds .venv-mediapipe)"
        ) from None
    tracking = args.mode == "tracking"
    lines = [{
        "format": FORMAT, "mediapipe_version": mp.__version__, "model": args.model, "mode": args.mode,
        "min_detection_confidence": args.min_detection_confidence,
        "min_tracking_confidence": args.min_tracking_confidence,
    }]
    graph, sequence, previous = None, None, []
    try:
        for fr in frames:
            if graph is None or (tracking and fr["sequence"] != sequence):
                if graph is not None:
                    graph.close()
                graph = _Objectron(args.model, tracking, args.max_num_objects,
                                   args.min_detection_confidence, args.min_tracking_confidence)
                sequence, previous = fr["sequence"], []
            bgr = cv2.imread(fr["path"], cv2.IMREAD_COLOR)
            if bgr is None:
                raise RunnerError(f"{fr['path']}: cannot read this image (frame index {fr['index']})")
            rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
            h, w = rgb.shape[:2]
            t0 = time.perf_counter()
            objects, dets = graph.process(rgb)
            dt_ms = (time.perf_counter() - t0) * 1000.0
            objects_px = [landmarks_to_pixels(o, w, h) for o in objects if len(o) == NUM_LANDMARKS]
            dets_px = [(s, (b[0] * w, b[1] * h, b[2] * w, b[3] * h)) for s, b in dets]
            scores = assign_scores(objects_px, dets_px, previous if tracking else [],
                                   args.min_detection_confidence)
            previous = [(s, box_of(p[1:])) for p, (s, _) in zip(objects_px, scores, strict=True)]
            lines.append(frame_line(fr["index"], w, h, dt_ms, objects_px, scores))
            if args.progress:
                print(f"{len(lines) - 1}/{len(frames)}", file=sys.stderr, flush=True)
    finally:
        if graph is not None:
            graph.close()
    tmp = args.out + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        for line in lines:
            f.write(json.dumps(line, separators=(",", ":")) + "\n")
    os.replace(tmp, args.out)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", required=True, help="JSON Lines frame list (index, path, sequence)")
    p.add_argument("--out", required=True, help="output JSON Lines file")
    p.add_argument("--model", choices=MODELS, required=True, help="MediaPipe Objectron model")
    p.add_argument("--mode", choices=("static", "tracking"), default="static",
                   help="static: detector on every frame; tracking: MediaPipe's landmark tracking")
    p.add_argument("--max-num-objects", type=int, default=5)
    p.add_argument("--min-detection-confidence", type=float, default=0.5)
    p.add_argument("--min-tracking-confidence", type=float, default=0.99)
    p.add_argument("--progress", action="store_true", help="print i/N per frame on stderr")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return run(args)
    except RunnerError as exc:
        print(f"mediapipe_runner: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
