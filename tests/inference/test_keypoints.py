"""The five keypoint strategies on constructed detections."""

from __future__ import annotations

import numpy as np
import pytest

from catpose.config import DecodeConfig
from catpose.inference.decode import decode
from catpose.inference.keypoints import fit_to_box, match_heatmap_keypoints, select_keypoints
from tests.inference.helpers import empty_maps, put_corner_peak, put_object

# corners of a 12x12 box around the centre (20, 20) (output px, relative to the centre)
KPS = np.array([[-6, -6], [-6, 6], [6, -6], [6, 6], [-4, -4], [-4, 4], [4, -4], [4, 4]], dtype=float)
CX, CY = 20, 20


def _dets(heads=("hm", "reg", "wh", "hps", "hm_hp", "hp_offset", "scale"), peaks=()):
    maps = empty_maps(h=48, w=48, heads=heads)
    put_object(maps, CX, CY, 0.9, KPS, wh=(12, 12))
    for corner, x, y, s in peaks:
        put_corner_peak(maps, corner, x, y, s)
    (dets,) = decode(maps, DecodeConfig())
    return dets


def test_displacement_strategy_returns_the_8_displacement_keypoints():
    corr = select_keypoints(_dets(), 0, DecodeConfig(strategy="displacement"))
    np.testing.assert_allclose(corr.points_2d, KPS + [CX, CY])
    assert corr.corner_ids.tolist() == list(range(1, 9))


def test_heatmap_snaps_to_the_nearest_peak_inside_the_box():
    # corner 1 sits at (14, 14): a near peak (15, 15), a farther one (17, 17) and a stronger one
    # outside the enlarged box (-> ignored)
    dets = _dets(peaks=[(1, 15, 15, 0.5), (1, 17, 17, 0.9), (1, 2, 2, 0.95)])
    corr = select_keypoints(dets, 0, DecodeConfig(strategy="heatmap"))
    np.testing.assert_allclose(corr.points_2d[0], [15, 15])
    # every other corner has no peak: falls back to displacement
    np.testing.assert_allclose(corr.points_2d[1:], KPS[1:] + [CX, CY])


def test_heatmap_rejects_weak_and_far_peaks():
    dets = _dets(peaks=[(2, 15, 26, 0.05)])  # below hp_threshold
    corr = select_keypoints(dets, 0, DecodeConfig(strategy="heatmap"))
    np.testing.assert_allclose(corr.points_2d[1], [14, 26])
    # a peak inside the box but farther than max_hp_distance·max(w, h) = 0.1·12 from corner 3
    dets = _dets(peaks=[(3, 24, 16, 0.9)])  # corner 3 at (26, 14), distance 2.83
    tight = select_keypoints(dets, 0, DecodeConfig(strategy="heatmap", max_hp_distance=0.1))
    np.testing.assert_allclose(tight.points_2d[2], [26, 14])
    loose = select_keypoints(dets, 0, DecodeConfig(strategy="heatmap"))
    np.testing.assert_allclose(loose.points_2d[2], [24, 16])


def test_disp_heatmap_gives_16_correspondences_when_all_peaks_match():
    shift = np.array([1.0, -1.0])
    peaks = [(j + 1, int(CX + KPS[j, 0] + shift[0]), int(CY + KPS[j, 1] + shift[1]), 0.8) for j in range(8)]
    corr = select_keypoints(_dets(peaks=peaks), 0, DecodeConfig(strategy="disp_heatmap"))
    assert corr.points_2d.shape == (16, 2)
    assert corr.corner_ids.tolist() == list(range(1, 9)) * 2
    np.testing.assert_allclose(corr.points_2d[:8], KPS + [CX, CY])
    np.testing.assert_allclose(corr.points_2d[8:], KPS + [CX, CY] + shift)
    np.testing.assert_allclose(corr.keypoints_2d, KPS + [CX, CY] + shift / 2)


def test_disp_heatmap_only_adds_matched_peaks():
    corr = select_keypoints(_dets(peaks=[(5, 16, 16, 0.7)]), 0, DecodeConfig())
    assert corr.points_2d.shape == (9, 2) and corr.corner_ids[-1] == 5


