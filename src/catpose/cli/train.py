"""``catpose train --config configs/X.yaml [--resume] [key.path=value ...]``."""

from __future__ import annotations

import argparse
import json
import logging

from catpose.cli._args import add_config_arguments

log = logging.getLogger(__name__)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "train",
        help="train the single-frame estimator",
        description=(
            "Train CenterPose from a YAML config into runs/<name>/ (config.yaml, train_log.csv, "
            "val_log.csv, last.pt, best.pt, tb/). Overrides: key.path=value, e.g. "
            "train.lr=1e-3 model.backbone=resnet18 name=myrun. Multi-GPU: torchrun "
            "--nproc_per_node=N -m catpose.cli train --config ..."
        ),
    )
    add_config_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from catpose.config import config_to_dict, load_config

    cfg = load_config(args.config, args.overrides)
    if args.print_config:
        print(json.dumps(config_to_dict(cfg), indent=2))
        return 0
    from catpose.engine.train import train

    result = train(cfg, resume=args.resume)
    print(
        json.dumps(
            {
                "run_dir": str(result.run_dir),
                "steps": result.steps,
                "epochs": result.epochs,
                "train_minutes": round(result.train_time_s / 60, 2),
                "images_per_s": round(result.images_per_s, 2),
                "final_loss": result.final_loss,
                "metrics": result.metrics,
            },
            indent=2,
        )
    )
    return 0
