"""Single-frame vs single-frame + Kalman vs cue-conditioned trackers, on annotated videos, one run.

Extends ``benchmarks/track_eval.py`` (same metrics, table and interleaving: every mode runs on
every sequence in one process, sequence by sequence, so load changes on a shared machine hit all
modes alike) with one mode per cue model: ``cue:NAME`` = ``Tracker(weights, cue_model=PATH)``
(Kalman smoothing; the first frame and re-detections from the single-frame estimator), and with
``--raw`` also ``cue_raw:NAME``: the same without the filter (``smoothing="none"``: the cue
network's own poses, conditioned on its previous output).

Usage:
    python benchmarks/track_cue_eval.py --data data/trk/sequences/test \\
        --weights src/catpose/assets/weights/cpu_cup_mug_shoe/best.pt \\
        --cue seed=runs/track_seed/model.pt --cue centerposetrack=runs/track_centerposetrack/model.pt \\
        --out runs/track_cue_eval

Writes OUT/{gt,MODE}.jsonl, OUT/results.json and prints a markdown table.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parent))
from track_eval import _override, _table, _untracked_line, _write  # noqa: E402

from catpose.cli.track import ground_truth_line, prediction_line  # noqa: E402
from catpose.evaluation.evaluator import evaluate_records  # noqa: E402
from catpose.evaluation.formats import FrameRecord  # noqa: E402
from catpose.evaluation.temporal import read_tracked, temporal_metrics  # noqa: E402
from catpose.inference.predictor import Predictor  # noqa: E402
from catpose.tracking.network import load_cue_model  # noqa: E402
from catpose.tracking.sources import Frame, iter_objectron  # noqa: E402
from catpose.tracking.tracker import Tracker, TrackerConfig  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="Objectron data (sequences or shards)")
    ap.add_argument("--weights", type=Path, required=True, help="single-frame estimator")
    ap.add_argument("--cue", action="append", default=[], metavar="NAME=PATH", help="a cue model (repeatable)")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--max-sequences", type=int, default=0)
    ap.add_argument("--raw", action="store_true", help="also each cue model without the Kalman filter")
    ap.add_argument("--no-single-frame", action="store_true",
                    help="skip the single_frame, sf_ids (its poses with track ids) and sf_kalman modes")
    ap.add_argument("--set", action="append", default=[], help="TrackerConfig override a.b=value")
    args = ap.parse_args(argv)
    predictor = Predictor.from_checkpoint(args.weights)
    base = _override(TrackerConfig(), args.set).replace(smoothing="kalman")
    trackers: dict[str, Tracker | None] = {}
    if not args.no_single_frame:
        trackers = {"single_frame": None, "sf_ids": Tracker(predictor, base.replace(smoothing="none")),
                    "sf_kalman": Tracker(predictor, base)}
    for item in args.cue:
        name, sep, path = item.partition("=")
        if not sep or not name or not path:
            print(f"--cue: expected NAME=PATH, got {item!r}", file=sys.stderr)
            return 2
        try:
            cue_model = load_cue_model(path)
            trackers[f"cue:{name}"] = Tracker(predictor, base, cue_model=cue_model)
            if args.raw:
                trackers[f"cue_raw:{name}"] = Tracker(predictor, base.replace(smoothing="none"), cue_model=cue_model)
        except (FileNotFoundError, ValueError) as exc:
            print(f"--cue {item}: {exc}", file=sys.stderr)
            return 2
    modes = list(trackers)
    seqs: dict[str, list[Frame]] = {}
    for f in iter_objectron(args.data):
        seqs.setdefault(f.sequence_id, []).append(f)
    names = list(seqs)[: args.max_sequences or None]
    lines = {m: [] for m in modes}
    gt_lines, seconds, frames = [], dict.fromkeys(modes, 0.0), 0
    for name in tqdm(names, desc="sequences"):
        seq = seqs[name]
        gt_lines += [ground_truth_line(f.sample) for f in seq]
        frames += len(seq)
        for m in modes:
            tr = trackers[m]
            if tr is not None:
                tr.reset()
            t0 = time.perf_counter()
            for f in seq:
                if tr is None:
                    lines[m].append(_untracked_line(f, predictor.predict(f.image, f.camera)))
                else:
                    lines[m].append(prediction_line(f, tr.update(f.image, f.camera)))
            seconds[m] += time.perf_counter() - t0
    args.out.mkdir(parents=True, exist_ok=True)
    _write(args.out / "gt.jsonl", gt_lines)
    gt_recs = [FrameRecord.from_json(d, "gt") for d in gt_lines]
    gt_tracked = read_tracked(args.out / "gt.jsonl", "gt")
    results = {"frames": frames, "sequences": len(names), "config": dataclasses.asdict(base),
               "cue_models": args.cue, "modes": {}}
    for m in modes:
        fname = m.replace(":", "_")
        _write(args.out / f"{fname}.jsonl", lines[m])
        ev = evaluate_records(gt_recs, [FrameRecord.from_json(d, "pred") for d in lines[m]])
        h = ev.headline("ranked")
        row = {
            "ap_iou3d_0.5": h["ap_iou3d_0.5"], "mean_error_2d": h["mean_error_2d"],
            "ap_azimuth_15": h["ap_azimuth_15"], "ap_elevation_10": h["ap_elevation_10"],
            "fps": frames / max(seconds[m], 1e-9),
        }
        if m != "single_frame":
            row["temporal"] = temporal_metrics(gt_tracked, read_tracked(args.out / f"{fname}.jsonl", "pred")).to_json()
        results["modes"][m] = row
    (args.out / "results.json").write_text(json.dumps(results, indent=1))
    print(_table(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
