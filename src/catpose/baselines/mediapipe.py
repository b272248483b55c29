"""The MediaPipe Objectron baseline: run Google's real-trained two-stage model, score it like catpose.

MediaPipe's legacy Objectron solution (mediapipe 0.10.21; models from the npm package
``@mediapipe/objectron``; ``make baseline-mediapipe`` builds its own venv ``.venv-mediapipe``)
runs in a subprocess — :mod:`catpose.baselines.mediapipe_runner`, a standalone script, with the
MediaPipe venv's python — and returns its nine 2D box landmarks per detection. This module lifts
them to a cuboid **with the frame's true intrinsics, the way catpose lifts keypoints**
(:func:`catpose.inference.pose.lift_keypoints`: EPnP-style lifting with the dimensions free, then
PnP against the lifted cuboid), as a height-1 box (``scale_source "none"``), so the evaluator's
ground-plane rescaling sets the metric scale. MediaPipe's own 3D landmarks are not used: they
assume its own focal length.

Landmark order: MediaPipe's ``BoxLandmark`` (centre, BACK_BOTTOM_LEFT, FRONT_BOTTOM_LEFT,
BACK_TOP_LEFT, FRONT_TOP_LEFT, BACK_BOTTOM_RIGHT, FRONT_BOTTOM_RIGHT, BACK_TOP_RIGHT,
FRONT_TOP_RIGHT; x right, y up, z front) is Objectron's, hence catpose's (``conventions.md``):
:data:`MEDIAPIPE_TO_CATPOSE` is the identity, derived from the names and checked by a test against
:data:`catpose.geometry.box.UNIT_KEYPOINTS`.

Frames: landmarks and ``keypoints_2d`` are pixels of the input image (pixel-corner model);
poses are computed in the OpenCV camera frame and written in the Objectron camera frame.
"""

from __future__ import annotations

import json
import logging
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from catpose.geometry.box import NUM_KEYPOINTS, UNIT_KEYPOINTS
from catpose.geometry.camera import Camera
from catpose.inference.pose import lift_keypoints
from catpose.structures import ObjectPose

log = logging.getLogger(__name__)

#: The runner script (run with the MediaPipe venv's python; imports nothing from catpose).
RUNNER = Path(__file__).with_name("mediapipe_runner.py")
RUNNER_FORMAT = "catpose-mediapipe-runner/1"
#: Default MediaPipe venv, relative to the repository root (``make baseline-mediapipe``).
DEFAULT_VENV = ".venv-mediapipe"
#: catpose category → MediaPipe Objectron model name.
CATEGORY_MODELS = {"shoe": "Shoe", "chair": "Chair", "cup": "Cup", "camera": "Camera"}

#: MediaPipe's ``BoxLandmark`` names, in MediaPipe's landmark order.
MEDIAPIPE_LANDMARK_NAMES = (
    "CENTER",
    "BACK_BOTTOM_LEFT",
    "FRONT_BOTTOM_LEFT",
    "BACK_TOP_LEFT",
    "FRONT_TOP_LEFT",
    "BACK_BOTTOM_RIGHT",
    "FRONT_BOTTOM_RIGHT",
    "BACK_TOP_RIGHT",
    "FRONT_TOP_RIGHT",
)


def _name_to_unit_corner(name: str) -> tuple[float, float, float]:
    """Unit-box position of a MediaPipe landmark name: LEFT/RIGHT = ∓x, BOTTOM/TOP = ∓y, BACK/FRONT = ∓z."""
    if name == "CENTER":
        return (0.0, 0.0, 0.0)
    z, y, x = name.split("_")
    return (
        {"LEFT": -0.5, "RIGHT": 0.5}[x],
        {"BOTTOM": -0.5, "TOP": 0.5}[y],
        {"BACK": -0.5, "FRONT": 0.5}[z],
    )


def _landmark_permutation() -> tuple[int, ...]:
    """perm[i] = MediaPipe landmark index of catpose keypoint i (matched by unit-box position)."""
    mp_pos = [_name_to_unit_corner(n) for n in MEDIAPIPE_LANDMARK_NAMES]
    return tuple(mp_pos.index(tuple(float(v) for v in UNIT_KEYPOINTS[i])) for i in range(NUM_KEYPOINTS))


#: ``catpose_keypoints = mediapipe_landmarks[MEDIAPIPE_TO_CATPOSE]`` (the identity, see above).
MEDIAPIPE_TO_CATPOSE = _landmark_permutation()


class MediaPipeError(Exception):
    """A problem running the MediaPipe baseline, meant for the user."""