def test_distance_fusion_weights_by_score_and_distance():
    # corner 1 displacement (14, 14), heatmap peak (15, 14) with score 0.8, sigma = 0.1·12 = 1.2
    corr = select_keypoints(_dets(peaks=[(1, 15, 14, 0.8)]), 0, DecodeConfig(strategy="distance"))
    a = 0.8 * np.exp(-1.0 / (2 * 1.2**2))
    np.testing.assert_allclose(corr.points_2d[0], [14 + a, 14], atol=1e-6)
    assert corr.points_2d.shape == (8, 2)
    np.testing.assert_allclose(corr.points_2d[1:], KPS[1:] + [CX, CY])  # nothing to fuse


def test_sampling_candidates_carry_weights():
    corr = select_keypoints(_dets(peaks=[(1, 15, 14, 0.8)]), 0, DecodeConfig(strategy="sampling"))
    assert corr.points_2d.shape == (9, 2)
    np.testing.assert_allclose(corr.weights, [0.5] * 8 + [0.8], atol=1e-6)


@pytest.mark.parametrize("strategy", ["heatmap", "disp_heatmap", "distance", "sampling"])
def test_heatmap_strategies_without_hm_hp_head_are_clear(strategy):
    dets = _dets(heads=("hm", "reg", "wh", "hps", "scale"))
    with pytest.raises(ValueError, match="needs the corner heatmap head 'hm_hp'"):
        select_keypoints(dets, 0, DecodeConfig(strategy=strategy))


def test_match_respects_box_margin():
    dets = _dets(peaks=[(1, 13, 13, 0.9)])  # box [14, 26]; margin 0.1·12 = 1.2 → 13 inside
    m = match_heatmap_keypoints(dets.keypoints_disp[0], dets.boxes[0], dets.corner_peaks, DecodeConfig())
    assert m.found[0]
    m = match_heatmap_keypoints(
        dets.keypoints_disp[0], dets.boxes[0], dets.corner_peaks, DecodeConfig(box_margin=0.0)
    )
    assert not m.found[0]


def _collapsed_dets(wh=(24, 12), peaks=()):
    """KPS pulled to a third of their offsets (a collapsed detection) with a wh box of ``wh``."""
    maps = empty_maps(h=48, w=48)
    put_object(maps, CX, CY, 0.9, KPS / 3.0, wh=wh)
    for corner, x, y, s in peaks:
        put_corner_peak(maps, corner, x, y, s)
    (dets,) = decode(maps, DecodeConfig())
    return dets


def test_fit_to_box_axes_makes_the_keypoints_box_the_detections():
    pts = fit_to_box(KPS / 3.0 + [3.0, -1.0], np.array([20.0, 20.0]), np.array([24.0, 12.0]), "axes")
    np.testing.assert_allclose(pts.min(axis=0), [8, 14])
    np.testing.assert_allclose(pts.max(axis=0), [32, 26])
    np.testing.assert_allclose(pts[4] - 20.0, [-8, -4])  # inner points keep their place in the box


def test_fit_to_box_scale_keeps_the_aspect_and_none_changes_nothing():
    pts = fit_to_box(KPS / 3.0, np.zeros(2), np.array([24.0, 12.0]), "scale")  # (w + h) / (4 + 4)
    np.testing.assert_allclose(pts, KPS / 3.0 * 4.5)
    np.testing.assert_array_equal(fit_to_box(KPS, np.zeros(2), np.array([1.0, 1.0]), "none"), KPS)
    one_point = fit_to_box(np.zeros((8, 2)), np.ones(2), np.array([4.0, 4.0]), "axes")
    assert np.all(np.isfinite(one_point))  # a zero extent is floored, never divided by
    with pytest.raises(ValueError, match="mode"):
        fit_to_box(KPS, np.zeros(2), np.ones(2), "box")


def test_box_fit_places_the_displacement_keypoints_before_heatmap_matching():
    # the true corner 1 is at (8, 14) in the wh box; its heatmap peak is too far from the collapsed
    # displacement keypoint (16, 18) to match unless the keypoints are first fitted to the box
    dets = _collapsed_dets(peaks=[(1, 8, 14, 0.8)])
    plain = select_keypoints(dets, 0, DecodeConfig(strategy="heatmap", max_hp_distance=0.2))
    fitted = select_keypoints(dets, 0, DecodeConfig(strategy="heatmap", max_hp_distance=0.2, box_fit="axes"))
    np.testing.assert_allclose(plain.points_2d[0], KPS[0] / 3.0 + [CX, CY])
    np.testing.assert_allclose(fitted.points_2d[0], [8, 14])
    np.testing.assert_allclose(fitted.points_2d[1], [8, 26])  # unmatched: the fitted keypoint
    with pytest.raises(ValueError, match="box_fit"):
        DecodeConfig(box_fit="axis")
