"""Single-frame vs tracker on annotated videos: AP, 2D error, viewpoint AP, jitter, id switches, fps.

Every mode runs on every sequence in one process, interleaved sequence by sequence (so a load
change on a shared machine hits all modes alike); frames/s counts the whole per-frame call
(preprocess, network, decode, PnP, association, filter).

Modes:
    single_frame   catpose.Predictor alone (no ids; the reference for frames/s and accuracy)
    sf_ids         Tracker(smoothing="none"): the single-frame poses with track ids
    sf_kalman      Tracker(smoothing="kalman"): single-frame + Kalman (CenterPoseTrack's baseline)
    sf_kalman_coast  the same, also reporting coasting tracks (predicted poses when unmatched)

Usage:
    python benchmarks/track_eval.py --data data/trk/sequences/test --weights W.pt --out runs/track_eval
    python benchmarks/track_eval.py ... --modes sf_ids,sf_kalman --max-sequences 10 --set kalman.accel_sigma_rel=0.02

Writes OUT/{gt,MODE}.jsonl, OUT/results.json and prints a markdown table.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from catpose.cli.track import ground_truth_line, prediction_line
from catpose.evaluation.evaluator import evaluate_records
from catpose.evaluation.formats import FrameRecord
from catpose.evaluation.temporal import read_tracked, temporal_metrics
from catpose.inference.predictor import Predictor
from catpose.tracking.sources import Frame, iter_objectron
from catpose.tracking.tracker import Tracker, TrackerConfig

MODES = ("single_frame", "sf_ids", "sf_kalman", "sf_kalman_coast")


def _parse(value: str, like):
    if isinstance(like, bool):
        if value.lower() not in ("true", "false", "1", "0"):
            raise SystemExit(f"--set: expected true/false, got {value!r}")
        return value.lower() in ("true", "1")
    return type(like)(value)


def _override(cfg: TrackerConfig, items: list[str]) -> TrackerConfig:
    """``kalman.accel_sigma_rel=0.02`` / ``association.gate=1.0`` / ``disp_sigma_rel=0.05``."""
    for item in items:
        key, _, value = item.partition("=")
        parts = key.split(".")
        if len(parts) == 2:
            sub = getattr(cfg, parts[0])
            value = _parse(value, getattr(sub, parts[1]))
            cfg = cfg.replace(**{parts[0]: dataclasses.replace(sub, **{parts[1]: value})})
        else:
            cfg = cfg.replace(**{key: _parse(value, getattr(cfg, key))})
    return cfg


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="Objectron data (sequences or shards)")
    ap.add_argument("--weights", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--modes", default=",".join(MODES))
    ap.add_argument("--max-sequences", type=int, default=0)
    ap.add_argument("--set", action="append", default=[], help="TrackerConfig override a.b=value")
    ap.add_argument("--cache-network", action="store_true",
                    help="run the network once per frame and reuse its outputs in every mode (accuracy "
                         "runs on a slow machine; frames/s is then not reported)")
    args = ap.parse_args(argv)
    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    bad = [m for m in modes if m not in MODES]
    if bad:
        print(f"unknown modes {bad}; expected {list(MODES)}", file=sys.stderr)
        return 2
    predictor = Predictor.from_checkpoint(args.weights)
    if args.cache_network:
        predictor.backend = _CachedBackend(predictor.backend)
    base = _override(TrackerConfig(), args.set)
    trackers = {
        "sf_ids": Tracker(predictor, base.replace(smoothing="none")),
        "sf_kalman": Tracker(predictor, base.replace(smoothing="kalman")),
        "sf_kalman_coast": Tracker(predictor, base.replace(smoothing="kalman", output_coasting=True)),
    }
    trackers = {m: None if m == "single_frame" else trackers[m] for m in modes}
    on_sequence = predictor.backend.cache.clear if args.cache_network else None  # modes interleave per sequence
    results = run_modes(predictor, trackers, args.data, args.out, args.max_sequences,
                        {"config": dataclasses.asdict(base)}, on_sequence=on_sequence,
                        report_fps=not args.cache_network)
    print(_table(results))
    return 0


def run_modes(predictor: Predictor, trackers: dict, data: Path, out: Path, max_sequences: int = 0,
              info: dict | None = None, on_sequence=None, report_fps: bool = True) -> dict:
    """Run every mode on every sequence of ``data``, interleaved sequence by sequence, and score.

    ``trackers`` maps a mode name to its :class:`Tracker`, or to None for the single-frame
    estimator alone (``predictor``, no ids). Writes ``OUT/gt.jsonl``, ``OUT/<mode>.jsonl``
    (``:`` in names becomes ``_``) and ``OUT/results.json``; returns the results (``info`` merged
    in). ``on_sequence()`` is called before each sequence.
    """
    modes = list(trackers)
    seqs: dict[str, list[Frame]] = {}
    for f in iter_objectron(data):
        seqs.setdefault(f.sequence_id, []).append(f)
    names = list(seqs)[: max_sequences or None]
    lines = {m: [] for m in modes}
    gt_lines, seconds, frames = [], dict.fromkeys(modes, 0.0), 0
    for name in tqdm(names, desc="sequences"):
        seq = seqs[name]
        if on_sequence is not None:
            on_sequence()
        gt_lines += [ground_truth_line(f.sample) for f in seq]
        frames += len(seq)
        for m in modes:
            tr = trackers[m]
            if tr is not None:
                tr.reset()
            t0 = time.perf_counter()
            for f in seq:  # the frame's ground plane (and camera pose), as catpose val and catpose track use them
                plane = f.sample.plane if f.sample is not None else None
                if tr is None:
                    lines[m].append(_untracked_line(f, predictor.predict(f.image, f.camera, plane=plane)))
                else:
                    T_wc = f.sample.T_world_from_cam if f.sample is not None else None
                    lines[m].append(prediction_line(f, tr.update(f.image, f.camera, plane=plane, T_world_from_cam=T_wc)))
            seconds[m] += time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    _write(out / "gt.jsonl", gt_lines)
    gt_recs = [FrameRecord.from_json(d, "gt") for d in gt_lines]
    gt_tracked = read_tracked(out / "gt.jsonl", "gt")
    results = {"frames": frames, "sequences": len(names), **(info or {}), "modes": {}}
    for m in modes:
        fname = re.sub(r"[^A-Za-z0-9_.=-]+", "_", m).strip("_")
        _write(out / f"{fname}.jsonl", lines[m])
        ev = evaluate_records(gt_recs, [FrameRecord.from_json(d, "pred") for d in lines[m]])
        h = ev.headline("ranked")
        row = {
            "ap_iou3d_0.5": h["ap_iou3d_0.5"], "mean_error_2d": h["mean_error_2d"],
            "ap_azimuth_15": h["ap_azimuth_15"], "ap_elevation_10": h["ap_elevation_10"],
            "fps": frames / max(seconds[m], 1e-9) if report_fps else None,
        }
        if trackers[m] is not None:
            row["temporal"] = temporal_metrics(gt_tracked, read_tracked(out / f"{fname}.jsonl", "pred")).to_json()
        results["modes"][m] = row
    (out / "results.json").write_text(json.dumps(results, indent=1))
    return results


class _CachedBackend:
    """The backend's outputs memoised by the input bytes (identical inputs → identical outputs)."""

    def __init__(self, backend) -> None:
        self.backend, self.name, self.cache = backend, backend.name, {}

    def __call__(self, x):
        import hashlib

        key = hashlib.sha1(x.tobytes()).hexdigest()
        if key not in self.cache:
            self.cache[key] = self.backend(x)
        return self.cache[key]


