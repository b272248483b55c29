"""The evaluation file format: JSON Lines, one frame per line (see ``docs/formats.md``).

Ground-truth and prediction files share one schema. A line holds a frame::

    {"sequence_id": "cup/batch-3/12", "frame_id": 40, "category": "cup",
     "intrinsics": {"fx": 520.0, "fy": 520.0, "cx": 240.0, "cy": 320.0},
     "image_size": [480, 640],
     "plane": {"center": [x, y, z], "normal": [x, y, z]},
     "objects": [{"category": "cup", "keypoints_2d": [[u, v] x 9],
                  "keypoints_3d": [[x, y, z] x 9], "scale": [sx, sy, sz],
                  "visibility": 0.9, "symmetric": true}]}

Units and frames:

- ``intrinsics`` are OpenCV pinhole intrinsics in pixels of the **portrait** image
  (``image_size`` = [width, height]).
- ``keypoints_2d`` are pixels of that image (u along columns, v along rows), keypoint 0 the
  box centre, 1..8 the corners in Objectron order.
- ``keypoints_3d`` and ``plane`` are in the **Objectron camera frame** (objects in front have
  z < 0), metres. Predictions may give ``keypoints_3d`` up to scale (``scale_source = "none"``);
  the evaluator rescales them (ground plane by default).
- Prediction objects carry ``score`` (confidence, used by the ranked AP).

Fields not listed here (e.g. a prediction line's ``file``, an object's ``subclass``) are
accepted and ignored. A ground-truth box must have positive volume.

Readers reject a malformed line with ``ValueError("FILE:LINE: field 'objects[2].keypoints_2d':
expected 9x2 numbers, got ...")``.
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from catpose.geometry.box import NUM_KEYPOINTS
from catpose.geometry.camera import Camera, cv_to_gl
from catpose.structures import ObjectPose, Plane, Sample

log = logging.getLogger(__name__)

RecordKind = Literal["gt", "pred"]

#: Values allowed in ``objects[i].scale_source`` (see :data:`catpose.structures.ScaleSource`).
SCALE_SOURCES = ("none", "object_height", "ground_plane", "ground_truth")


class FieldError(ValueError):
    """A record field is missing or malformed; ``field`` is its path (``objects[2].score``)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"field {field!r}: {message}")
        self.field = field
        self.detail = message


def _short(value: Any, limit: int = 80) -> str:
    text = json.dumps(value) if not isinstance(value, str) else repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _require(d: dict, key: str, path: str, why: str = "") -> Any:
    if key not in d:
        suffix = f" ({why})" if why else ""
        raise FieldError(path + key, f"missing{suffix}")
    return d[key]


def _matrix(value: Any, rows: int, cols: int, field: str) -> np.ndarray:
    """Parse a ``rows x cols`` list of finite numbers (a flat list of rows*cols also accepted)."""
    expected = f"expected {rows}x{cols} numbers" if rows > 1 else f"expected {cols} numbers"
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise FieldError(field, f"{expected}, got {_short(value)}") from None
    if arr.shape == (rows * cols,) and rows > 1:
        arr = arr.reshape(rows, cols)
    want = (rows, cols) if rows > 1 else (cols,)
    if arr.shape != want:
        raise FieldError(field, f"{expected}, got shape {arr.shape}: {_short(value)}")
    if not np.all(np.isfinite(arr)):
        raise FieldError(field, f"{expected}, got non-finite values: {_short(value)}")
    return arr


