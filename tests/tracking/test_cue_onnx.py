"""The cue network exported to ONNX: same heads as PyTorch, its cue set in the metadata, the
tracker running on onnxruntime end to end, and clear errors for mixed-up files and backends."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from catpose.cli import main
from catpose.config import ExperimentConfig
from catpose.models.centerpose import build_model
from catpose.models.checkpoint import save_checkpoint
from catpose.tracking.cues import CueConfig
from catpose.tracking.model import CueModel
from catpose.tracking.network import CUE_CHECKPOINT_KIND, CueNet, TrackNetConfig, load_cue_model
from tests.tracking.test_network import TINY

pytest.importorskip("onnxruntime")


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """A tiny single-frame model and a seed-cue network on it (random weights), saved and exported."""
    from catpose.tracking.training import TrackExperimentConfig

    tmp = tmp_path_factory.mktemp("cue_onnx")
    torch.manual_seed(0)
    est = save_checkpoint(tmp / "est.pt", build_model(TINY), ExperimentConfig(model=TINY))
    cfg = TrackExperimentConfig(model=TINY, tracknet=TrackNetConfig(cues=CueConfig(), transformer_depth=1,
                                                                    transformer_heads=2))
    cue = save_checkpoint(tmp / "cue.pt", CueNet(TINY, cfg.tracknet), cfg, kind=CUE_CHECKPOINT_KIND)
    assert main(["export", "onnx", "--weights", str(est), "--out", str(tmp / "est.onnx")]) == 0
    assert main(["export", "onnx", "--weights", str(cue), "--out", str(tmp / "cue.onnx")]) == 0
    return tmp


def test_export_matches_pytorch_and_carries_the_cue_set(tiny):
    from catpose.inference.onnx import read_metadata
    from catpose.tracking.onnx import CUE_METADATA_KEY, OnnxCueModel, cue_parity, is_cue_onnx

    ref = load_cue_model(tiny / "cue.pt")
    got = load_cue_model(tiny / "cue.onnx", backend="onnx")
    assert isinstance(got, OnnxCueModel) and isinstance(got, CueModel)
    assert got.cue_config == ref.cue_config and got.info.heads == ref.info.heads
    assert json.loads(read_metadata(tiny / "cue.onnx")[CUE_METADATA_KEY])["cue_set"] == "seed"
    assert is_cue_onnx(tiny / "cue.onnx") and not is_cue_onnx(tiny / "est.onnx")
    assert cue_parity(ref, got, seed=3) < 1e-4
    rng = np.random.default_rng(1)
    x = torch.from_numpy(rng.standard_normal((1, 3, 64, 64)).astype(np.float32))
    c = torch.from_numpy(rng.random((1, ref.cue_config.num_channels, 64, 64)).astype(np.float32))
    a, b = ref(x, c), got(x, c)
    for k in a:
        np.testing.assert_allclose(b[k].numpy(), a[k].numpy(), atol=1e-4)


def test_tracker_runs_on_onnxruntime_like_on_torch(tmp_path):
    """The bundled estimator and a cue network warm-started from it (so it detects what the
    estimator detects), both exported: the ONNX tracker gives the torch tracker's tracks."""
    import dataclasses

    import torchvision  # noqa: F401  (import before the EGL renderer starts)

    from catpose.data.synth import SynthConfig, generate_dataset
    from catpose.data.synth.render import RendererUnavailableError, get_renderer
    from catpose.models.checkpoint import load_checkpoint
    from catpose.tracking.network import warm_start
    from catpose.tracking.sources import iter_source
    from catpose.tracking.tracker import Tracker
    from catpose.tracking.training import TrackExperimentConfig
    from tests.tracking.test_network import BUNDLED

    try:
        get_renderer()
    except RendererUnavailableError as exc:  # pragma: no cover - EGL is part of the environment
        pytest.skip(str(exc))
    generate_dataset(SynthConfig(categories=("cup",), videos=1, frames=4, size=(120, 160), seed=5,
                                 split_fractions=(0.0, 0.0, 1.0), sequences=True, max_distractors=0,
                                 occluder_prob=0.0, videos_per_shard=1), tmp_path / "v", workers=1, progress=False)
    frames = list(iter_source(tmp_path / "v" / "sequences"))
    _, cfg, _ = load_checkpoint(BUNDLED)
    tcfg = TrackExperimentConfig(model=cfg.model, tracknet=TrackNetConfig(transformer_depth=0))
    net = CueNet(dataclasses.replace(cfg.model, pretrained=False), tcfg.tracknet)
    warm_start(net, BUNDLED)
    cue = save_checkpoint(tmp_path / "cue.pt", net, tcfg, kind=CUE_CHECKPOINT_KIND)
    for src, dst in ((BUNDLED, "est.onnx"), (cue, "cue.onnx")):
        assert main(["export", "onnx", "--weights", str(src), "--out", str(tmp_path / dst)]) == 0
    from catpose.tracking.tracker import TrackerConfig

    # re-detection every 2nd frame: the torch tracker's estimator reuses the cue network's encoder
    # maps there (share_backbone), the dense one runs its own, the ONNX one cannot share
    tc = TrackerConfig(redetect_every=2)
    torch_tr = Tracker(BUNDLED, tc, cue_model=cue)  # point heads evaluated sparsely (the default)
    dense_tr = Tracker(BUNDLED, tc.replace(sparse_heads=False, share_backbone=False), cue_model=cue)
    onnx_tr = Tracker(tmp_path / "est.onnx", tc, cue_model=tmp_path / "cue.onnx", backend="onnx")
    assert torch_tr._estimator_net is not None and dense_tr._estimator_net is None and onnx_tr._estimator_net is None
    n = 0
    for f in frames:
        a, b = torch_tr.update(f.image, f.camera), onnx_tr.update(f.image, f.camera)
        d = dense_tr.update(f.image, f.camera)
        n += len(a)
        assert [t.track_id for t in a] == [t.track_id for t in b] == [t.track_id for t in d]
        for ta, tb, td in zip(a, b, d, strict=True):
            np.testing.assert_allclose(ta.pose.keypoints_2d, tb.pose.keypoints_2d, atol=0.05)
            np.testing.assert_allclose(ta.pose.keypoints_2d, td.pose.keypoints_2d, atol=1e-3)
    assert n >= len(frames) - 1  # the cup is tracked


def test_mixed_up_files_and_backends_are_clear_errors(tiny, capsys):
    from catpose.tracking.tracker import Tracker

    with pytest.raises(ValueError, match="needs the onnx backend"):
        load_cue_model(tiny / "cue.onnx")
    with pytest.raises(ValueError, match="needs an exported cue model"):
        load_cue_model(tiny / "cue.pt", backend="onnx")
    with pytest.raises(ValueError, match="not an exported cue network"):
        load_cue_model(tiny / "est.onnx", backend="onnx")
    with pytest.raises(ValueError, match="needs the onnx backend"):
        Tracker(tiny / "est.pt", cue_model=tiny / "cue.onnx")
    assert main(["export", "onnx", "--weights", str(tiny / "cue.pt"), "--out", str(tiny / "x.onnx"),
                 "--input-size", "96,96"]) == 2
    assert "exported at its training input size" in capsys.readouterr().err
    assert not (tiny / "x.onnx").exists()
