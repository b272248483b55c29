"""ONNX export of the cue-conditioned network and an onnxruntime :class:`~catpose.tracking.model.CueModel`.

The exported graph takes ``input`` (1, 3, H, W), the normalised letterboxed image, and ``cues``
(1, C, H, W), the cue tensor of :func:`~catpose.tracking.cues.render_cues` (absent when the
network uses no cues), and returns the same head maps as :class:`~catpose.tracking.network.CueNet`
(the estimator's heads, the offsets to the previous frame, the log-variances). Its metadata
carries the model info (as a single-frame export does) and the cue set under
:data:`CUE_METADATA_KEY`, so ``catpose track --backend onnx --weights est.onnx --cue-weights
cue.onnx`` needs nothing else — the tracker renders exactly the cues the network was trained on.

Example::

    catpose export onnx --weights runs/track_seed/model.pt --out cue_seed.onnx
    catpose export onnx --weights default --out estimator.onnx
    catpose track clip.mp4 --backend onnx --weights estimator.onnx --cue-weights cue_seed.onnx \\
        --intrinsics 520,520,240,320 --out out
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import torch

from catpose.inference.onnx import OnnxBackend, export_onnx, read_metadata
from catpose.tracking.cues import CueConfig

#: ONNX metadata key of the cue set (JSON of :class:`CueConfig`).
CUE_METADATA_KEY = "catpose_cue_config"
#: Name of the cue input of an exported cue network.
CUES_INPUT = "cues"


def export_cue_onnx(model, path: str | Path, *, opset: int | None = None) -> Path:
    """Export a loaded cue network (:class:`~catpose.tracking.network.CueNetModel`) to ``path``."""
    cfg = model.cue_config
    extra = ((CUES_INPUT, cfg.num_channels),) if cfg.num_channels else ()
    return export_onnx(model.net.cpu().eval(), model.info, path, opset=opset, extra_inputs=extra,
                       extra_metadata={CUE_METADATA_KEY: json.dumps(dataclasses.asdict(cfg))})


def is_cue_onnx(path: str | Path) -> bool:
    """Whether ``path`` is an ONNX file exported from a cue network (raises ValueError if not ONNX)."""
    return CUE_METADATA_KEY in read_metadata(path)


class OnnxCueModel:
    """An exported cue network run by onnxruntime; the :class:`~catpose.tracking.model.CueModel` interface.

    Args:
        path: ``.onnx`` file written by :func:`export_cue_onnx` (``catpose export onnx`` of a
            ``catpose train-track`` checkpoint).
        device: ``"cpu"`` or ``"cuda"``.
        threads: intra-op threads (see :class:`~catpose.inference.onnx.OnnxBackend`).

    Raises:
        FileNotFoundError: no such file.
        ValueError: not ONNX, or an ONNX model that is not an exported cue network.
    """

    def __init__(self, path: str | Path, device: str = "cpu", threads: int | None = None) -> None:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such cue-model file")
        props = read_metadata(path)
        if CUE_METADATA_KEY not in props:
            raise ValueError(f"{path}: not an exported cue network (no {CUE_METADATA_KEY!r} metadata); "
                             f"a single-frame ONNX model goes to --weights")
        try:
            self.cue_config = CueConfig(**json.loads(props[CUE_METADATA_KEY]))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{path}: malformed {CUE_METADATA_KEY!r} metadata: {exc}") from None
        self.backend = OnnxBackend(path, device=device, threads=threads)
        self.info = self.backend.info
        self.path = path

    def __call__(self, image: torch.Tensor, cues: torch.Tensor) -> dict[str, torch.Tensor]:
        x = image.detach().cpu().numpy()
        if not self.cue_config.num_channels:
            return self.backend(x)
        return self.backend(x, **{CUES_INPUT: cues.detach().cpu().numpy()})


def cue_parity(model, onnx_model: OnnxCueModel, seed: int = 0) -> float:
    """Max abs difference of every head between the PyTorch cue network and its ONNX export,
    on a random image and random cues."""
    w, h = model.info.input_size
    rng = np.random.default_rng(seed)
    x = torch.from_numpy(rng.standard_normal((1, 3, h, w)).astype(np.float32))
    cues = torch.from_numpy(rng.random((1, model.cue_config.num_channels, h, w)).astype(np.float32))
    ref, got = model(x, cues), onnx_model(x, cues)
    if set(ref) != set(got):
        raise ValueError(f"ONNX outputs {sorted(got)} differ from the network's heads {sorted(ref)}")
    return max(float((ref[k].float() - got[k]).abs().max()) for k in ref)