def _number(value: Any, field: str, lo: float | None = None, hi: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise FieldError(field, f"expected a finite number, got {_short(value)}")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise FieldError(field, f"expected a number in [{lo}, {hi}], got {value}")
    return float(value)


def _string(value: Any, field: str) -> str:
    if not isinstance(value, str):
        raise FieldError(field, f"expected a string, got {_short(value)}")
    return value


def box_problem(keypoints_3d: np.ndarray) -> str | None:
    """Why a box given by its 9 keypoints cannot be evaluated, or None if it can.

    A box must have finite keypoints and a volume ``|det(v2−v1, v3−v1, v5−v1)|`` (the
    official formula) above ``1e-9`` of the cube of its longest edge from corner 1.
    """
    kp = np.asarray(keypoints_3d, dtype=np.float64)
    if not np.all(np.isfinite(kp)):
        return "expected finite numbers, got non-finite values"
    edges = kp[[2, 3, 5]] - kp[1]
    volume = abs(float(np.linalg.det(edges)))
    longest = float(np.max(np.linalg.norm(edges, axis=1)))
    if not volume > 1e-9 * longest**3 or longest == 0.0:
        return f"expected a box of positive volume, got volume {volume:.3g} (degenerate corners)"
    return None


@dataclass(frozen=True, eq=False)
class ObjectRecord:
    """One object (ground truth or prediction) of one frame.

    Attributes:
        category: category name (``"cup"``).
        keypoints_2d: (9, 2) pixels of the frame's image; 0 = centre, 1..8 corners.
        keypoints_3d: (9, 3) Objectron camera frame (z < 0 in front). Metres for ground
            truth; predictions may be up to scale (see ``scale_source``).
        scale: (3,) side lengths [sx, sy, sz] in the units of ``keypoints_3d`` (required for
            ground truth; optional for predictions).
        visibility: fraction visible in [0, 1] (ground truth; Objectron ``object/visibility``).
        symmetric: ground truth: whether the object is rotationally symmetric about its up axis
            (``False`` for a mug); None (not given): the evaluator's symmetric categories decide.
        score: detection confidence (required for predictions, None for ground truth).
        scale_source: for predictions, which cue fixed the metric scale (``"none"`` = relative).
    """

    category: str
    keypoints_2d: np.ndarray
    keypoints_3d: np.ndarray
    scale: np.ndarray | None = None
    visibility: float = 1.0
    symmetric: bool | None = None
    score: float | None = None
    scale_source: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "keypoints_2d", _matrix(self.keypoints_2d, NUM_KEYPOINTS, 2, "keypoints_2d")
        )
        object.__setattr__(
            self, "keypoints_3d", _matrix(self.keypoints_3d, NUM_KEYPOINTS, 3, "keypoints_3d")
        )
        if self.scale is not None:
            object.__setattr__(self, "scale", _matrix(self.scale, 1, 3, "scale"))

    def to_json(self) -> dict:
        out: dict[str, Any] = {
            "category": self.category,
            "keypoints_2d": np.round(self.keypoints_2d, 4).tolist(),
            "keypoints_3d": np.round(self.keypoints_3d, 7).tolist(),
        }
        if self.scale is not None:
            out["scale"] = np.round(self.scale, 7).tolist()
        if self.score is None:
            out["visibility"] = float(self.visibility)
        else:
            out["score"] = float(self.score)
        if self.symmetric is not None:
            out["symmetric"] = bool(self.symmetric)
        if self.scale_source is not None:
            out["scale_source"] = self.scale_source
        return out

    @classmethod
    def from_json(cls, d: Any, kind: RecordKind = "gt", path: str = "") -> ObjectRecord:
        """Parse one object; errors name the field as ``{path}keypoints_2d`` etc."""
        if not isinstance(d, dict):
            raise FieldError(path.rstrip("."), f"expected an object, got {_short(d)}")
        category = _string(_require(d, "category", path), path + "category")
        kp2 = _matrix(_require(d, "keypoints_2d", path), NUM_KEYPOINTS, 2, path + "keypoints_2d")
        kp3 = _matrix(_require(d, "keypoints_3d", path), NUM_KEYPOINTS, 3, path + "keypoints_3d")
        if kind == "gt":
            scale = _matrix(
                _require(d, "scale", path, "required in ground-truth files"), 1, 3, path + "scale"
            )
        else:
            scale = (
                _matrix(d["scale"], 1, 3, path + "scale") if d.get("scale") is not None else None
            )
        if scale is not None and np.any(scale <= 0):
            raise FieldError(path + "scale", f"expected 3 positive numbers, got {scale.tolist()}")
        if kind == "gt":
            problem = box_problem(kp3)
            if problem:
                raise FieldError(path + "keypoints_3d", problem)
        visibility = _number(d.get("visibility", 1.0), path + "visibility", 0.0, 1.0)
        symmetric = d.get("symmetric")
        if symmetric is not None and not isinstance(symmetric, bool):
            raise FieldError(path + "symmetric", f"expected true/false, got {_short(symmetric)}")
        score = None
        if kind == "pred":
            score = _number(
                _require(d, "score", path, "required in prediction files"), path + "score"
            )
        source = d.get("scale_source")
        if source is not None and source not in SCALE_SOURCES:
            raise FieldError(
                path + "scale_source",
                f"expected one of {list(SCALE_SOURCES)}, got {_short(source)}",
            )
        return cls(category, kp2, kp3, scale, visibility, symmetric, score, source)


