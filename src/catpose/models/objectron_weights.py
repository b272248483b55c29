"""MediaPipe Objectron's real-trained networks as backbones (weights read from their ``.tflite``).

MediaPipe's legacy Objectron solution (the baseline of ``catpose baseline mediapipe``) ships one
3D-landmark network per category — ``object_detection_3d_{sneakers,chair,cup,camera}.tflite``,
trained by Google on real Objectron video. Each maps a 224x224 crop (RGB in [-1, 1]) to the nine
projected box keypoints and an object flag. Its encoder is an EfficientNet-Lite0 variant (ReLU6,
no squeeze-excite, BatchNorm folded into the convolutions, TF "same" padding) that differs from
Lite0 only at the start and the end: a 24-channel stem (Lite0: 32), expansion 4 in the first
stride-4 block (Lite0: 6), and no 320-channel stage or 1280-channel head — after the fourth
192-channel block it expands to 1152, applies one 3x3 depthwise convolution, averages and
regresses. The stride-4/8/16 maps have Lite0's channels (24, 40, 112), so the neck and heads of
a Lite0 model fit unchanged.

The ``.tflite`` files come from the npm package ``@mediapipe/objectron`` and are installed into the
MediaPipe venv by ``make baseline-mediapipe`` (docs/baselines.md); they are never downloaded at
run time. The FlatBuffer is read with the ``tflite`` package (the TensorFlow Lite schema); its
float16 constants (``DEQUANTIZE`` inputs) are widened to float32.

Layouts: TFLite ``CONV_2D`` weights are (O, H, W, I) → torch (O, I, H, W); ``DEPTHWISE_CONV_2D``
(1, H, W, C) → (C, 1, H, W); ``FULLY_CONNECTED`` (out, in) as torch's. A folded convolution's bias
becomes the following BatchNorm's shift (scale √(1 + ε), mean 0, variance 1: an exact identity
otherwise).
"""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
import torch
from torch import nn

#: Backbone name → the MediaPipe model it is read from (``object_detection_3d_<model>.tflite``).
OBJECTRON_BACKBONES = {
    "objectron_shoe": "sneakers",
    "objectron_chair": "chair",
    "objectron_cup": "cup",
    "objectron_camera": "camera",
}

#: The encoder as timm block strings, stage by stage (strides 2, 4, 8, 16, 16, 32).
_ARCH = (
    ("ds_r1_k3_s1_e1_c16",),
    ("ir_r1_k3_s2_e4_c24", "ir_r1_k3_s1_e6_c24"),
    ("ir_r2_k5_s2_e6_c40",),
    ("ir_r3_k3_s2_e6_c80",),
    ("ir_r3_k5_s1_e6_c112",),
    ("ir_r4_k5_s2_e6_c192",),
)
STEM_CHANNELS = 24
#: TF's BatchNorm epsilon (the folded layers were trained with it).
BN_EPS = 1e-3
#: Environment variable naming a folder that holds the ``.tflite`` files directly.
MODELS_ENV = "CATPOSE_OBJECTRON_MODELS"


class ObjectronWeightsError(RuntimeError, ValueError):
    """The MediaPipe Objectron weights could not be found or read: a user-facing error."""


@dataclass(frozen=True)
class TfliteLayer:
    """One weighted operator of a TFLite graph, in graph order, weights in torch layout.

    Attributes:
        op: ``CONV_2D``, ``DEPTHWISE_CONV_2D`` or ``FULLY_CONNECTED``.
        weight: (O, I, kh, kw) / (C, 1, kh, kw) / (out, in) float32.
        bias: (O,) float32.
        stride: the convolution's stride (1 for a fully connected layer).
        activation: TFLite fused activation code (0 none, 1 ReLU, 3 ReLU6).
    """

    op: str
    weight: np.ndarray
    bias: np.ndarray
    stride: int
    activation: int


def find_objectron_model(backbone: str, venv: str | Path | None = None) -> Path:
    """The ``.tflite`` file of an ``objectron_*`` backbone.

    Searched in ``$CATPOSE_OBJECTRON_MODELS``, else in the MediaPipe venv
    (``$CATPOSE_MEDIAPIPE_VENV`` or ``.venv-mediapipe``, as ``catpose baseline mediapipe``).

    Raises:
        ObjectronWeightsError: unknown name or no such file (naming where it looked and how to
            get it).
    """
    if backbone not in OBJECTRON_BACKBONES:
        raise ObjectronWeightsError(
            f"unknown Objectron backbone {backbone!r}; expected one of {', '.join(OBJECTRON_BACKBONES)}"
        )
    filename = f"object_detection_3d_{OBJECTRON_BACKBONES[backbone]}.tflite"
    places: list[Path] = []
    if os.environ.get(MODELS_ENV):
        places.append(Path(os.environ[MODELS_ENV]))
    else:
        from catpose.baselines.mediapipe import MediaPipeError, find_python

        try:
            root = find_python(venv).parent.parent
        except MediaPipeError as exc:
            raise ObjectronWeightsError(
                f"backbone {backbone!r}: its weights are MediaPipe's {filename}, which `make "
                f"baseline-mediapipe` installs into the MediaPipe venv ({exc}); or set {MODELS_ENV} "
                f"to a folder holding it"
            ) from None
        places += [Path(p) for p in sorted(glob.glob(str(root / "lib" / "python3*" / "site-packages"
                                                         / "mediapipe" / "modules" / "objectron")))]
    for place in places:
        if (place / filename).is_file():
            return place / filename
    raise ObjectronWeightsError(
        f"backbone {backbone!r}: no {filename} in {', '.join(map(str, places)) or 'the MediaPipe venv'} "
        f"(`make baseline-mediapipe` copies it there from the npm package @mediapipe/objectron)"
    )


