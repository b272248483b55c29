"""MediaPipe Objectron's TFLite networks as backbones: the FlatBuffer reader, the layout
conversions, the folded-BatchNorm loading, and (where the MediaPipe venv is built) the whole torch
port against the TFLite interpreter's outputs."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import flatbuffers
import numpy as np
import pytest
import torch
from torch import nn

from catpose.models.backbones import create_backbone
from catpose.models.objectron_weights import (
    OBJECTRON_BACKBONES,
    ObjectronLandmarkNet,
    ObjectronWeightsError,
    _conv_bn_pairs,
    find_objectron_model,
    load_folded,
    objectron_features,
    read_tflite_layers,
)

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "objectron_reference.json"

# TFLite schema (tensorflow/lite/schema/schema.fbs) numbers the builder below needs.
_CONV_2D, _DEPTHWISE_CONV_2D, _DEQUANTIZE = 3, 4, 6
_FLOAT32, _FLOAT16 = 0, 1
_OPTIONS_CONV, _OPTIONS_DEPTHWISE = 1, 2


def _vector(b: flatbuffers.Builder, items: list, prepend, size: int = 4) -> int:
    b.StartVector(size, len(items), size)
    for item in reversed(items):
        prepend(item)
    return b.EndVector()


def _tiny_tflite(conv_w: np.ndarray, conv_b: np.ndarray, dw_w: np.ndarray, dw_b: np.ndarray) -> bytes:
    """A TFLite FlatBuffer: x → CONV_2D(float16 weights through DEQUANTIZE, stride 2, ReLU6) →
    DEPTHWISE_CONV_2D(float32 weights, stride 1). Weights in TFLite layout."""
    b = flatbuffers.Builder(1024)
    # (array, tensor type): 0 input, 1 fp16 conv weights, 2 dequantized, 3 conv bias,
    # 4 conv out, 5 dw weights, 6 dw bias, 7 output
    tensors = [(None, _FLOAT32, [1, 8, 8, 3]), (conv_w.astype(np.float16), _FLOAT16, list(conv_w.shape)),
               (None, _FLOAT32, list(conv_w.shape)), (conv_b, _FLOAT32, list(conv_b.shape)),
               (None, _FLOAT32, [1, 4, 4, conv_w.shape[0]]), (dw_w, _FLOAT32, list(dw_w.shape)),
               (dw_b, _FLOAT32, list(dw_b.shape)), (None, _FLOAT32, [1, 4, 4, dw_w.shape[3]])]
    buffers = []
    for array, _, _ in [(None, None, None)] + tensors:  # buffer 0 is the empty sentinel
        data = None if array is None else _vector(b, list(np.ascontiguousarray(array).tobytes()), b.PrependUint8, 1)
        b.StartObject(3)
        if data is not None:
            b.PrependUOffsetTRelativeSlot(0, data, 0)
        buffers.append(b.EndObject())
    tensor_offsets = []
    for i, (array, ttype, shape) in enumerate(tensors):
        shp = _vector(b, shape, b.PrependInt32)
        name = b.CreateString(f"t{i}")
        b.StartObject(8)
        b.PrependUOffsetTRelativeSlot(0, shp, 0)
        b.PrependInt8Slot(1, ttype, 0)
        b.PrependUint32Slot(2, i + 1 if array is not None else 0, 0)
        b.PrependUOffsetTRelativeSlot(3, name, 0)
        tensor_offsets.append(b.EndObject())

    def options(kind: int) -> int:
        if kind == _OPTIONS_CONV:  # padding, stride_w, stride_h, fused activation
            b.StartObject(6)
            b.PrependInt32Slot(1, 2, 0)
            b.PrependInt32Slot(2, 2, 0)
            b.PrependInt8Slot(3, 3, 0)
        else:  # padding, stride_w, stride_h, depth_multiplier, fused activation
            b.StartObject(7)
            b.PrependInt32Slot(1, 1, 0)
            b.PrependInt32Slot(2, 1, 0)
            b.PrependInt32Slot(3, 1, 0)
        return b.EndObject()

    ops = []
    for opcode, ins, outs, kind in [(0, [1], [2], 0), (1, [0, 2, 3], [4], _OPTIONS_CONV),
                                    (2, [4, 5, 6], [7], _OPTIONS_DEPTHWISE)]:
        opt = options(kind) if kind else None
        iv, ov = _vector(b, ins, b.PrependInt32), _vector(b, outs, b.PrependInt32)
        b.StartObject(6)
        b.PrependUint32Slot(0, opcode, 0)
        b.PrependUOffsetTRelativeSlot(1, iv, 0)
        b.PrependUOffsetTRelativeSlot(2, ov, 0)
        if opt is not None:
            b.PrependUint8Slot(3, kind, 0)
            b.PrependUOffsetTRelativeSlot(4, opt, 0)
        ops.append(b.EndObject())
    codes = []
    for code in (_DEQUANTIZE, _CONV_2D, _DEPTHWISE_CONV_2D):
        b.StartObject(4)
        b.PrependInt8Slot(0, code, 0)
        b.PrependInt32Slot(2, 1, 1)
        b.PrependInt32Slot(3, code, 0)
        codes.append(b.EndObject())
    tv, opv = _vector(b, tensor_offsets, b.PrependUOffsetTRelative), _vector(b, ops, b.PrependUOffsetTRelative)
    iv, ov = _vector(b, [0], b.PrependInt32), _vector(b, [7], b.PrependInt32)
    b.StartObject(5)
    b.PrependUOffsetTRelativeSlot(0, tv, 0)
    b.PrependUOffsetTRelativeSlot(1, iv, 0)
    b.PrependUOffsetTRelativeSlot(2, ov, 0)
    b.PrependUOffsetTRelativeSlot(3, opv, 0)
    graph = b.EndObject()
    cv = _vector(b, codes, b.PrependUOffsetTRelative)
    gv = _vector(b, [graph], b.PrependUOffsetTRelative)
    bv = _vector(b, buffers, b.PrependUOffsetTRelative)
    b.StartObject(5)
    b.PrependUint32Slot(0, 3, 0)
    b.PrependUOffsetTRelativeSlot(1, cv, 0)
    b.PrependUOffsetTRelativeSlot(2, gv, 0)
    b.PrependUOffsetTRelativeSlot(4, bv, 0)
    b.Finish(b.EndObject(), file_identifier=b"TFL3")
    return bytes(b.Output())


def test_reader_converts_layouts_and_widens_float16(tmp_path):
    rng = np.random.default_rng(0)
    conv_w = rng.normal(size=(4, 3, 3, 3)).astype(np.float32)  # (O, H, W, I)
    conv_b = rng.normal(size=4).astype(np.float32)
    dw_w = rng.normal(size=(1, 5, 5, 4)).astype(np.float32)  # (1, H, W, C)
    dw_b = rng.normal(size=4).astype(np.float32)
    path = tmp_path / "tiny.tflite"
    path.write_bytes(_tiny_tflite(conv_w, conv_b, dw_w, dw_b))
    conv, dw = read_tflite_layers(path)
    assert (conv.op, conv.stride, conv.activation) == ("CONV_2D", 2, 3)
    assert (dw.op, dw.stride) == ("DEPTHWISE_CONV_2D", 1)
    np.testing.assert_array_equal(conv.weight, conv_w.astype(np.float16).astype(np.float32).transpose(0, 3, 1, 2))
    np.testing.assert_array_equal(dw.weight, dw_w.transpose(3, 0, 1, 2))
    np.testing.assert_array_equal(conv.bias, conv_b)
    assert conv.weight.shape == (4, 3, 3, 3) and dw.weight.shape == (4, 1, 5, 5)
    # a torch convolution with these weights is TFLite's: spot-check one output pixel by hand
    x = rng.normal(size=(1, 3, 6, 6)).astype(np.float32)
    y = nn.functional.conv2d(torch.from_numpy(x), torch.from_numpy(conv.weight), torch.from_numpy(conv.bias))
    by_hand = sum(x[0, i, 1 + kh, 2 + kw] * conv_w[2, kh, kw, i] for i in range(3) for kh in range(3) for kw in range(3))
    assert float(y[0, 2, 1, 2]) == pytest.approx(by_hand + conv_b[2], abs=0.02)  # fp16 weights


def test_reader_rejects_a_file_that_is_not_tflite(tmp_path):
    bad = tmp_path / "model.tflite"
    bad.write_bytes(b"\x00" * 64)
    with pytest.raises(ObjectronWeightsError, match="model.tflite: not a TFLite FlatBuffer"):
        read_tflite_layers(bad)


def test_folded_convolutions_load_exactly():
    """A convolution with a folded bias becomes conv + BatchNorm with the same output."""
    body = objectron_features(out_indices=(1, 2, 3), max_stride=16)
    pairs = _conv_bn_pairs(body)
    rng = np.random.default_rng(1)
    from catpose.models.objectron_weights import TfliteLayer

    layers = [TfliteLayer("CONV_2D", rng.normal(size=tuple(c.weight.shape)).astype(np.float32),
                          rng.normal(size=c.out_channels).astype(np.float32), c.stride[0], 0) for c, _ in pairs]
    assert load_folded(pairs, layers, "test") == len(pairs)
    conv, bn = pairs[0]
    bn.eval()
    x = torch.randn(1, 3, 16, 16)
    expect = nn.functional.conv2d(nn.functional.pad(x, (0, 1, 0, 1)), torch.from_numpy(layers[0].weight),
                                  torch.from_numpy(layers[0].bias), stride=2)  # TF "same", stride 2
    torch.testing.assert_close(bn(conv(x)), expect.clamp(0, 6), atol=1e-5, rtol=1e-5)  # timm's BN + ReLU6
    with pytest.raises(ObjectronWeightsError, match="layer 0 .* expected"):
        load_folded(pairs, [layers[1]] + layers[1:], "test")
    with pytest.raises(ObjectronWeightsError, match="convolutions, the network needs"):
        load_folded(pairs, layers[:3], "test")


def test_objectron_backbone_shapes_and_freezing():
    bb = create_backbone("objectron_chair", pretrained=False, max_stride=16, freeze_at=4, frozen_bn=True)
    assert bb.channels == (24, 40, 112) and bb.strides == (4, 8, 16)  # Lite0's: its neck fits
    assert bb.body.conv_stem.out_channels == 24
    assert not bb.body.blocks[1][1].conv_pw.weight.requires_grad and bb.body.blocks[2][0].conv_pw.weight.requires_grad
    maps = bb(torch.rand(1, 3, 192, 160))
    assert [tuple(m.shape[1:]) for m in maps] == [(24, 48, 40), (40, 24, 20), (112, 12, 10)]


def test_missing_models_are_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("CATPOSE_OBJECTRON_MODELS", str(tmp_path))
    with pytest.raises(ObjectronWeightsError, match="no object_detection_3d_sneakers.tflite in"):
        find_objectron_model("objectron_shoe")
    with pytest.raises(ObjectronWeightsError, match="unknown Objectron backbone 'objectron_mug'"):
        find_objectron_model("objectron_mug")
    with pytest.raises(ObjectronWeightsError, match="make baseline-mediapipe"):
        create_backbone("objectron_cup", pretrained=True)


def _installed_models() -> bool:
    try:
        return all(find_objectron_model(n).is_file() for n in OBJECTRON_BACKBONES)
    except ObjectronWeightsError:
        return False


@pytest.mark.skipif(not _installed_models(), reason="MediaPipe venv with the Objectron models not built "
                    "(make baseline-mediapipe)")
def test_torch_port_reproduces_the_tflite_interpreter():
    """The whole network in torch gives the interpreter's landmarks (px of the 224 crop) and flag."""
    import skimage.data

    ref = json.loads(FIXTURE.read_text())
    img = cv2.resize(skimage.data.chelsea(), (224, 224), interpolation=cv2.INTER_AREA)
    x = torch.from_numpy(img.astype(np.float32) / 127.5 - 1.0).permute(2, 0, 1)[None]
    for backbone, model in OBJECTRON_BACKBONES.items():
        net = ObjectronLandmarkNet.from_tflite(find_objectron_model(backbone))
        with torch.no_grad():
            landmarks, flag = net(x)
        np.testing.assert_allclose(landmarks[0].numpy(), ref["models"][model]["landmarks"], atol=0.01)
        assert float(flag[0]) == pytest.approx(ref["models"][model]["objectflag"], abs=1e-4)
        bb = create_backbone(backbone, pretrained=True, max_stride=16)
        assert torch.equal(bb.body.blocks[4][2].conv_pwl.weight, net.encoder.blocks[4][2].conv_pwl.weight)
