"""``catpose export onnx``: export a checkpoint to a self-describing ONNX model.

Example::

    catpose export onnx --weights runs/train/cup/best.pt --out cup.onnx
    catpose export onnx --weights best.pt --out cup_256.onnx --input-size 256,256
    catpose predict clip.mp4 --weights cup.onnx --intrinsics 520,520,240,320 --out out

The ONNX file carries the categories, input size and normalisation in its metadata, so
``catpose predict`` and ``Predictor.from_checkpoint(path, backend="onnx")`` need nothing else.
A ``catpose train-track`` checkpoint (the tracker's cue network) exports the same way, with a
second input ``cues`` and its cue set in the metadata (:mod:`catpose.tracking.onnx`); use it as
``catpose track --backend onnx --weights est.onnx --cue-weights cue.onnx``.
After export the ONNX outputs are compared with PyTorch on a random input (``--no-check`` skips).
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
from pathlib import Path

import numpy as np

from catpose.cli import CatposeError
from catpose.cli._args import add_weights_argument, check_in_file, check_out_file

log = logging.getLogger(__name__)


def register(subparsers) -> None:
    p = subparsers.add_parser("export", help="export a checkpoint (ONNX)", description=__doc__.splitlines()[0])
    p.add_argument("format", choices=("onnx",), help="export format")
    add_weights_argument(p, "catpose checkpoint (.pt)")
    p.add_argument("--out", type=Path, required=True, help="output file (.onnx)")
    p.add_argument("--input-size", metavar="W,H", help="network input size (default: the checkpoint's)")
    p.add_argument("--opset", type=int, default=None, help="ONNX opset (default 17, 19 with deformable conv)")
    p.add_argument("--dynamo", action="store_true", help="force the dynamo exporter")
    p.add_argument("--no-check", action="store_true", help="skip the onnxruntime parity check")
    p.set_defaults(func=run)


def _input_size(text: str | None) -> tuple[int, int] | None:
    if text is None:
        return None
    try:
        w, h = (int(v) for v in text.split(","))
    except ValueError:
        raise CatposeError(f"--input-size: expected W,H (two integers), got {text!r}") from None
    if w <= 0 or h <= 0 or w % 32 or h % 32:
        raise CatposeError(f"--input-size: W and H must be positive multiples of 32, got {text!r}")
    return w, h


def parity_check(model, onnx_path: Path, info, seed: int = 0) -> float:
    """Max abs difference between PyTorch and onnxruntime outputs on a random normalised input."""
    import torch

    from catpose.inference.onnx import OnnxBackend

    w, h = info.input_size
    x = np.random.default_rng(seed).standard_normal((1, 3, h, w)).astype(np.float32)
    with torch.no_grad():
        ref = model(torch.from_numpy(x))
    got = OnnxBackend(onnx_path)(x)
    missing = set(ref) ^ set(got)
    if missing:
        raise CatposeError(f"{onnx_path}: ONNX outputs differ from the model's heads: {sorted(missing)}")
    return max(float((ref[k] - got[k]).abs().max()) for k in ref)


def run(args: argparse.Namespace) -> int:
    import json

    from catpose.inference.model_info import ModelInfo
    from catpose.inference.onnx import DECODE_KEY, export_onnx
    from catpose.inference.predictor import beside_decode
    from catpose.io import atomic_path
    from catpose.models.checkpoint import load_checkpoint

    if args.out.suffix != ".onnx":
        raise CatposeError(f"--out {args.out}: expected a .onnx file name")
    out = check_out_file(args.out)
    check_in_file(args.weights, "--weights")
    if args.weights.suffix == ".onnx":
        raise CatposeError(f"--weights {args.weights}: already an ONNX model; expected a catpose "
                           f"checkpoint (.pt)")
    size = _input_size(args.input_size)
    if _is_cue_checkpoint(args.weights):
        return _export_cue(args, out, size)
    model, cfg, _ = load_checkpoint(args.weights)
    info = ModelInfo.from_config(cfg)
    decode = beside_decode(args.weights, cfg.decode)  # the options the checkpoint decodes with
    meta = {DECODE_KEY: json.dumps(dataclasses.asdict(decode), sort_keys=True)}
    if size is not None:
        info = dataclasses.replace(info, input_size=size)
    # Export and check a temporary file; it becomes --out only if both succeed.
    with atomic_path(out) as tmp:
        export_onnx(model, info, tmp, opset=args.opset, dynamo=True if args.dynamo else None,
                    extra_metadata=meta)
        size_mb = tmp.stat().st_size / 1e6
        if not args.no_check:
            diff = parity_check(model, tmp, info)
            if diff > 1e-3:
                raise CatposeError(f"{out}: onnxruntime outputs differ from PyTorch by {diff:.2e} "
                                   f"(> 1e-3); nothing written")
    print(f"exported {args.weights} → {out} (input {info.input_size[0]}x{info.input_size[1]}, "
          f"heads {', '.join(info.heads)}, {size_mb:.1f} MB)")
    if not args.no_check:
        print(f"onnxruntime vs PyTorch: max abs diff {diff:.2e}")
    return 0


def _is_cue_checkpoint(path: Path) -> bool:
    from catpose.models.checkpoint import read_checkpoint
    from catpose.tracking.network import CUE_CHECKPOINT_KIND

    try:
        return read_checkpoint(path).get("kind") == CUE_CHECKPOINT_KIND
    except Exception:  # not readable here: load_checkpoint gives the precise error
        return False


def _export_cue(args: argparse.Namespace, out: Path, size) -> int:
    """``catpose export onnx`` of a ``catpose train-track`` checkpoint (the cue network)."""
    from catpose.io import atomic_path
    from catpose.tracking.network import load_cue_model
    from catpose.tracking.onnx import OnnxCueModel, cue_parity, export_cue_onnx

    if size is not None:
        raise CatposeError("--input-size: a cue network is exported at its training input size (the "
                           "tracker renders its cues there); leave --input-size out")
    if args.dynamo:
        raise CatposeError("--dynamo: cue networks are exported with the TorchScript exporter only")
    model = load_cue_model(args.weights)
    info = model.info
    with atomic_path(out) as tmp:
        export_cue_onnx(model, tmp, opset=args.opset)
        size_mb = tmp.stat().st_size / 1e6
        if not args.no_check:
            diff = cue_parity(model, OnnxCueModel(tmp))
            if diff > 1e-3:
                raise CatposeError(f"{out}: onnxruntime outputs differ from PyTorch by {diff:.2e} "
                                   f"(> 1e-3); nothing written")
    print(f"exported cue network {args.weights} → {out} (input {info.input_size[0]}x{info.input_size[1]}, "
          f"cues {model.cue_config.cue_set} ({model.cue_config.num_channels} channels), "
          f"heads {', '.join(info.heads)}, {size_mb:.1f} MB)")
    if not args.no_check:
        print(f"onnxruntime vs PyTorch: max abs diff {diff:.2e}")
    return 0

