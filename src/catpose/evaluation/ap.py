"""Average precision, two ways: the official Objectron accumulation and CenterPose's ranking.

Both end in the same Pascal-VOC integration (:func:`voc_ap`); they differ in what is
accumulated and in which order.

**Official** (``objectron/dataset/metrics.py``, :func:`official_ap`):

- One entry *per image* (not per prediction): the image's number of hits and misses at each
  threshold. Entries are cumulated **in image order** — there is no confidence ranking, so the
  same predictions give a different AP if the images come in a different order.
- ``recall = cumTP / #instances``, ``precision = cumTP / (cumTP + cumFP)``; precision and recall
  change only at image boundaries.
- A hit is ``metric >= thr`` (IoU) or ``error <= thr``: **ties count as hits**.
- Recall is **not capped**: there is no one-to-one matching, so when several predictions hit the
  same instance ``cumTP`` can exceed ``#instances``; recall then goes over 1 and AP can exceed 1.

**Ranked** (the default, :func:`ranked_ap`): one entry per prediction (with its confidence);
all predictions of all images are sorted by decreasing confidence (stable sort here, so ties keep
image order; CenterPose's ``argsort`` is not stable), matched **one-to-one** (COCO's rule, which
is also what the Objectron paper's text describes): at each threshold, in that order, a hit on an
instance is a true positive only if no earlier prediction already took that instance; a second
hit on it (a duplicate) is a false positive, and so is every miss. The same cumulation and VOC
integration follow; recall, and so AP, never exceed 1. (CenterPose's ``metrics_nvidia.py`` has
no one-to-one rule; neither has the official code.) A hit on an instance that does not count
towards #instances (e.g. centre outside the image) is *ignored* (neither TP nor FP; COCO's
"ignore" instances), once; a further hit on it is a duplicate.
"""

from __future__ import annotations

import numpy as np


def voc_ap(recall: np.ndarray, precision: np.ndarray) -> np.ndarray:
    """Pascal-VOC AP of one or several precision/recall curves.

    The curve is padded with (recall 0, precision 0) in front and (recall 1, precision 0) at the
    end; precision is made monotonically non-increasing from the right; then
    ``AP = Σ_i (r_i − r_{i−1}) · p̂_i`` over the points where recall changes. (When the last
    recall exceeds 1 the closing step has negative Δrecall but zero precision, so it adds 0 —
    exactly as in the official code.)

    Args:
        recall: (K,) or (T, K) recall after each of K entries (one row per threshold).
        precision: same shape, precision after each entry.

    Returns:
        () or (T,) average precision.

    Example:
        >>> float(voc_ap(np.array([0.5, 1.0]), np.array([1.0, 0.5])))
        0.75
    """
    r = np.asarray(recall, dtype=np.float64)
    p = np.asarray(precision, dtype=np.float64)
    if r.shape != p.shape:
        raise ValueError(f"recall {r.shape} and precision {p.shape} must have the same shape")
    squeeze = r.ndim == 1
    r2, p2 = np.atleast_2d(r), np.atleast_2d(p)
    t = r2.shape[0]
    r_pad = np.concatenate([np.zeros((t, 1)), r2, np.ones((t, 1))], axis=1)
    p_pad = np.concatenate([np.zeros((t, 1)), p2, np.zeros((t, 1))], axis=1)
    mono = np.flip(np.maximum.accumulate(np.flip(p_pad, axis=1), axis=1), axis=1)
    ap = np.sum(np.diff(r_pad, axis=1) * mono[:, 1:], axis=1)
    return ap[0] if squeeze else ap


def _curve(tp: np.ndarray, fp: np.ndarray, num_instances: float) -> np.ndarray:
    """AP per threshold from per-entry TP/FP counts (K, T) cumulated in row order."""
    if num_instances <= 0:
        return np.full(tp.shape[1], np.nan)
    ctp = np.cumsum(tp, axis=0).T  # (T, K)
    cfp = np.cumsum(fp, axis=0).T
    tot = ctp + cfp
    precision = np.divide(ctp, tot, out=np.zeros_like(ctp), where=tot != 0)
    return voc_ap(ctp / num_instances, precision)


def official_recall(hits_per_image: np.ndarray, num_instances: float) -> np.ndarray:
    """(T,) final recall of the official accumulation: total hits / #instances (may exceed 1).

    Args:
        hits_per_image: (M, T) hits of each image at each threshold.
        num_instances: instances of those M images (0 gives zeros).
    """
    tp = np.asarray(hits_per_image, dtype=np.float64)
    if num_instances <= 0:
        return np.zeros(tp.shape[1] if tp.ndim == 2 else 0)
    return tp.sum(axis=0) / num_instances


