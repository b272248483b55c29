"""Cue rendering on hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from catpose.data.targets import gaussian_radius
from catpose.tracking.cues import (
    CueConfig,
    affinity_fields,
    centernet_radius,
    centerposetrack_heatmaps,
    keypoint_heatmaps,
    render_cues,
)


def _box(center, corners):
    """(1, 1, 9, 2) keypoints from a centre and 8 corners."""
    kp = torch.tensor([center] + list(corners), dtype=torch.float32)
    return kp[None, None]


def _square(cx, cy, half):
    """8 corners on a (2·half)-wide square around (cx, cy) (front and back faces coincide)."""
    pts = [(cx - half, cy - half), (cx - half, cy + half), (cx + half, cy - half), (cx + half, cy + half)]
    return pts + pts


def test_heatmap_peak_and_sigma_relative():
    # corners span 20 x 5 px → s = 10; r = 0.1 → σ = 1
    corners = [(0.0, 0.0), (20.0, 5.0)] + [(10.0, 2.5)] * 6
    kp = _box((3.5, 2.5), corners)
    cfg = CueConfig(r=0.1, sigma_min_px=0.0)
    hm = keypoint_heatmaps(kp, None, (8, 24), cfg)
    assert hm.shape == (1, 9, 8, 24)
    c = hm[0, 0]
    assert c[2, 3].item() == pytest.approx(1.0)
    assert c[2, 4].item() == pytest.approx(math.exp(-0.5))  # one pixel away, σ = 1
    assert c[4, 5].item() == pytest.approx(math.exp(-(4 + 4) / 2))
    assert c.argmax().item() == 2 * 24 + 3


def test_heatmap_sigma_floor_and_size_adaptive():
    small = _box((8.5, 8.5), _square(8.5, 8.5, 1.0))  # s = 2 → r·s = 0.2, floored to 1.5
    cfg = CueConfig(r=0.1, sigma_min_px=1.5)
    hm = keypoint_heatmaps(small, None, (16, 16), cfg)[0, 0]
    assert hm[8, 9].item() == pytest.approx(math.exp(-1 / (2 * 1.5**2)))
    big = _box((8.5, 8.5), _square(8.5, 8.5, 20.0))  # s = 40 → σ = 4
    hm = keypoint_heatmaps(big, None, (16, 16), cfg)[0, 0]
    assert hm[8, 10].item() == pytest.approx(math.exp(-4 / (2 * 16)))


def test_heatmaps_max_over_objects_and_invalid_objects_skipped():
    a = _box((2.5, 2.5), _square(2.5, 2.5, 2.0))
    b = _box((6.5, 2.5), _square(6.5, 2.5, 2.0))
    kp = torch.cat([a, b, a + 100], dim=1)  # third object would land off-map anyway
    kp[0, 2] = torch.tensor([4.5, 2.5]).expand(9, 2)
    valid = torch.tensor([[True, True, False]])
    cfg = CueConfig(r=0.0, sigma_min_px=1.0)
    hm = keypoint_heatmaps(kp, valid, (6, 10), cfg)[0, 0]
    assert hm[2, 2].item() == pytest.approx(1.0)
    assert hm[2, 6].item() == pytest.approx(1.0)
    # midway (col 4) both objects give exp(-4/2); the invalid object at (4.5, 2.5) would give 1
    assert hm[2, 4].item() == pytest.approx(math.exp(-2.0))


def test_affinity_field_horizontal_segment():
    # corner 1 at (1.5, 4.5), centre at (9.5, 4.5): the unit vector (1, 0) on row 4, cols 1..9
    corners = [(1.5, 4.5)] + [(9.5, 4.5)] * 7  # the other corners coincide with the centre
    kp = _box((9.5, 4.5), corners)
    cfg = CueConfig(field_halfwidth_px=0.6, field_halfwidth_rel=0.0)
    f = affinity_fields(kp, None, (9, 12), cfg)
    assert f.shape == (1, 16, 9, 12)
    u, v = f[0, 0], f[0, 1]
    expected = torch.zeros(9, 12)
    expected[4, 1:10] = 1.0
    assert torch.equal(u, expected)
    assert torch.count_nonzero(v) == 0
    assert torch.count_nonzero(f[0, 2:]) == 0  # zero-length segments write nothing


def test_affinity_field_diagonal_and_width():
    corners = [(0.5, 0.5)] + [(4.5, 4.5)] * 7
    kp = _box((4.5, 4.5), corners)
    s2 = 1 / math.sqrt(2)
    thin = affinity_fields(kp, None, (6, 6), CueConfig(field_halfwidth_px=0.5, field_halfwidth_rel=0.0))
    on = thin[0, 0] != 0
    assert torch.equal(on, torch.eye(6, dtype=torch.bool) & (torch.arange(6) <= 4)[:, None])
    assert thin[0, 0, 2, 2].item() == pytest.approx(s2)
    assert thin[0, 1, 2, 2].item() == pytest.approx(s2)
    # half-width 0.75 > 1/√2: the off-diagonal neighbours join (distance 0.707 from the line)
    wide = affinity_fields(kp, None, (6, 6), CueConfig(field_halfwidth_px=0.75, field_halfwidth_rel=0.0))
    assert wide[0, 0, 1, 2].item() == pytest.approx(s2)
    assert wide[0, 0, 0, 2].item() == 0.0  # distance 1.41


def test_affinity_fields_average_where_objects_overlap():
    a = _box((8.5, 2.5), [(0.5, 2.5)] + [(8.5, 2.5)] * 7)  # → +x
    b = _box((0.5, 2.5), [(8.5, 2.5)] + [(0.5, 2.5)] * 7)  # → −x over the same pixels
    c = _box((4.5, 0.5), [(4.5, 4.5)] + [(4.5, 0.5)] * 7)  # → −y through column 4
    cfg = CueConfig(field_halfwidth_px=0.4, field_halfwidth_rel=0.0)
    f = affinity_fields(torch.cat([a, b, c], dim=1), None, (5, 10), cfg)[0]
    assert f[0, 2, 1].item() == pytest.approx(0.0)  # +x and −x cancel
    assert f[0, 2, 4].item() == pytest.approx(0.0)
    assert f[1, 2, 4].item() == pytest.approx(-1 / 3)  # three vectors average there
    assert f[1, 1, 4].item() == pytest.approx(-1.0)


def test_centernet_radius_matches_targets():
    h = torch.tensor([5.0, 17.0, 60.0, 3.0])
    w = torch.tensor([9.0, 17.0, 20.0, 80.0])
    ours = centernet_radius(h, w)
    for i in range(4):
        assert ours[i].item() == pytest.approx(gaussian_radius((h[i].item(), w[i].item())), rel=1e-5)


def test_centerposetrack_centre_is_box_centre():
    corners = [(2.5, 2.5), (2.5, 10.5), (12.5, 2.5), (12.5, 10.5)] * 2
    kp = _box((4.5, 4.5), corners)  # keypoint 0 off the box centre (7.5, 6.5)
    hm = centerposetrack_heatmaps(kp, None, (14, 16))
    assert hm.shape == (1, 9, 14, 16)
    assert hm[0, 0].argmax().item() == 6 * 16 + 7
    r = math.floor(gaussian_radius((8.0, 10.0)))
    sigma = (2 * r + 1) / 6
    assert hm[0, 0, 6, 8].item() == pytest.approx(math.exp(-1 / (2 * sigma**2)), rel=1e-5)


@pytest.mark.parametrize(
    ("cfg", "channels"),
    [
        (CueConfig(), 25),
        (CueConfig(fields=False), 9),
        (CueConfig(heatmaps=False), 16),
        (CueConfig(prev_image=True), 28),
        (CueConfig(cue_set="centerposetrack"), 12),
        (CueConfig(cue_set="none"), 0),
    ],
)
def test_render_cues_channels(cfg, channels):
    kp = _box((8.0, 8.0), _square(8.0, 8.0, 4.0)).repeat(2, 3, 1, 1)
    prev = torch.randn(2, 3, 16, 20)
    cues = render_cues(kp, None, (16, 20), cfg, prev_image=prev)
    assert cues.shape == (2, channels, 16, 20) and cfg.num_channels == channels
    if cfg.prev_image or cfg.cue_set == "centerposetrack":
        assert torch.equal(cues[:, :3], prev)


def test_batch_items_are_independent_and_empty_objects_allowed():
    kp = torch.cat([_box((2.5, 2.5), _square(2.5, 2.5, 1.0)), _box((6.5, 6.5), _square(6.5, 6.5, 1.0))], dim=0)
    cues = render_cues(kp, None, (9, 9), CueConfig())
    assert cues[0, 0].argmax().item() == 2 * 9 + 2 and cues[1, 0].argmax().item() == 6 * 9 + 6
    empty = render_cues(torch.zeros(2, 0, 9, 2), None, (9, 9), CueConfig())
    assert empty.shape == (2, 25, 9, 9) and torch.count_nonzero(empty) == 0


def test_nan_keypoints_are_treated_as_missing():
    kp = _box((2.5, 2.5), _square(2.5, 2.5, 1.0))
    kp[0, 0, 3, 0] = float("nan")
    assert torch.count_nonzero(render_cues(kp, None, (6, 6), CueConfig())) == 0


def test_bad_input_errors():
    with pytest.raises(ValueError, match=r"shape \(B, N, 9, 2\), got \(1, 8, 2\)"):
        keypoint_heatmaps(torch.zeros(1, 8, 2), None, (4, 4), CueConfig())
    with pytest.raises(ValueError, match="valid must have shape"):
        keypoint_heatmaps(torch.zeros(1, 2, 9, 2), torch.ones(2, 1, dtype=torch.bool), (4, 4), CueConfig())
    with pytest.raises(ValueError, match="needs prev_image"):
        render_cues(torch.zeros(1, 1, 9, 2), None, (4, 4), CueConfig(cue_set="centerposetrack"))
    with pytest.raises(ValueError, match="cue_set"):
        CueConfig(cue_set="optical_flow")
    with pytest.raises(ValueError, match="size must be positive"):
        keypoint_heatmaps(torch.zeros(1, 1, 9, 2), None, (0, 4), CueConfig())


def test_accepts_numpy_keypoints():
    kp = np.zeros((1, 1, 9, 2))
    kp[..., 0] = 1.5
    assert keypoint_heatmaps(kp, None, (3, 3), CueConfig()).shape == (1, 9, 3, 3)


def _fields_reference(kp: np.ndarray, valid: np.ndarray, h: int, w: int, half: np.ndarray) -> np.ndarray:
    """The docstring's definition, pixel by pixel over the whole image (float64 numpy)."""
    out = np.zeros((kp.shape[0], 8, 2, h, w))
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    for bi in range(kp.shape[0]):
        for k in range(8):
            acc, cnt = np.zeros((2, h, w)), np.zeros((h, w))
            for ni in range(kp.shape[1]):
                c0, ck = kp[bi, ni, 0], kp[bi, ni, k + 1]
                length = np.linalg.norm(c0 - ck)
                if not valid[bi, ni] or length < 1e-6:
                    continue
                e = (c0 - ck) / length
                dx, dy = xs - ck[0], ys - ck[1]
                along, across = dx * e[0] + dy * e[1], np.abs(dx * e[1] - dy * e[0])
                on = (along >= 0) & (along <= length) & (across <= half[bi, ni])
                acc += on * e[:, None, None]
                cnt += on
            out[bi, k] = acc / np.maximum(cnt, 1)
    return out.reshape(kp.shape[0], 16, h, w)