def read_tflite_layers(path: str | Path) -> list[TfliteLayer]:
    """The weighted operators of a TFLite model's first subgraph, in graph order.

    Raises:
        ObjectronWeightsError: ``tflite`` not installed, not a TFLite FlatBuffer, or a constant
            of a type other than float16 / float32.
    """
    path = Path(path)
    try:
        import tflite
    except ImportError:
        raise ObjectronWeightsError(
            f"{path}: reading TFLite weights needs the PyPI package 'tflite' (pip install tflite)"
        ) from None
    buf = path.read_bytes()
    if len(buf) < 8 or buf[4:8] != b"TFL3":
        raise ObjectronWeightsError(f"{path}: not a TFLite FlatBuffer (expected the file tag 'TFL3' at byte 4)")
    model = tflite.Model.GetRootAsModel(buf, 0)
    graph = model.Subgraphs(0)
    op_names = {v: k for k, v in vars(tflite.BuiltinOperator).items() if not k.startswith("_")}
    dtypes = {tflite.TensorType.FLOAT16: np.float16, tflite.TensorType.FLOAT32: np.float32}

    def constant(index: int) -> np.ndarray | None:
        t = graph.Tensors(index)
        data = model.Buffers(t.Buffer()).DataAsNumpy() if t.Buffer() else 0
        if isinstance(data, int):  # no data: not a constant
            return None
        if t.Type() not in dtypes:
            raise ObjectronWeightsError(f"{path}: tensor {t.Name().decode()!r} has TFLite type {t.Type()}, "
                                        "expected float16 or float32")
        return np.frombuffer(data.tobytes(), dtype=dtypes[t.Type()]).reshape(t.ShapeAsNumpy()).astype(np.float32)

    def op_name(op) -> str:
        code = model.OperatorCodes(op.OpcodeIndex())
        return op_names.get(max(code.BuiltinCode(), code.DeprecatedBuiltinCode()), "?")

    dequantized: dict[int, np.ndarray] = {}  # output tensor of a DEQUANTIZE → its float32 value
    layers: list[TfliteLayer] = []
    for i in range(graph.OperatorsLength()):
        op = graph.Operators(i)
        name = op_name(op)
        if name == "DEQUANTIZE":
            value = constant(op.Inputs(0))
            if value is not None:
                dequantized[op.Outputs(0)] = value
            continue
        if name not in ("CONV_2D", "DEPTHWISE_CONV_2D", "FULLY_CONNECTED"):
            continue
        w, b = (dequantized.get(op.Inputs(j)) if op.Inputs(j) in dequantized else constant(op.Inputs(j))
                for j in (1, 2))
        if w is None or b is None:
            raise ObjectronWeightsError(f"{path}: operator {i} ({name}) has no constant weights or bias")
        stride, act = 1, 0
        if name != "FULLY_CONNECTED":
            opts = tflite.Conv2DOptions() if name == "CONV_2D" else tflite.DepthwiseConv2DOptions()
            table = op.BuiltinOptions()
            opts.Init(table.Bytes, table.Pos)
            stride, act = int(opts.StrideH()), int(opts.FusedActivationFunction())
            w = w.transpose(0, 3, 1, 2) if name == "CONV_2D" else w.transpose(3, 0, 1, 2)
        layers.append(TfliteLayer(name, np.ascontiguousarray(w), b, stride, act))
    return layers


def objectron_features(out_indices: tuple[int, ...], max_stride: int = 32) -> nn.Module:
    """The Objectron encoder as a timm ``EfficientNetFeatures`` (random weights).

    ``out_indices``: timm feature indices (1, 2, 3 = strides 4, 8, 16; 4 = stride 32, 192
    channels). ``max_stride`` 16 leaves out the stride-32 stage.
    """
    from timm.models._efficientnet_builder import decode_arch_def
    from timm.models.efficientnet import EfficientNetFeatures

    arch = [list(stage) for stage in (_ARCH if max_stride > 16 else _ARCH[:-1])]
    return EfficientNetFeatures(
        decode_arch_def(arch, fix_first_last=False), out_indices=out_indices, stem_size=STEM_CHANNELS,
        fix_stem=True, pad_type="same", act_layer=nn.ReLU6, norm_layer=partial(nn.BatchNorm2d, eps=BN_EPS),
    )


