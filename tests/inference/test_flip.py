"""Flip test (``decode.flip_test``): the mirror image's head maps mapped back exactly."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from catpose.config import config_from_dict
from catpose.data.fixtures import make_fixture_samples
from catpose.data.targets import build_targets
from catpose.data.transforms import Augmenter, flip_sample
from catpose.inference.flip import CORNER_PERM, flip_average, mirror_input, unflip_outputs

SIZE = (96, 128)


def _random_outputs(seed=0, C=3, h=8, w=10):
    g = torch.Generator().manual_seed(seed)
    shapes = {"hm": C, "hm_hp": 8, "wh": 2, "reg": 2, "hps": 16, "hp_offset": 2, "scale": 3, "extra": 4}
    return {k: torch.randn(1, c, h, w, generator=g) for k, c in shapes.items()}


def test_unflip_is_an_involution_and_equivariant_nets_are_unchanged():
    out = _random_outputs()
    twice = unflip_outputs(unflip_outputs(out))
    for k in twice:
        torch.testing.assert_close(twice[k], out[k])
    assert "extra" not in unflip_outputs(out)  # unknown heads are not mapped ...
    mirrored = {**unflip_outputs(out), "extra": torch.zeros_like(out["extra"])}
    avg = flip_average(out, mirrored)
    for k in out:  # ... and keep the first pass; an equivariant network's maps are unchanged
        torch.testing.assert_close(avg[k], out[k], atol=1e-5, rtol=1e-5)
    assert sorted(CORNER_PERM) == list(range(8)) and all(CORNER_PERM[p] == j for j, p in enumerate(CORNER_PERM))


def test_average_of_different_passes():
    out = _random_outputs(0)
    other = _random_outputs(1)
    avg = flip_average(out, other)
    back = unflip_outputs(other)
    p = 0.5 * (torch.sigmoid(out["hm"]) + torch.sigmoid(back["hm"]))
    torch.testing.assert_close(torch.sigmoid(avg["hm"]), p, atol=1e-6, rtol=1e-5)
    torch.testing.assert_close(avg["hps"], 0.5 * (out["hps"] + back["hps"]))
    with pytest.raises(ValueError, match="B, C, H, W"):
        mirror_input(np.zeros((3, 4, 5)))


def _dense(t, h, w):
    """Training targets of one object written as head maps at its centre cell."""
    maps = {"hps": torch.zeros(1, 16, h, w), "reg": torch.zeros(1, 2, h, w)}
    y, x = divmod(int(t["ind"][0]), w)
    maps["hps"][0, :, y, x] = torch.from_numpy(t["hps"][0])
    maps["reg"][0, :, y, x] = torch.from_numpy(t["reg"][0])
    maps["hm_hp"] = torch.from_numpy(t["hm_hp"][None])
    return maps, (y, x)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_unflip_matches_the_training_flip(seed):
    """Targets of a mirrored sample (training's flip augmentation), mapped back, are the targets
    of the sample: corner order, the one-cell shift of the centre and the sub-cell offsets."""
    cfg = config_from_dict({"model": {"categories": ["shoe", "laptop"], "input_size": list(SIZE)}})
    frames = make_fixture_samples(1, 1, seed=seed, size=(120, 160), categories=["laptop"])
    s = Augmenter(cfg.data, SIZE, train=False)(frames[0])
    t, tf = build_targets(s, cfg), build_targets(flip_sample(s), cfg)
    w, h = cfg.model.output_size
    orig, (y, x) = _dense(t, h, w)
    mirr, (yf, xf) = _dense(tf, h, w)
    assert (yf, xf) == (y, w - 1 - x)
    back = unflip_outputs(mirr)
    vis = t["hps_mask"][0] > 0
    np.testing.assert_allclose(back["hps"][0, :, y, x].numpy()[vis], t["hps"][0][vis], atol=1e-4)
    np.testing.assert_allclose(back["reg"][0, :, y, x].numpy(), t["reg"][0], atol=1e-4)
    np.testing.assert_allclose(back["hm_hp"].numpy(), orig["hm_hp"].numpy(), atol=1e-6)