@pytest.mark.parametrize("seed", range(6))
def test_affinity_fields_equal_the_full_image_definition(seed):
    """The fields are computed on a crop around each object; the result must equal the
    definition evaluated on every pixel, for objects inside, across and outside the image."""
    rng = np.random.default_rng(seed)
    h, w, b, n = 24, 32, 1 + seed % 2, 3
    kp = rng.uniform(-10, 40, (b, n, 9, 2)).astype(np.float32)
    kp[0] = rng.uniform(8, 20, (n, 9, 2))           # batch item 0: small objects well inside,
    kp[0, :, :, 1] -= 2                              # so the crop is a part of the image
    valid = rng.random((b, n)) < 0.8
    valid[0, 0] = True
    cfg = CueConfig()
    got = affinity_fields(torch.from_numpy(kp), torch.from_numpy(valid), (h, w), cfg).numpy()
    from catpose.tracking.cues import projected_size

    _, _, s = projected_size(torch.from_numpy(kp))
    half = np.maximum(cfg.field_halfwidth_rel * s.numpy(), cfg.field_halfwidth_px)
    want = _fields_reference(kp.astype(np.float64), valid, h, w, half.astype(np.float32).astype(np.float64))
    np.testing.assert_allclose(got, want, atol=1e-5)
    far = np.full((1, 1, 9, 2), -500.0, np.float32)
    far[0, 0, 1:] += rng.uniform(0, 5, (8, 2))       # entirely outside the image: nothing written
    assert not affinity_fields(torch.from_numpy(far), None, (h, w), cfg).any()
