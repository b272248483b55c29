"""Temporal metrics of a tracker: jitter and track fragmentation.

Inputs are the evaluator's JSONL files (``docs/formats.md``) with identities: every predicted
object carries an integer ``track_id`` (``catpose track`` writes it) and every ground-truth object
an ``object_id`` (``catpose track`` writes it into ``ground_truth.jsonl`` for annotated input;
where it is missing the object's index in its frame is used, right for Objectron's single-object
sequences and for the synthetic generator, whose objects keep their order).

Per frame, ground-truth objects and predictions of the same category are matched one-to-one
(Hungarian) on the mean distance of their 8 projected corners divided by the ground truth's 2D
box diagonal; pairs above ``gate`` (default 0.5) are not matched. Then, per ground-truth object:

- **jitter** over consecutive frames ``(f, f+1)`` in which the object is matched to the *same*
  track in both (a matched track): the frame-to-frame change of the estimate minus that of the
  ground truth, averaged over all such steps —
  rotation: ``mean ∠(R_{f+1} R_fᵀ)`` (degrees; for rotationally symmetric objects the angle between
  consecutive up axes, so spins about the symmetry axis do not count), 2D corners: ``mean_k
  ‖c_k,f+1 − c_k,f‖`` (pixels, 8 corners). A perfectly smooth and correct tracker has jitter 0;
  a jittery one has positive jitter. ``motion_error_*`` is the mean ``|Δ_est − Δ_gt|`` per step
  (rotation: ``∠(ΔR_est ΔR_gtᵀ)``, for symmetric objects the absolute difference of the up-axis
  changes; 2D: the mean corner norm of ``Δc_est − Δc_gt``), which cannot be negative.
- **id switches** (CLEAR-MOT): each time the object is matched to a track other than the one it
  was last matched to; reported per 100 ground-truth object-frames. **fragmentations**: each time
  a matched trajectory is interrupted (matched → unmatched → matched).

Rotations are fitted to ``keypoints_3d`` (:func:`catpose.geometry.box.fit_box_parameters`, then
the nearest rotation), so both relative and metric predictions are handled.

Example:
    >>> result = temporal_metrics_from_files("gt.jsonl", "pred.jsonl")   # doctest: +SKIP
    >>> result.jitter_rot_deg, result.id_switches_per_100                # doctest: +SKIP
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from catpose.evaluation.formats import FieldError, FrameRecord
from catpose.geometry.box import fit_box_parameters
from catpose.structures import SYMMETRIC_CATEGORIES


@dataclass(frozen=True, eq=False)
class TrackedObject:
    """One object of one frame, with its identity.

    Attributes:
        identity: ``track_id`` (predictions) or ``object_id`` (ground truth).
        category: category name.
        keypoints_2d: (9, 2) pixels.
        rotation: (3, 3) rotation of the box (any fixed camera frame), orthonormal.
        symmetric: rotationally symmetric about its up (y) axis.
    """

    identity: int
    category: str
    keypoints_2d: np.ndarray
    rotation: np.ndarray
    symmetric: bool = False


@dataclass(frozen=True)
class TemporalResult:
    """Temporal metrics over a set of sequences (see the module docstring for definitions).

    Attributes:
        frames: ground-truth frames.
        gt_object_frames: ground-truth object instances over all frames.
        matched_object_frames: of those, matched to a prediction.
        steps: consecutive-frame steps on a matched track (what the jitter averages over).
        rot_change_est_deg / rot_change_gt_deg: mean frame-to-frame rotation change.
        jitter_rot_deg: their difference (estimate − ground truth).
        corner_change_est_px / corner_change_gt_px: mean frame-to-frame 2D corner motion.
        jitter_2d_px: their difference.
        motion_error_rot_deg / motion_error_2d_px: mean |Δ_est − Δ_gt| per step.
        id_switches / fragmentations: counts over all ground-truth objects.
        id_switches_per_100 / fragmentations_per_100: per 100 ground-truth object-frames.
        tracks: distinct predicted (sequence, track_id) pairs.
    """

    frames: int
    gt_object_frames: int
    matched_object_frames: int
    steps: int
    rot_change_est_deg: float
    rot_change_gt_deg: float
    jitter_rot_deg: float
    corner_change_est_px: float
    corner_change_gt_px: float
    jitter_2d_px: float
    motion_error_rot_deg: float
    motion_error_2d_px: float
    id_switches: int
    fragmentations: int
    id_switches_per_100: float
    fragmentations_per_100: float
    tracks: int

    def to_json(self) -> dict:
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in asdict(self).items()}


# ---------------------------------------------------------------------------- reading
def nearest_rotation(m: np.ndarray) -> np.ndarray:
    """The rotation closest to a 3x3 matrix (SVD, det +1)."""
    u, _, vt = np.linalg.svd(np.asarray(m, dtype=np.float64))
    d = np.sign(np.linalg.det(u @ vt)) or 1.0
    return u @ np.diag([1.0, 1.0, d]) @ vt


def _objects(rec: FrameRecord, raw: dict, id_key: str, where: str, kind: str,
             symmetric: frozenset[str]) -> list[TrackedObject]:
    out = []
    for i, (obj, d) in enumerate(zip(rec.objects, raw["objects"], strict=True)):
        ident = d.get(id_key)
        if ident is None:
            if kind == "pred":
                raise FieldError(f"objects[{i}].{id_key}",
                                 f"missing in {where} (temporal metrics need track ids; catpose track writes them)")
            ident = i
        if isinstance(ident, bool) or not isinstance(ident, int):
            raise FieldError(f"objects[{i}].{id_key}", f"expected an integer in {where}, got {ident!r}")
        R, _, _ = fit_box_parameters(obj.keypoints_3d)
        sym = obj.category in symmetric and obj.symmetric is not False
        out.append(TrackedObject(int(ident), obj.category, obj.keypoints_2d, nearest_rotation(R), sym))
    return out


def read_tracked(
    path: str | Path, kind: str = "pred", symmetric: Iterable[str] = SYMMETRIC_CATEGORIES
) -> dict[tuple[str, int], list[TrackedObject]]:
    """``(sequence_id, frame_id)`` → objects with identities, from a JSONL file.

    Args:
        path: ground truth (``kind="gt"``, ``object_id`` optional) or predictions
            (``kind="pred"``, ``track_id`` required).
        symmetric: categories treated as symmetric (ground-truth objects marked
            ``"symmetric": false`` excepted).

    Raises:
        FileNotFoundError, ValueError (``FILE:LINE: field ...: ...``).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    id_key = "track_id" if kind == "pred" else "object_id"
    sym = frozenset(symmetric)
    frames: dict[tuple[str, int], list[TrackedObject]] = {}
    with path.open(encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                raw = json.loads(line)
                rec = FrameRecord.from_json(raw, kind)
                frames[rec.key] = _objects(rec, raw, id_key, f"{path}:{n}", kind, sym)
            except json.JSONDecodeError as exc:
                raise ValueError(f"{path}:{n}: invalid JSON: {exc}") from None
            except FieldError as exc:
                raise ValueError(f"{path}:{n}: {exc}") from None
    return frames


# ---------------------------------------------------------------------------- metrics
def _rot_angle_deg(R: np.ndarray) -> float:
    c = (np.trace(R) - 1.0) / 2.0
    return math.degrees(math.acos(min(1.0, max(-1.0, c))))


def _up_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    c = float(np.dot(a[:, 1], b[:, 1]))
    return math.degrees(math.acos(min(1.0, max(-1.0, c))))


def _diag(kp: np.ndarray) -> float:
    c = kp[1:]
    return float(max(np.linalg.norm(c.max(axis=0) - c.min(axis=0)), 1e-6))


def match_objects(gt: Sequence[TrackedObject], pred: Sequence[TrackedObject], gate: float = 0.5) -> list[tuple[int, int]]:
    """One-to-one (Hungarian) matching on mean corner distance / GT 2D diagonal, same category."""
    if not gt or not pred:
        return []
    from scipy.optimize import linear_sum_assignment

    cost = np.full((len(gt), len(pred)), np.inf)
    for i, g in enumerate(gt):
        for j, p in enumerate(pred):
            if g.category == p.category:
                d = np.linalg.norm(g.keypoints_2d[1:] - p.keypoints_2d[1:], axis=1).mean()
                cost[i, j] = d / _diag(g.keypoints_2d)
    ok = cost <= gate
    if not ok.any():
        return []
    rows, cols = linear_sum_assignment(np.where(ok, cost, 1e6))
    return [(int(i), int(j)) for i, j in zip(rows, cols, strict=True) if ok[i, j]]


def temporal_metrics(
    gt: dict[tuple[str, int], list[TrackedObject]],
    pred: dict[tuple[str, int], list[TrackedObject]],
    gate: float = 0.5,
) -> TemporalResult:
    """Jitter and fragmentation of ``pred`` against ``gt`` (frames keyed ``(sequence_id, frame_id)``).

    Frames are ordered by ``frame_id`` within each sequence; consecutive means adjacent in that
    order. Prediction frames without ground truth are ignored.
    """
    by_seq: dict[str, list[int]] = {}
    for seq, fid in gt:
        by_seq.setdefault(seq, []).append(fid)
    rot_e, rot_g, cor_e, cor_g, mot_r, mot_c = [], [], [], [], [], []
    switches = frags = n_obj = n_matched = 0
    tracks: set[tuple[str, int]] = set()
    for seq, fids in by_seq.items():
        fids.sort()
        last_track: dict[int, int] = {}
        prev: dict[int, tuple[int, TrackedObject, TrackedObject]] = {}  # gt id → (track, gt, est)
        was_matched: dict[int, bool] = {}
        for fid in fids:
            g_objs = gt[(seq, fid)]
            p_objs = pred.get((seq, fid), [])
            tracks.update((seq, p.identity) for p in p_objs)
            n_obj += len(g_objs)
            pairs = dict(match_objects(g_objs, p_objs, gate))
            cur: dict[int, tuple[int, TrackedObject, TrackedObject]] = {}
            for gi, g in enumerate(g_objs):
                if gi not in pairs:
                    if was_matched.get(g.identity):
                        was_matched[g.identity] = False
                    continue
                p = p_objs[pairs[gi]]
                n_matched += 1
                if g.identity in last_track and last_track[g.identity] != p.identity:
                    switches += 1
                if was_matched.get(g.identity) is False:
                    frags += 1
                was_matched[g.identity] = True
                last_track[g.identity] = p.identity
                cur[g.identity] = (p.identity, g, p)
                before = prev.get(g.identity)
                if before is not None and before[0] == p.identity:
                    _step(before[1], before[2], g, p, rot_e, rot_g, cor_e, cor_g, mot_r, mot_c)
            prev = cur
    steps = len(rot_e)

    def mean(v):
        return float(np.mean(v)) if v else math.nan

    n = max(n_obj, 1)
    return TemporalResult(
        frames=sum(len(v) for v in by_seq.values()), gt_object_frames=n_obj, matched_object_frames=n_matched,
        steps=steps, rot_change_est_deg=mean(rot_e), rot_change_gt_deg=mean(rot_g),
        jitter_rot_deg=mean(rot_e) - mean(rot_g), corner_change_est_px=mean(cor_e),
        corner_change_gt_px=mean(cor_g), jitter_2d_px=mean(cor_e) - mean(cor_g),
        motion_error_rot_deg=mean(mot_r), motion_error_2d_px=mean(mot_c),
        id_switches=switches, fragmentations=frags,
        id_switches_per_100=100.0 * switches / n, fragmentations_per_100=100.0 * frags / n,
        tracks=len(tracks),
    )


def _step(g0, e0, g1, e1, rot_e, rot_g, cor_e, cor_g, mot_r, mot_c) -> None:
    if g1.symmetric:
        de, dg = _up_angle_deg(e0.rotation, e1.rotation), _up_angle_deg(g0.rotation, g1.rotation)
        mr = abs(de - dg)
    else:
        dRe = e1.rotation @ e0.rotation.T
        dRg = g1.rotation @ g0.rotation.T
        de, dg = _rot_angle_deg(dRe), _rot_angle_deg(dRg)
        mr = _rot_angle_deg(dRe @ dRg.T)
    ve = e1.keypoints_2d[1:] - e0.keypoints_2d[1:]
    vg = g1.keypoints_2d[1:] - g0.keypoints_2d[1:]
    rot_e.append(de)
    rot_g.append(dg)
    mot_r.append(mr)
    cor_e.append(float(np.linalg.norm(ve, axis=1).mean()))
    cor_g.append(float(np.linalg.norm(vg, axis=1).mean()))
    mot_c.append(float(np.linalg.norm(ve - vg, axis=1).mean()))


def temporal_metrics_from_files(
    gt_path: str | Path, pred_path: str | Path, gate: float = 0.5,
    symmetric: Iterable[str] = SYMMETRIC_CATEGORIES,
) -> TemporalResult:
    """:func:`temporal_metrics` of two JSONL files (see :func:`read_tracked`)."""
    return temporal_metrics(read_tracked(gt_path, "gt", symmetric), read_tracked(pred_path, "pred", symmetric), gate)
