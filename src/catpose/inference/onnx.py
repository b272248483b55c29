"""ONNX export of CenterPoseNet and an onnxruntime backend for the predictor.

The exported graph takes ``input`` (1, 3, H, W) float32 normalised and returns one output per
head (``hm``, ``hps``, ...: the same raw maps as the PyTorch model). The model info the
predictor needs (input size, categories, normalisation, heads) is stored as JSON in the ONNX
metadata under :data:`METADATA_KEY`, so an ``.onnx`` file is self-describing; ``catpose export
onnx`` also stores the checkpoint's decoding options (its ``decode`` section with the
``decode.yaml`` beside it: threshold, NMS, flip test, corner spread ...) under
:data:`DECODE_KEY`, so the exported model decodes as the checkpoint does.

Models with deformable convolution (``torchvision.ops.deform_conv2d``) are exported with the
dynamo exporter (opset 19, native ``DeformConv``); others with the TorchScript exporter at
opset 17 (faster to export); onnxruntime runs both (max difference to PyTorch ~1e-5).
"""

from __future__ import annotations

import json
import logging
import os
import warnings
from pathlib import Path

import numpy as np
import torch

from catpose.inference.model_info import ModelInfo

log = logging.getLogger(__name__)

METADATA_KEY = "catpose_model_info"
DECODE_KEY = "catpose_decode"
INPUT_NAME = "input"
DEFAULT_OPSET = 17
DEFORM_OPSET = 19


class _TupleOutputs(torch.nn.Module):
    """Wraps a dict-returning model so that the exporter sees a fixed tuple of outputs."""

    def __init__(self, model: torch.nn.Module, heads: tuple[str, ...]) -> None:
        super().__init__()
        self.model = model
        self.heads = heads

    def forward(self, *inputs: torch.Tensor):
        out = self.model(*inputs)
        return tuple(out[h] for h in self.heads)


def has_deformable_conv(model: torch.nn.Module) -> bool:
    """Whether any submodule is a (modulated) deformable convolution."""
    return any("deform" in type(m).__name__.lower() for m in model.modules())


