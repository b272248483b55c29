"""``catpose average``: average the weights of several checkpoints of one network ("model soup").

Example::

    catpose average runs/a/model.pt runs/b/model.pt --out runs/soup/model.pt
    catpose track clip.mp4 --weights cpu_cup_mug_shoe --cue-weights runs/soup/model.pt ...

For fine-tunes of one warm start (e.g. ``catpose train-track`` runs with other seeds or
augmentations): the inputs must share their network layout (config sections ``model``,
``tracknet``, ``decode``) and tensors; training settings may differ. The output keeps the first
checkpoint's config and lists its inputs under ``averaged_from``
(:func:`catpose.models.average_checkpoints`).
"""

from __future__ import annotations

from pathlib import Path

from catpose.cli._args import check_in_file, check_out_file


def register(subparsers) -> None:
    p = subparsers.add_parser("average", help="average the weights of checkpoints of one network (model soup)",
                              description=__doc__.splitlines()[0])
    p.add_argument("checkpoints", nargs="+", type=Path, help="two or more catpose checkpoints (.pt)")
    p.add_argument("--out", type=Path, required=True, help="output checkpoint (.pt)")
    p.set_defaults(func=run)


def run(args) -> int:
    from catpose.models import average_checkpoints

    paths = [check_in_file(p, "checkpoint") for p in args.checkpoints]
    out = average_checkpoints(paths, check_out_file(args.out))
    print(f"{out}: average of {len(paths)} checkpoints")
    return 0