def _untracked_line(frame: Frame, poses) -> dict:
    from catpose.evaluation.formats import frame_record_from_poses

    return frame_record_from_poses(FrameRecord(frame.sequence_id, frame.frame_id, (), frame.camera), poses).to_json()


def _write(path: Path, lines: list[dict]) -> None:
    with path.open("w", encoding="utf-8") as f:
        for d in lines:
            f.write(json.dumps(d, separators=(",", ":")) + "\n")


def _fmt(v, nd=3) -> str:
    return "–" if v is None or (isinstance(v, float) and not np.isfinite(v)) else f"{v:.{nd}f}"


def _table(results: dict) -> str:
    cats = [c for c in next(iter(results["modes"].values()))["ap_iou3d_0.5"] if c != "mean"]
    head = ("| mode | AP@0.5 3D IoU (" + " / ".join(cats) + " / mean) | 2D err | AP az 15° | AP el 10° | "
            "jitter rot (°) | jitter 2D (px) | motion err rot (°) / 2D (px) | id sw /100 | frag /100 | frames/s |")
    rows = [head, "|" + "---|" * 11]
    for m, r in results["modes"].items():
        t = r.get("temporal") or {}
        ap = " / ".join(_fmt(r["ap_iou3d_0.5"][c]) for c in cats + ["mean"])
        rows.append(
            f"| {m} | {ap} | {_fmt(r['mean_error_2d']['mean'], 4)} | {_fmt(r['ap_azimuth_15']['mean'])} | "
            f"{_fmt(r['ap_elevation_10']['mean'])} | {_fmt(t.get('jitter_rot_deg'), 2)} | "
            f"{_fmt(t.get('jitter_2d_px'), 2)} | {_fmt(t.get('motion_error_rot_deg'), 2)} / "
            f"{_fmt(t.get('motion_error_2d_px'), 2)} | {_fmt(t.get('id_switches_per_100'), 2)} | "
            f"{_fmt(t.get('fragmentations_per_100'), 2)} | {_fmt(r['fps'], 1)} |"
        )
    rows.append(f"\n{results['frames']} frames, {results['sequences']} sequences")
    return "\n".join(rows)


if __name__ == "__main__":
    sys.exit(main())