@dataclass(frozen=True)
class RunnerDetection:
    """One MediaPipe detection.

    Attributes:
        landmarks_2d_px: (9, 2) MediaPipe's 2D landmarks in its own order, pixels of the image.
        score: the 2D detector's confidence (see the runner's docstring).
        score_source: ``"detector"``, ``"tracked"`` or ``"none"``.
    """

    landmarks_2d_px: np.ndarray
    score: float
    score_source: str = "detector"

    @property
    def keypoints_2d(self) -> np.ndarray:
        """(9, 2) the landmarks in catpose's keypoint order (pixels)."""
        return self.landmarks_2d_px[list(MEDIAPIPE_TO_CATPOSE)]


@dataclass(frozen=True)
class RunnerFrame:
    """One frame of the runner's output: its index in the frame list, size, time, detections."""

    index: int
    image_size: tuple[int, int]
    time_ms: float
    detections: tuple[RunnerDetection, ...] = ()


@dataclass(frozen=True)
class RunnerOutput:
    """The runner's output file: its header (settings, mediapipe version) and its frames."""

    header: dict
    frames: tuple[RunnerFrame, ...] = field(default=())


def _bad(path: Path, line: int, what: str) -> MediaPipeError:
    return MediaPipeError(f"{path}:{line}: {what}")


def _parse_detection(d, path: Path, n: int, j: int) -> RunnerDetection:
    where = f"objects[{j}]"
    if not isinstance(d, dict):
        raise _bad(path, n, f"field '{where}': expected an object")
    try:
        lm = np.asarray(d["landmarks_2d_px"], dtype=np.float64)
    except KeyError:
        raise _bad(path, n, f"field '{where}.landmarks_2d_px': missing") from None
    except (TypeError, ValueError):
        raise _bad(path, n, f"field '{where}.landmarks_2d_px': expected 9x2 numbers") from None
    if lm.shape != (NUM_KEYPOINTS, 2) or not np.all(np.isfinite(lm)):
        raise _bad(path, n, f"field '{where}.landmarks_2d_px': expected 9x2 finite numbers, got shape {lm.shape}")
    score = d.get("score")
    if not isinstance(score, (int, float)) or not np.isfinite(score):
        raise _bad(path, n, f"field '{where}.score': expected a number, got {score!r}")
    return RunnerDetection(lm, float(score), str(d.get("score_source", "detector")))


