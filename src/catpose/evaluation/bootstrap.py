"""Paired bootstrap over videos: how sure is a difference in AP between two runs on one data set?

A val set of a few hundred frames is a few dozen videos, and frames of one video are not
independent draws, so the spread of an AP has to be estimated over **videos** (sequences).
:func:`paired_bootstrap` resamples the sequences of a data set with replacement — the same draw
for every run scored on it (paired) — and recomputes each run's ranked AP of one metric at its
headline threshold (AP@0.5 3D IoU by default), per category and as the mean over categories, for
every draw. Sequences are resampled within strata of the categories they show, so that every draw
keeps each stratum's number of videos (a photoreal pool with 8 videos per category keeps 8 of
each; a category never drops out of the mean).

The point estimates are exactly :meth:`EvalResult.ap` of the unresampled frames (tested), so a
run's bootstrap centre is the number its ``metrics.json`` reports. :func:`mean_over_sets` combines
data sets scored independently (e.g. the synthetic and the photoreal val set, whose mean the
stage rules of docs/results.md compare) by averaging their draws index by index.

Given the frame census of each run (the ``"kind": "frame"`` lines of ``per_frame.jsonl``), the
same draws also give each category's false positives per negative frame (the issue's limit of
0.05 is a rate over a few hundred frames; its interval says how far a measured 0.055 is from it).

Example:
    >>> a = read_per_frame("runs/a/syn/disp_heatmap/per_frame.jsonl")
    >>> b = read_per_frame("runs/b/syn/disp_heatmap/per_frame.jsonl")
    >>> res = paired_bootstrap([a, b], num_samples=1000, seed=0)
    >>> res.difference(1, 0)          # (point, low, high, fraction of draws > 0), 95 %
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from catpose.evaluation.ap import ranked_ap
from catpose.evaluation.results import (
    FrameCensus,
    FrameEvaluation,
    MetricSpec,
    _hits,
    _instance_ids,
    category_order,
    default_metric_specs,
)


@dataclass(frozen=True, eq=False)
class _Pool:
    """One run's predictions of one category over all sequences, ready to resample.

    Attributes:
        seq: (P,) sequence index of each prediction (predictions grouped by sequence).
        scores: (P,) ranking scores (unmatched predictions 0, as the ranked AP ranks them).
        hits: (P, 1) bool, hit at the headline threshold.
        inst: (P,) instance ids, unique over the pool (-1: unmatched).
        counted: (P,) bool, the instance counts.
        num_instances: (S,) counted instances of the category per sequence.
    """

    seq: np.ndarray
    scores: np.ndarray
    hits: np.ndarray
    inst: np.ndarray
    counted: np.ndarray
    num_instances: np.ndarray

    def ap(self, copies: np.ndarray) -> float:
        """Ranked AP with sequence ``s`` taken ``copies[s]`` times (each copy its own
        instances); NaN without instances."""
        n = int(copies @ self.num_instances)
        per = copies[self.seq]
        rep = np.repeat(np.arange(self.seq.size), per)
        copy = np.arange(rep.size) - np.repeat(np.cumsum(per) - per, per)
        inst = self.inst[rep]
        inst = np.where(inst >= 0, inst * (int(copies.max(initial=1)) + 1) + copy, -1)
        return float(ranked_ap(self.hits[rep], self.scores[rep], n, inst, self.counted[rep])[0])


def _pool(by_seq: list[list[FrameEvaluation]], spec: MetricSpec) -> _Pool:
    """The pool of one run and category; ``by_seq[s]``: its frames of sequence ``s``."""
    seq, scores, hits, inst, counted = [], [], [], [], []
    offset = 0
    for s, frames in enumerate(by_seq):
        preds = [p for f in frames for p in f.predictions]
        if not preds:
            continue
        matched = np.array([p.matched for p in preds], dtype=bool)
        raw = np.fromiter((p.value(spec.name) for p in preds), np.float64, len(preds))
        ids, cnt = _instance_ids(frames)
        seq.append(np.full(len(preds), s))
        scores.append(np.where(matched, [p.score for p in preds], 0.0))
        hits.append(_hits(raw, matched, spec)[:, [spec.headline_index]])
        inst.append(np.where(ids >= 0, ids + offset, -1))
        counted.append(cnt)
        offset += int(ids.max(initial=-1)) + 1

    def cat(parts, dtype, shape=(0,)):
        return np.concatenate(parts) if parts else np.zeros(shape, dtype)

    return _Pool(cat(seq, np.int64), cat(scores, np.float64), cat(hits, bool, (0, 1)),
                 cat(inst, np.int64), cat(counted, bool),
                 np.array([sum(f.num_instances for f in frames) for frames in by_seq], dtype=np.int64))


@dataclass(frozen=True)
class BootstrapResult:
    """Per-draw APs of several runs on one data set (or the mean over sets).

    Attributes:
        runs: run names.
        categories: the categories, in table order (the mean is extra).
        point: (R, C + 1) AP of every run per category, last column the mean over categories.
        draws: (N, R, C + 1) the same for every bootstrap draw.
        num_sequences: sequences (videos) resampled; 0 for a mean over sets.
        strata: number of strata they were resampled within.
        fp_point, fp_draws: (R, C + 1) and (N, R, C + 1) false positives per negative frame
            (last column the mean over categories with negative frames), when the census was
            given; else None.
    """

    runs: tuple[str, ...]
    categories: tuple[str, ...]
    point: np.ndarray
    draws: np.ndarray
    num_sequences: int = 0
    strata: int = 0
    fp_point: np.ndarray | None = None
    fp_draws: np.ndarray | None = None

    def _col(self, category: str | None) -> int:
        if category is None or category == "mean":
            return len(self.categories)
        try:
            return self.categories.index(category)
        except ValueError:
            raise KeyError(f"no category {category!r}; have {list(self.categories)}") from None

    def interval(self, run: int, category: str | None = None, level: float = 0.95) -> tuple[float, float, float]:
        """(point, low, high): run's AP (mean over categories by default) and its percentile
        interval at ``level``."""
        c = self._col(category)
        lo, hi = _percentiles(self.draws[:, run, c], level)
        return float(self.point[run, c]), lo, hi

    def fp_interval(self, run: int, category: str | None = None, level: float = 0.95) -> tuple[float, float, float]:
        """(point, low, high) of the run's false positives per negative frame (mean over
        categories by default)."""
        if self.fp_point is None or self.fp_draws is None:
            raise ValueError("no false positives: the bootstrap was run without the frame census")
        c = self._col(category)
        lo, hi = _percentiles(self.fp_draws[:, run, c], level)
        return float(self.fp_point[run, c]), lo, hi

    def difference(
        self, run: int, base: int, category: str | None = None, level: float = 0.95
    ) -> tuple[float, float, float, float]:
        """(point, low, high, share of draws where run > base) of ``AP[run] − AP[base]``."""
        c = self._col(category)
        d = self.draws[:, run, c] - self.draws[:, base, c]
        lo, hi = _percentiles(d, level)
        return float(self.point[run, c] - self.point[base, c]), lo, hi, float(np.mean(d > 0))


def _percentiles(x: np.ndarray, level: float) -> tuple[float, float]:
    if not 0.0 < level < 1.0:
        raise ValueError(f"level: expected a number in (0, 1), got {level}")
    x = x[np.isfinite(x)]
    if not x.size:
        return math.nan, math.nan
    a = (1.0 - level) / 2.0
    lo, hi = np.quantile(x, [a, 1.0 - a])
    return float(lo), float(hi)


def _keys(frames: Sequence[FrameEvaluation]) -> set[tuple[str, int, str, int]]:
    return {(f.sequence_id, f.frame_id, f.category, f.num_instances) for f in frames if f.num_instances > 0}


def paired_bootstrap(
    runs: Sequence[Sequence[FrameEvaluation]],
    names: Sequence[str] | None = None,
    *,
    num_samples: int = 1000,
    seed: int = 0,
    metric: str = "iou3d",
    specs: Mapping[str, MetricSpec] | None = None,
    census: Sequence[Sequence[FrameCensus]] | None = None,
    fp_threshold: float | None = None,
) -> BootstrapResult:
    """Resample the sequences of one data set and re-score every run on each draw.

    Args:
        runs: R >= 1 runs' per-(frame, category) errors (``per_frame.jsonl``), all scored on
            the same ground truth (the same frames, categories and counted instances).
        names: R run names (default ``run0``, ``run1``, ...).
        num_samples: bootstrap draws (>= 1).
        seed: seed of the draws (the same seed and frames give the same draws for any runs).
        metric: the metric whose ranked AP at its headline threshold is resampled.
        specs: metric thresholds (default :func:`default_metric_specs`).
        census: R runs' frame census (``read_per_frame_file``), for the false positives per
            negative frame; None: no false positives.
        fp_threshold: count false positives with ``score >= fp_threshold`` (None: all).

    Returns:
        A :class:`BootstrapResult`.

    Raises:
        ValueError: no runs, runs on different ground truth, no counted instance, a bad
            ``num_samples`` or an unknown metric.
    """
    names, keys = _check_runs(runs, names, num_samples)
    specs = dict(specs or default_metric_specs())
    if metric not in specs:
        raise ValueError(f"metric: expected one of {sorted(specs)}, got {metric!r}")
    categories = tuple(category_order({k[2] for k in keys}))
    if census is not None:
        _check_census(census, names)
    seqs = sorted({k[0] for k in keys} | ({f.sequence_id for f in census[0]} if census else set()))
    pools = [_pools(frames, seqs, categories, specs[metric]) for frames in runs]  # [run][category]
    groups = _strata(keys, seqs, categories)
    fp_counts = None if census is None else [_fp_counts(c, seqs, categories, fp_threshold) for c in census]

    def score(copies: np.ndarray) -> np.ndarray:
        return _with_mean(np.array([[pool.ap(copies) for pool in row] for row in pools]))

    def fp_rate(copies: np.ndarray) -> np.ndarray:
        rates = []
        for neg, fp in fp_counts:
            n, k = copies @ neg, copies @ fp
            rates.append(np.divide(k, n, out=np.full(len(categories), math.nan), where=n > 0))
        return _with_mean(np.array(rates))

    rng = np.random.default_rng(seed)
    ones = np.ones(len(seqs), dtype=np.int64)
    point = score(ones)
    draws = np.empty((int(num_samples), *point.shape))
    fp_draws = None if fp_counts is None else np.empty_like(draws)
    for n in range(int(num_samples)):
        chosen = np.concatenate([g[rng.integers(0, len(g), len(g))] for g in groups])
        copies = np.bincount(chosen, minlength=len(seqs))
        draws[n] = score(copies)
        if fp_draws is not None:
            fp_draws[n] = fp_rate(copies)
    return BootstrapResult(names, categories, point, draws, len(seqs), len(groups),
                           None if fp_counts is None else fp_rate(ones), fp_draws)


def _with_mean(values: np.ndarray) -> np.ndarray:
    """(R, C) → (R, C + 1): the mean over each row's finite values appended (NaN if none)."""
    finite = np.isfinite(values)
    total = np.where(finite, values, 0.0).sum(axis=1)
    count = finite.sum(axis=1)
    mean = np.divide(total, count, out=np.full(len(values), math.nan), where=count > 0)
    return np.concatenate([values, mean[:, None]], axis=1)


