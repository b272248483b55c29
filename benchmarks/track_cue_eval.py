"""Single-frame vs single-frame + Kalman vs cue-conditioned trackers, on annotated videos, one run.

Extends ``benchmarks/track_eval.py`` (same metrics, table and interleaving: every mode runs on
every sequence in one process, sequence by sequence, so load changes on a shared machine hit all
modes alike) with one mode per cue model: ``cue:NAME`` = ``Tracker(weights, cue_model=PATH)``
(Kalman smoothing; the first frame and re-detections from the single-frame estimator), and with
``--raw`` also ``cue_raw:NAME``: the same without the filter (``smoothing="none"``: the cue
network's own poses, conditioned on its previous output), and with ``--world`` also ``sf_world``
and ``cue_world:NAME``: ``smoothing="world"`` (each track's poses averaged in the world frame with
the frames' camera poses) without and with each cue model.

Usage:
    python benchmarks/track_cue_eval.py --data data/trk/sequences/test \\
        --weights src/catpose/assets/weights/cpu_cup_mug_shoe/best.pt \\
        --cue seed=runs/track_seed/model.pt --cue centerposetrack=runs/track_centerposetrack/model.pt \\
        --out runs/track_cue_eval

With ``--sweep KEY=V1,V2,...`` every cue model also runs once per value (mode
``cue:NAME[KEY=V]``, Kalman smoothing), and with ``--variant LABEL:KEY=V,KEY=V`` once per set of
overrides (mode ``cue:NAME[LABEL]``), all interleaved in the same run — for choosing a tracker
setting on a val split:

    python benchmarks/track_cue_eval.py --data data/trk/sequences/val --weights ... \
        --cue seed110=runs/track_seed_long/model.pt --no-single-frame \
        --sweep kalman.accel_sigma_rel=0.01,0.03,0.1,0.3 \
        --variant loose:kalman.accel_sigma_rel=0.1,kalman.scale_process_var=1 --out runs/sweep_val

Writes OUT/{gt,MODE}.jsonl, OUT/results.json and prints a markdown table.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import torch  # noqa: E402
from track_eval import _override, _table, run_modes  # noqa: E402

from catpose.inference.predictor import Predictor  # noqa: E402
from catpose.tracking.network import load_cue_model  # noqa: E402
from catpose.tracking.tracker import Tracker, TrackerConfig  # noqa: E402


def tracker_variants(base: TrackerConfig, sweep: str | None, variants: list[str]) -> list[tuple[str, TrackerConfig]]:
    """(label, config) per ``--sweep KEY=V1,V2`` value and per ``--variant LABEL:KEY=V,KEY=V``;
    ValueError naming the option for a malformed one."""
    items: list[tuple[str, str, list[str]]] = []  # (option, label, overrides)
    if sweep:
        key, sep, values = sweep.partition("=")
        vals = [v for v in values.split(",") if v]
        if not sep or not key or not vals:
            raise ValueError(f"--sweep: expected KEY=V1,V2,..., got {sweep!r}")
        items += [(f"--sweep {sweep}", f"{key.rsplit('.', 1)[-1]}={v}", [f"{key}={v}"]) for v in vals]
    for item in variants:
        label, sep, sets = item.partition(":")
        if not sep or not label or not sets:
            raise ValueError(f"--variant: expected LABEL:KEY=V[,KEY=V...], got {item!r}")
        items.append((f"--variant {item}", label, sets.split(",")))
    out = []
    for option, label, sets in items:
        try:
            out.append((label, _override(base, sets)))
        except (AttributeError, TypeError, ValueError) as exc:
            raise ValueError(f"{option}: {exc}") from None
    return out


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
    ap.add_argument("--only", default=None, metavar="MODE[,MODE...]",
                    help="run only these modes (e.g. sf_world; the untracked single_frame needs no tracker)")
    ap.add_argument("--world", action="store_true",
                    help="also sf_world and cue_world:NAME (smoothing=world: the camera poses of the data)")
    ap.add_argument("--set", action="append", default=[], help="TrackerConfig override a.b=value")
    ap.add_argument("--sweep", default=None, metavar="KEY=V1,V2,...",
                    help="also run every cue model (Kalman) once per value of one TrackerConfig key")
    ap.add_argument("--variant", action="append", default=[], metavar="LABEL:KEY=V[,KEY=V...]",
                    help="also run every cue model with these TrackerConfig overrides (repeatable; "
                         "smoothing=none is allowed)")
    ap.add_argument("--backend", choices=("torch", "onnx"), default="torch",
                    help="runtime of the estimator and the cue models (onnx: .onnx files from catpose export onnx)")
    ap.add_argument("--threads", type=int, default=1,
                    help="torch / onnxruntime threads (default 1, as every frames/s in docs/tracking.md)")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    os.environ.setdefault("CATPOSE_ORT_THREADS", str(args.threads))
    predictor = Predictor.from_checkpoint(args.weights, backend=args.backend)
    base = _override(TrackerConfig(), args.set).replace(smoothing="kalman")
    try:
        sweep = tracker_variants(base, args.sweep, args.variant)
    except ValueError as exc:
        print(exc, file=sys.stderr)
        return 2
    trackers: dict[str, Tracker | None] = {}
    if not args.no_single_frame:
        trackers = {"single_frame": None, "sf_ids": Tracker(predictor, base.replace(smoothing="none")),
                    "sf_kalman": Tracker(predictor, base)}
        if args.world:
            trackers["sf_world"] = Tracker(predictor, base.replace(smoothing="world"))
    for item in args.cue:
        name, sep, path = item.partition("=")
        if not sep or not name or not path:
            print(f"--cue: expected NAME=PATH, got {item!r}", file=sys.stderr)
            return 2
        try:
            cue_model = load_cue_model(path, backend=args.backend)
            trackers[f"cue:{name}"] = Tracker(predictor, base, cue_model=cue_model)
            if args.world:
                trackers[f"cue_world:{name}"] = Tracker(predictor, base.replace(smoothing="world"), cue_model=cue_model)
            if args.raw:
                trackers[f"cue_raw:{name}"] = Tracker(predictor, base.replace(smoothing="none"), cue_model=cue_model)
            for label, cfg in sweep:
                trackers[f"cue:{name}[{label}]"] = Tracker(predictor, cfg, cue_model=cue_model)
        except (FileNotFoundError, ValueError) as exc:
            print(f"--cue {item}: {exc}", file=sys.stderr)
            return 2
    if args.only:
        keep = [m for m in args.only.split(",") if m]
        bad = [m for m in keep if m not in trackers]
        if bad:
            print(f"--only: unknown modes {bad}; this run has {list(trackers)}", file=sys.stderr)
            return 2
        trackers = {m: trackers[m] for m in keep}
    results = run_modes(predictor, trackers, args.data, args.out, args.max_sequences,
                        {"config": dataclasses.asdict(base), "cue_models": args.cue,
                         "sweep": args.sweep})
    print(_table(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