@dataclass(frozen=True, eq=False)
class FrameRecord:
    """One frame of a ground-truth or prediction file.

    Attributes:
        sequence_id: sequence name (``"cup/batch-3/12"``); with ``frame_id`` the frame's key.
        frame_id: frame index within the sequence.
        objects: the frame's objects.
        camera: portrait OpenCV intrinsics and image size (required for ground truth;
            optional in prediction files, where the ground truth's is used).
        plane: ground plane in the Objectron camera frame, or None.
        category: the frame's category (Objectron frames show one category), or None.
    """

    sequence_id: str
    frame_id: int
    objects: tuple[ObjectRecord, ...] = ()
    camera: Camera | None = None
    plane: Plane | None = None
    category: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "objects", tuple(self.objects))

    @property
    def key(self) -> tuple[str, int]:
        """(sequence_id, frame_id): how ground truth and predictions are paired."""
        return self.sequence_id, self.frame_id

    def to_json(self) -> dict:
        out: dict[str, Any] = {"sequence_id": self.sequence_id, "frame_id": int(self.frame_id)}
        if self.category is not None:
            out["category"] = self.category
        if self.camera is not None:
            c = self.camera
            out["intrinsics"] = {"fx": c.fx, "fy": c.fy, "cx": c.cx, "cy": c.cy}
            out["image_size"] = [c.width, c.height]
        out["plane"] = (
            None
            if self.plane is None
            else {
                "center": np.round(self.plane.center_gl, 7).tolist(),
                "normal": np.round(self.plane.normal_gl, 7).tolist(),
            }
        )
        out["objects"] = [o.to_json() for o in self.objects]
        return out

    @classmethod
    def from_json(cls, d: Any, kind: RecordKind = "gt") -> FrameRecord:
        """Parse one frame (``kind`` = ``"gt"`` or ``"pred"``); raises :class:`FieldError`."""
        if not isinstance(d, dict):
            raise FieldError("<line>", f"expected a JSON object, got {_short(d)}")
        seq = _string(_require(d, "sequence_id", ""), "sequence_id")
        fid = _require(d, "frame_id", "")
        if isinstance(fid, bool) or not isinstance(fid, int):
            raise FieldError("frame_id", f"expected an integer, got {_short(fid)}")
        category = d.get("category")
        if category is not None:
            category = _string(category, "category")
        camera = _parse_camera(d, kind)
        plane = _parse_plane(d.get("plane"))
        objs = _require(d, "objects", "")
        if not isinstance(objs, list):
            raise FieldError("objects", f"expected a list, got {_short(objs)}")
        objects = tuple(
            ObjectRecord.from_json(o, kind, f"objects[{i}].") for i, o in enumerate(objs)
        )
        return cls(seq, fid, objects, camera, plane, category)


def _parse_camera(d: dict, kind: RecordKind) -> Camera | None:
    if kind == "pred" and "intrinsics" not in d and "image_size" not in d:
        return None
    why = (
        "required in ground-truth files"
        if kind == "gt"
        else "intrinsics and image_size go together"
    )
    intr = _require(d, "intrinsics", "", why)
    size = _require(d, "image_size", "", why)
    if not isinstance(intr, dict):
        raise FieldError("intrinsics", f"expected {{fx, fy, cx, cy}}, got {_short(intr)}")
    vals = {
        k: _number(_require(intr, k, "intrinsics."), f"intrinsics.{k}")
        for k in ("fx", "fy", "cx", "cy")
    }
    if (
        not isinstance(size, list)
        or len(size) != 2
        or not all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in size)
    ):
        raise FieldError(
            "image_size", f"expected [width, height] positive integers, got {_short(size)}"
        )
    try:
        return Camera(vals["fx"], vals["fy"], vals["cx"], vals["cy"], size[0], size[1])
    except ValueError as exc:
        raise FieldError("intrinsics", str(exc)) from None


def _parse_plane(p: Any) -> Plane | None:
    if p is None:
        return None
    if not isinstance(p, dict):
        raise FieldError("plane", f"expected {{center, normal}} or null, got {_short(p)}")
    center = _matrix(_require(p, "center", "plane."), 1, 3, "plane.center")
    normal = _matrix(_require(p, "normal", "plane."), 1, 3, "plane.normal")
    if np.linalg.norm(normal) < 1e-9:
        raise FieldError("plane.normal", f"expected a non-zero vector, got {normal.tolist()}")
    return Plane(center, normal)


