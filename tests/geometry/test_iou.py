"""Exact 3D IoU: properties, analytic cases, Monte Carlo, the Objectron fixture, batch == reference."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import catpose.geometry.iou as iou_module
from catpose.geometry import (
    UNIT_KEYPOINTS,
    Box,
    fit_box_parameters,
    iou3d,
    iou3d_batch,
    iou3d_reference,
    keypoint_volume,
    plane_scale,
)

# The Objectron IoU tutorial fixture (docs/evaluation.md), Objectron camera frame.
V1 = np.array([
    [-0.33968984, -0.05288385, -1.17507233], [-0.40124338, 0.05014238, -1.2934148],
    [-0.43014634, -0.06355323, -1.33895528], [-0.47653974, 0.04960908, -1.17049374],
    [-0.5054427, -0.06408653, -1.21603422], [-0.17393698, -0.04168116, -1.13411044],
    [-0.20283994, -0.15537677, -1.17965092], [-0.24923333, -0.04221446, -1.01118938],
    [-0.27813629, -0.15591008, -1.05672986]])  # fmt: skip
V2 = np.array([
    [-0.28304723, -0.03790521, -0.95919561], [-0.34334973, 0.04826891, -1.07497346],
    [-0.35822576, -0.0410708, -1.09632719], [-0.41593161, 0.03950843, -0.98775709],
    [-0.43080765, -0.04983126, -1.00911069], [-0.13528676, -0.02597914, -0.90928042],
    [-0.15016282, -0.11531886, -0.93063414], [-0.20786867, -0.03473962, -0.82206404],
    [-0.22274472, -0.12407933, -0.84341764]])  # fmt: skip
PLANE_CENTER = np.array([-0.18802881, 0.13143663, -0.937361])
PLANE_NORMAL = np.array([-0.63777405, -0.07697788, 0.7663672])


def make_box(scale, translation=(0.0, 0.0, 0.0), rotation=None) -> np.ndarray:
    R = np.eye(3) if rotation is None else rotation
    return Box(R, np.asarray(translation, float), np.asarray(scale, float)).keypoints


def random_boxes(rng: np.random.Generator, n: int, spread: float = 0.4) -> np.ndarray:
    R = Rotation.random(n, random_state=rng).as_matrix()
    t = rng.normal(size=(n, 3)) * spread
    s = rng.uniform(0.2, 1.5, size=(n, 3))
    return (UNIT_KEYPOINTS[None] * s[:, None]) @ R.transpose(0, 2, 1) + t[:, None]


def rigid(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    return Rotation.random(random_state=rng).as_matrix(), rng.normal(size=3)


def mixed_pairs(rng: np.random.Generator, n_per_kind: int = 50) -> tuple[np.ndarray, np.ndarray]:
    """Partial overlaps, nested, same-centre rotated, disjoint and near-identical pairs."""
    a_list, b_list = [], []
    a = random_boxes(rng, n_per_kind)
    a_list.append(a)
    b_list.append(random_boxes(rng, n_per_kind))  # partial (or no) overlap
    # Nested: B is A shrunk and slightly turned about A's centre.
    for kp in random_boxes(rng, n_per_kind):
        R, t, s = fit_box_parameters(kp)
        turn = Rotation.from_rotvec(rng.normal(size=3) * 0.05).as_matrix()
        a_list.append(kp[None])
        b_list.append(Box(R @ turn, t, s * rng.uniform(0.3, 0.7)).keypoints[None])
    # Same centre, random relative rotation.
    for kp in random_boxes(rng, n_per_kind):
        R, t, s = fit_box_parameters(kp)
        a_list.append(kp[None])
        b_list.append(
            Box(Rotation.random(random_state=rng).as_matrix(), t, s[::-1]).keypoints[None]
        )
    # Disjoint: far apart.
    a = random_boxes(rng, n_per_kind)
    a_list.append(a)
    b_list.append(random_boxes(rng, n_per_kind) + np.array([10.0, 0.0, 0.0]))
    # Near-identical: small perturbations of the same box (noisy keypoints).
    a = random_boxes(rng, n_per_kind)
    a_list.append(a)
    b_list.append(a + rng.normal(size=a.shape) * 0.01)
    return np.concatenate(a_list), np.concatenate(b_list)


def interval_overlap(lo_a, hi_a, lo_b, hi_b) -> np.ndarray:
    return np.clip(np.minimum(hi_a, hi_b) - np.maximum(lo_a, lo_b), 0.0, None)


# ----------------------------------------------------------------------------------------------


def test_objectron_tutorial_fixture():
    """Fitted R, t of v1/v2 kept, scales replaced by [3, 1, 0.5] and [1.9, 1.6, 0.7]."""
    R1, t1, _ = fit_box_parameters(V1)
    R2, t2, _ = fit_box_parameters(V2)
    b1 = Box(R1, t1, [3.0, 1.0, 0.5]).keypoints
    b2 = Box(R2, t2, [1.9, 1.6, 0.7]).keypoints
    expected = 0.3404659405048503
    assert abs(iou3d(b1, b2) - expected) < 1e-12
    assert abs(iou3d_reference(b1, b2) - expected) < 1e-12
    assert abs(iou3d_batch(b1[None], b2[None])[0] - expected) < 1e-12


def test_objectron_tutorial_plane_rescaling():
    """The tutorial's plane scale and rescaled IoU are for the *raw* v1/v2 keypoints."""
    s = plane_scale(V1, PLANE_CENTER, PLANE_NORMAL)
    assert abs(s - 0.8104950298726317) < 1e-12
    assert abs(iou3d(s * V1, V2) - 0.7440724988227102) < 1e-12
    assert abs(iou3d_reference(s * V1, V2) - 0.7440724988227102) < 1e-12