def _check_runs(runs, names, num_samples) -> tuple[tuple[str, ...], set[tuple[str, int, str, int]]]:
    """The run names and the ground truth's keys (:func:`_keys`); raises ValueError unless the
    runs share their ground truth."""
    if not runs:
        raise ValueError("paired_bootstrap: no runs given")
    names = tuple(names) if names is not None else tuple(f"run{i}" for i in range(len(runs)))
    if len(names) != len(runs):
        raise ValueError(f"{len(names)} names for {len(runs)} runs")
    if int(num_samples) != num_samples or num_samples < 1:
        raise ValueError(f"num_samples: expected an integer >= 1, got {num_samples}")
    keys = _keys(runs[0])
    if not keys:
        raise ValueError("no frame has a counted ground-truth instance")
    for name, frames in zip(names[1:], runs[1:], strict=True):
        other = _keys(frames)
        if other != keys:
            diff = sorted(keys ^ other)[:3]
            raise ValueError(
                f"run {name!r} was not scored on the same ground truth as {names[0]!r}: "
                f"{len(keys ^ other)} (sequence, frame, category, instances) entries differ, e.g. {diff}"
            )
    return names, keys


def _pools(frames: Sequence[FrameEvaluation], seqs: Sequence[str], categories: Sequence[str],
           spec: MetricSpec) -> list[_Pool]:
    """One run's pool per category."""
    by: dict[tuple[str, str], list[FrameEvaluation]] = {}
    for f in frames:
        if f.num_instances > 0:
            by.setdefault((f.category, f.sequence_id), []).append(f)
    return [_pool([by.get((c, s), []) for s in seqs], spec) for c in categories]


