"""``catpose train-track --config configs/track_cpu.yaml [--resume] [key.path=value ...]``."""

from __future__ import annotations

import argparse
import json

from catpose.cli._args import add_config_arguments


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "train-track",
        help="train the cue-conditioned tracker network",
        description=(
            "Train the cue network (catpose.tracking.network) on SequenceExample videos with "
            "simulated priors into runs/<name>/ (config.yaml, train_log.csv, last.pt, model.pt). "
            "Use the result with catpose track --cue-weights runs/<name>/model.pt. Overrides: "
            "key.path=value, e.g. tracknet.cues.cue_set=centerposetrack tracknet.transformer_depth=0 "
            "name=myrun."
        ),
    )
    add_config_arguments(p, "e.g. configs/track_cpu.yaml")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from catpose.config import config_to_dict
    from catpose.tracking.training import load_track_config, train_track

    cfg = load_track_config(args.config, args.overrides)
    if args.print_config:
        print(json.dumps(config_to_dict(cfg), indent=2))
        return 0
    result = train_track(cfg, resume=args.resume, progress=not args.no_progress)
    print(json.dumps({
        "run_dir": str(result.run_dir), "steps": result.steps,
        "train_minutes": round(result.train_time_s / 60, 2), "final_loss": result.last_loss,
        "val_loss": result.val_loss, "weights": str(result.run_dir / "model.pt"),
    }, indent=2))
    return 0