def test_identical_boxes_give_one():
    boxes = random_boxes(np.random.default_rng(1), 50)
    np.testing.assert_allclose(iou3d_batch(boxes, boxes), 1.0, atol=1e-12)
    for kp in boxes[:5]:
        assert abs(iou3d_reference(kp, kp) - 1.0) < 1e-12
        assert abs(iou3d(kp, kp) - 1.0) < 1e-12


def test_symmetric_in_its_arguments():
    rng = np.random.default_rng(2)
    a, b = mixed_pairs(rng, 20)
    np.testing.assert_allclose(iou3d_batch(a, b), iou3d_batch(b, a), atol=1e-12)


def test_invariant_to_common_rigid_motion():
    rng = np.random.default_rng(3)
    a, b = mixed_pairs(rng, 20)
    R, t = rigid(rng)
    moved = iou3d_batch(a @ R.T + t, b @ R.T + t)
    np.testing.assert_allclose(moved, iou3d_batch(a, b), atol=1e-12)


def test_disjoint_boxes_give_zero():
    rng = np.random.default_rng(4)
    a = random_boxes(rng, 30)
    b = random_boxes(rng, 30) + np.array([0.0, 0.0, 8.0])
    assert np.all(iou3d_batch(a, b) == 0.0)
    assert iou3d_reference(a[0], b[0]) == 0.0


@pytest.mark.parametrize("shift", [[1, 0, 0], [1, 0.3, -0.2], [1, 1, 0], [1, 1, 1], [0, 0, -1]])
def test_touching_boxes_give_zero(shift):
    """Shared face, partially shared face, shared edge, shared vertex: a flat intersection."""
    rng = np.random.default_rng(5)
    a = make_box([1, 1, 1])
    b = make_box([1, 1, 1], shift)
    R, t = rigid(rng)
    for x, y in ((a, b), (a @ R.T + t, b @ R.T + t)):
        assert iou3d(x, y) == 0.0
        assert iou3d(y, x) == 0.0
        assert iou3d_reference(x, y) == 0.0