def official_ap(
    hits_per_image: np.ndarray, misses_per_image: np.ndarray, num_instances: float
) -> np.ndarray:
    """AP as the official Objectron code computes it (image order, no ranking).

    Args:
        hits_per_image: (M, T) number of hits of each of M images (in evaluation order) at
            each of T thresholds.
        misses_per_image: (M, T) number of misses (matched predictions that failed).
        num_instances: total ground-truth instances of the M images.

    Returns:
        (T,) AP per threshold (NaN if ``num_instances`` is 0; the official code raises).
    """
    tp = np.asarray(hits_per_image, dtype=np.float64)
    fp = np.asarray(misses_per_image, dtype=np.float64)
    if tp.ndim != 2 or tp.shape != fp.shape:
        raise ValueError(f"hits {tp.shape} and misses {fp.shape}: expected equal (M, T) shapes")
    return _curve(tp, fp, num_instances)


def first_hits(hits: np.ndarray, instances: np.ndarray) -> np.ndarray:
    """Which hits take their instance: the first hit on each instance, per threshold.

    Args:
        hits: (P, T) bool, in rank order (row 0 = most confident).
        instances: (P,) int instance id of each prediction; -1 = matched to none.

    Returns:
        (P, T) bool: ``hits[p, t]`` and no row before p with the same instance id hits at t.
        Rows with instance -1 are False.

    Example:
        >>> first_hits(np.array([[True], [True], [False], [True]]), np.array([0, 0, 1, 1]))[:, 0]
        array([ True, False, False,  True])
    """
    h = np.asarray(hits, dtype=bool)
    inst = np.asarray(instances, dtype=np.int64)
    out = np.zeros_like(h)
    rows = np.flatnonzero(inst >= 0)
    if rows.size == 0:
        return out
    rows = rows[np.argsort(inst[rows], kind="stable")]  # grouped by instance, rank order kept
    g = inst[rows]
    hh = h[rows].astype(np.int64)
    inclusive = np.cumsum(hh, axis=0)
    exclusive = inclusive - hh
    starts = np.concatenate([[True], g[1:] != g[:-1]])
    start_of = np.maximum.accumulate(np.where(starts, np.arange(len(g)), 0))
    within = inclusive - exclusive[start_of]  # hits so far within the instance's group
    out[rows] = (hh == 1) & (within == 1)
    return out


def ranked_ap(
    hits: np.ndarray,
    scores: np.ndarray,
    num_instances: float,
    instances: np.ndarray | None = None,
    counted: np.ndarray | None = None,
) -> np.ndarray:
    """AP with predictions ranked by confidence and matched one-to-one (see module doc).

    Args:
        hits: (P, T) bool, whether each of P predictions (all images) hits its matched instance
            at each of T thresholds (unmatched predictions never hit).
        scores: (P,) confidences; sorted decreasingly with a stable sort.
        num_instances: total ground-truth instances that count.
        instances: (P,) int id of the instance each prediction is matched to (unique over all
            images; -1 = unmatched). None: every prediction is matched to its own instance
            (the caller guarantees one-to-one).
        counted: (P,) bool, whether that instance counts towards ``num_instances``; a first
            hit on an instance that does not count is ignored. None: all count.

    Returns:
        (T,) AP per threshold (NaN if ``num_instances`` is 0), in [0, 1].

    Raises:
        ValueError: on shape mismatches, or if more predictions take a counted instance than
            there are instances (``num_instances`` too small for the ids given).
    """
    h = np.asarray(hits, dtype=bool)
    s = np.asarray(scores, dtype=np.float64)
    if h.ndim != 2 or s.shape != (h.shape[0],):
        raise ValueError(f"hits {h.shape} and scores {s.shape}: expected (P, T) and (P,)")
    n = h.shape[0]
    inst = np.arange(n) if instances is None else np.asarray(instances, dtype=np.int64)
    cnt = np.ones(n, bool) if counted is None else np.asarray(counted, dtype=bool)
    if inst.shape != (n,) or cnt.shape != (n,):
        raise ValueError(
            f"instances {inst.shape} and counted {cnt.shape}: expected ({n},) like the scores"
        )
    order = np.argsort(-s, kind="stable")
    taken = first_hits(h[order], inst[order])
    cnt = cnt[order][:, None]
    tp = taken & cnt
    fp = ~taken  # ignored: a first hit on an instance that does not count
    if n and num_instances > 0 and tp.sum(axis=0).max() > num_instances:
        raise ValueError(
            f"{int(tp.sum(axis=0).max())} true positives but {num_instances} instances: "
            "instance ids must identify the counted instances"
        )
    return _curve(tp.astype(np.float64), fp.astype(np.float64), num_instances)
