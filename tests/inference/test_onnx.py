"""ONNX export and the onnxruntime backend: parity with PyTorch."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from catpose.config import DecodeConfig
from catpose.geometry.camera import Camera
from catpose.inference.model_info import ModelInfo
from catpose.inference.onnx import METADATA_KEY, OnnxBackend, export_onnx, read_model_info
from catpose.inference.predictor import Predictor

CAM = Camera(150.0, 150.0, 80.0, 60.0, 160, 120)
IMG = np.random.default_rng(3).integers(0, 256, (120, 160, 3), dtype=np.uint8)
LOW = DecodeConfig(hm_threshold=0.0, max_objects=4)


@pytest.fixture(scope="module")
def exported(tiny_model, tmp_path_factory):
    model, cfg = tiny_model
    path = tmp_path_factory.mktemp("onnx") / "tiny.onnx"
    export_onnx(model, ModelInfo.from_config(cfg), path)
    return path


def test_onnx_outputs_match_torch(tiny_model, exported):
    model, cfg = tiny_model
    backend = OnnxBackend(exported, threads=1)
    x = np.random.default_rng(0).standard_normal((1, 3, 64, 96)).astype(np.float32)
    with torch.no_grad():
        ref = model(torch.from_numpy(x))
    got = backend(x)
    assert set(got) == set(ref)
    for k in ref:
        assert got[k].shape == ref[k].shape
        assert float((got[k] - ref[k]).abs().max()) < 1e-4, k


def test_onnx_metadata_round_trip(tiny_model, exported):
    _, cfg = tiny_model
    info = read_model_info(exported)
    assert info.input_size == (96, 64) and info.categories == ("cup", "shoe")
    assert info.mean == tuple(cfg.model.mean) and "hm_hp" in info.heads


def test_onnx_predictor_matches_torch_predictor(tiny_model, exported):
    model, cfg = tiny_model
    a = Predictor(model, cfg, decode_cfg=LOW).predict(IMG, CAM)
    b = Predictor.from_checkpoint(exported, backend="onnx", decode_cfg=LOW).predict(IMG, CAM)
    assert [p.category for p in a] == [p.category for p in b]
    for pa, pb in zip(a, b, strict=True):
        assert pa.score == pytest.approx(pb.score, abs=1e-5)
        np.testing.assert_allclose(pa.keypoints_2d, pb.keypoints_2d, atol=1e-2)


def test_onnx_without_metadata_or_corrupt_is_a_clear_error(exported, tmp_path):
    import onnx

    proto = onnx.load(str(exported))
    del proto.metadata_props[:]
    bare = tmp_path / "bare.onnx"
    onnx.save(proto, str(bare))
    with pytest.raises(ValueError, match=f"without catpose metadata.*{METADATA_KEY}"):
        OnnxBackend(bare)
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"\x00not onnx at all")
    with pytest.raises(ValueError, match="junk.onnx: not a readable ONNX model"):
        Predictor.from_checkpoint(junk, backend="onnx")
    with pytest.raises(ValueError, match="needs backend='onnx'"):
        Predictor.from_checkpoint(exported)


def test_checkpoint_with_onnx_backend_exports_on_the_fly(tiny_checkpoint):
    pred = Predictor.from_checkpoint(tiny_checkpoint, backend="onnx", decode_cfg=LOW)
    assert pred.backend.name == "onnx"
    assert len(pred.predict(IMG, CAM)) >= 1


@pytest.mark.slow
def test_onnx_parity_with_deformable_conv_and_gru(tmp_path):
    """The paper's layout (DLA-up neck with deformable conv, convGRU) through the dynamo exporter."""
    from catpose.inference.onnx import has_deformable_conv
    from catpose.models.centerpose import build_model
    from tests.inference.helpers import tiny_config

    cfg = tiny_config(input_size=(64, 64), neck="dla_up", deform=True, gru=True)
    torch.manual_seed(0)
    model = build_model(cfg.model).eval()
    assert has_deformable_conv(model)
    path = export_onnx(model, ModelInfo.from_config(cfg), tmp_path / "dcn.onnx")
    x = np.random.default_rng(0).standard_normal((1, 3, 64, 64)).astype(np.float32)
    with torch.no_grad():
        ref = model(torch.from_numpy(x))
    got = OnnxBackend(path, threads=1)(x)
    for k in ref:
        assert float((got[k] - ref[k]).abs().max()) < 1e-4, k


def test_onnx_decode_metadata_absent_round_trip_and_malformed(tiny_model, tmp_path):
    import dataclasses
    import json

    from catpose.inference.onnx import DECODE_KEY, read_decode_config

    model, cfg = tiny_model
    info = ModelInfo.from_config(cfg)
    plain = export_onnx(model, info, tmp_path / "plain.onnx")
    assert read_decode_config(plain) is None  # exported without it: the defaults apply
    assert Predictor.from_checkpoint(plain, backend="onnx").decode_cfg == DecodeConfig()
    want = DecodeConfig(hm_threshold=0.25, corner_spread={"cup": 1.2})
    good = export_onnx(model, info, tmp_path / "good.onnx",
                       extra_metadata={DECODE_KEY: json.dumps(dataclasses.asdict(want))})
    assert read_decode_config(good) == want
    for text, match in (("{not json", "malformed 'catpose_decode'"), ('{"hm_treshold": 0.2}', "unknown option"),
                        ("[1]", "expected a JSON object")):
        bad = export_onnx(model, info, tmp_path / "bad.onnx", extra_metadata={DECODE_KEY: text})
        with pytest.raises(ValueError, match=match):
            Predictor.from_checkpoint(bad, backend="onnx")