def parse_lines(lines: Iterable[str], source: str, kind: RecordKind = "gt") -> list[FrameRecord]:
    """Parse JSON Lines text; errors read ``"{source}:{line}: ..."``. Blank lines are skipped."""
    records: list[FrameRecord] = []
    seen: dict[tuple[str, int], int] = {}
    for lineno, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            data = json.loads(line)
        except json.JSONDecodeError as exc:
            raise ValueError(
                f"{source}:{lineno}: invalid JSON: {exc.msg} (column {exc.colno})"
            ) from None
        try:
            rec = FrameRecord.from_json(data, kind)
        except FieldError as exc:
            raise ValueError(f"{source}:{lineno}: {exc}") from None
        if rec.key in seen:
            raise ValueError(
                f"{source}:{lineno}: frame {rec.key} already given on line {seen[rec.key]}"
            )
        seen[rec.key] = lineno
        records.append(rec)
    return records


def read_jsonl(path: str | Path, kind: RecordKind = "gt") -> list[FrameRecord]:
    """Read a ground-truth (``kind="gt"``) or prediction (``kind="pred"``) file.

    A prediction file without any frame, or without any object, is read (it is a valid
    "detected nothing") but logs a warning naming the file: it usually means a wrong path or
    a failed predictor run.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    with path.open(encoding="utf-8") as f:
        records = parse_lines(f, str(path), kind)
    if kind == "pred":
        if not records:
            log.warning(
                "%s: the prediction file is empty (no frames): every ground-truth instance "
                "counts as missed",
                path,
            )
        elif not any(r.objects for r in records):
            log.warning(
                "%s: the prediction file has %d frames but no predicted object: every "
                "ground-truth instance counts as missed",
                path,
                len(records),
            )
    return records


def write_jsonl(path: str | Path, records: Iterable[FrameRecord]) -> int:
    """Write frames as JSON Lines (parent folders created); returns the number written."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    n = 0
    with path.open("w", encoding="utf-8") as f:
        for rec in records:
            f.write(json.dumps(rec.to_json(), separators=(",", ":")) + "\n")
            n += 1
    return n


def frame_record_from_sample(sample: Sample) -> FrameRecord:
    """A ground-truth record from a :class:`~catpose.structures.Sample`.

    ``keypoints_3d`` = the annotation's ``keypoints_3d_gl`` (Objectron camera frame, metres);
    ``keypoints_2d`` = its pixel keypoints; the frame's category is that of its first object.
    ``symmetric`` is always written, as the annotation says (``false`` for a mug, a cup with a
    handle, and for any object not marked symmetric), so the evaluator follows the ground truth.
    """
    objects = tuple(
        ObjectRecord(
            category=a.category,
            keypoints_2d=a.keypoints_2d,
            keypoints_3d=a.keypoints_3d_gl,
            scale=a.scale,
            visibility=float(a.visibility),
            symmetric=bool(a.symmetric) and not a.mug,
        )
        for a in sample.objects
    )
    category = objects[0].category if objects else None
    return FrameRecord(
        sample.sequence_id, int(sample.frame_id), objects, sample.camera, sample.plane, category
    )


def frame_record_from_poses(
    sample_meta: Sample | FrameRecord, poses: Sequence[ObjectPose]
) -> FrameRecord:
    """A prediction record for the frame ``sample_meta`` (a Sample or its GT record).

    Each :class:`~catpose.structures.ObjectPose`'s ``keypoints_3d_cv`` (OpenCV camera frame) is
    converted with :func:`catpose.geometry.cv_to_gl`; its ``scale_source`` is kept, so the
    evaluator knows whether the box is metric or relative (height 1).
    """
    objects = tuple(
        ObjectRecord(
            category=p.category,
            keypoints_2d=p.keypoints_2d,
            keypoints_3d=cv_to_gl(p.keypoints_3d_cv),
            scale=np.asarray(p.scale, dtype=np.float64),
            score=float(p.score),
            scale_source=p.scale_source,
        )
        for p in poses
    )
    camera = sample_meta.camera
    category = getattr(sample_meta, "category", None)
    if category is None and getattr(sample_meta, "objects", ()):
        category = sample_meta.objects[0].category
    return FrameRecord(
        sample_meta.sequence_id, int(sample_meta.frame_id), objects, camera, None, category
    )