def _conv_bn_pairs(module: nn.Module) -> list[tuple[nn.Conv2d, nn.BatchNorm2d]]:
    """Every convolution of ``module`` with the BatchNorm that follows it, in module order."""
    pairs, pending = [], None
    for m in module.modules():
        if isinstance(m, nn.Conv2d):
            if pending is not None:
                raise ObjectronWeightsError(f"{type(module).__name__}: a convolution without BatchNorm")
            pending = m
        elif isinstance(m, nn.BatchNorm2d) and pending is not None:
            pairs.append((pending, m))
            pending = None
    if pending is not None:
        raise ObjectronWeightsError(f"{type(module).__name__}: its last convolution has no BatchNorm")
    return pairs


def load_folded(pairs: list[tuple[nn.Conv2d, nn.BatchNorm2d]], layers: list[TfliteLayer], source: str) -> int:
    """Copy folded TFLite convolutions into (conv, BatchNorm) pairs, in order; returns the count.

    Raises:
        ObjectronWeightsError: more pairs than layers, or a shape that differs.
    """
    if len(layers) < len(pairs):
        raise ObjectronWeightsError(f"{source}: {len(layers)} convolutions, the network needs {len(pairs)}")
    with torch.no_grad():
        for k, ((conv, bn), layer) in enumerate(zip(pairs, layers, strict=False)):
            if layer.op == "FULLY_CONNECTED" or tuple(conv.weight.shape) != layer.weight.shape:
                raise ObjectronWeightsError(
                    f"{source}: layer {k} ({layer.op}) has weights {layer.weight.shape}, "
                    f"expected {tuple(conv.weight.shape)}"
                )
            if conv.stride[0] != layer.stride:
                raise ObjectronWeightsError(f"{source}: layer {k} has stride {layer.stride}, expected {conv.stride[0]}")
            conv.weight.copy_(torch.from_numpy(layer.weight))
            bn.weight.fill_(float(np.sqrt(1.0 + bn.eps)))
            bn.bias.copy_(torch.from_numpy(layer.bias))
            bn.running_mean.zero_()
            bn.running_var.fill_(1.0)
    return len(pairs)


def load_objectron_backbone(body: nn.Module, backbone: str, path: str | Path | None = None) -> Path:
    """Load an ``objectron_*`` backbone's weights into ``body`` (from :func:`objectron_features`).

    Returns the ``.tflite`` file read.
    """
    path = Path(path) if path is not None else find_objectron_model(backbone)
    load_folded(_conv_bn_pairs(body), read_tflite_layers(path), str(path))
    return path


class ObjectronLandmarkNet(nn.Module):
    """The whole MediaPipe Objectron 3D-landmark network in torch (for checking the weights).

    ``forward``: (B, 3, 224, 224) RGB in [-1, 1] → (landmarks (B, 18) = the nine keypoints' (x, y)
    in pixels of the 224x224 crop, object flag (B,) in [0, 1]). Matches the TFLite interpreter to
    2e-4 px (tests/models/test_objectron_weights.py).
    """

    def __init__(self) -> None:
        super().__init__()
        self.encoder = objectron_features(out_indices=(4,), max_stride=32)
        bn = partial(nn.BatchNorm2d, eps=BN_EPS)
        self.tail = nn.Sequential(
            nn.Conv2d(192, 1152, 1, bias=False), bn(1152), nn.ReLU6(),
            nn.Conv2d(1152, 1152, 3, padding=1, groups=1152, bias=False), bn(1152), nn.ReLU6(),
        )
        self.landmarks = nn.Linear(1152, 18)
        self.objectflag = nn.Linear(1152, 1)

    @classmethod
    def from_tflite(cls, path: str | Path) -> ObjectronLandmarkNet:
        net = cls()
        layers = read_tflite_layers(path)
        n = load_folded(_conv_bn_pairs(net.encoder) + _conv_bn_pairs(net.tail), layers, str(path))
        fcs = layers[n:]
        if [layer.op for layer in fcs] != ["FULLY_CONNECTED"] * 2:
            raise ObjectronWeightsError(f"{path}: expected two fully connected layers after {n} convolutions")
        with torch.no_grad():
            for fc, layer in zip((net.landmarks, net.objectflag), fcs, strict=True):
                fc.weight.copy_(torch.from_numpy(layer.weight))
                fc.bias.copy_(torch.from_numpy(layer.bias))
        return net.eval()

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        f = self.tail(self.encoder(x)[-1]).mean(dim=(2, 3))
        return self.landmarks(f), torch.sigmoid(self.objectflag(f))[:, 0]