@pytest.mark.parametrize("quarter_turns", [False, True])
def test_axis_aligned_boxes_match_the_analytic_value(quarter_turns):
    """Coordinates on a coarse grid, so shared planes, nesting and touching happen often.

    With ``quarter_turns`` each box frame is turned by multiples of 90° (its keypoint order
    changes, the occupied region does not), and both boxes get a common random rotation.
    """
    rng = np.random.default_rng(6)
    n = 300
    lo = rng.integers(0, 4, size=(2, n, 3)) * 0.5
    size = rng.integers(1, 5, size=(2, n, 3)) * 0.5
    centre = lo + size / 2
    if quarter_turns:
        turns = Rotation.from_euler("xyz", rng.integers(0, 4, size=(2 * n, 3)) * 90, degrees=True)
        R = np.round(turns.as_matrix()).reshape(2, n, 3, 3)  # signed permutations
        local = np.einsum("knji,knj->kni", np.abs(R), size)  # own-frame extents: |R|ᵀ · size
        boxes = np.einsum("knij,knpj->knpi", R, UNIT_KEYPOINTS[None, None] * local[:, :, None])
        boxes = (boxes + centre[:, :, None]) @ Rotation.random(random_state=rng).as_matrix().T
    else:
        boxes = (UNIT_KEYPOINTS[None, None] * size[:, :, None]) + centre[:, :, None]
    inter = np.prod(interval_overlap(lo[0], lo[0] + size[0], lo[1], lo[1] + size[1]), axis=1)
    vol = np.prod(size, axis=2)
    expected = inter / (vol[0] + vol[1] - inter)
    got = iou3d_batch(boxes[0], boxes[1])
    np.testing.assert_allclose(got, expected, atol=1e-12)
    for i in range(0, n, 30):
        assert abs(iou3d_reference(boxes[0, i], boxes[1, i]) - expected[i]) < 1e-12


def test_rotated_cross_matches_the_analytic_value():
    """A bar and the same bar turned 90° about y through a common centre: I = 1, V = 3 each."""
    a = make_box([3, 1, 1])
    b = make_box([3, 1, 1], rotation=Rotation.from_euler("y", 90, degrees=True).as_matrix())
    assert abs(iou3d(a, b) - 1.0 / 5.0) < 1e-12
    # 45° turn of a unit cube about its vertical axis: I = octagon area 2(√2 − 1), V = 1.
    c = make_box([1, 1, 1], rotation=Rotation.from_euler("y", 45, degrees=True).as_matrix())
    inter = 2.0 * (np.sqrt(2.0) - 1.0)
    assert abs(iou3d(make_box([1, 1, 1]), c) - inter / (2.0 - inter)) < 1e-12


def test_agrees_with_monte_carlo_within_its_error():
    rng = np.random.default_rng(7)
    R1, R2 = Rotation.random(2, random_state=rng).as_matrix()
    a = Box(R1, np.zeros(3), [1.0, 0.8, 1.2])
    b = Box(R2, np.array([0.3, -0.2, 0.25]), [0.9, 1.1, 0.7])
    n = 200_000
    samples = (rng.uniform(-0.5, 0.5, size=(n, 3)) * a.scale) @ a.rotation.T + a.translation
    local = (samples - b.translation) @ b.rotation  # into b's frame (R orthonormal)
    inside = np.all(np.abs(local) <= b.scale / 2, axis=1)
    frac = inside.mean()
    inter_mc = a.volume * frac
    sigma = a.volume * np.sqrt(frac * (1 - frac) / n)
    iou = iou3d(a.keypoints, b.keypoints)
    inter = iou * (a.volume + b.volume) / (1 + iou)
    assert 0.05 < frac < 0.95
    assert abs(inter - inter_mc) < 4.5 * sigma


def test_batch_equals_reference_on_mixed_pairs():
    rng = np.random.default_rng(8)
    a, b = mixed_pairs(rng, 50)  # 300 pairs
    got = iou3d_batch(a, b, chunk_size=64)
    ref = np.array([iou3d_reference(x, y) for x, y in zip(a, b, strict=True)])
    assert np.count_nonzero(ref == 0) >= 40 and np.count_nonzero(ref > 0.5) >= 40
    np.testing.assert_allclose(got, ref, atol=1e-9, rtol=0)


