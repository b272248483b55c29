"""Corner-spread correction: the decode option, its application and its fit."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from catpose.config import DecodeConfig, config_from_dict
from catpose.geometry.camera import Camera
from catpose.inference.calibrate import fit_corner_spread, match_truth, spread_ratio
from catpose.inference.decode import decode
from catpose.inference.keypoints import corner_spread_factor, select_keypoints, spread_points
from catpose.inference.model_info import ModelInfo
from catpose.inference.predictor import Predictor
from tests.inference.helpers import empty_maps, put_corner_peak, put_object, tiny_config

# corner offsets of a 2D "cuboid" (output px), corners 1..8
OFFSETS = np.array([[-3, -2], [-3, 2], [3, 2], [3, -2], [-2, -3], [-2, 3], [2, 3], [2, -3]], dtype=float)


def test_config_accepts_validates_and_round_trips_corner_spread():
    cfg = DecodeConfig(corner_spread={"bike": 1.1, "mug": "1.05"})
    assert cfg.corner_spread == {"bike": 1.1, "mug": 1.05}
    assert DecodeConfig().corner_spread == {} and DecodeConfig(corner_spread=None).corner_spread == {}
    assert cfg.replace(hm_threshold=0.4).corner_spread == cfg.corner_spread
    full = config_from_dict({"decode": {"corner_spread": {"shoe": 1.2}}})
    assert full.decode.corner_spread == {"shoe": 1.2}
    with pytest.raises(ValueError, match=r"corner_spread: unknown class 'bikes'; did you mean 'bike'"):
        DecodeConfig(corner_spread={"bikes": 1.1})
    with pytest.raises(ValueError, match=r"corner_spread\.bike: expected a value in \[0\.5, 2\.0\], got 3"):
        DecodeConfig(corner_spread={"bike": 3})
    with pytest.raises(ValueError, match=r"corner_spread\.bike: expected a number, got 'big'"):
        DecodeConfig(corner_spread={"bike": "big"})
    with pytest.raises(ValueError, match=r"corner_spread: expected a mapping"):
        DecodeConfig(corner_spread=[1.1])


def test_factor_falls_back_from_class_to_category_to_one():
    cfg = DecodeConfig(corner_spread={"cup": 1.2, "shoe": 0.9})
    assert corner_spread_factor(cfg, "cup") == 1.2
    assert corner_spread_factor(cfg, "mug") == 1.2  # a mug is a cup
    assert corner_spread_factor(cfg.replace(corner_spread={"cup": 1.2, "mug": 1.4}), "mug") == 1.4
    assert corner_spread_factor(cfg, "bike") == 1.0


def test_spread_points_scales_offsets_about_the_centre():
    pts = np.array([[1.0, 2.0], [5.0, -1.0]])
    c = np.array([3.0, 1.0])
    np.testing.assert_allclose(spread_points(pts, c, 1.0), pts)
    np.testing.assert_allclose(spread_points(pts, c, 2.0), [[-1.0, 3.0], [7.0, -3.0]])
    np.testing.assert_allclose(spread_points(spread_points(pts, c, 1.25), c, 0.8), pts)


@pytest.mark.parametrize("strategy", ["displacement", "heatmap", "disp_heatmap", "distance"])
def test_select_keypoints_spreads_every_point_about_the_detection_centre(strategy):
    maps = empty_maps()
    put_object(maps, 16, 12, 0.9, OFFSETS, reg=(0.5, 0.25))
    for j, (dx, dy) in enumerate(OFFSETS, start=1):  # heatmap peaks one px outside the corners
        put_corner_peak(maps, j, int(16 + dx * 1.3), int(12 + dy * 1.3), 0.8)
    cfg = DecodeConfig(strategy=strategy, hm_threshold=0.5)
    dets = decode(maps, cfg)[0]
    plain = select_keypoints(dets, 0, cfg)
    wide = select_keypoints(dets, 0, cfg, spread=1.5)
    c = dets.centers[0]
    np.testing.assert_allclose(c, [16.5, 12.25])
    np.testing.assert_allclose(wide.points_2d, c + 1.5 * (plain.points_2d - c))
    np.testing.assert_allclose(wide.keypoints_2d, c + 1.5 * (plain.keypoints_2d - c))
    np.testing.assert_array_equal(wide.corner_ids, plain.corner_ids)


class MapsBackend:
    """A fake network: the same hand-built head maps for every input."""

    name = "fake"

    def __init__(self, maps):
        self.maps = maps

    def __call__(self, x):
        return self.maps


def _scene(shrink: float, categories=("cup", "shoe")):
    """A predictor whose one detection (class 1, 'shoe') has corners ``shrink`` x the truth's
    offsets from the centre, and the matching annotated frame (96x64 image = the network input)."""
    cfg = tiny_config(categories=categories)
    info = ModelInfo.from_config(cfg)
    w, h = info.output_size
    maps = empty_maps(len(categories), h, w)
    put_object(maps, 12, 8, 0.9, OFFSETS * shrink, cat=1)
    stride = info.output_stride
    truth = np.vstack([[12 * stride, 8 * stride], (np.array([12, 8]) + OFFSETS) * stride])
    sample = SimpleNamespace(
        image=np.zeros((64, 96, 3), np.uint8), camera=Camera(100.0, 100.0, 48.0, 32.0, 96, 64),
        objects=(SimpleNamespace(category="shoe", keypoints_2d=truth),),
    )
    decode_cfg = DecodeConfig(strategy="displacement", hm_threshold=0.5)
    return Predictor(None, info, decode_cfg=decode_cfg, backend=MapsBackend(maps)), sample


def test_fit_recovers_the_shrinkage_and_the_fitted_factor_undoes_it():
    pred, sample = _scene(0.8)
    fit = fit_corner_spread(pred, [sample] * 3, min_count=3)
    assert fit.frames == 3 and fit.counts == {"shoe": 3}
    assert fit.factors["shoe"] == pytest.approx(1.25, abs=1e-3)
    assert fit.medians["shoe"] == pytest.approx(0.8, abs=1e-3)
    assert "| shoe | 3 | 0.8000 | 1.250 |" in fit.table()
    # too few matches: no factor
    assert fit_corner_spread(pred, [sample], min_count=2).factors == {}
    # the predictor with the factor decodes the true corners; the fit ignores an existing factor
    fixed = Predictor(None, pred.info, decode_cfg=pred.decode_cfg.replace(corner_spread=fit.factors),
                      backend=pred.backend)
    prep = fixed.preprocess(sample.image, sample.camera)
    _, corrs = fixed.decode_outputs(fixed.network_outputs(prep.x), prep.affine)
    np.testing.assert_allclose(corrs[0].keypoints_2d, sample.objects[0].keypoints_2d[1:], atol=0.05)
    assert fit_corner_spread(fixed, [sample] * 3, min_count=3).factors == fit.factors


def test_fit_clips_to_the_allowed_range():
    pred, sample = _scene(0.3)
    assert fit_corner_spread(pred, [sample] * 3, min_count=1).factors == {"shoe": 2.0}


def test_match_truth_needs_the_category_the_radius_and_visible_corners():
    truth = np.vstack([[50.0, 30.0], [50.0, 30.0] + OFFSETS * 4])  # extent 24 px
    obj = SimpleNamespace(category="shoe", keypoints_2d=truth)
    far = SimpleNamespace(category="shoe", keypoints_2d=truth + [30.0, 0.0])
    assert match_truth("shoe", np.array([52.0, 31.0]), [far, obj], (96, 64)) is obj
    assert match_truth("cup", np.array([52.0, 31.0]), [obj], (96, 64)) is None
    assert match_truth("shoe", np.array([60.0, 30.0]), [obj], (96, 64)) is None  # 10 px > 0.3 * 24
    assert match_truth("shoe", np.array([50.0, 30.0]), [obj], (60, 64)) is None  # corners cut off
    assert match_truth("shoe", np.array([50.0, 30.0]), [], (96, 64)) is None


def test_spread_ratio():
    c = np.zeros(2)
    assert spread_ratio(OFFSETS * 0.5, c, OFFSETS, c) == pytest.approx(2.0)
    assert np.isnan(spread_ratio(np.zeros((8, 2)), c, OFFSETS, c))
