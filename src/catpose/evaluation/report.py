"""Reports of an :class:`~catpose.evaluation.results.EvalResult`: the seed's table, files, plots.

:func:`format_table` gives the seed's table (rows: AP@0.5 3D IoU ↑, mean 2D error ↓,
AP@15° azimuth ↑, AP@10° elevation ↑; columns: categories, symmetric ones starred, and Mean)
as Markdown. :func:`write_report` writes a run folder::

    DIR/metrics.md       the table (chosen variant) + the other variant's AP@0.5 + counts
    DIR/metrics.csv      one row per category (+ mean): counts, headline APs of both variants, means
    DIR/metrics.json     everything: settings, thresholds, both variants' full AP curves, means
    DIR/per_frame.jsonl  per-frame, per-prediction errors (re-score with :func:`read_per_frame`)
    DIR/ap_curves.png    AP vs threshold for IoU / 2D / azimuth / elevation, one line per category
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from catpose.evaluation.results import VARIANTS, EvalResult, FrameEvaluation, Variant

_ROWS = (
    ("ap_iou3d_0.5", "AP @ 0.5 3D IoU ↑"),
    ("mean_error_2d", "Mean 2D error (normalised) ↓"),
    ("ap_azimuth_15", "AP @ 15° azimuth ↑"),
    ("ap_elevation_10", "AP @ 10° elevation ↑"),
)
_PLOTTED = ("iou3d", "error_2d", "azimuth", "elevation")


def _fmt(x: float) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.4f}"


def _columns(result: EvalResult) -> list[tuple[str, str]]:
    cols = [(c.category, c.category + ("*" if c.symmetric else "")) for c in result.categories]
    return cols + [("mean", "Mean")]


def format_table(result: EvalResult, variant: Variant = "ranked") -> str:
    """The seed's table as Markdown, for AP variant ``variant``."""
    cols = _columns(result)
    head = result.headline(variant)
    lines = [
        f"| Metric ({variant} AP) | " + " | ".join(label for _, label in cols) + " |",
        "|---|" + "---:|" * len(cols),
    ]
    for key, label in _ROWS:
        lines.append(f"| {label} | " + " | ".join(_fmt(head[key][c]) for c, _ in cols) + " |")
    return "\n".join(lines)


def other_variant_line(result: EvalResult, variant: Variant = "ranked") -> str:
    """One line with the other variant's AP@0.5 3D IoU per category and mean."""
    other: Variant = "official" if variant == "ranked" else "ranked"
    row = result.ap("iou3d", other)
    cells = ", ".join(f"{label} {_fmt(row[c])}" for c, label in _columns(result))
    return f"{other} AP @ 0.5 3D IoU: {cells}"


def summary_text(result: EvalResult, variant: Variant = "ranked") -> str:
    """Table + other-variant line + counts + legend (what ``catpose eval`` prints)."""
    counts = ", ".join(
        f"{c.category} {c.num_frames}/{c.num_instances}/{c.num_predictions}/{c.num_matched}"
        for c in result.categories
    )
    s = result.settings
    legend = (
        f"* symmetric (best of {s.get('num_angles', 100)} rotations). "
        f"rescale: {s.get('rescale', '?')}. 2D error thresholds: CenterPose's linspace(0, 0.1, 21). "
        "ranked = predictions sorted by confidence (CenterPose); official = image order "
        "(Objectron's code). AP is not capped at 1 (no one-to-one matching)."
    )
    return "\n".join(
        [
            format_table(result, variant),
            "",
            other_variant_line(result, variant),
            f"frames/instances/predictions/matched: {counts}",
            legend,
        ]
    )


def write_csv(result: EvalResult, path: Path) -> None:
    fields = [
        "category",
        "symmetric",
        "num_frames",
        "num_instances",
        "num_instances_official",
        "num_predictions",
        "num_matched",
    ]
    aps = [
        (m, v)
        for m in ("iou3d", "azimuth", "elevation", "error_2d", "add", "adds")
        for v in VARIANTS
    ]
    ap_cols = [f"ap_{m}@{result.specs[m].headline_threshold:g}_{v}" for m, v in aps]
    mean_cols = [f"mean_{m}" for m in result.specs]
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(fields + ap_cols + mean_cols)
        for c in result.categories:
            row = [
                c.category,
                int(c.symmetric),
                c.num_frames,
                c.num_instances,
                c.num_instances_official,
                c.num_predictions,
                c.num_matched,
            ]
            row += [_fmt(c.ap(m, v, specs=result.specs)) for m, v in aps]
            row += [_fmt(c.means[m]) for m in result.specs]
            w.writerow(row)
        mean_row = ["mean", "", "", "", "", "", ""]
        mean_row += [_fmt(result.ap(m, v)["mean"]) for m, v in aps]
        mean_row += [_fmt(result.mean(m)["mean"]) for m in result.specs]
        w.writerow(mean_row)


def write_per_frame(frames: tuple[FrameEvaluation, ...], path: Path) -> None:
    with path.open("w", encoding="utf-8") as f:
        for fe in frames:
            f.write(json.dumps(fe.to_json(), separators=(",", ":")) + "\n")


def read_per_frame(path: str | Path) -> list[FrameEvaluation]:
    """Read ``per_frame.jsonl`` back (then :func:`~catpose.evaluation.results.aggregate`)."""
    path = Path(path)
    out = []
    with path.open(encoding="utf-8") as f:
        for lineno, line in enumerate(f, start=1):
            if not line.strip():
                continue
            try:
                out.append(FrameEvaluation.from_json(json.loads(line)))
            except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
                raise ValueError(f"{path}:{lineno}: bad per-frame record: {exc}") from None
    return out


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
    paths["metrics.md"].write_text("\n".join(md), encoding="utf-8")
    write_csv(result, paths["metrics.csv"])
    data = result.to_json() | {"variant": variant}
    paths["metrics.json"].write_text(json.dumps(data, indent=1, allow_nan=False), encoding="utf-8")
    write_per_frame(result.frames, paths["per_frame.jsonl"])
    plot_ap_curves(result, paths["ap_curves.png"], variant)
    return paths


def headline_array(result: EvalResult, variant: Variant = "ranked") -> np.ndarray:
    """(4, C+1) the table's numbers (rows as :func:`format_table`, last column the mean)."""
    head = result.headline(variant)
    cols = [c for c, _ in _columns(result)]
    return np.array([[head[k][c] for c in cols] for k, _ in _ROWS], dtype=np.float64)