def test_batch_does_not_fall_back_to_the_reference_on_generic_pairs(monkeypatch):
    rng = np.random.default_rng(9)
    a, b = mixed_pairs(rng, 20)
    expected = iou3d_batch(a, b)

    def forbidden(*args):
        raise AssertionError("generic pairs must be handled by the vectorised path")

    monkeypatch.setattr(iou_module, "iou3d_reference", forbidden)
    np.testing.assert_array_equal(iou3d_batch(a, b), expected)


def test_near_plane_vertices_follow_objectron_epsilon_rule():
    """A gap below ε = 1e-6 still yields Objectron's thin (non-zero) hull; batch == reference."""
    a = make_box([1, 1, 1])
    for gap in (5e-7, -5e-7, 2e-6):
        b = make_box([1, 1, 1], [1 + gap, 0.1, 0.0])
        ref = iou3d_reference(a, b)
        assert abs(iou3d(a, b) - ref) < 1e-15
    assert iou3d_reference(a, make_box([1, 1, 1], [1 + 5e-7, 0.1, 0.0])) > 0


def test_union_uses_keypoint_volumes():
    a = make_box([1, 2, 3])
    assert abs(float(keypoint_volume(a)) - 6.0) < 1e-12
    b = make_box([1, 2, 3], [0.5, 0, 0])
    assert abs(iou3d(a, b) - 3.0 / 9.0) < 1e-12


def test_degenerate_box_gives_zero():
    flat = make_box([1, 0, 1])
    assert iou3d(flat, make_box([1, 1, 1])) == 0.0
    assert iou3d_reference(flat, make_box([1, 1, 1])) == 0.0
    point = np.zeros((9, 3))
    assert iou3d_batch(point[None], make_box([1, 1, 1])[None]).tolist() == [0.0]


def test_empty_batch():
    assert iou3d_batch(np.zeros((0, 9, 3)), np.zeros((0, 9, 3))).shape == (0,)


@pytest.mark.parametrize("bad", [np.zeros((8, 3)), np.zeros((9, 2)), np.zeros(27)])
def test_bad_shapes_are_rejected(bad):
    with pytest.raises(ValueError, match=r"\(9, 3\)"):
        iou3d(bad, make_box([1, 1, 1]))
    with pytest.raises(ValueError, match=r"\(9, 3\)"):
        iou3d_reference(make_box([1, 1, 1]), bad)
    with pytest.raises(ValueError, match=r"\(N, 9, 3\)"):
        iou3d_batch(bad[None], bad[None])
    with pytest.raises(ValueError, match="equal shapes"):
        iou3d_batch(np.zeros((2, 9, 3)), np.zeros((3, 9, 3)))
    with pytest.raises(ValueError, match="non-finite"):
        iou3d(np.full((9, 3), np.nan), make_box([1, 1, 1]))


rotvecs = st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3)
vectors = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3)
scales = st.lists(st.floats(0.1, 2.0), min_size=3, max_size=3)


@settings(max_examples=60, deadline=None)
@given(rotvecs, vectors, scales, rotvecs, vectors, scales)
def test_iou_properties(r1, t1, s1, r2, t2, s2):
    a = Box(Rotation.from_rotvec(r1).as_matrix(), t1, s1).keypoints
    b = Box(Rotation.from_rotvec(r2).as_matrix(), t2, s2).keypoints
    ab = iou3d(a, b)
    assert 0.0 <= ab <= 1.0 + 1e-12
    assert abs(ab - iou3d(b, a)) < 1e-12
    assert abs(ab - iou3d_reference(a, b)) < 1e-9
    vol_a, vol_b = np.prod(s1), np.prod(s2)
    assert ab <= min(vol_a, vol_b) / max(vol_a, vol_b) + 1e-9


def test_near_equal_boxes_do_not_exceed_one():
    # hypothesis found it: 1e-6 rad apart, the EPS-thick clipping planes gave 1.000002
    a = Box(Rotation.from_rotvec([0.0, 0.0, 1e-6]).as_matrix(), [0, 0, 0], [1, 1, 1]).keypoints
    b = Box(np.eye(3), [0, 0, 0], [1, 1, 1]).keypoints
    assert 1.0 - 1e-5 < iou3d(a, b) <= 1.0 and iou3d_reference(a, b) <= 1.0
