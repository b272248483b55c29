"""The moderngl/EGL renderer: projection agrees with Camera.project, clear error without EGL."""

from __future__ import annotations

import numpy as np
import pytest

from catpose.data.synth import render as render_mod
from catpose.data.synth.camera_path import look_at, look_at_many, orbit_path
from catpose.data.synth.materials import Material
from catpose.data.synth.primitives import rounded_box
from catpose.data.synth.render import Drawable, Lighting, RendererUnavailableError
from catpose.geometry.camera import Camera


def test_a_box_renders_where_camera_project_puts_it(renderer):
    cam = Camera(70.0, 75.0, 41.3, 50.2, 80, 96)
    mesh = rounded_box([0.2, 0.3, 0.1], 0.0)
    T_obj = np.eye(4)
    T_obj[:3, 3] = [0.03, 0.15, -0.02]
    T = look_at(np.array([0.4, 0.5, 0.9]), np.array([0.0, 0.15, 0.0]), roll=0.2)
    light = Lighting(np.array([0, 1.0, 0]), np.ones(3), np.full(3, 0.3))
    renderer.load_scene([Drawable(mesh, (Material(np.array([1.0, 0, 0])),), T_obj, 7)], light)
    rgb, ids = renderer.render(cam, T)
    renderer.release_scene()
    ys, xs = np.nonzero(ids == 7)
    sil = np.array([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1])
    v = mesh.positions.astype(float) + T_obj[:3, 3]
    uv = cam.project(v @ T[:3, :3].T + T[:3, 3])
    proj = np.array([uv[:, 0].min(), uv[:, 1].min(), uv[:, 0].max(), uv[:, 1].max()])
    assert np.abs(sil - proj).max() < 1.0
    assert rgb[ys, xs, 0].mean() > 2 * rgb[ys, xs, 1].mean()  # red object
    assert (ids != 7).sum() == (rgb.sum(-1) == 0).sum()  # cleared to black outside


def test_renders_ids_alone(renderer):
    cam = Camera(60.0, 60.0, 32.0, 32.0, 64, 64)
    T = look_at(np.array([0.0, 0.2, 1.0]), np.array([0.0, 0.0, 0.0]))
    a = Drawable(rounded_box([0.2, 0.2, 0.2], 0.01), (Material(np.ones(3)),), np.eye(4), 1)
    T_front = np.eye(4)
    T_front[:3, 3] = [0.05, 0.0, 0.4]
    b = Drawable(rounded_box([0.1, 0.1, 0.1], 0.01), (Material(np.ones(3)),), T_front, 2)
    renderer.load_scene([a, b], Lighting(np.array([0, 1.0, 0]), np.ones(3), np.full(3, 0.3)))
    _, ids = renderer.render(cam, T)
    alone = renderer.render_ids(cam, T, [1])
    renderer.release_scene()
    assert (alone == 1).sum() > (ids == 1).sum() > 0  # b hides part of a
    assert set(np.unique(alone)) <= {0, 1}


def test_missing_egl_gives_a_clear_error(monkeypatch):
    import moderngl

    def no_egl(*args, **kwargs):
        raise Exception("libEGL.so.1: cannot open shared object file")

    monkeypatch.setattr(render_mod, "_CONTEXT", None)
    monkeypatch.setattr(moderngl, "create_standalone_context", no_egl)
    with pytest.raises(RendererUnavailableError, match="EGL.*libegl1"):
        render_mod.get_context()


def test_orbit_path_is_smooth_and_aims_at_the_target():
    rng = np.random.default_rng(0)
    target = np.array([0.1, 0.2, -0.1])
    path = orbit_path(rng, target, 0.15, 60, 96, 128)
    assert path.T_cv_from_world.shape == (60, 4, 4)
    for i in range(60):
        T = path.T_cv_from_world[i]
        assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-9)
        p = T[:3, :3] @ target + T[:3, 3]
        uv = path.camera.project(p)
        assert p[2] > 0 and 0.2 * 96 < uv[0] < 0.8 * 96 and 0.2 * 128 < uv[1] < 0.8 * 128
    assert np.all(np.diff(path.timestamps_us) > 0)


def test_look_at_many_matches_look_at():
    rng = np.random.default_rng(1)
    eyes, targets, rolls = rng.normal(size=(5, 3)), rng.normal(size=(5, 3)), rng.normal(size=5)
    many = look_at_many(eyes, targets, rolls)
    for i in range(5):
        T = look_at(eyes[i], targets[i], rolls[i])
        assert np.allclose(many[i], T)
        # The camera sits at the eye and looks along +z (OpenCV) towards the target.
        assert np.allclose(T[:3, :3] @ eyes[i] + T[:3, 3], 0)
        p = T[:3, :3] @ targets[i] + T[:3, 3]
        assert np.allclose(p[:2], 0, atol=1e-9) and p[2] > 0


def test_a_context_inherited_through_fork_is_refused_clearly(renderer, monkeypatch):
    monkeypatch.setattr(render_mod, "_CONTEXT_PID", -12345)
    with pytest.raises(RendererUnavailableError, match="forked.*spawn"):
        render_mod.get_context()
