"""Reports of an :class:`~catpose.evaluation.results.EvalResult`: the seed's table, files, plots.

:func:`format_table` gives the seed's table (rows: AP@0.5 3D IoU ↑, mean 2D error ↓,
AP@15° azimuth ↑, AP@10° elevation ↑, then false positives per negative frame ↓ and per positive
frame ↓; columns: categories — ``cup*`` when the ground truth marks all its instances symmetric,
``cup(*)`` some of them — then categories that have false positives but no evaluated frame, and
Mean) as Markdown. :func:`write_report` writes a run folder::

    DIR/metrics.md       the table (chosen variant) + the other variant's AP@0.5 + counts
    DIR/metrics.csv      one row per category (+ mean): counts, headline APs of both variants,
                         means, false positives
    DIR/metrics.json     everything: settings, thresholds, both variants' full AP curves, means,
                         false positives, official recall
    DIR/per_frame.jsonl  per-frame, per-prediction errors, and one ``"kind": "frame"`` line per
                         ground-truth frame (categories present, negative predictions' scores);
                         re-score with :func:`read_per_frame_file`
    DIR/ap_curves.png    AP vs threshold for IoU / 2D / azimuth / elevation, one line per category
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
from pathlib import Path

import numpy as np

from catpose.evaluation.results import (
    VARIANTS,
    EvalResult,
    FrameCensus,
    FrameEvaluation,
    Variant,
)

_ROWS = (
    ("ap_iou3d_0.5", "AP @ 0.5 3D IoU ↑"),
    ("mean_error_2d", "Mean 2D error (normalised) ↓"),
    ("ap_azimuth_15", "AP @ 15° azimuth ↑"),
    ("ap_elevation_10", "AP @ 10° elevation ↑"),
)
_PLOTTED = ("iou3d", "error_2d", "azimuth", "elevation")


@contextlib.contextmanager
def _atomic(path: Path, newline: str | None = None):
    """Write a text file through a temporary file in its folder, renamed into place on success."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with tmp.open("w", encoding="utf-8", newline=newline) as f:
            yield f
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _fmt(x: float) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.4f}"


def _columns(result: EvalResult, fp_only: bool = True) -> list[tuple[str, str]]:
    """(key, label) of the table's columns: evaluated categories, then (``fp_only``) the
    categories that are only predicted (or have no counted instance), then the mean."""
    cols = [(c.category, c.label) for c in result.categories]
    if fp_only:
        evaluated = {c.category for c in result.categories}
        cols += [
            (f.category, f.category) for f in result.false_positives if f.category not in evaluated
        ]
    return cols + [("mean", "Mean")]


def _fp_label(result: EvalResult, where: str) -> str:
    thr = result.settings.get("fp_threshold")
    return f"FP / {where} frame ↓" + ("" if thr is None else f" (score ≥ {thr:g})")


def format_table(result: EvalResult, variant: Variant = "ranked") -> str:
    """The seed's table as Markdown, for AP variant ``variant``, with the false-positive rows."""
    cols = _columns(result)
    head = result.headline(variant)
    lines = [
        f"| Metric ({variant} AP) | " + " | ".join(label for _, label in cols) + " |",
        "|---|" + "---:|" * len(cols),
    ]
    for key, label in _ROWS:
        row = head[key]
        lines.append(
            f"| {label} | " + " | ".join(_fmt(row.get(c, math.nan)) for c, _ in cols) + " |"
        )
    if result.false_positives:
        for where in ("negative", "positive"):
            rate = result.fp_rate(where)  # type: ignore[arg-type]
            cells = " | ".join(_fmt(rate.get(c, math.nan)) for c, _ in cols)
            lines.append(f"| {_fp_label(result, where)} | {cells} |")
    return "\n".join(lines)


def other_variant_line(result: EvalResult, variant: Variant = "ranked") -> str:
    """One line with the other variant's AP@0.5 3D IoU per category and mean."""
    other: Variant = "official" if variant == "ranked" else "ranked"
    row = result.ap("iou3d", other)
    cells = ", ".join(f"{label} {_fmt(row[c])}" for c, label in _columns(result, fp_only=False))
    return f"{other} AP @ 0.5 3D IoU: {cells}"