def _strata(keys, seqs: Sequence[str], categories: Sequence[str]) -> list[np.ndarray]:
    """Indices of ``seqs`` grouped by the categories each sequence shows (counted instances)."""
    present = {(k[0], k[2]) for k in keys}
    strata: dict[tuple[str, ...], list[int]] = {}
    for i, s in enumerate(seqs):
        strata.setdefault(tuple(c for c in categories if (s, c) in present), []).append(i)
    return [np.array(v) for _, v in sorted(strata.items())]


def _check_census(census: Sequence[Sequence[FrameCensus]], names: Sequence[str]) -> None:
    if len(census) != len(names):
        raise ValueError(f"{len(census)} frame censuses for {len(names)} runs")
    frames = [{(f.sequence_id, f.frame_id, f.present) for f in c} for c in census]
    if not frames[0]:
        raise ValueError(f"run {names[0]!r} has no frame census (a per-frame file of an older version?)")
    for name, other in zip(names[1:], frames[1:], strict=True):
        if other != frames[0]:
            raise ValueError(f"run {name!r}'s frame census differs from {names[0]!r}'s: not the same ground truth")


def _fp_counts(
    census: Sequence[FrameCensus], seqs: Sequence[str], categories: Sequence[str], threshold: float | None
) -> tuple[np.ndarray, np.ndarray]:
    """(S, C) negative frames and false positives on them, per sequence and category."""
    thr = -math.inf if threshold is None else float(threshold)
    row = {s: i for i, s in enumerate(seqs)}
    neg = np.zeros((len(seqs), len(categories)), dtype=np.int64)
    fp = np.zeros_like(neg)
    for f in census:
        for j, c in enumerate(categories):
            if c not in f.present:
                neg[row[f.sequence_id], j] += 1
                fp[row[f.sequence_id], j] += int(np.sum(np.asarray(f.negative_scores.get(c, ())) >= thr))
    return neg, fp