def read_runner_output(path: str | Path) -> RunnerOutput:
    """Parse the runner's JSONL (header line, then one line per frame); errors name file:line:field."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise MediaPipeError(f"{path}: cannot read the MediaPipe runner output ({exc.strerror})") from None
    rows = []
    for n, line in enumerate(lines, 1):
        if line.strip():
            try:
                rows.append((n, json.loads(line)))
            except json.JSONDecodeError as exc:
                raise _bad(path, n, f"invalid JSON: {exc}") from None
    if not rows or not isinstance(rows[0][1], dict) or rows[0][1].get("format") != RUNNER_FORMAT:
        raise MediaPipeError(f"{path}:1: field 'format': expected a header line with format {RUNNER_FORMAT!r}")
    frames = []
    for n, d in rows[1:]:
        if not isinstance(d, dict):
            raise _bad(path, n, "expected a JSON object")
        idx, size, t = d.get("index"), d.get("image_size"), d.get("time_ms")
        if not isinstance(idx, int):
            raise _bad(path, n, f"field 'index': expected an integer, got {idx!r}")
        if not (isinstance(size, list) and len(size) == 2 and all(isinstance(v, int) and v > 0 for v in size)):
            raise _bad(path, n, f"field 'image_size': expected [width, height] (positive integers), got {size!r}")
        if not isinstance(t, (int, float)) or not t >= 0:
            raise _bad(path, n, f"field 'time_ms': expected a number >= 0, got {t!r}")
        objs = d.get("objects")
        if not isinstance(objs, list):
            raise _bad(path, n, "field 'objects': expected a list")
        dets = tuple(_parse_detection(o, path, n, j) for j, o in enumerate(objs))
        frames.append(RunnerFrame(idx, (size[0], size[1]), float(t), dets))
    return RunnerOutput(rows[0][1], tuple(frames))


def landmarks_to_pose(
    landmarks_2d_px: np.ndarray, camera: Camera, category: str, score: float, pnp_method: str = "iterative"
) -> ObjectPose | None:
    """Lift MediaPipe's nine 2D landmarks to a height-1 cuboid with the frame's intrinsics.

    Args:
        landmarks_2d_px: (9, 2) landmarks in **MediaPipe's** order, pixels of ``camera``'s image.
        camera: the frame's true intrinsics.
        category: catpose category written on the pose.
        score: detection confidence.
        pnp_method: refinement solver of :func:`~catpose.inference.pose.lift_keypoints`.

    Returns:
        The pose (OpenCV camera frame, height 1, ``scale_source "none"``; ``keypoints_2d`` the
        lifted box reprojected), or None when lifting fails (degenerate landmarks).
    """
    lm = np.asarray(landmarks_2d_px, dtype=np.float64)
    if lm.shape != (NUM_KEYPOINTS, 2):
        raise ValueError(f"landmarks_to_pose: expected landmarks (9, 2), got {lm.shape}")
    kp = lm[list(MEDIAPIPE_TO_CATPOSE)]
    sol = lift_keypoints(kp, np.arange(NUM_KEYPOINTS), camera, method=pnp_method)
    if sol is None:
        return None
    kp3 = sol.keypoints_3d_cv
    return ObjectPose(
        category=category,
        score=float(score),
        rotation_cv=sol.rotation_cv,
        translation_cv=sol.translation_cv,
        dims=sol.dims,
        scale=sol.dims.copy(),
        keypoints_2d=camera.project(kp3),
        keypoints_3d_cv=kp3,
        scale_source="none",
    )


def find_python(venv: str | Path | None = None) -> Path:
    """The MediaPipe venv's python, with a clear error when the venv is missing.

    ``venv``: the venv folder; default ``$CATPOSE_MEDIAPIPE_VENV`` or ``.venv-mediapipe`` in the
    current folder, then in the repository root (next to ``src/``).
    """
    if venv is None and os.environ.get("CATPOSE_MEDIAPIPE_VENV"):
        venv = os.environ["CATPOSE_MEDIAPIPE_VENV"]
    candidates = [Path(venv)] if venv is not None else [
        Path.cwd() / DEFAULT_VENV, Path(__file__).resolve().parents[3] / DEFAULT_VENV,
    ]
    for c in candidates:
        py = c / "bin" / "python"
        if py.exists():
            return py
    raise MediaPipeError(
        f"no MediaPipe virtual environment at {' or '.join(str(c) for c in candidates)}: "
        "build it with `make baseline-mediapipe` (mediapipe 0.10.21 and the Objectron models from "
        "npm), or pass --venv DIR / set CATPOSE_MEDIAPIPE_VENV"
    )


def run_runner(
    frame_list: list[dict], out_jsonl: Path, model: str, *, python: Path, mode: str = "static",
    min_detection_confidence: float = 0.5, min_tracking_confidence: float = 0.99,
    max_num_objects: int = 5, progress: bool = False,
) -> RunnerOutput:
    """Run the runner script on ``frame_list`` ([{"index", "path", "sequence"}]) and parse its output."""
    if model not in CATEGORY_MODELS.values():
        raise MediaPipeError(f"unknown MediaPipe model {model!r}; expected one of {', '.join(CATEGORY_MODELS.values())}")
    out_jsonl = Path(out_jsonl)
    out_jsonl.parent.mkdir(parents=True, exist_ok=True)
    list_path = out_jsonl.with_name(out_jsonl.stem + "_frames.jsonl")
    with list_path.open("w", encoding="utf-8") as f:
        for fr in frame_list:
            f.write(json.dumps(fr) + "\n")
    cmd = [
        str(python), "-I", str(RUNNER), "--frames", str(list_path), "--out", str(out_jsonl), "--model", model,
        "--mode", mode, "--min-detection-confidence", str(min_detection_confidence),
        "--min-tracking-confidence", str(min_tracking_confidence), "--max-num-objects", str(max_num_objects),
    ]
    env = {**os.environ, "GLOG_minloglevel": "2", "TF_CPP_MIN_LOG_LEVEL": "2"}
    env.pop("PYTHONPATH", None)  # the runner must not see catpose (or its numpy); -I ignores it too
    log.info("running MediaPipe Objectron %s (%s) on %d frame(s) with %s", model, mode, len(frame_list), python)
    try:
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    except OSError as exc:
        raise MediaPipeError(f"{python}: cannot run the MediaPipe venv's python ({exc.strerror})") from None
    if proc.returncode != 0:
        tail = "\n".join(proc.stderr.strip().splitlines()[-5:])
        raise MediaPipeError(f"the MediaPipe runner failed (exit {proc.returncode}):\n{tail}")
    out = read_runner_output(out_jsonl)
    if len(out.frames) != len(frame_list):
        raise MediaPipeError(f"{out_jsonl}: {len(out.frames)} frame(s) for {len(frame_list)} given")
    return out


@dataclass(frozen=True)
class InputFrame:
    """A frame to run on: its key, intrinsics, and either an image file or pixels.

    ``camera`` is in pixels of the image; ``image`` (H, W, 3) uint8 RGB when the frame has no file.
    """

    sequence_id: str
    frame_id: int
    camera: Camera
    path: Path | None = None
    image: np.ndarray | None = None
    category: str | None = None


@dataclass(frozen=True)
class BaselineResult:
    """What :func:`run_baseline` wrote and measured (times in ms per frame)."""

    predictions: Path
    num_frames: int
    num_objects: int
    mediapipe_ms_mean: float
    mediapipe_ms_median: float
    lifting_ms_mean: float
    failed_lifts: int

    def to_json(self) -> dict:
        return {k: (str(v) if isinstance(v, Path) else v) for k, v in self.__dict__.items()}


def _write_png(path: Path, image_rgb: np.ndarray) -> None:
    import cv2

    if not cv2.imwrite(str(path), np.ascontiguousarray(image_rgb[:, :, ::-1]), [cv2.IMWRITE_PNG_COMPRESSION, 1]):
        raise MediaPipeError(f"{path}: cannot write a temporary frame")


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def run_baseline(
    frames: Iterator[InputFrame], category: str, out: str | Path, *, python: Path, mode: str = "static",
    min_detection_confidence: float = 0.5, pnp_method: str = "iterative",
) -> BaselineResult:
    """Run MediaPipe on ``frames``, lift its landmarks, write the evaluator's predictions.

    Writes ``OUT/predictions.jsonl`` (docs/formats.md; relative height-1 boxes), ``OUT/timing.csv``
    (per frame: MediaPipe ms, lifting ms, detections), ``OUT/summary.json`` and the runner's raw
    output ``OUT/mediapipe_raw.jsonl``. Frames without a file are written as PNGs to a temporary
    folder for the runner. In ``tracking`` mode frames must come in video order.
    """
    from catpose.evaluation.formats import FrameRecord, frame_record_from_poses, write_jsonl

    if category not in CATEGORY_MODELS:
        raise MediaPipeError(
            f"--category {category!r}: MediaPipe Objectron has models for {', '.join(CATEGORY_MODELS)} only"
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    metas: list[InputFrame] = []
    with tempfile.TemporaryDirectory(prefix="catpose-mediapipe-") as tmp:
        frame_list = []
        for i, fr in enumerate(frames):
            path = fr.path
            if path is None:
                if fr.image is None:
                    raise MediaPipeError(f"frame {fr.sequence_id}/{fr.frame_id}: neither an image file nor pixels")
                path = Path(tmp) / f"{i:07d}.png"
                _write_png(path, fr.image)
            metas.append(InputFrame(fr.sequence_id, fr.frame_id, fr.camera, category=fr.category))
            frame_list.append({"index": i, "path": str(Path(path).resolve()), "sequence": fr.sequence_id})
        if not frame_list:
            raise MediaPipeError("no frames to run on")
        raw = run_runner(
            frame_list, out / "mediapipe_raw.jsonl", CATEGORY_MODELS[category], python=python, mode=mode,
            min_detection_confidence=min_detection_confidence,
        )
    records, timing, n_obj, failed = [], ["sequence_id,frame_id,mediapipe_ms,lifting_ms,detections,poses"], 0, 0
    lift_ms = []
    for meta, rf in zip(metas, raw.frames, strict=True):
        if rf.image_size != meta.camera.size:
            raise MediaPipeError(
                f"frame {meta.sequence_id}/{meta.frame_id}: the runner saw a {rf.image_size[0]}x"
                f"{rf.image_size[1]} image but its intrinsics are for {meta.camera.width}x{meta.camera.height}"
            )
        t0 = time.perf_counter()
        poses = []
        for det in rf.detections:
            pose = landmarks_to_pose(det.landmarks_2d_px, meta.camera, category, det.score, pnp_method)
            if pose is None:
                failed += 1
            else:
                poses.append(pose)
        lift_ms.append((time.perf_counter() - t0) * 1000.0)
        n_obj += len(poses)
        rec = FrameRecord(meta.sequence_id, meta.frame_id, (), meta.camera, None, meta.category or category)
        records.append(frame_record_from_poses(rec, poses))
        timing.append(f"{meta.sequence_id},{meta.frame_id},{rf.time_ms:.3f},{lift_ms[-1]:.3f},"
                      f"{len(rf.detections)},{len(poses)}")
    pred = out / "predictions.jsonl"
    tmp_pred = out / "predictions.jsonl.tmp"
    write_jsonl(tmp_pred, records)
    os.replace(tmp_pred, pred)
    _atomic_write(out / "timing.csv", "\n".join(timing) + "\n")
    mp_ms = [f.time_ms for f in raw.frames]
    result = BaselineResult(
        predictions=pred, num_frames=len(records), num_objects=n_obj,
        mediapipe_ms_mean=round(statistics.fmean(mp_ms), 3),
        mediapipe_ms_median=round(statistics.median(mp_ms), 3),
        lifting_ms_mean=round(statistics.fmean(lift_ms), 3), failed_lifts=failed,
    )
    summary = {**result.to_json(), "category": category, "mode": mode, "runner": raw.header,
               "python": str(python), "platform": sys.platform}
    _atomic_write(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    return result