def recall_flag_line(result: EvalResult) -> str | None:
    """A warning line when the official AP's recall exceeds 1 (duplicates counted), else None."""
    over = result.recall_over_one()
    if not over:
        return None
    cells = ", ".join(
        f"{c} {m}@{result.specs[m].headline_threshold:g} {r:.4f}"
        for c, row in over.items()
        for m, r in row.items()
    )
    return (
        f"WARNING official recall > 1 ({cells}): the official code has no one-to-one "
        "matching, so several predictions hit one instance; its AP can exceed 1"
    )


def false_positive_line(result: EvalResult) -> str:
    """Counts behind the false-positive rows: FP / frames per category."""
    if not result.false_positives:
        return "false positives: not available"
    neg = ", ".join(
        f"{f.category} {f.num_fp_negative}/{f.num_negative_frames}" for f in result.false_positives
    )
    pos = ", ".join(
        f"{f.category} {f.num_fp_positive}/{f.num_positive_frames}"
        for f in result.false_positives
        if f.num_positive_frames
    )
    return f"false positives/negative frames: {neg}; false positives/positive frames: {pos}"


def summary_text(result: EvalResult, variant: Variant = "ranked") -> str:
    """Table + other-variant line + counts + legend (what ``catpose eval`` prints)."""
    counts = ", ".join(
        f"{c.category} {c.num_frames}/{c.num_instances}/{c.num_predictions}/{c.num_matched}"
        f"/{c.num_duplicates}"
        for c in result.categories
    )
    s = result.settings
    legend = (
        f"* symmetric as the ground truth says (best of {s.get('num_angles', 100)} rotations; "
        "(*) = some instances). "
        f"rescale: {s.get('rescale', '?')}. 2D error thresholds: CenterPose's linspace(0, 0.1, 21). "
        "ranked = predictions sorted by confidence, matched one-to-one (a duplicate is a false "
        "positive; AP <= 1); official = image order, no one-to-one matching (Objectron's code; "
        "recall and AP can exceed 1). FP / negative frame: predictions of a category on "
        "ground-truth frames without it; FP / positive frame: predictions on its evaluated "
        "frames that are not a true positive at 0.5 3D IoU."
    )
    lines = [
        format_table(result, variant),
        "",
        other_variant_line(result, variant),
        f"frames/instances/predictions/matched/duplicates: {counts}",
        false_positive_line(result),
    ]
    flag = recall_flag_line(result)
    if flag:
        lines.append(flag)
    return "\n".join(lines + [legend])


def write_csv(result: EvalResult, path: Path) -> None:
    fields = [
        "category",
        "symmetric",
        "num_frames",
        "num_instances",
        "num_instances_official",
        "num_predictions",
        "num_matched",
        "num_duplicates",
        "official_recall_iou3d@0.5",
    ]
    fp_fields = [
        "num_negative_frames",
        "num_fp_negative",
        "fp_per_negative_frame",
        "num_positive_frames",
        "num_fp_positive",
        "fp_per_positive_frame",
    ]
    aps = [
        (m, v)
        for m in ("iou3d", "azimuth", "elevation", "error_2d", "add", "adds")
        for v in VARIANTS
    ]
    ap_cols = [f"ap_{m}@{result.specs[m].headline_threshold:g}_{v}" for m, v in aps]
    mean_cols = [f"mean_{m}" for m in result.specs]
    fps = {f.category: f for f in result.false_positives}

    def fp_cells(cat: str) -> list:
        f = fps.get(cat)
        if f is None:
            return [""] * len(fp_fields)
        return [
            f.num_negative_frames,
            f.num_fp_negative,
            _fmt(f.per_negative_frame),
            f.num_positive_frames,
            f.num_fp_positive,
            _fmt(f.per_positive_frame),
        ]

    evaluated = [c.category for c in result.categories]
    with _atomic(path, newline="") as f:
        w = csv.writer(f)
        w.writerow(fields + ap_cols + mean_cols + fp_fields)
        for c in result.categories:
            row = [
                c.category,
                int(c.symmetric),
                c.num_frames,
                c.num_instances,
                c.num_instances_official,
                c.num_predictions,
                c.num_matched,
                c.num_duplicates,
                _fmt(c.official_recall("iou3d", result.specs["iou3d"].headline_index))
                if "iou3d" in c.curves
                else "-",
            ]
            row += [_fmt(c.ap(m, v, specs=result.specs)) for m, v in aps]
            row += [_fmt(c.means[m]) for m in result.specs]
            w.writerow(row + fp_cells(c.category))
        for cat in fps:  # categories with false positives only
            if cat not in evaluated:
                blank = [cat] + [""] * (len(fields) - 1) + ["-"] * (len(ap_cols) + len(mean_cols))
                w.writerow(blank + fp_cells(cat))
        mean_row = ["mean"] + [""] * (len(fields) - 1)
        mean_row += [_fmt(result.ap(m, v)["mean"]) for m, v in aps]
        mean_row += [_fmt(result.mean(m)["mean"]) for m in result.specs]
        mean_fp = ["", "", _fmt(result.fp_rate("negative")["mean"])]
        mean_fp += ["", "", _fmt(result.fp_rate("positive")["mean"])]
        w.writerow(mean_row + mean_fp)