def mean_over_sets(results: Sequence[BootstrapResult]) -> BootstrapResult:
    """The mean over independently scored data sets of each run's mean AP, draw by draw.

    The sets must have the same runs and the same number of draws; the result has no
    categories (only the mean column).
    """
    if not results:
        raise ValueError("mean_over_sets: no results given")
    first = results[0]
    for r in results[1:]:
        if r.runs != first.runs or r.draws.shape[0] != first.draws.shape[0]:
            raise ValueError("mean_over_sets: every set needs the same runs and number of draws")
    point = np.mean([r.point[:, -1] for r in results], axis=0)[:, None]
    draws = np.mean([r.draws[:, :, -1] for r in results], axis=0)[:, :, None]
    return BootstrapResult(first.runs, (), point, draws)


def format_bootstrap(
    sets: Sequence[tuple[str, BootstrapResult]], level: float = 0.95, per_category: bool = True
) -> str:
    """Markdown tables: each run's mean AP with its interval per set (and the mean over sets
    when there are several), each later run's difference from the first, and per category."""
    runs = sets[0][1].runs
    pct = f"{100 * level:g} %"
    rows = list(sets)
    if len(sets) > 1:
        rows.append(("mean of the sets", mean_over_sets([r for _, r in sets])))
    head = ["set", "videos"] + [f"{n} [{pct}]" for n in runs]
    head += [f"{n} − {runs[0]} [{pct}]" for n in runs[1:]] + [f"P({n} > {runs[0]})" for n in runs[1:]]
    lines = ["| " + " | ".join(head) + " |", "|---|---:|" + "---:|" * (len(head) - 2)]
    for label, res in rows:
        cells = [label, str(res.num_sequences or "")]
        for i in range(len(runs)):
            p, lo, hi = res.interval(i, level=level)
            cells.append(f"{p:.4f} [{lo:.4f}, {hi:.4f}]")
        diffs = [res.difference(i, 0, level=level) for i in range(1, len(runs))]
        cells += [f"{p:+.4f} [{lo:+.4f}, {hi:+.4f}]" for p, lo, hi, _ in diffs]
        cells += [f"{share:.2f}" for *_, share in diffs]
        lines.append("| " + " | ".join(cells) + " |")
    for label, res in sets:
        if res.fp_point is None:
            continue
        lines += ["", f"false positives per negative frame, {label} [{pct}]", ""]
        lines.append("| run | " + " | ".join(res.categories) + " | mean |")
        lines.append("|---|" + "---:|" * (len(res.categories) + 1))
        for i, name in enumerate(runs):
            cells = []
            for c in (*res.categories, "mean"):
                p, lo, hi = res.fp_interval(i, c, level)
                cells.append(f"{p:.3f} [{lo:.3f}, {hi:.3f}]")
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    if per_category and len(runs) > 1:
        for label, res in sets:
            lines += ["", f"per category, {label}: {runs[-1]} − {runs[0]} [{pct}]", ""]
            lines.append("| " + " | ".join(res.categories) + " |")
            lines.append("|" + "---:|" * len(res.categories))
            cells = []
            for c in res.categories:
                p, lo, hi, _ = res.difference(len(runs) - 1, 0, c, level)
                cells.append(f"{p:+.3f} [{lo:+.3f}, {hi:+.3f}]")
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot_bootstrap(sets: Sequence[tuple[str, BootstrapResult]], path, level: float = 0.95) -> None:
    """One panel per set (and the mean of the sets): the draws of each later run's mean AP
    minus the base run's (one run: that run's mean AP), with the point estimate and interval."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    rows = list(sets)
    if len(sets) > 1:
        rows.append(("mean of the sets", mean_over_sets([r for _, r in sets])))
    runs = rows[0][1].runs
    fig, axes = plt.subplots(1, len(rows), figsize=(4.5 * len(rows), 3.4), squeeze=False)
    for ax, (label, res) in zip(axes[0], rows, strict=True):
        if len(runs) == 1:
            series = [(runs[0], res.draws[:, 0, -1], res.interval(0, level=level))]
            ax.set_xlabel("mean AP@0.5 3D IoU")
        else:
            series = [(f"{runs[i]} − {runs[0]}", res.draws[:, i, -1] - res.draws[:, 0, -1],
                       res.difference(i, 0, level=level)[:3]) for i in range(1, len(runs))]
            ax.axvline(0.0, color="k", lw=0.8)
            ax.set_xlabel("difference of mean AP@0.5 3D IoU")
        for name, x, (p, lo, hi) in series:
            line = ax.hist(x[np.isfinite(x)], bins=40, alpha=0.5, label=f"{name}: {p:+.3f} [{lo:+.3f}, {hi:+.3f}]")[2][0]
            ax.axvline(p, color=line.get_facecolor(), lw=1.5)
            ax.axvspan(lo, hi, color=line.get_facecolor(), alpha=0.12)
        ax.set_title(label if not res.num_sequences else f"{label} ({res.num_sequences} videos)")
        ax.legend(fontsize=7)
    fig.suptitle(f"paired bootstrap over videos ({rows[0][1].draws.shape[0]} draws, {100 * level:g} % intervals)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
