"""Association of detections to tracks, and the track life cycle (birth, loss, re-detection).

Association is on **offset-compensated centre distance**: a detection's 2D centre ``c_d`` (the
centre of its corners' 2D box, pixels) is compared with where the track is expected. With a
cue-conditioned model that predicts the offset ``o_d`` from each detection to its centre in the
previous frame (CenterPoseTrack's ``tracking`` head), the compared points are ``c_d + o_d`` and
the track's centre in the previous frame; with the single-frame estimator alone they are ``c_d``
and the track's Kalman-predicted centre. :func:`compensated_points` builds the former.

A pair is allowed only if the categories agree and the distance is at most
``gate · max(s_d, s_t) · (1 + gate_growth · missed)`` (``s`` = ``sqrt(w·h)`` of the 2D box, so the
gate scales with the object; it widens while a track coasts unmatched).

- ``"greedy"``: repeatedly take the allowed pair with the smallest distance (CenterPoseTrack's
  choice; ties broken by detection order then track order).
- ``"hungarian"``: the minimum-total-distance one-to-one matching among allowed pairs
  (``scipy.optimize.linear_sum_assignment``).

Life cycle (:class:`TrackBook`): an unmatched detection with score ≥ ``birth_score`` starts a
track with a new integer id (1, 2, ...); a track unmatched for more than ``max_missed``
consecutive frames is lost (deleted); a track matched again after 1..``max_missed`` missed frames
is **re-detected** and keeps its id.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

AssociationMethod = Literal["greedy", "hungarian"]
METHODS: tuple[str, ...] = ("greedy", "hungarian")


@dataclass(frozen=True)
class AssociationConfig:
    """Association and life-cycle parameters.

    Attributes:
        method: ``"greedy"`` or ``"hungarian"``.
        gate: maximum centre distance as a fraction of the larger object size ``s``.
        gate_growth: relative widening of the gate per missed frame of the track.
        max_missed: a track is lost after more than this many consecutive unmatched frames
            (CenterPoseTrack: 5).
        birth_score: minimum detection score to start a track.
        same_category: only match detections and tracks of one category.
    """

    method: AssociationMethod = "greedy"
    gate: float = 0.75
    gate_growth: float = 0.25
    max_missed: int = 5
    birth_score: float = 0.3
    same_category: bool = True

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"AssociationConfig.method: expected one of {list(METHODS)}, got {self.method!r}")
        if not self.gate > 0 or self.gate_growth < 0:
            raise ValueError(
                f"AssociationConfig: gate must be > 0 and gate_growth >= 0, got {self.gate}, {self.gate_growth}"
            )
        if int(self.max_missed) != self.max_missed or self.max_missed < 0:
            raise ValueError(f"AssociationConfig.max_missed: expected an integer >= 0, got {self.max_missed}")
        if not 0 <= self.birth_score <= 1:
            raise ValueError(f"AssociationConfig.birth_score: expected a value in [0, 1], got {self.birth_score}")


@dataclass(frozen=True)
class Matching:
    """Result of :func:`associate`: index pairs and what was left over.

    Attributes:
        pairs: (M, 2) int rows ``(detection index, track index)``.
        unmatched_detections: detection indices without a track.
        unmatched_tracks: track indices without a detection.
    """

    pairs: np.ndarray
    unmatched_detections: tuple[int, ...]
    unmatched_tracks: tuple[int, ...]


def compensated_points(centers: np.ndarray, offsets: np.ndarray | None) -> np.ndarray:
    """``centers + offsets`` (both (D, 2), pixels); ``centers`` when there are no offsets."""
    c = np.asarray(centers, dtype=np.float64).reshape(-1, 2)
    if offsets is None:
        return c
    return c + np.asarray(offsets, dtype=np.float64).reshape(-1, 2)


def distance_costs(
    det_points: np.ndarray,
    track_points: np.ndarray,
    det_sizes: np.ndarray,
    track_sizes: np.ndarray,
    cfg: AssociationConfig,
    det_categories: Sequence[str] | None = None,
    track_categories: Sequence[str] | None = None,
    track_missed: np.ndarray | None = None,
) -> np.ndarray:
    """(D, T) centre distances in pixels, ``inf`` where a pair is not allowed (gate, category).

    Args:
        det_points: (D, 2) (offset-compensated) detection centres, pixels.
        track_points: (T, 2) expected track centres, pixels.
        det_sizes / track_sizes: (D,) / (T,) object sizes ``s`` in pixels.
        cfg: gate and category rule.
        det_categories / track_categories: category names (None = all compatible).
        track_missed: (T,) consecutive missed frames of each track (widens its gate).
    """
    dp = np.asarray(det_points, dtype=np.float64).reshape(-1, 2)
    tp = np.asarray(track_points, dtype=np.float64).reshape(-1, 2)
    d, t = len(dp), len(tp)
    ds = np.asarray(det_sizes, dtype=np.float64).reshape(d)
    ts = np.asarray(track_sizes, dtype=np.float64).reshape(t)
    missed = np.zeros(t) if track_missed is None else np.asarray(track_missed, dtype=np.float64).reshape(t)
    dist = np.linalg.norm(dp[:, None, :] - tp[None, :, :], axis=-1)
    limit = cfg.gate * np.maximum(ds[:, None], ts[None, :]) * (1.0 + cfg.gate_growth * missed[None, :])
    ok = np.isfinite(dist) & (dist <= limit)
    if cfg.same_category and det_categories is not None and track_categories is not None:
        ok &= np.asarray(det_categories, dtype=object)[:, None] == np.asarray(track_categories, dtype=object)[None, :]
    return np.where(ok, dist, np.inf)


def associate(costs: np.ndarray, method: AssociationMethod = "greedy") -> Matching:
    """One-to-one matching of detections (rows) to tracks (columns) on ``costs`` (inf = forbidden)."""
    costs = np.asarray(costs, dtype=np.float64)
    if costs.ndim != 2:
        raise ValueError(f"associate: costs must be a (D, T) matrix, got shape {costs.shape}")
    d, t = costs.shape
    pairs: list[tuple[int, int]] = []
    if d and t:
        if method == "greedy":
            pairs = _greedy(costs)
        elif method == "hungarian":
            pairs = _hungarian(costs)
        else:
            raise ValueError(f"associate: unknown method {method!r}; expected one of {list(METHODS)}")
    used_d = {p[0] for p in pairs}
    used_t = {p[1] for p in pairs}
    arr = np.asarray(sorted(pairs), dtype=np.int64).reshape(-1, 2)
    return Matching(
        arr,
        tuple(i for i in range(d) if i not in used_d),
        tuple(j for j in range(t) if j not in used_t),
    )


def _greedy(costs: np.ndarray) -> list[tuple[int, int]]:
    rows, cols = np.nonzero(np.isfinite(costs))
    order = np.lexsort((cols, rows, costs[rows, cols]))
    used_d: set[int] = set()
    used_t: set[int] = set()
    pairs = []
    for k in order:
        i, j = int(rows[k]), int(cols[k])
        if i in used_d or j in used_t:
            continue
        pairs.append((i, j))
        used_d.add(i)
        used_t.add(j)
    return pairs


def _hungarian(costs: np.ndarray) -> list[tuple[int, int]]:
    from scipy.optimize import linear_sum_assignment

    finite = np.isfinite(costs)
    if not finite.any():
        return []
    big = 1.0 + 2.0 * float(costs[finite].max()) * max(costs.shape)
    rows, cols = linear_sum_assignment(np.where(finite, costs, big))
    return [(int(i), int(j)) for i, j in zip(rows, cols, strict=True) if finite[i, j]]


# ---------------------------------------------------------------------------- life cycle
@dataclass
class TrackStatus:
    """Book-keeping of one track (the tracker keeps its filter state next to it).

    Attributes:
        track_id: integer id, unique over the tracker's life.
        category: category name.
        hits: frames the track was matched (birth included).
        missed: consecutive frames without a match (0 when matched this frame).
        age: frames since birth.
        redetections: how often it was matched again after missed frames.
    """

    track_id: int
    category: str
    hits: int = 1
    missed: int = 0
    age: int = 0
    redetections: int = 0


@dataclass(frozen=True)
class StepResult:
    """What :meth:`TrackBook.step` decided for one frame (detection indices, track ids).

    Attributes:
        matched: (detection index, track id) of detections continuing a track.
        born: (detection index, new track id).
        redetected: track ids matched this frame after 1..max_missed missed frames.
        missed: track ids unmatched this frame but still alive (coasting).
        lost: track ids deleted this frame.
    """

    matched: tuple[tuple[int, int], ...]
    born: tuple[tuple[int, int], ...]
    redetected: tuple[int, ...]
    missed: tuple[int, ...]
    lost: tuple[int, ...]

    @property
    def assigned(self) -> dict[int, int]:
        """detection index → track id, for every detection that has a track this frame."""
        return dict(self.matched + self.born)


@dataclass
class TrackBook:
    """The set of live tracks and their life cycle.

    Example:
        >>> book = TrackBook(AssociationConfig(max_missed=1))
        >>> r = book.step(np.array([[10.0, 10.0]]), np.array([20.0]), np.array([0.9]), ["cup"])
        >>> r.born
        ((0, 1),)
    """

    cfg: AssociationConfig = field(default_factory=AssociationConfig)
    tracks: dict[int, TrackStatus] = field(default_factory=dict)
    next_id: int = 1

    def step(
        self,
        det_points: np.ndarray,
        det_sizes: np.ndarray,
        det_scores: np.ndarray,
        det_categories: Sequence[str],
        track_points: dict[int, np.ndarray] | None = None,
        track_sizes: dict[int, float] | None = None,
    ) -> StepResult:
        """Associate one frame's detections with the live tracks and update the life cycle.

        Args:
            det_points: (D, 2) (offset-compensated) detection centres, pixels.
            det_sizes: (D,) detection sizes ``s``, pixels.
            det_scores: (D,) detection scores (births need ``birth_score``).
            det_categories: (D,) category names.
            track_points: expected centre (2,) of each live track id (required for every live
                track).
            track_sizes: size ``s`` of each live track id.
        """
        ids = list(self.tracks)
        track_points = track_points or {}
        track_sizes = track_sizes or {}
        missing = [i for i in ids if i not in track_points or i not in track_sizes]
        if missing:
            raise ValueError(f"TrackBook.step: no expected centre / size given for live tracks {missing}")
        scores = np.asarray(det_scores, dtype=np.float64).reshape(-1)
        d = scores.size
        if len(det_categories) != d:
            raise ValueError(f"TrackBook.step: {d} detections but {len(det_categories)} categories")
        costs = distance_costs(
            det_points,
            np.array([track_points[i] for i in ids]).reshape(-1, 2),
            det_sizes,
            np.array([track_sizes[i] for i in ids], dtype=np.float64),
            self.cfg,
            list(det_categories),
            [self.tracks[i].category for i in ids],
            np.array([self.tracks[i].missed for i in ids], dtype=np.float64),
        )
        m = associate(costs, self.cfg.method)
        matched, redetected = [], []
        for di, tj in m.pairs:
            tid = ids[int(tj)]
            st = self.tracks[tid]
            if st.missed > 0:
                redetected.append(tid)
                st.redetections += 1
            st.hits += 1
            st.missed = 0
            matched.append((int(di), tid))
        missed, lost = [], []
        for tj in m.unmatched_tracks:
            tid = ids[tj]
            st = self.tracks[tid]
            st.missed += 1
            if st.missed > self.cfg.max_missed:
                lost.append(tid)
            else:
                missed.append(tid)
        for tid in lost:
            del self.tracks[tid]
        for st in self.tracks.values():
            st.age += 1
        born = []
        for di in m.unmatched_detections:
            if scores[di] >= self.cfg.birth_score:
                tid = self.next_id
                self.next_id += 1
                self.tracks[tid] = TrackStatus(tid, str(det_categories[di]))
                born.append((int(di), tid))
        return StepResult(tuple(matched), tuple(born), tuple(redetected), tuple(missed), tuple(lost))

    def reset(self) -> None:
        """Forget every track (ids keep counting up)."""
        self.tracks.clear()
