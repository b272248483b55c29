"""Procedural shape families: every category, tight boxes, determinism, real variation."""

from __future__ import annotations

import numpy as np
import pytest

from catpose.data.synth.primitives import lathe, rounded_box, tube, vertex_normals
from catpose.data.synth.shapes import FAMILIES, make_object
from catpose.structures import CATEGORIES


@pytest.mark.parametrize("category", CATEGORIES)
def test_every_category_builds_a_valid_mesh(category):
    m = make_object(category, 0)
    mesh = m.mesh
    assert m.category == category
    assert len(mesh.faces) > 100
    assert np.all(np.isfinite(mesh.positions)) and np.all(np.isfinite(mesh.normals))
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-3)
    assert mesh.material.max() < len(m.roles) <= 8
    lo, hi = mesh.bounds
    assert lo[1] == pytest.approx(0.0, abs=1e-6), "objects rest on y = 0"
    # The GT box is the tight axis-aligned box of the mesh in the object frame.
    assert np.allclose(m.box_center, (lo + hi) / 2) and np.allclose(m.box_scale, hi - lo)
    assert np.all(m.box_scale > 0.004) and np.all(m.box_scale < 2.5)


@pytest.mark.parametrize("category", CATEGORIES)
def test_instances_are_deterministic_and_vary(category):
    a, b = make_object(category, 5), make_object(category, 5)
    assert np.array_equal(a.mesh.positions, b.mesh.positions) and a.roles == b.roles
    scales = np.array([make_object(category, s).box_scale for s in range(12)])
    rel = scales / scales[:, 1:2]
    # Real category-level variation: sizes and proportions differ between instances.
    assert np.ptp(scales[:, 1]) / scales[:, 1].mean() > 0.1
    assert np.max(np.ptp(rel, axis=0)) > 0.05


def test_variants_cover_several_sub_types():
    for category in CATEGORIES:
        variants = {make_object(category, s).variant.split("_")[0] for s in range(30)}
        if category != "laptop":  # laptops vary continuously (opening angle), named by angle
            assert len(variants) >= 2, (category, variants)


def test_symmetry_and_mug_flags():
    cups = [make_object("cup", s) for s in range(30)]
    assert any(c.mug for c in cups) and any(not c.mug for c in cups)
    assert all(c.symmetric != c.mug for c in cups)
    # A mug's handle sticks out on +x: its box is wider along x than along z.
    for c in cups:
        if c.mug:
            assert c.box_scale[0] > c.box_scale[2] + 0.005
            assert c.box_center[0] > 0.003
    assert all(make_object("bottle", s).symmetric for s in range(5))
    assert not any(make_object(c, 0).symmetric for c in ("shoe", "chair", "laptop", "book"))


def test_front_is_plus_z():
    # Shoes are long along z, bikes too; the laptop's screen is at the back (-z).
    for s in range(5):
        shoe = make_object("shoe", s).box_scale
        bike = make_object("bike", s).box_scale
        assert shoe[2] > 1.8 * shoe[0] and bike[2] > 1.5 * bike[0]
        cam = make_object("camera", s)
        lens_tip = cam.mesh.positions[cam.mesh.material == cam.roles.index("lens_glass"), 2].max()
        assert lens_tip == pytest.approx(cam.mesh.bounds[1][2], abs=0.02)


def test_unknown_category_lists_the_known_ones():
    with pytest.raises(ValueError, match="expected one of bike"):
        make_object("sofa", 0)


def test_primitives_bounds_and_normals():
    b = rounded_box([0.2, 0.1, 0.3], 0.02)
    lo, hi = b.bounds
    assert np.allclose(lo, [-0.1, -0.05, -0.15], atol=1e-6) and np.allclose(hi, [0.1, 0.05, 0.15], atol=1e-6)
    lt = lathe([0.0, 0.05, 0.05, 0.0], [0.0, 0.0, 0.1, 0.1])
    assert np.allclose(lt.bounds[1], [0.05, 0.1, 0.05], atol=1e-6)
    t = tube([[0, 0, 0], [0, 1, 0]], 0.1)
    assert np.allclose(t.bounds[0], [-0.1, 0, -0.1], atol=1e-3)
    n = vertex_normals(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]]), np.array([[0, 1, 2]]))
    assert np.allclose(np.abs(n[:, 2]), 1)
    assert set(FAMILIES) == set(CATEGORIES)
