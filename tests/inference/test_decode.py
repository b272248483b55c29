"""Decoding on hand-built head maps: NMS, top-K, thresholds, categories, gathered heads."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from catpose.config import DecodeConfig
from catpose.inference.decode import decode, gather_features, peak_nms
from tests.inference.helpers import empty_maps, logit, put_object

KPS = np.array([[-3, -3], [-3, 3], [3, -3], [3, 3], [-2, -2], [-2, 2], [2, -2], [2, 2]], dtype=float)


def test_peak_nms_keeps_only_local_maxima():
    heat = torch.zeros(1, 1, 5, 5)
    heat[0, 0, 2, 2] = 0.9
    heat[0, 0, 2, 3] = 0.8  # neighbour of a higher peak: suppressed
    heat[0, 0, 0, 0] = 0.5  # isolated: kept
    out = peak_nms(heat)
    assert out[0, 0, 2, 2] == pytest.approx(0.9)
    assert out[0, 0, 2, 3] == 0
    assert out[0, 0, 0, 0] == pytest.approx(0.5)


def test_gather_features_reads_flat_indices():
    feat = torch.arange(2 * 3 * 4, dtype=torch.float32).reshape(1, 2, 3, 4)
    pix = torch.tensor([[0, 5, 11]])
    out = gather_features(feat, pix)
    assert out.shape == (1, 3, 2)
    np.testing.assert_array_equal(out[0].numpy(), [[0, 12], [5, 17], [11, 23]])


def test_decode_single_object_gathers_all_heads():
    maps = empty_maps()
    put_object(maps, 10, 12, 0.9, KPS, reg=(0.25, 0.5), wh=(8, 6), dims=(0.5, 1.0, 2.0))
    (dets,) = decode(maps, DecodeConfig())
    assert len(dets) == 1
    assert dets.scores[0] == pytest.approx(0.9, abs=1e-6)
    np.testing.assert_array_equal(dets.centers_int[0], [10, 12])
    np.testing.assert_allclose(dets.centers[0], [10.25, 12.5])
    np.testing.assert_allclose(dets.sizes[0], [8, 6])
    np.testing.assert_allclose(dets.keypoints_disp[0], KPS + [10, 12])  # integer centre + hps
    np.testing.assert_allclose(dets.dims[0], [0.5, 1.0, 2.0])
    np.testing.assert_allclose(dets.boxes[0], [6.25, 9.5, 14.25, 15.5])


def test_decode_threshold_topk_and_order():
    maps = empty_maps(h=40, w=40)
    for k, s in enumerate([0.95, 0.6, 0.31, 0.29, 0.8]):
        put_object(maps, 4 + 7 * k, 20, s, KPS)
    (dets,) = decode(maps, DecodeConfig(hm_threshold=0.3))
    np.testing.assert_allclose(dets.scores, [0.95, 0.8, 0.6, 0.31], atol=1e-6)  # 0.29 dropped
    np.testing.assert_array_equal(dets.centers_int[:, 0], [4, 32, 11, 18])
    (top2,) = decode(maps, DecodeConfig(max_objects=2))
    np.testing.assert_allclose(top2.scores, [0.95, 0.8], atol=1e-6)


def test_decode_nms_suppresses_adjacent_peak():
    maps = empty_maps()
    put_object(maps, 10, 10, 0.9, KPS)
    maps["hm"][0, 0, 11, 11] = logit(0.85)  # touching, lower: not a separate object
    (dets,) = decode(maps, DecodeConfig())
    assert len(dets) == 1


def test_decode_multi_category_and_batch():
    maps = empty_maps(categories=3)
    put_object(maps, 5, 5, 0.7, KPS, cat=2)
    put_object(maps, 20, 20, 0.9, KPS, cat=1)
    maps["hm"][0, 0, 5, 5] = logit(0.5)  # another category at the same pixel: its own detection
    batch = {k: torch.cat([v, torch.full_like(v, -12.0 if k in ("hm", "hm_hp") else 0.0)]) for k, v in maps.items()}
    a, b = decode(batch, DecodeConfig())
    np.testing.assert_array_equal(a.categories, [1, 2, 0])
    assert len(b) == 0 and b.keypoints_disp.shape == (0, 8, 2)


def test_cross_category_nms_keeps_the_best_category_per_window():
    maps = empty_maps(categories=3)
    put_object(maps, 5, 5, 0.7, KPS, cat=2)
    maps["hm"][0, 0, 5, 5] = logit(0.5)  # another category at the same pixel
    maps["hm"][0, 1, 6, 5] = logit(0.4)  # and one next to it
    put_object(maps, 20, 20, 0.6, KPS, cat=0)  # far away: unaffected
    maps["hm"][0, 1, 20, 23] = logit(0.45)  # outside the 3x3 window: kept
    (plain,) = decode(maps, DecodeConfig())
    assert sorted(plain.categories.tolist()) == [0, 0, 1, 1, 2]
    (dets,) = decode(maps, DecodeConfig(cross_category_nms=True))
    np.testing.assert_allclose(dets.scores, [0.7, 0.6, 0.45], atol=1e-6)
    assert dets.categories.tolist() == [2, 0, 1]
    with pytest.raises(ValueError, match="cross_category_nms: expected true or false"):
        DecodeConfig(cross_category_nms="yes")


def test_decode_corner_peaks_with_offset_and_threshold():
    maps = empty_maps()
    maps["hm_hp"][0, 2, 7, 9] = logit(0.6)
    maps["hp_offset"][0, :, 7, 9] = torch.tensor([0.3, 0.7])
    maps["hm_hp"][0, 2, 20, 20] = logit(0.05)  # below hp_threshold 0.1
    (dets,) = decode(maps, DecodeConfig(hp_topk=4))
    peaks = dets.corner_peaks
    assert peaks.points.shape == (8, 4, 2)
    np.testing.assert_allclose(peaks.points[2, 0], [9.3, 7.7], atol=1e-6)
    assert peaks.valid[2].tolist() == [True, False, False, False]
    assert not peaks.valid[0].any()


def test_decode_without_optional_heads():
    maps = empty_maps(heads=("hm", "hps"))
    put_object(maps, 10, 10, 0.9, KPS)
    (dets,) = decode(maps, DecodeConfig())
    assert dets.dims is None and dets.corner_peaks is None
    np.testing.assert_allclose(dets.sizes[0], [6, 6])  # extent of the displacement keypoints
    np.testing.assert_allclose(dets.centers[0], [10, 10])


def test_decode_missing_required_head_is_clear():
    maps = empty_maps(heads=("hm", "reg"))
    with pytest.raises(ValueError, match="no 'hps' head"):
        decode(maps)
    bad = empty_maps()
    bad["hps"] = bad["hps"][:, :8]
    with pytest.raises(ValueError, match="'hps': expected shape"):
        decode(bad)


def test_decode_accepts_numpy_outputs():
    maps = empty_maps()
    put_object(maps, 3, 4, 0.9, KPS)
    (dets,) = decode({k: v.numpy() for k, v in maps.items()})
    assert len(dets) == 1


def test_decode_config_validation():
    with pytest.raises(ValueError, match="did you mean 'disp_heatmap'"):
        DecodeConfig(strategy="disp_heatmaps")
    with pytest.raises(ValueError, match="unknown option 'hm_thresh'.*hm_threshold"):
        DecodeConfig().replace(hm_thresh=0.2)
    with pytest.raises(ValueError, match="nms_kernel"):
        DecodeConfig(nms_kernel=2)
    assert DecodeConfig().replace(pnp_method="sqpnp").pnp_method == "sqpnp"


def test_channel_groups_give_one_detection_per_object():
    maps = empty_maps(categories=3)  # cup, mug, shoe
    put_object(maps, 10, 12, 0.6, KPS, cat=0)
    put_object(maps, 10, 12, 0.8, KPS, cat=1)  # the same object, higher as a mug
    put_object(maps, 11, 12, 0.3, KPS, cat=0)  # cup-channel shoulder next to it: suppressed
    put_object(maps, 20, 20, 0.7, KPS, cat=2)
    (plain,) = decode(maps, DecodeConfig())
    assert len(plain) == 3  # separate channels: the object counted twice (shoulder NMS'd)
    (dets,) = decode(maps, DecodeConfig(), groups=(0, 0, 1))
    assert len(dets) == 2
    np.testing.assert_allclose(dets.scores, [0.8, 0.7], atol=1e-6)
    assert dets.categories.tolist() == [1, 2]  # labelled with the winning channel
    assert dets.centers_int.tolist() == [[10, 12], [20, 20]]
    with pytest.raises(ValueError, match="channel groups"):
        decode(maps, DecodeConfig(), groups=(0, 1))


def test_per_channel_thresholds_replace_the_global_one():
    maps = empty_maps(categories=2)
    rel = np.zeros((8, 2))
    put_object(maps, 5, 5, 0.5, rel, cat=0)
    put_object(maps, 20, 20, 0.5, rel, cat=1)
    cfg = DecodeConfig(hm_threshold=0.3)
    assert sorted(decode(maps, cfg)[0].categories.tolist()) == [0, 1]
    only0 = decode(maps, cfg, thresholds=[0.3, 0.6])[0]
    assert only0.categories.tolist() == [0]
    assert len(decode(maps, cfg.replace(hm_threshold=0.9), thresholds=[0.1, 0.1])[0]) == 2
    with pytest.raises(ValueError, match=r"one value per hm channel \(2\)"):
        decode(maps, cfg, thresholds=[0.3])


def test_predictor_channel_thresholds_resolve_class_then_category_then_global():
    from catpose.inference.model_info import ModelInfo
    from catpose.inference.predictor import Predictor
    from tests.inference.helpers import tiny_config

    info = ModelInfo.from_config(tiny_config(categories=("cup", "mug", "shoe", "bike")))
    backend = type("B", (), {"name": "fake", "__call__": lambda self, x: {}})()

    def pred(table):
        return Predictor(None, info, decode_cfg=DecodeConfig(hm_threshold=0.3, class_threshold=table),
                         backend=backend)

    assert pred({}).channel_thresholds() is None
    assert pred({"cup": 0.4, "shoe": 0.5}).channel_thresholds() == (0.4, 0.4, 0.5, 0.3)
    assert pred({"cup": 0.4, "mug": 0.2}).channel_thresholds() == (0.4, 0.2, 0.3, 0.3)
    with pytest.raises(ValueError, match=r"class_threshold\.shoe: expected a value in \[0\.0, 1\.0\), got 1"):
        DecodeConfig(class_threshold={"shoe": 1})
    with pytest.raises(ValueError, match=r"class_threshold: unknown class 'shoes'"):
        DecodeConfig(class_threshold={"shoes": 0.4})