def write_per_frame(
    frames: tuple[FrameEvaluation, ...], path: Path, census: tuple[FrameCensus, ...] = ()
) -> None:
    """Per-(frame, category) errors, then one ``"kind": "frame"`` line per ground-truth frame."""
    with _atomic(path) as f:
        for fe in frames:
            f.write(json.dumps(fe.to_json(), separators=(",", ":")) + "\n")
        for fc in census:
            f.write(json.dumps(fc.to_json(), separators=(",", ":")) + "\n")


def read_per_frame_file(path: str | Path) -> tuple[list[FrameEvaluation], list[FrameCensus]]:
    """Read ``per_frame.jsonl`` back: the per-(frame, category) errors and the frame census
    (empty for files written before it was recorded); then
    :func:`~catpose.evaluation.results.aggregate`."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    frames, census = [], []
    with path.open(encoding="utf-8") as f:
        for lineno, line in enumerate(f, start=1):
            if not line.strip():
                continue
            try:
                d = json.loads(line)
                if isinstance(d, dict) and d.get("kind") == "frame":
                    census.append(FrameCensus.from_json(d))
                else:
                    frames.append(FrameEvaluation.from_json(d))
            except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
                raise ValueError(f"{path}:{lineno}: bad per-frame record: {exc}") from None
    return frames, census


def read_per_frame(path: str | Path) -> list[FrameEvaluation]:
    """Read the per-(frame, category) errors of ``per_frame.jsonl`` (see
    :func:`read_per_frame_file` for the frame census too)."""
    return read_per_frame_file(path)[0]


def plot_ap_curves(result: EvalResult, path: Path, variant: Variant = "ranked") -> None:
    """AP vs threshold (2x2: IoU, 2D error, azimuth, elevation), one line per category."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    for ax, metric in zip(axes.ravel(), _PLOTTED, strict=True):
        spec = result.specs[metric]
        for c in result.categories:
            ax.plot(
                spec.thresholds,
                c.curves[metric].ap(variant),
                marker=".",
                label=c.category + ("*" if c.symmetric else ""),
            )
        ax.axvline(spec.headline_threshold, color="0.7", linestyle="--", linewidth=1)
        ax.set_xlabel(spec.label)
        ax.set_ylabel(f"AP ({variant})")
        ax.set_title(f"AP vs {spec.label} threshold")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_report(
    result: EvalResult, out_dir: str | Path, variant: Variant = "ranked"
) -> dict[str, Path]:
    """Write metrics.md/.csv/.json, per_frame.jsonl and ap_curves.png; returns their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        name: out / name
        for name in (
            "metrics.md",
            "metrics.csv",
            "metrics.json",
            "per_frame.jsonl",
            "ap_curves.png",
        )
    }
    md = ["# Objectron evaluation", "", summary_text(result, variant), ""]
    with _atomic(paths["metrics.md"]) as f:
        f.write("\n".join(md))
    write_csv(result, paths["metrics.csv"])
    data = result.to_json() | {"variant": variant}
    with _atomic(paths["metrics.json"]) as f:
        f.write(json.dumps(data, indent=1, allow_nan=False))
    write_per_frame(result.frames, paths["per_frame.jsonl"], result.census)
    plot_ap_curves(result, paths["ap_curves.png"], variant)
    return paths


def headline_array(result: EvalResult, variant: Variant = "ranked") -> np.ndarray:
    """(4, C+1) the table's numbers (rows as :func:`format_table`, last column the mean)."""
    head = result.headline(variant)
    cols = [c for c, _ in _columns(result)]
    return np.array([[head[k][c] for c in cols] for k, _ in _ROWS], dtype=np.float64)
