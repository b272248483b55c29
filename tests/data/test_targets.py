"""Target builder: exact round trip from targets back to the annotation, symmetry variants,
visibility rules, the Gaussian radius."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from catpose.config import config_from_dict
from catpose.data.fixtures import make_fixture_samples
from catpose.data.targets import (
    build_targets,
    draw_gaussian,
    gaussian_kernel,
    gaussian_radius,
    num_variants,
    variant_turn,
)
from catpose.data.transforms import Augmenter
from catpose.geometry.box import Box
from catpose.geometry.se3 import rotation_y

SIZE = (96, 128)


def _cfg(categories=("cup", "shoe"), **data):
    return config_from_dict({"model": {"categories": list(categories), "input_size": list(SIZE)},
                             "data": data})


def _sample(categories=("shoe",), seed=0, n_objects=1):
    frames = make_fixture_samples(1, n_objects, seed=seed, size=(120, 160), categories=list(categories))
    cfg = _cfg()
    return Augmenter(cfg.data, SIZE, train=False)(frames[0])


def test_gaussian_radius_known_value():
    # h = w = 10, overlap 0.7: the third root (b3 + sqrt(b3^2 - 4 a3 c3)) / 2 is the smallest
    a3, b3, c3 = 2.8, -28.0, -30.0
    expected = (b3 + math.sqrt(b3 * b3 - 4 * a3 * c3)) / 2
    assert gaussian_radius((10, 10), 0.7) == pytest.approx(expected)
    assert gaussian_radius((20, 20)) > gaussian_radius((10, 10))


def test_draw_gaussian_peak_and_clipping():
    hm = np.zeros((5, 6), np.float32)
    draw_gaussian(hm, (0, 4), 2)  # corner: clipped, no error
    assert hm[4, 0] == 1.0 and hm.max() == 1.0
    assert hm[4, 1] < 1.0 and hm[4, 3] == 0.0


def test_gaussian_kernel_is_the_formula_cached_and_read_only():
    r = 3
    sigma = (2 * r + 1) / 6.0
    ys, xs = np.mgrid[-r:r + 1, -r:r + 1]
    expected = np.exp(-(xs ** 2 + ys ** 2) / (2 * sigma ** 2))
    g = gaussian_kernel(r)
    np.testing.assert_allclose(g, expected, rtol=1e-12)
    assert g[r, r] == 1.0 and gaussian_kernel(r) is g
    with pytest.raises(ValueError):
        g[0, 0] = 5.0  # a shared kernel must not be changed by a caller
    hm = np.zeros((9, 9))
    draw_gaussian(hm, (4, 4), r)
    np.testing.assert_array_equal(hm[1:8, 1:8], g)
    assert hm.sum() == pytest.approx(g.sum())


def test_round_trip_recovers_keypoints():
    sample = _sample(("shoe",))
    cfg = _cfg()
    t = build_targets(sample, cfg)
    w = SIZE[0] // 4
    obj = sample.objects[0]
    corners = obj.keypoints_2d[1:] / 4
    assert t["mask"][0] == 1 and t["mask"][1:].sum() == 0
    assert t["cat"][0] == 1  # shoe
    ci = np.array([t["ind"][0] % w, t["ind"][0] // w])
    centre = ci + t["reg"][0]
    lo, hi = corners.min(0), corners.max(0)
    np.testing.assert_allclose(centre, (lo + hi) / 2, atol=1e-5)
    np.testing.assert_allclose(t["wh"][0], hi - lo, atol=1e-5)
    np.testing.assert_allclose(ci + t["hps"][0].reshape(8, 2), corners, atol=1e-5)
    hp = np.stack([t["hp_ind"][0] % w, t["hp_ind"][0] // w], -1) + t["hp_offset"][0]
    vis = t["hp_mask"][0] > 0
    assert vis.all()
    np.testing.assert_allclose(hp[vis], corners[vis], atol=1e-5)
    assert np.any(t["hp_offset"][0] > 0.01)  # float corners: offsets are not truncated to 0
    np.testing.assert_allclose(t["scale"][0], obj.scale / obj.scale[1], rtol=1e-6)
    assert t["hm"][1].reshape(-1)[t["ind"][0]] == 1.0 and t["hm"][0].max() == 0
    for j in range(8):
        assert t["hm_hp"][j].reshape(-1)[t["hp_ind"][0, j]] == 1.0
    assert "hps_v" in t and t["sym"][0] == 0  # cup in the model → variants exist; shoe repeats v0
    assert np.all(t["hps_v"] == t["hps_v"][:1])


def test_symmetric_variants_are_rotated_ground_truths():
    sample = _sample(("cup",), seed=0)
    obj = sample.objects[0]
    assert obj.symmetric and not obj.mug
    cfg = _cfg()
    V = num_variants(cfg)
    assert V == 12
    t = build_targets(sample, cfg)
    assert t["hps_v"].shape == (12, 10, 16) and t["hm_hp_v"].shape == (12, 8, 32, 24)
    assert t["sym"][0] == 1
    np.testing.assert_array_equal(t["hps_v"][0], t["hps"])
    w = SIZE[0] // 4
    ci = np.array([t["ind"][0] % w, t["ind"][0] // w])
    for v in (1, 5):
        box = Box(obj.rotation_cv @ rotation_y(2 * np.pi * v / 12), obj.translation_cv, obj.scale)
        kp = sample.camera.project(box.keypoints[1:]) / 4
        np.testing.assert_allclose(ci + t["hps_v"][v, 0].reshape(8, 2), kp, atol=1e-4)
    assert not np.allclose(t["hps_v"][1], t["hps_v"][0])


def test_variant_heatmaps_of_an_image_are_the_maxima_of_its_objects():
    # a symmetric cup (turned per variant) and a shoe (the same Gaussians in every variant, drawn
    # once and merged): each variant's corner heatmap is the element-wise max of the two objects'
    shoe = _sample(("shoe",), seed=2)
    cup = _sample(("cup",), seed=0)
    cfg = _cfg()
    alone = [build_targets(dataclasses.replace(shoe, objects=objs), cfg)
             for objs in (cup.objects, shoe.objects)]
    both = build_targets(dataclasses.replace(shoe, objects=cup.objects + shoe.objects), cfg)
    assert both["hm_hp_v"].shape[0] == 12 and both["hp_mask_v"][:, 1].sum() > 0
    np.testing.assert_array_equal(both["hm_hp_v"], np.maximum(alone[0]["hm_hp_v"], alone[1]["hm_hp_v"]))
    assert not np.array_equal(both["hm_hp_v"][1], both["hm_hp_v"][0])  # the cup turns
    assert np.all(alone[1]["hm_hp_v"] == alone[1]["hm_hp_v"][:1])        # the shoe does not
    for v in (0, 7):
        for j in np.flatnonzero(both["hp_mask_v"][v, 1]):
            assert both["hm_hp_v"][v, j].reshape(-1)[both["hp_ind_v"][v, 1, j]] == 1.0


def test_mug_has_no_variants():
    frames = make_fixture_samples(1, 1, seed=1, size=(120, 160), categories=["cup"])  # odd seed: mug
    cfg = _cfg()
    s = Augmenter(cfg.data, SIZE, train=False)(frames[0])
    assert s.objects[0].mug
    t = build_targets(s, cfg)
    assert t["sym"][0] == 0 and np.all(t["hps_v"] == t["hps_v"][:1])


@pytest.mark.parametrize("seed, mug", [(0, False), (1, True)])
def test_mug_channel_of_a_cup_mug_model(seed, mug):
    frames = make_fixture_samples(1, 1, seed=seed, size=(120, 160), categories=["cup"])
    cfg = _cfg(("cup", "mug", "shoe"))
    s = Augmenter(cfg.data, SIZE, train=False)(frames[0])
    assert s.objects[0].mug == mug
    t = build_targets(s, cfg)
    channel = 1 if mug else 0
    assert t["cat"][0] == channel and t["hm"][channel].max() == 1.0
    assert t["hm"][1 - channel].max() == 0.0 and t["hm"][2].max() == 0.0
    assert t["sym"][0] == (0 if mug else 1)  # symmetric cups keep the rotated variants


def test_annotation_class():
    from catpose.structures import annotation_class

    assert annotation_class("cup", True, ("cup", "mug")) == "mug"
    assert annotation_class("cup", True, ("cup", "shoe")) == "cup"  # no mug channel: a cup
    assert annotation_class("mug", False, ("cup",)) == "cup"  # the raw form's category "mug"
    assert annotation_class("cup", False, ("cup", "mug")) == "cup"
    assert annotation_class("cup", True, ("shoe",)) is None
    assert annotation_class("shoe", False, ("cup", "mug")) is None


def test_no_variant_keys_without_symmetric_categories():
    t = build_targets(_sample(("shoe",)), _cfg(categories=("shoe",)))
    assert "hps_v" not in t and t["hm"].shape == (1, 32, 24)


def test_chair_four_fold_option():
    assert num_variants(_cfg(categories=("chair",), chair_symmetry=True)) == 4
    assert num_variants(_cfg(categories=("chair",))) == 1


@pytest.mark.parametrize("category", ["cereal_box", "book"])
def test_box_two_fold_option(category):
    assert num_variants(_cfg(categories=(category,), box_symmetry=True)) == 2
    assert num_variants(_cfg(categories=(category,))) == 1
    assert num_variants(_cfg(categories=("cup", category), box_symmetry=True)) == 12
    frames = make_fixture_samples(1, 1, seed=0, size=(120, 160), categories=[category])
    cfg = _cfg((category, "cup"), box_symmetry=True)
    s = Augmenter(cfg.data, SIZE, train=False)(frames[0])
    obj = s.objects[0]
    t = build_targets(s, cfg)
    assert t["sym"][0] == 1 and t["hps_v"].shape[0] == 12
    w = SIZE[0] // 4
    ci = np.array([t["ind"][0] % w, t["ind"][0] // w])
    turned = Box(obj.rotation_cv @ rotation_y(np.pi), obj.translation_cv, obj.scale)
    kp = s.camera.project(turned.keypoints[1:]) / 4
    for v in (1, 3, 11):  # odd variants: turned by 180°, even ones: the annotation
        np.testing.assert_allclose(ci + t["hps_v"][v, 0].reshape(8, 2), kp, atol=1e-4)
    for v in (0, 2, 10):
        np.testing.assert_allclose(t["hps_v"][v, 0], t["hps"][0], atol=1e-6)
    assert not np.allclose(t["hps_v"][1, 0], t["hps"][0])
    # the turned box is the same cuboid: its corners are a permutation of the annotation's
    d = np.linalg.norm(turned.keypoints[1:, None] - obj.keypoints_3d_cv[None, 1:], axis=-1)
    assert np.allclose(d.min(axis=1), 0, atol=1e-6)
    off = build_targets(s, _cfg((category, "cup")))
    assert off["sym"][0] == 0 and np.all(off["hps_v"] == off["hps_v"][:1])


def _shift(sample, dx):
    objs = tuple(dataclasses.replace(o, keypoints_2d=o.keypoints_2d + [dx, 0]) for o in sample.objects)
    return dataclasses.replace(sample, objects=objs)


def test_visibility_rules():
    cfg = _cfg()
    s = _sample(("shoe",))
    kp = s.objects[0].keypoints_2d[1:]
    # push the object right until its box centre leaves the image: ≤ 4 corners visible → dropped
    dx = SIZE[0] - (kp[:, 0].min() + kp[:, 0].max()) / 2 + 1
    t = build_targets(_shift(s, dx), cfg)
    assert t["mask"].sum() == 0 and t["hm"].max() == 0
    # a smaller shift: some corners outside → not supervised, object kept
    dx = SIZE[0] - kp[:, 0].max() + 2
    t = build_targets(_shift(s, dx), cfg)
    assert t["mask"][0] == 1
    outside = (kp[:, 0] + dx) / 4 >= SIZE[0] // 4
    assert outside.any() and not outside.all()
    np.testing.assert_array_equal(t["hp_mask"][0] > 0, ~outside)
    np.testing.assert_array_equal(t["hps_mask"][0].reshape(8, 2)[:, 0] > 0, ~outside)


def test_wrong_size_and_unknown_category_objects():
    cfg = _cfg(categories=("cup",))
    frames = make_fixture_samples(1, 1, size=(120, 160), categories=["shoe"])
    with pytest.raises(ValueError, match="network input size"):
        build_targets(frames[0], cfg)
    s = Augmenter(cfg.data, SIZE, train=False)(frames[0])
    assert build_targets(s, cfg)["mask"].sum() == 0  # shoe not in the model: ignored


def test_max_objects():
    cfg = _cfg(categories=("cup", "bottle", "shoe", "chair"), max_objects=2)
    frames = make_fixture_samples(1, 4, size=(120, 160), categories=["cup", "bottle", "shoe", "chair"])
    s = Augmenter(cfg.data, SIZE, train=False)(frames[0])
    t = build_targets(s, cfg)
    assert t["ind"].shape == (2,) and t["mask"].sum() <= 2


def test_half_precision_variant_heatmaps_keep_only_exact_peaks():
    from catpose.data.targets import to_half_keep_peaks

    a = np.array([1.0, 0.99999, 0.5, 0.0], np.float32)
    h = to_half_keep_peaks(a)
    assert h.dtype == np.float16 and (h == 1).tolist() == [True, False, False, False]


def test_independent_variants_cover_every_combination():
    cfg = _cfg(("cup", "cereal_box"), box_symmetry=True, independent_variants=True)
    assert num_variants(cfg) == 24
    assert num_variants(_cfg(("cup", "cereal_box"), box_symmetry=True)) == 12
    assert num_variants(_cfg(("cereal_box",), box_symmetry=True, independent_variants=True)) == 2
    both = _cfg(("cup", "chair", "book"), chair_symmetry=True, box_symmetry=True,
                independent_variants=True)
    assert num_variants(both) == 96
    frames = make_fixture_samples(1, 1, seed=0, size=(120, 160), categories=["cup"])
    cup = frames[0].objects[0]
    box = dataclasses.replace(cup, category="cereal_box", symmetric=False)
    turns = {(round(variant_turn(cup, v, cfg), 9), round(variant_turn(box, v, cfg), 9))
             for v in range(24)}
    assert len(turns) == 24  # every (cup turn, box turn) pair exactly once
    assert (0.0, 0.0) in turns and variant_turn(cup, 0, cfg) == variant_turn(box, 0, cfg) == 0
    coupled = _cfg(("cup", "cereal_box"), box_symmetry=True)
    pairs = {(round(variant_turn(cup, v, coupled), 9), round(variant_turn(box, v, coupled), 9))
             for v in range(12)}
    assert len(pairs) == 12  # the shared index: the box's turn follows the cup's
    # three-group digits: chair is the second digit (stride 12), book the third (stride 48)
    chair = dataclasses.replace(cup, category="chair", symmetric=False)
    book = dataclasses.replace(cup, category="book", symmetric=False)
    assert variant_turn(chair, 12, both) == pytest.approx(np.pi / 2)
    assert variant_turn(chair, 11, both) == 0 and variant_turn(book, 47, both) == 0
    assert variant_turn(book, 48, both) == pytest.approx(np.pi)
    assert variant_turn(cup, 13, both) == pytest.approx(np.pi / 6)


def test_independent_variant_targets():
    """A box in a 24-variant layout: its targets are turned by 180° exactly in v ≥ 12."""
    frames = make_fixture_samples(1, 1, seed=0, size=(120, 160), categories=["cereal_box"])
    cfg = _cfg(("cereal_box", "cup"), box_symmetry=True, independent_variants=True)
    s = Augmenter(cfg.data, SIZE, train=False)(frames[0])
    t = build_targets(s, cfg)
    assert t["sym"][0] == 1 and t["hps_v"].shape[0] == 24
    for v in range(12):
        np.testing.assert_allclose(t["hps_v"][v, 0], t["hps"][0], atol=1e-6)
        assert not np.allclose(t["hps_v"][12 + v, 0], t["hps"][0])
        np.testing.assert_allclose(t["hps_v"][12 + v, 0], t["hps_v"][12, 0], atol=1e-6)


def test_box_objects_give_each_box_of_an_image_its_own_turn():
    """data.box_objects 2: two boxes of one image turn independently (4 variants on the box axis)."""
    cfg = _cfg(("cup", "book", "cereal_box"), box_symmetry=True, independent_variants=True, box_objects=2)
    assert num_variants(cfg) == 48  # 12 round x 2^2 box
    frames = make_fixture_samples(1, 1, seed=0, size=(120, 160), categories=["cup"])
    book = dataclasses.replace(frames[0].objects[0], category="book", symmetric=False)
    turns = {tuple(round(variant_turn(book, v, cfg, rank), 9) for rank in (0, 1, 2)) for v in range(48)}
    assert turns == {(0.0, 0.0, 0.0), (round(np.pi, 9), 0.0, 0.0), (0.0, round(np.pi, 9), round(np.pi, 9)),
                     (round(np.pi, 9), round(np.pi, 9), round(np.pi, 9))}  # a third box shares the second's bit
    assert variant_turn(book, 12, cfg, 0) == pytest.approx(np.pi) and variant_turn(book, 12, cfg, 1) == 0
    # the targets: the first box turns in v // 12 odd, the second in v // 12 >= 2
    two = make_fixture_samples(1, 2, seed=3, size=(120, 160), categories=["cereal_box", "book"])
    s = Augmenter(cfg.data, SIZE, train=False)(two[0])
    t = build_targets(s, cfg)
    assert t["mask"].sum() == 2 and t["hps_v"].shape[0] == 48
    for v in range(48):
        for k, turned in ((0, (v // 12) % 2 == 1), (1, v // 24 == 1)):
            same = np.allclose(t["hps_v"][v, k], t["hps"][k], atol=1e-6)
            assert same != turned, (v, k)


def test_box_objects_is_validated():
    with pytest.raises(ValueError, match="box_objects"):
        _cfg(("book",), box_symmetry=True, box_objects=2)  # needs independent_variants
    with pytest.raises(ValueError, match="box_objects"):
        _cfg(("book",), box_symmetry=True, independent_variants=True, box_objects=0)
