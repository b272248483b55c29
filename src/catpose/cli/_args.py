"""Checks of command-line arguments shared by several subcommands (``--device``, ``--out``,
``--threads``).

Each raises :class:`~catpose.cli.CatposeError` with one line naming the option, the value and
what was expected, before any work is done.
"""

from __future__ import annotations

import re
from pathlib import Path

from catpose.cli import CatposeError
from catpose.io import OutputPathError, check_output_dir, check_output_file

_DEVICE = re.compile(r"(cpu|cuda)(?::(\d+))?")


def check_device(device: str, backend: str = "torch") -> str:
    """Validate ``--device`` (``cpu``, ``cuda`` or ``cuda:N``) for ``backend``; returns it.

    ``cuda`` needs a visible CUDA GPU (PyTorch backend) or onnxruntime's CUDA execution
    provider (ONNX backend).
    """
    text = str(device).strip().lower()
    m = _DEVICE.fullmatch(text)
    if m is None:
        raise CatposeError(f"--device {device!r}: expected cpu, cuda or cuda:N")
    if m[1] == "cpu":
        if m[2] is not None:
            raise CatposeError(f"--device {device!r}: expected cpu, cuda or cuda:N")
        return text
    if backend == "onnx":
        import onnxruntime as ort

        if "CUDAExecutionProvider" not in ort.get_available_providers():
            raise CatposeError(
                f"--device {device}: onnxruntime has no CUDA execution provider here "
                f"(available: {', '.join(ort.get_available_providers())}); use --device cpu"
            )
        return text
    import torch

    if not torch.cuda.is_available():
        raise CatposeError(
            f"--device {device}: no CUDA GPU is available to PyTorch on this machine; "
            f"use --device cpu"
        )
    index = int(m[2] or 0)
    if index >= torch.cuda.device_count():
        raise CatposeError(
            f"--device {device}: only {torch.cuda.device_count()} CUDA GPU(s) here "
            f"(cuda:0 .. cuda:{torch.cuda.device_count() - 1})"
        )
    return text


def check_out_dir(path: str | Path, option: str = "--out") -> Path:
    """``--out`` must be a folder (existing or not), not an existing file."""
    try:
        return check_output_dir(path, option)
    except OutputPathError as exc:
        raise CatposeError(str(exc)) from None


def check_out_file(path: str | Path, option: str = "--out") -> Path:
    """``--out`` must be a file name, not an existing folder."""
    try:
        return check_output_file(path, option)
    except OutputPathError as exc:
        raise CatposeError(str(exc)) from None


def check_in_file(path: str | Path, option: str) -> Path:
    """An input file that must exist and be a file (not a folder)."""
    path = Path(path)
    if path.is_dir():
        raise CatposeError(f"{option} {path}: is a folder; expected a file")
    if not path.is_file():
        raise CatposeError(f"{option} {path}: no such file")
    return path


def check_count(value: int, option: str) -> int:
    """A frame count option: 0 (= all) or a positive integer."""
    if value < 0:
        raise CatposeError(f"{option}: expected 0 (all) or a positive number, got {value}")
    return value


def weights_path(text: str) -> Path:
    """argparse ``type`` of ``--weights``: ``default``, a bundled model's name, or a file path.

    Bundled names resolve to their ``best.pt`` (:mod:`catpose.zoo`, offline); anything
    else is returned as a path (checked later by :func:`check_in_file`).
    """
    import argparse

    from catpose.zoo import bundled_models, resolve_weights

    if text == "default" or text in bundled_models():
        try:
            return resolve_weights(text)
        except FileNotFoundError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    return Path(text)


def add_weights_argument(parser, what: str = "checkpoint (.pt) or exported model (.onnx)") -> None:
    """``--weights W`` (default: the bundled default model)."""
    from catpose.zoo import DEFAULT_MODEL

    parser.add_argument(
        "--weights", type=weights_path, default="default",
        help=f"{what}, or 'default' / a bundled model's name [default: {DEFAULT_MODEL}]",
    )


def add_config_arguments(p, example: str = "see configs/") -> None:
    """``--config``, ``--resume``, ``--print-config`` and ``KEY=VALUE`` overrides (the training commands)."""
    p.add_argument("--config", required=True, help=f"YAML config file ({example})")
    p.add_argument("--resume", action="store_true", help="continue runs/<name>/last.pt")
    p.add_argument("--print-config", action="store_true", help="print the resolved config and exit")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE", help="config overrides")



def add_threads_argument(parser) -> None:
    """``--threads N``: CPU threads of the inference backends (0 = the libraries' default)."""
    parser.add_argument(
        "--threads", type=int, default=0, metavar="N",
        help="CPU threads for inference (PyTorch intra-op and onnxruntime); 0 = the libraries' "
             "default (all cores) [0]",
    )


def apply_threads(threads: int) -> int:
    """Apply ``--threads``: ``torch.set_num_threads`` and onnxruntime's intra-op threads.

    onnxruntime sessions created afterwards read ``CATPOSE_ORT_THREADS``
    (:class:`~catpose.inference.onnx.OnnxBackend`). 0 leaves both libraries alone.
    """
    import os

    if threads < 0:
        raise CatposeError(f"--threads: expected 0 (the default) or a positive number, got {threads}")
    if threads > 0:
        import torch

        torch.set_num_threads(threads)
        os.environ["CATPOSE_ORT_THREADS"] = str(threads)
    return threads


#: ``--threshold``'s help on every command that decodes.
THRESHOLD_HELP = ("one centre-score threshold for every class: replaces the checkpoint's decode.hm_threshold "
                  "and its per-class decode.class_threshold [both as the checkpoint says]")


def add_threshold_argument(parser) -> None:
    """``--threshold T``: one threshold for every class (:func:`threshold_changes`)."""
    parser.add_argument("--threshold", type=float, default=None, help=THRESHOLD_HELP)


def threshold_changes(threshold: float | None) -> dict:
    """The decode fields ``--threshold`` sets: ``hm_threshold`` and an empty ``class_threshold``
    (a per-class table would otherwise keep, e.g., cups at 0.35 under ``--threshold 0.1``); none
    when it is not given. CatposeError outside [0, 1)."""
    if threshold is None:
        return {}
    if not 0.0 <= threshold < 1.0:
        raise CatposeError(f"--threshold: expected a score in [0, 1), got {threshold}")
    return {"hm_threshold": float(threshold), "class_threshold": {}}


def add_decode_arguments(parser) -> None:
    """``--threshold T`` (:func:`threshold_changes`) and repeatable ``--decode KEY=VALUE`` (fields of
    the checkpoint's decode section, applied after ``--threshold`` by :func:`decode_overrides`)."""
    add_threshold_argument(parser)
    parser.add_argument("--decode", action="append", default=[], metavar="KEY=VALUE",
                        help="override a field of the checkpoint's decode section, e.g. "
                             "cross_category_nms=true or 'corner_spread={bike: 1.1}' (repeatable; "
                             "catpose.config.DecodeConfig)")


def decode_changes(items: list[str]) -> dict:
    """``--decode key=value`` items as a mapping of decode fields (values parsed as YAML)."""
    import yaml

    changes = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise CatposeError(f"--decode: expected KEY=VALUE, got {item!r}")
        try:
            changes[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise CatposeError(f"--decode {item!r}: not a YAML value ({exc})") from None
    return changes


def decode_overrides(cfg, items: list[str]):
    """``--decode key=value`` items applied to a DecodeConfig (:func:`decode_changes`)."""
    changes = decode_changes(items)
    return cfg.replace(**changes) if changes else cfg

