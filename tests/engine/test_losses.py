"""Losses on known inputs, and the min-over-variants rule for symmetric objects."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from catpose.config import LossWeights, config_from_dict
from catpose.data.fixtures import make_fixture_samples
from catpose.data.targets import build_targets
from catpose.data.transforms import Augmenter
from catpose.engine.losses import (
    centerpose_loss,
    focal_loss,
    gather_feat,
    head_terms,
    masked_l1,
    select_variants,
    variant_totals,
)

torch.set_num_threads(1)


def test_focal_known_values():
    gt = torch.zeros(1, 1, 2, 2)
    gt[0, 0, 0, 0] = 1.0
    logits = torch.zeros(1, 1, 2, 2)  # p = 0.5 everywhere
    # positive: -log(.5)·(.5)^2 = 0.1733; 3 negatives with gt 0: -log(.5)·(.5)^2 each; / 1 positive
    assert float(focal_loss(logits, gt)) == pytest.approx(4 * math.log(2) * 0.25, rel=1e-5)
    # penalty reduction: a negative next to the peak (gt 0.5) counts (1 - 0.5)^4
    gt[0, 0, 0, 1] = 0.5
    expected = (3 + 0.0625 - 1) * math.log(2) * 0.25 + math.log(2) * 0.25
    assert float(focal_loss(logits, gt)) == pytest.approx(expected, rel=1e-5)


def test_focal_near_zero_for_perfect_prediction_and_no_positives():
    gt = torch.zeros(2, 3, 4, 4)
    gt[:, 1, 2, 2] = 1
    logits = torch.where(gt == 1, 20.0, -20.0)
    assert float(focal_loss(logits, gt)) < 1e-6
    empty = torch.zeros(1, 1, 3, 3)
    assert float(focal_loss(torch.zeros(1, 1, 3, 3), empty)) == pytest.approx(9 * math.log(2) * 0.25, rel=1e-5)
    per = focal_loss(logits, gt, per_image=True)
    assert per.shape == (2,)


def test_gather_and_masked_l1():
    feat = torch.arange(2 * 3 * 4, dtype=torch.float32).reshape(1, 2, 3, 4)
    ind = torch.tensor([[5, 11]])
    g = gather_feat(feat, ind)
    assert g.tolist() == [[[5.0, 17.0], [11.0, 23.0]]]
    pred = torch.tensor([[[1.0, 2.0], [3.0, 4.0]]])
    tgt = torch.zeros_like(pred)
    mask = torch.tensor([[[1.0], [0.0]]])
    assert float(masked_l1(pred, tgt, mask)) == pytest.approx(3.0 / 2, rel=1e-3)


def _batch(categories=("cup",), seed=0):
    cfg = config_from_dict({"model": {"categories": list(categories), "input_size": [96, 128]}})
    frames = make_fixture_samples(2, 1, seed=seed, size=(120, 160), categories=list(categories))
    aug = Augmenter(cfg.data, (96, 128), train=False)
    ts = [build_targets(aug(f), cfg) for f in frames]
    return cfg, {k: torch.from_numpy(np.stack([t[k] for t in ts])) for k in ts[0]}


def _perfect_outputs(t, variant: int):
    """Outputs whose corner heads match variant ``variant`` exactly (at the supervised cells)."""
    B, K = t["ind"].shape
    h, w = t["hm"].shape[-2:]
    out = {
        "hm": torch.where(t["hm"] == 1, 20.0, -20.0),
        "wh": torch.zeros(B, 2, h, w), "reg": torch.zeros(B, 2, h, w), "scale": torch.zeros(B, 3, h, w),
        "hm_hp": torch.where(t["hm_hp_v"][:, variant] == 1, 20.0, -20.0),
        "hps": torch.zeros(B, 16, h, w), "hp_offset": torch.zeros(B, 2, h, w),
    }  # fmt: skip
    for b in range(B):
        for k in range(K):
            if t["mask"][b, k]:
                i = int(t["ind"][b, k])
                out["hps"][b, :, i // w, i % w] = t["hps_v"][b, variant, k]
                for j in range(8):
                    if t["hp_mask_v"][b, variant, k, j]:
                        c = int(t["hp_ind_v"][b, variant, k, j])
                        out["hp_offset"][b, :, c // w, c % w] = t["hp_offset_v"][b, variant, k, j]
    return out


def test_min_over_variants_picks_the_matching_ground_truth():
    cfg, t = _batch(("cup",))
    assert "hps_v" in t and t["sym"][:, 0].all()
    out = _perfect_outputs(t, variant=4)
    chosen, best = select_variants(out, t, cfg.train.loss_weights)
    assert best.tolist() == [4, 4]
    loss, terms = centerpose_loss(out, t, cfg.train.loss_weights)
    assert terms["hps"] < 1e-4 and terms["hm_hp"] < 1e-4
    # without the variants the same prediction is penalised
    t0 = {k: v for k, v in t.items() if not k.endswith("_v")}
    _, terms0 = centerpose_loss(out, t0, cfg.train.loss_weights)
    assert terms0["hps"] > 0.3


def test_vectorised_variant_totals_match_per_variant_loop():
    cfg, t = _batch(("cup",), seed=2)
    torch.manual_seed(0)
    B, h, w = 2, 32, 24
    out = {"hm_hp": torch.randn(B, 8, h, w), "hps": torch.randn(B, 16, h, w) * 3,
           "hp_offset": torch.rand(B, 2, h, w)}
    wts = LossWeights()
    tot = variant_totals(out, t, wts)
    V = t["hps_v"].shape[1]
    for v in range(V):
        tv = dict(t)
        for key in ("hm_hp", "hps", "hps_mask", "hp_ind", "hp_offset", "hp_mask"):
            tv[key] = t[key + "_v"][:, v]
        terms = head_terms(out, tv, per_image=True)
        ref = sum(getattr(wts, k) * val for k, val in terms.items())
        torch.testing.assert_close(tot[:, v], ref, rtol=1e-4, atol=1e-4)


def test_missing_heads_are_skipped_and_weights_apply():
    cfg, t = _batch(("shoe",))
    h, w = t["hm"].shape[-2:]
    out = {"hm": torch.zeros(2, 1, h, w), "wh": torch.zeros(2, 2, h, w)}
    loss, terms = centerpose_loss(out, t, LossWeights())
    assert set(terms) == {"hm", "wh"}
    assert float(loss) == pytest.approx(terms["hm"] + 0.1 * terms["wh"], rel=1e-5)


def test_relative_scale_loss_weighs_proportions_alike_and_ignores_padding():
    from catpose.engine.losses import head_terms, relative_l1_centre

    B, K, h, w = 2, 3, 4, 5
    out = {"scale": torch.zeros(B, 3, h, w)}
    ind = torch.tensor([[0, 7, 0], [3, 0, 0]])
    mask = torch.tensor([[1.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    target = torch.zeros(B, K, 3)
    target[0, 0] = torch.tensor([0.5, 1.0, 0.5])  # a bottle
    target[0, 1] = torch.tensor([10.0, 1.0, 15.0])  # a lying book
    target[1, 0] = torch.tensor([2.0, 1.0, 3.0])
    flat = out["scale"].view(B, 3, -1)
    flat[0, :, 0] = target[0, 0] * 1.1  # both 10 % too large
    flat[0, :, 7] = target[0, 1] * 1.1
    flat[1, :, 3] = target[1, 0]
    t = {"scale": target, "ind": ind, "mask": mask}
    rel = relative_l1_centre(out, t, "scale")
    assert torch.isfinite(rel) and float(rel) == pytest.approx(0.1 * 6 / 9, rel=1e-3)
    per = relative_l1_centre(out, t, "scale", per_image=True)
    assert per.shape == (B,) and float(per[1]) == pytest.approx(0.0, abs=1e-6)
    l1 = head_terms(out, t)["scale"]  # the plain L1: the book's error dominates
    assert float(l1) == pytest.approx((0.05 + 0.1 + 0.05 + 1.0 + 0.1 + 1.5) / 9, rel=1e-3)
    assert float(head_terms(out, t, scale_loss="relative")["scale"]) == pytest.approx(float(rel))
    with pytest.raises(ValueError, match="scale_loss"):
        head_terms(out, t, scale_loss="log")


def test_box_objects_let_two_boxes_of_one_image_take_different_turns():
    """A prediction with the first box turned and the second not: matched exactly with
    data.box_objects 2 (variant 1 of 4); with the boxes tied (box_objects 1) no variant matches it."""
    def batch(box_objects):
        cfg = config_from_dict({"model": {"categories": ["book", "cereal_box"], "input_size": [96, 128]},
                                "data": {"box_symmetry": True, "independent_variants": True,
                                         "box_objects": box_objects}})
        frames = make_fixture_samples(2, 2, seed=3, size=(120, 160), categories=["cereal_box", "book"])
        aug = Augmenter(cfg.data, (96, 128), train=False)
        ts = [build_targets(aug(f), cfg) for f in frames]
        return cfg, {k: torch.from_numpy(np.stack([t[k] for t in ts])) for k in ts[0]}

    cfg, t = batch(2)
    assert t["hps_v"].shape[1] == 4 and (t["mask"].sum(dim=1) == 2).all()
    out = _perfect_outputs(t, variant=1)  # box 0 turned by 180°, box 1 as annotated
    _, best = select_variants(out, t, cfg.train.loss_weights)
    assert best.tolist() == [1, 1]
    assert centerpose_loss(out, t, cfg.train.loss_weights)[1]["hps"] < 1e-4
    cfg1, t1 = batch(1)
    assert t1["hps_v"].shape[1] == 2
    torch.testing.assert_close(t1["hps_v"][:, 1], t["hps_v"][:, 3])  # tied: both boxes turned
    assert centerpose_loss(out, t1, cfg1.train.loss_weights)[1]["hps"] > 0.3
