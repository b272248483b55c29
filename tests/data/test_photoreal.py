"""The photoreal check: held-out instances, the Blender scene description and the annotation path.

The default tests need no Blender: they check the frames handed to Blender against the written
ground truth (a point projected the way Blender's camera projects it lands on its annotated
keypoint), and the records through the project's readers. One slow test renders a tiny frame
when the bpy environment exists. (Here, not in tests/data: visibility uses the GL renderer, and
like the other GL tests this module must run after tests/engine, whose DataLoader workers fork.)
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from catpose.data.objectron_records import iter_example_shard
from catpose.data.photoreal import BlenderNotFound, PhotorealConfig, build_video, heldout_object
from catpose.data.photoreal.generate import (
    VideoJob,
    find_bpy_python,
    plan,
    visibilities,
    write_video_shards,
)
from catpose.data.photoreal.scene import (
    A_BLENDER_FROM_CATPOSE,
    annotate,
    scene_description,
    write_scene,
)
from catpose.data.proto import example_pb2
from catpose.data.read import read_samples, read_sequences
from catpose.data.synth.shapes import make_object
from catpose.data.synth.video import SPLIT_RESIDUE, instance_seed
from catpose.data.tfrecord import iter_records
from catpose.structures import CATEGORIES

SMALL = (60, 80)




def _blender_project(spec: dict, frame: int, p_world_blender: np.ndarray) -> np.ndarray:
    """Pixel of a Blender-world point as Blender's camera of ``spec`` images it (sensor fit
    horizontal, lens and shift as blender_render.py sets them; camera looks down -z, +y up)."""
    W = spec["width"]
    H = spec["height"]
    K = spec["intrinsics"]
    sensor = 36.0
    lens = K["fx"] * sensor / W
    shift_x = (W / 2 - K["cx"]) / W
    shift_y = (K["cy"] - H / 2) / W
    T = np.array(spec["cameras"][frame]).reshape(4, 4)
    p = np.linalg.inv(T) @ np.append(p_world_blender, 1.0)
    x, y, z = p[:3]
    assert z < 0, "point behind Blender's camera"
    f_px = lens / sensor * W  # pixels per unit of the image plane at distance 1
    u = W / 2 - shift_x * W + f_px * x / -z
    v = H / 2 + shift_y * W - f_px * y / -z
    return np.array([u, v])


@pytest.mark.parametrize("category", CATEGORIES)
def test_heldout_instances_are_not_training_instances(category):
    held = [heldout_object(category, k) for k in range(3)]
    assert np.allclose(held[0].mesh.positions, heldout_object(category, 0).mesh.positions)  # deterministic
    for k, m in enumerate(held):
        assert m.category == category and m.box_scale.min() > 0
        assert abs(m.mesh.bounds[0][1]) < 1e-5  # rests on y = 0
        for split in SPLIT_RESIDUE:
            if split == "distractor":
                continue
            for s in (k, instance_seed(split, k)):
                train = make_object(category, s)
                same = train.mesh.positions.shape == m.mesh.positions.shape and np.allclose(
                    train.box_scale, m.box_scale, atol=1e-6)
                assert not same, f"held-out {category} {k} equals generator instance {s}"


def test_symmetric_instances_stay_symmetric():
    for k in range(4):
        m = heldout_object("bottle", k)
        assert m.symmetric
        assert abs(m.box_scale[0] - m.box_scale[2]) < 1e-4 * m.box_scale[0] + 1e-6


@pytest.mark.parametrize("category", ["cup", "chair", "laptop"])
def test_scene_cameras_reproduce_the_annotated_keypoints(category, tmp_path):
    """What Blender is told (object matrix, camera matrices, intrinsics) images every box
    corner at its written 2D keypoint (≤ 0.5 px): the frames handed over are consistent."""
    video = build_video(category, 1, 3, SMALL, seed=2, samples=1)
    spec = json.loads(write_scene(video, tmp_path, "/nonexistent/hdris").read_text())
    M = np.array(spec["objects"][0]["matrix_world"]).reshape(4, 4)
    m = video.model
    lo, hi = m.mesh.bounds
    corners_obj = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    centre = (lo + hi) / 2
    samples = annotate(video, [np.zeros((SMALL[1], SMALL[0], 3), np.uint8)] * 3)
    for i, s in enumerate(samples):
        kp = s.objects[0].keypoints_2d
        uv_c = _blender_project(spec, i, (M @ np.append(centre, 1))[:3])
        assert np.abs(uv_c - kp[0]).max() <= 0.5
        # every mesh-box corner projects onto one of the 8 annotated corners
        for c in corners_obj:
            uv = _blender_project(spec, i, (M @ np.append(c, 1))[:3])
            assert np.min(np.abs(kp[1:] - uv).max(axis=1)) <= 0.5


def test_scene_file_meshes_and_fields(tmp_path):
    import trimesh

    video = build_video("bike", 0, 2, SMALL, seed=0, samples=3)
    path = write_scene(video, tmp_path, "/hdris")
    spec = json.loads(path.read_text())
    assert spec["version"] == 1 and spec["samples"] == 3 and len(spec["cameras"]) == 2
    assert spec["world"]["hdri"].startswith("/hdris/") and spec["world"]["hdri"].endswith(".exr")
    assert (spec["width"], spec["height"]) == SMALL
    n_faces = 0
    for o in spec["objects"]:
        tm = trimesh.load(tmp_path / o["mesh"], process=False)
        assert np.allclose(tm.bounds, o["bounds"], atol=1e-6)
        n_faces += len(tm.faces)
        assert o["material"]["pattern"] in ("plain", "noise", "voronoi", "wave", "brick", "magic")
    assert n_faces == len(video.model.mesh.faces)
    # the ground plane z = 0 in Blender is the catpose ground y = 0
    assert np.allclose(A_BLENDER_FROM_CATPOSE @ [0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
    assert spec == json.loads(json.dumps(scene_description(
        video, "/hdris", [(k, o["mesh"], np.array(o["bounds"])) for k, o in
                          zip([int(o["mesh"][5:-4]) for o in spec["objects"]], spec["objects"], strict=True)])))


@pytest.mark.parametrize("category", ["book", "cereal_box", "cup", "laptop"])
def test_exported_faces_wind_with_their_normals(category, tmp_path):
    """A path tracer takes a face's side from its winding; the generator's winding is arbitrary
    (half a rounded box winds inwards), so the export must orient every face by its normals."""
    import trimesh

    video = build_video(category, 0, 1, SMALL)
    spec = json.loads(write_scene(video, tmp_path, "/hdris").read_text())
    for o in spec["objects"]:
        tm = trimesh.load(tmp_path / o["mesh"], process=False)
        p = tm.vertices[tm.faces]
        g = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        n = tm.vertex_normals[tm.faces].sum(axis=1)
        assert np.all((g * n).sum(axis=1) >= 0), o["mesh"]


def test_videos_are_deterministic_and_objectron_like():
    a = build_video("shoe", 3, 8, (480, 640), seed=1)
    b = build_video("shoe", 3, 8, (480, 640), seed=1)
    assert np.allclose(a.path.T_cv_from_world, b.path.T_cv_from_world) and a.materials == b.materials
    assert build_video("shoe", 4, 8, (480, 640), seed=1).materials != a.materials
    eyes = np.array([a.path.eye(i) for i in range(8)])
    dist = np.linalg.norm(eyes - a.box_center_world, axis=1)
    assert np.all((dist > 0.2) & (dist < 3.0))
    assert np.all(eyes[:, 1] > 0)  # above the support plane
    assert np.allclose(np.diff(a.path.timestamps_us), 1e6 / 30, atol=1)


def test_records_read_back_with_exact_ground_truth(tmp_path, renderer):
    config = PhotorealConfig(categories=("cup",), videos_per_category=1, frames=3, size=SMALL, samples=1)
    job = plan(config)[0]
    video = build_video("cup", job.index, 3, SMALL, seed=0, samples=1)
    rng = np.random.default_rng(0)
    images = [rng.integers(0, 255, (SMALL[1], SMALL[0], 3), dtype=np.uint8) for _ in range(3)]
    vis = visibilities(video)
    assert all(0.0 <= v <= 1.0 for v in vis)
    write_video_shards(config, job, tmp_path, annotate(video, images, vis))
    got = sorted(read_samples(tmp_path / "test"), key=lambda s: s.frame_id)
    assert [s.frame_id for s in got] == [0, 1, 2]
    seqs = list(read_sequences(tmp_path / "sequences"))
    assert len(seqs) == 1 and [s.frame_id for s in seqs[0]] == [0, 1, 2]
    for s in got:
        o = s.objects[0]
        assert s.sequence_id == video.sequence_id and o.category == "cup"
        assert o.instance_id.startswith("photoreal:cup:")
        assert abs(o.visibility - vis[s.frame_id]) < 1e-6
        # the written camera reproduces the written 2D keypoints from the written 3D ones
        assert np.abs(s.camera.project_gl(o.keypoints_3d_gl) - o.keypoints_2d).max() <= 0.5
        truth = video.path.T_cv_from_world[s.frame_id]
        assert np.allclose(s.camera.K, video.path.camera.K, atol=1e-4)
        assert np.allclose(o.scale, video.model.box_scale, atol=1e-5)
        centre_cv = truth[:3, :3] @ video.box_center_world + truth[:3, 3]
        assert np.allclose(o.translation_cv, centre_cv, atol=1e-5)
    # camera/projection P agrees with the keypoints (Objectron's NDC convention)
    for rec in iter_records(job.example_path(tmp_path)):
        ex = example_pb2.Example.FromString(rec.data)
        f = ex.features.feature
        P = np.array(f["camera/projection"].float_list.value).reshape(4, 4)
        p3 = np.array(f["point_3d"].float_list.value).reshape(-1, 3)
        p2 = np.array(f["point_2d"].float_list.value).reshape(-1, 3)
        X = np.concatenate([p3, np.ones((9, 1))], 1) @ P.T
        ndc = X[:, :3] / X[:, 3:]
        col, row = (1 + ndc[:, 1]) / 2 * SMALL[0], (1 + ndc[:, 0]) / 2 * SMALL[1]
        assert np.abs(col - p2[:, 0] * SMALL[0]).max() <= 0.5 and np.abs(row - p2[:, 1] * SMALL[1]).max() <= 0.5
    assert len(list(iter_example_shard(job.example_path(tmp_path)))) == 3


def test_plan_is_round_robin_and_named_like_objectron():
    jobs = plan(PhotorealConfig(categories=("cup", "shoe"), videos_per_category=2))
    assert [(j.category, j.index) for j in jobs] == [("cup", 0), ("shoe", 0), ("cup", 1), ("shoe", 1)]
    assert jobs[0].shard_name == "cup_test-00000-of-00002"
    assert isinstance(jobs[0], VideoJob)


def test_missing_bpy_is_a_clear_error(tmp_path, monkeypatch, capsys):
    with pytest.raises(BlenderNotFound, match="make photoreal-env"):
        find_bpy_python(tmp_path / "no-python")
    from catpose.cli import main

    rc = main(["photoreal", "--out", str(tmp_path / "o"), "--bpy-python", str(tmp_path / "nope"),
               "--no-progress"])
    assert rc == 2 and "make photoreal-env" in capsys.readouterr().err


def test_bad_config_is_a_clear_error():
    with pytest.raises(ValueError, match="categories"):
        PhotorealConfig(categories=("mug",))
    with pytest.raises(ValueError, match="samples"):
        PhotorealConfig(samples=0)


@pytest.mark.slow
def test_blender_renders_a_tiny_frame(tmp_path):
    """Needs the bpy environment (`make photoreal-env`); skipped without it."""
    try:
        python = find_bpy_python()
    except BlenderNotFound as exc:
        pytest.skip(str(exc))
    import cv2

    from catpose.data.photoreal.generate import hdri_dir, render_video

    video = build_video("cup", 0, 1, (48, 64), seed=0, samples=1)
    scene = write_scene(video, tmp_path, hdri_dir(python), threads=1)
    rlog = render_video(python, scene, tmp_path / "frames")
    img = cv2.imread(str(tmp_path / "frames" / "frame_0000.png"))
    assert img is not None and img.shape == (64, 48, 3) and img.std() > 1.0
    assert rlog["rendered"] == 1 and rlog["seconds"][0] > 0
