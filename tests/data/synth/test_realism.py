"""Realism of the synthetic images (issue 9 part 2): shading, shadows, camera pipeline, clutter,
annotated distractors, shape variety; and the forked workers of ``generate_dataset``."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from catpose.data.synth import render as render_mod
from catpose.data.synth.camera_path import look_at
from catpose.data.synth.generate import SynthConfig, _scene_options, _start_method, generate_dataset
from catpose.data.synth.materials import Material
from catpose.data.synth.primitives import grid_faces, make_mesh, rounded_box
from catpose.data.synth.render import Drawable, Lighting
from catpose.data.synth.scene import SceneOptions
from catpose.data.synth.shapes import CLUTTER_KINDS, make_clutter, make_object
from catpose.data.synth.video import (
    VideoSpec,
    _PhoneCamera,
    build_scene,
    distractor_seed,
    instance_seed,
    render_scene,
    split_of_distractor_seed,
)
from catpose.geometry.camera import Camera


def _ground(half=3.0, color=(0.8, 0.8, 0.8)):
    pos = np.array([[-half, 0, -half], [half, 0, -half], [-half, 0, half], [half, 0, half]], float)
    mesh = make_mesh(pos, grid_faces(2, 2), pos[:, [0, 2]], 0, normals=np.tile([0.0, 1.0, 0.0], (4, 1)))
    return Drawable(mesh, (Material(np.array(color), roughness=0.9),), np.eye(4), 0, "ground")


def _box(size, x, rid, color=(0.9, 0.9, 0.9)):
    T = np.eye(4)
    T[:3, 3] = [x, size[1] / 2, 0.0]
    return Drawable(rounded_box(size, 0.0), (Material(np.array(color), roughness=0.8),), T, rid)


def test_shadow_map_shadows_objects_as_well_as_the_ground(renderer):
    """A tall box shadows a small box beside it (only the shadow map can: the footprint shadows
    fall on the ground alone), and the ground behind it."""
    cam = Camera(120.0, 120.0, 64.0, 48.0, 128, 96)
    T = look_at(np.array([0.12, 0.7, 0.7]), np.array([0.12, 0.0, 0.0]))
    scene = [_box([0.1, 0.4, 0.1], 0.0, 1), _box([0.1, 0.05, 0.12], 0.16, 2), _ground()]
    casters = [render_mod.ShadowCaster((0.0, 0.0), (0.05, 0.05), 0.0, 0.4, 0.7),
               render_mod.ShadowCaster((0.16, 0.0), (0.05, 0.06), 0.0, 0.05, 0.7)]
    means = {}
    for smap in (False, True):
        light = Lighting(np.array([-1.0, 1.0, 0.0]) / np.sqrt(2), np.ones(3), np.full(3, 0.25), pbr=True,
                         shadow_map=smap, shadow_softness=0.005)
        renderer.load_scene(scene, light, casters)
        rgb, ids = renderer.render(cam, T)
        renderer.release_scene()
        top = (ids == 2) & (np.arange(96)[:, None] < np.nonzero(ids == 2)[0].mean())  # its upper half (top face)
        means[smap] = float(rgb[top].mean())
    assert means[True] < 0.75 * means[False], means


def test_environment_light_takes_the_colours_of_the_backdrop(renderer):
    cam = Camera(100.0, 100.0, 32.0, 32.0, 64, 64)
    T = look_at(np.array([0.0, 0.3, 0.6]), np.array([0.0, 0.05, 0.0]))
    backdrop = Drawable(rounded_box([4.0, 4.0, 0.1], 0.0), (Material(np.array([1.0, 0.1, 0.1])),),
                        np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -1.5], [0, 0, 0, 1.0]]), 0, "unlit")
    obj = _box([0.1, 0.1, 0.1], 0.0, 1)
    ratio = {}
    for pbr in (False, True):
        light = Lighting(np.array([0.0, 1.0, 0.0]), np.zeros(3), np.full(3, 0.6), pbr=pbr, env_mix=1.0)
        renderer.load_scene([obj, backdrop], light)
        rgb, ids = renderer.render(cam, T)
        renderer.release_scene()
        px = rgb[ids == 1].astype(float)
        ratio[pbr] = px[:, 0].mean() / max(px[:, 1].mean(), 1.0)
    assert ratio[False] == pytest.approx(1.0, abs=0.05)  # neutral ambient
    assert ratio[True] > 1.5, ratio  # the red backdrop tints the white box


def test_material_roughness_follows_the_shininess_unless_given():
    assert Material(np.ones(3), shininess=2.0).effective_roughness == pytest.approx(np.sqrt(0.5))
    assert Material(np.ones(3), shininess=500.0).effective_roughness < 0.1
    assert Material(np.ones(3), roughness=0.3).effective_roughness == 0.3


def test_phone_camera_is_deterministic_vignettes_and_blurs_along_the_motion():
    img = np.full((64, 80, 3), 128, np.uint8)
    img[:, 40:] = 230
    a = _PhoneCamera(np.random.default_rng(3), 80, 64)
    b = _PhoneCamera(np.random.default_rng(3), 80, 64)
    assert np.array_equal(a(img, np.array([6.0, 0.0])), b(img, np.array([6.0, 0.0])))
    # A video whose corners fall off: flat grey gets darker towards the corners.
    for seed in range(50):
        cam = _PhoneCamera(np.random.default_rng(seed), 80, 64)
        cam.jpeg, cam.noise[:] = 0, 0
        if cam.gain[0, 0].mean() < 0.75 * cam.gain[32, 40].mean():
            break
    flat = cam(np.full((64, 80, 3), 128, np.uint8), None).astype(float)
    assert flat[:4, :4].mean() < 0.85 * flat[28:36, 36:44].mean()
    # Motion blur: a horizontal motion of 14 px spreads the vertical edge over more columns.
    widths = []
    for motion in ((0.0, 0.0), (14.0, 0.0)):
        cam = _PhoneCamera(np.random.default_rng(7), 80, 64)
        cam.jpeg, cam.noise[:], cam.shake, cam.shutter, cam.defocus, cam.sigma = 0, 0, 0.0, 1.0, 0, 0.0
        cam.gain[:], cam.lut, cam.exposure, cam.drift = 128, np.arange(256, dtype=np.uint8), 1.0, 0.0
        row = cam(img, np.array(motion))[32, :, 1].astype(float)
        lo, hi = row[10], row[70]
        widths.append(int(np.sum((row > lo + 0.1 * (hi - lo)) & (row < hi - 0.1 * (hi - lo)))))
    assert widths[1] >= widths[0] + 8, widths


def test_camera_effects_change_the_image_and_can_be_turned_off(renderer):
    def frame(**kw):
        spec = VideoSpec("cup", (0,), 5, 2, (64, 80), options=SceneOptions(**kw))
        return render_scene(build_scene(spec), spec)[1].image

    on, off = frame(), frame(camera_effects=False)
    assert on.shape == off.shape and not np.array_equal(on, off)
    assert np.array_equal(frame(), on)  # deterministic from the video seed


def test_annotated_distractors_are_instances_of_their_own_category_and_split():
    found = 0
    for v in range(6):
        spec = VideoSpec("shoe", (instance_seed("test", v),), v, 4, (96, 128),
                         options=SceneOptions(annotate_distractors=True, max_distractors=3), postprocess=False)
        samples = render_scene(build_scene(spec), spec)
        others = [o for s in samples for o in s.objects if o.category != "shoe"]
        found += len(others)
        for o in others:
            cat, seed = o.instance_id.split(":")[1:]
            assert cat == o.category and split_of_distractor_seed(int(seed)) == "test"
            assert 0.0 < o.visibility <= 1.0
        plain = VideoSpec("shoe", spec.instance_seeds, v, 4, (96, 128), options=SceneOptions(max_distractors=3),
                          postprocess=False)
        assert all(o.category == "shoe" for s in render_scene(build_scene(plain), plain) for o in s.objects)
    assert found > 0


def test_distractor_seeds_are_disjoint_between_splits():
    seen = {}
    for split in ("train", "val", "test"):
        for k in (0, 1, 333_333_332):
            s = distractor_seed(split, k)
            assert s % 4 == 3 and split_of_distractor_seed(s) == split
            assert s not in seen
            seen[s] = split
        for v in range(3):
            scene = build_scene(VideoSpec("cup", (instance_seed(split, v),), v, 2, (64, 80)))
            for o in scene.objects[1:]:
                if o.model.category not in ("clutter", "occluder"):
                    assert split_of_distractor_seed(o.model.instance_seed) == split
    with pytest.raises(ValueError, match="distractor index"):
        distractor_seed("train", -1)


@pytest.mark.parametrize("kind", CLUTTER_KINDS)
def test_clutter_kinds_are_real_sized_objects_on_the_ground(kind):
    m = make_clutter(11, kind)
    lo, hi = m.mesh.bounds
    assert m.category == "clutter" and m.variant == kind
    assert lo[1] == pytest.approx(0.0, abs=1e-6)
    assert np.all(np.isfinite(m.mesh.positions)) and m.mesh.material.max() < len(m.roles)
    assert 0.005 < m.box_scale.max() < 0.6


def test_scenes_hold_unannotated_clutter():
    kinds = []
    for v in range(8):
        scene = build_scene(VideoSpec("bottle", (instance_seed("train", v),), v, 2, (64, 80)))
        kinds += [o.model.variant for o in scene.objects if o.model.category == "clutter"]
        assert all(not o.annotated for o in scene.objects if o.model.category == "clutter")
    assert len(set(kinds)) >= 3
    assert not any(o.model.category == "clutter" for o in build_scene(
        VideoSpec("bottle", (0,), 0, 2, (64, 80), options=SceneOptions(max_clutter=0))).objects)


def test_shape_families_have_part_variety():
    def features(cat):
        return {f for s in range(60) for f in make_object(cat, s).features}

    cup = features("cup")
    assert "rim" in cup and len({f for f in cup if f.startswith("handle:")}) == 4
    assert {"tread", "heel"} <= features("shoe")
    assert {"spine:round", "spiral"} <= features("book")
    assert {"hinge:bar", "hinge:barrels", "hinge:flush"} <= features("laptop")


def test_scene_options_are_validated_and_reach_the_scene():
    with pytest.raises(ValueError, match="shading"):
        SceneOptions(shading="toon")
    with pytest.raises(ValueError, match="shadows"):
        SynthConfig(shadows="none")
    cfg = SynthConfig(annotate_distractors=True, max_clutter=1, shading="phong", shadows="footprint",
                      camera_effects=False)
    assert SynthConfig.from_json(cfg.to_json()) == cfg
    opts = _scene_options(cfg)
    assert (opts.annotate_distractors, opts.max_clutter, opts.shading, opts.shadows, opts.camera_effects) == (
        True, 1, "phong", "footprint", False)
    light = build_scene(VideoSpec("cup", (0,), 0, 2, (64, 80), options=opts)).lighting
    assert not light.pbr and not light.shadow_map
    light = build_scene(VideoSpec("cup", (0,), 0, 2, (64, 80))).lighting
    assert light.pbr and light.shadow_map and light.shadow_softness > 0


def test_plain_surfaces_are_plain_and_off_by_default_draw_nothing():
    from catpose.data.synth.materials import surface_texture

    with pytest.raises(ValueError, match="plain_surfaces"):
        SynthConfig(plain_surfaces=1.5)
    with pytest.raises(ValueError, match="plain_surfaces"):
        SceneOptions(plain_surfaces=-0.1)
    assert _scene_options(SynthConfig(plain_surfaces=0.4)).plain_surfaces == 0.4
    # plain = 0 consumes no random numbers: the textures (and so older data sets) are unchanged
    a, b = np.random.default_rng(3), np.random.default_rng(3)
    assert np.array_equal(surface_texture(a), surface_texture(b, plain=0.0))
    assert a.random() == b.random()
    plain = [surface_texture(np.random.default_rng(s), plain=1.0).astype(np.float32) for s in range(6)]
    textured = [surface_texture(np.random.default_rng(s)).astype(np.float32) for s in range(6)]
    # one colour with a faint variation: far less contrast than the textured surfaces
    spread = lambda im: float(np.percentile(im.mean(-1), 99) - np.percentile(im.mean(-1), 1))  # noqa: E731
    assert max(spread(t) for t in plain) < 40 and np.median([spread(t) for t in textured]) > max(spread(t) for t in plain)
    # the option reaches the scene: its ground is plain
    scene = build_scene(VideoSpec("cup", (0,), 0, 2, (64, 80), options=SceneOptions(plain_surfaces=1.0)))
    ground = [m.texture for d in scene.scenery if d.mode == "ground" for m in d.materials][0]
    assert spread(ground.astype(np.float32)) < 40


def test_workers_fork_only_without_a_gl_context(renderer, monkeypatch):
    assert _start_method() == "spawn"  # this process holds a context (the fixture)
    monkeypatch.setattr(render_mod, "_CONTEXT", None)
    assert _start_method() == ("fork" if sys.platform.startswith("linux") else "spawn")


def test_forked_workers_write_the_same_bytes_as_one_process(tmp_path, renderer):
    cfg = SynthConfig(categories=("cup", "book"), videos=3, frames=2, size=(48, 64), seed=4, videos_per_shard=1)
    generate_dataset(cfg, tmp_path / "one", workers=1, progress=False)
    src = Path(__file__).resolve().parents[3] / "src"
    code = ("from catpose.data.synth.generate import SynthConfig, generate_dataset, _start_method\n"
            "import json, sys\n"
            "assert _start_method() == 'fork'\n"
            "cfg = SynthConfig.from_json(json.loads(sys.argv[1]))\n"
            "generate_dataset(cfg, sys.argv[2], workers=2, progress=False)\n")
    import json

    env = dict(os.environ, PYTHONPATH=f"{src}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    subprocess.run([sys.executable, "-c", code, json.dumps(cfg.to_json()), str(tmp_path / "two")], check=True,
                   env=env, timeout=300)
    files = sorted(p.relative_to(tmp_path / "one") for p in (tmp_path / "one").rglob("*") if p.is_file())
    assert len(files) > 6
    for f in files:
        assert (tmp_path / "one" / f).read_bytes() == (tmp_path / "two" / f).read_bytes(), f