def export_onnx(
    model: torch.nn.Module,
    info: ModelInfo,
    path: str | Path,
    *,
    opset: int | None = None,
    dynamo: bool | None = None,
    extra_inputs: tuple[tuple[str, int], ...] = (),
    extra_metadata: dict[str, str] | None = None,
) -> Path:
    """Export ``model`` to ONNX at ``info.input_size`` with its model info in the metadata.

    Args:
        model: the network (``catpose.models.CenterPoseNet``), put in eval mode on the CPU.
        info: input size, categories, normalisation and heads (:class:`ModelInfo`).
        path: output ``.onnx`` file (parent folders created).
        opset: ONNX opset (default 17, or 19 with deformable conv).
        dynamo: use the dynamo exporter (default: only when the model has deformable conv).
        extra_inputs: ``(name, channels)`` of further (1, C, H, W) float32 inputs, passed to the
            model after the image (e.g. the cue network's ``("cues", 25)``).
        extra_metadata: more ONNX metadata entries (key → string).

    Returns:
        The written path.
    """
    import onnx

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    model = model.cpu().eval()
    deform = has_deformable_conv(model)
    dynamo = deform if dynamo is None else dynamo
    opset = opset or (DEFORM_OPSET if dynamo else DEFAULT_OPSET)
    w, h = info.input_size
    x = torch.zeros(1, 3, h, w)
    args = (x, *(torch.zeros(1, c, h, w) for _, c in extra_inputs))
    names = [INPUT_NAME, *(n for n, _ in extra_inputs)]
    with torch.no_grad():
        heads = tuple(model(*args).keys())
    wrapped = _TupleOutputs(model, heads).eval()
    log.info("exporting ONNX (%s exporter, opset %d, input %dx%d) to %s",
             "dynamo" if dynamo else "torchscript", opset, w, h, path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if dynamo:
            program = torch.onnx.export(
                wrapped, args, input_names=names, output_names=list(heads),
                opset_version=opset, dynamo=True, verbose=False,
            )
            program.save(str(path))
        else:
            torch.onnx.export(
                wrapped, args, str(path), input_names=names, output_names=list(heads),
                opset_version=opset, dynamo=False, do_constant_folding=True,
            )
    proto = onnx.load(str(path))
    meta = {**info.to_dict(), "heads": list(heads)}
    del proto.metadata_props[:]
    entry = proto.metadata_props.add()
    entry.key, entry.value = METADATA_KEY, json.dumps(meta)
    for key, value in (extra_metadata or {}).items():
        entry = proto.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.save(proto, str(path))
    return path


def read_metadata(path: str | Path) -> dict[str, str]:
    """The metadata entries of an ONNX file (raises ValueError if it is not readable ONNX)."""
    import onnx

    try:
        proto = onnx.load(str(path), load_external_data=False)
    except Exception as exc:
        raise ValueError(f"{path}: not a readable ONNX model ({type(exc).__name__}: {exc})") from None
    return {p.key: p.value for p in proto.metadata_props}


def read_model_info(path: str | Path) -> ModelInfo:
    """The :class:`ModelInfo` stored in an exported ONNX file (raises ValueError if absent)."""
    props = read_metadata(path)
    if METADATA_KEY not in props:
        raise ValueError(f"{path}: ONNX model without catpose metadata ({METADATA_KEY!r}); export it "
                         f"with `catpose export onnx`")
    try:
        return ModelInfo.from_dict(json.loads(props[METADATA_KEY]))
    except (json.JSONDecodeError, ValueError) as exc:
        raise ValueError(f"{path}: malformed {METADATA_KEY!r} metadata: {exc}") from None


def read_decode_config(path: str | Path):
    """The :class:`~catpose.config.DecodeConfig` stored in an exported ONNX file, or None (files
    exported before the entry existed); raises ValueError naming the file if it is malformed."""
    from catpose.config import decode_config_from_dict

    props = read_metadata(path)
    if DECODE_KEY not in props:
        return None
    try:
        values = json.loads(props[DECODE_KEY])
        if not isinstance(values, dict):
            raise ValueError(f"expected a JSON object, got {type(values).__name__}")
        return decode_config_from_dict(values)
    except (json.JSONDecodeError, ValueError, TypeError) as exc:
        raise ValueError(f"{path}: malformed {DECODE_KEY!r} metadata: {exc}") from None


class OnnxBackend:
    """onnxruntime backend with the same outputs as :class:`~catpose.inference.predictor.TorchBackend`.

    Args:
        path: ``.onnx`` file written by :func:`export_onnx`.
        device: ``"cpu"`` or ``"cuda"`` (CUDA execution provider, if onnxruntime has it).
        threads: intra-op threads (0 = onnxruntime's default; env ``CATPOSE_ORT_THREADS``).
    """

    name = "onnx"

    def __init__(self, path: str | Path, device: str = "cpu", threads: int | None = None) -> None:
        import onnxruntime as ort

        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"{self.path}: no such ONNX file")
        self.info = read_model_info(self.path)
        opts = ort.SessionOptions()
        threads = int(os.environ.get("CATPOSE_ORT_THREADS", "0")) if threads is None else threads
        if threads > 0:
            opts.intra_op_num_threads = threads
            opts.inter_op_num_threads = 1
        providers = ["CPUExecutionProvider"]
        if str(device).startswith("cuda"):
            if "CUDAExecutionProvider" not in ort.get_available_providers():
                raise ValueError("onnxruntime has no CUDAExecutionProvider here; use device='cpu'")
            providers = ["CUDAExecutionProvider", "CPUExecutionProvider"]
        try:
            self.session = ort.InferenceSession(str(self.path), opts, providers=providers)
        except Exception as exc:
            raise ValueError(f"{self.path}: onnxruntime cannot load it ({type(exc).__name__}: {exc})") from None
        self.output_names = [o.name for o in self.session.get_outputs()]
        self.input_names = [i.name for i in self.session.get_inputs()]
        shape = self.session.get_inputs()[0].shape
        self.input_shape = tuple(shape)

    def __call__(self, x: np.ndarray, **extra: np.ndarray) -> dict[str, torch.Tensor]:
        """Head maps for the normalised image ``x`` (1, 3, H, W) (and any extra inputs by name)."""
        feed = {INPUT_NAME: np.ascontiguousarray(x, dtype=np.float32)}
        feed.update({k: np.ascontiguousarray(v, dtype=np.float32) for k, v in extra.items()})
        if set(feed) != set(self.input_names):
            raise ValueError(f"{self.path}: the model takes inputs {self.input_names}, got {sorted(feed)}")
        outs = self.session.run(self.output_names, feed)
        return {name: torch.from_numpy(np.asarray(o)) for name, o in zip(self.output_names, outs, strict=True)}
