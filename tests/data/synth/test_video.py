"""Rendered videos: ground truth agrees with the rendered pixels, for every category."""

from __future__ import annotations

import numpy as np
import pytest

from catpose.data.synth.scene import SceneOptions
from catpose.data.synth.video import (
    VideoSpec,
    build_scene,
    generate_video,
    instance_seed,
    render_instance_views,
    render_scene,
    split_of_instance_seed,
)
from catpose.geometry.camera import M_CV_TO_GL, gl_to_cv
from catpose.structures import CATEGORIES

CLEAN = SceneOptions(max_distractors=0, occluder_prob=0.0)


def _render(category, frames=3, size=(96, 128), options=CLEAN, seed=0, video_seed=11):
    spec = VideoSpec(category, (instance_seed("train", seed),), video_seed, frames, size, f"{category}/t/0",
                     options, postprocess=False)
    scene = build_scene(spec)
    samples, ids = render_scene(scene, spec, with_ids=True)
    return scene, samples, ids


def _bbox(mask):
    ys, xs = np.nonzero(mask)
    return np.array([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1], float)


@pytest.mark.parametrize("category", CATEGORIES)
def test_ground_truth_matches_the_rendered_silhouette(renderer, category):
    scene, samples, ids = _render(category)
    obj = scene.targets[0]
    verts_obj = obj.model.mesh.positions.astype(np.float64)
    for s, im in zip(samples, ids, strict=True):
        a = s.objects[0]
        mask = im == obj.render_id
        assert mask.sum() > 30, "the object must be visible"
        sil = _bbox(mask)
        # 1) The projected mesh (through the annotated pose and the box centre offset) covers
        #    exactly the rendered silhouette.
        R, t = a.rotation_cv, a.translation_cv
        v_cv = (verts_obj - obj.model.box_center) @ R.T + t
        uv = s.camera.project(v_cv)
        proj = np.array([uv[:, 0].min(), uv[:, 1].min(), uv[:, 0].max(), uv[:, 1].max()])
        inside = (proj[:2] >= 0).all() and proj[2] <= s.camera.width and proj[3] <= s.camera.height
        if inside:
            assert np.abs(proj - sil).max() < 2.0, (category, proj, sil)
        # 2) The silhouette lies within the projected GT cuboid's 2D box.
        kp = a.keypoints_2d[1:]
        cub = np.array([kp[:, 0].min(), kp[:, 1].min(), kp[:, 0].max(), kp[:, 1].max()])
        assert (sil[:2] >= cub[:2] - 1.5).all() and (sil[2:] <= cub[2:] + 1.5).all()
        # 3) The tight box contains every mesh vertex, and touches it on all six sides.
        local = (v_cv - t) @ R
        assert np.all(np.abs(local) <= a.scale / 2 + 1e-6)
        assert np.allclose(np.abs(local).max(axis=0), a.scale / 2, atol=1e-6)
        assert a.visibility == pytest.approx(1.0, abs=0.02) or not inside


def test_box_shaped_objects_fill_their_projected_cuboid(renderer):
    scene, samples, ids = _render("cereal_box", frames=4)
    for s, im in zip(samples, ids, strict=True):
        kp = s.objects[0].keypoints_2d[1:]
        cub = np.array([kp[:, 0].min(), kp[:, 1].min(), kp[:, 0].max(), kp[:, 1].max()])
        assert np.abs(_bbox(im == 1) - cub).max() < 2.0


def test_annotation_frames_are_consistent(renderer):
    scene, samples, _ = _render("laptop", frames=3)
    for s in samples:
        a = s.objects[0]
        # point_3d (Objectron camera frame) projects onto keypoints_2d.
        assert np.allclose(s.camera.project(gl_to_cv(a.keypoints_3d_gl)), a.keypoints_2d, atol=1e-6)
        # The box rests on the ground plane: its 4 bottom corners (1, 2, 5, 6) lie on it.
        kp = a.keypoints_3d_gl
        d = (kp[[1, 2, 5, 6]] - s.plane.center_gl) @ s.plane.normal_gl
        assert np.abs(d).max() < 1e-6
        # T_world_from_cam maps Objectron-frame points to the world, where the ground is y = 0.
        T = s.T_world_from_cam
        assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-9)
        c_world = T[:3, :3] @ s.plane.center_gl + T[:3, 3]
        n_world = T[:3, :3] @ s.plane.normal_gl
        assert c_world[1] == pytest.approx(0.0, abs=1e-9) and np.allclose(n_world, [0, 1, 0], atol=1e-9)
        # ...and it is the OpenCV pose composed with M.
        R_cv_from_world = T[:3, :3] @ M_CV_TO_GL
        assert np.allclose(np.linalg.det(R_cv_from_world), 1.0)
    # 30 fps timestamps and frame ids.
    assert [s.frame_id for s in samples] == [0, 1, 2]
    assert np.allclose(np.diff([s.timestamp_us for s in samples]), 1e6 / 30, atol=1)


def test_camera_moves_smoothly_and_keeps_the_object_in_view(renderer):
    scene, samples, ids = _render("shoe", frames=12, size=(48, 64))
    eyes = np.array([scene.path.eye(i) for i in range(12)])
    steps = np.linalg.norm(np.diff(eyes, axis=0), axis=1)
    assert steps.max() < 0.05 * np.linalg.norm(eyes[0] - scene.targets[0].box_center_world) + 0.02
    assert np.all(eyes[:, 1] > 0)
    for s in samples:
        c = s.objects[0].keypoints_2d[0]
        assert 0 < c[0] < 48 and 0 < c[1] < 64


def test_visibility_drops_under_occlusion(renderer):
    # With an occluder in every video, some frames must show a partly hidden object, and the
    # measured visibility must agree with the pixel counts.
    found = False
    for vs in range(12):
        spec = VideoSpec("bottle", (instance_seed("train", 1),), vs, 6, (64, 80), "bottle/t/0",
                         SceneOptions(max_distractors=3, occluder_prob=1.0), postprocess=False)
        scene = build_scene(spec)
        samples, ids = render_scene(scene, spec, with_ids=True)
        vis = np.array([s.objects[0].visibility for s in samples])
        assert np.all((vis >= 0) & (vis <= 1))
        if vis.min() < 0.95:
            found = True
            break
    assert found


def test_several_annotated_objects(renderer):
    frames = generate_video("shoe", instance_seed("train", 0), 3, 2, (48, 64), postprocess=False,
                            extra_instance_seeds=(instance_seed("train", 500_000),), options=CLEAN)
    assert all(len(f.objects) == 2 for f in frames)
    a, b = frames[0].objects
    assert a.instance_id != b.instance_id and (a.object_id, b.object_id) == (0, 1)


def test_same_seeds_same_pixels_and_square_sizes(renderer):
    a = generate_video("cup", 4, 9, 2, (64, 64))
    b = generate_video("cup", 4, 9, 2, (64, 64))
    assert all(np.array_equal(x.image, y.image) for x, y in zip(a, b, strict=True))
    assert a[0].image.shape == (64, 64, 3) and a[0].camera.size == (64, 64)
    c = generate_video("cup", 4, 10, 1, (64, 64))
    assert not np.array_equal(a[0].image, c[0].image)


def test_instance_seeds_are_split_disjoint():
    seen = {}
    for split in ("train", "val", "test"):
        for seed in (0, 1, 7):
            for k in (0, 1, 999_999):
                s = instance_seed(split, k, seed)
                assert split_of_instance_seed(s) == split
                assert seen.setdefault(s, split) == split
    with pytest.raises(ValueError, match="split"):
        instance_seed("holdout", 0)
    with pytest.raises(ValueError, match="seed"):
        instance_seed("train", 0, -1)


def test_generate_video_rejects_bad_input():
    with pytest.raises(ValueError, match="unknown category"):
        generate_video("sofa", 0, 0, 1)
    with pytest.raises(ValueError, match="n_frames"):
        generate_video("cup", 0, 0, 0)


def test_visibility_shortcut_equals_the_full_computation(renderer):
    from catpose.data.synth.video import visibility

    checked = 0
    for vs in range(4):
        spec = VideoSpec("cup", (instance_seed("train", vs),), 40 + vs, 5, (64, 80), "cup/t/0",
                         SceneOptions(max_distractors=3, occluder_prob=0.7), postprocess=False)
        scene = build_scene(spec)
        samples, ids = render_scene(scene, spec, with_ids=True)
        renderer.load_scene(scene.drawables(), scene.lighting, scene.casters())
        for i, (s, im) in enumerate(zip(samples, ids, strict=True)):
            T = scene.path.T_cv_from_world[i]
            full = visibility(renderer, im, scene.targets[0], T, s.camera, exact=True)
            assert s.objects[0].visibility == pytest.approx(full, abs=1e-9)
            checked += 1
        renderer.release_scene()
    assert checked == 20


def test_render_instance_views(renderer):
    views = render_instance_views("camera", instance_seed("val", 3), 3, (48, 64), seed=2)
    assert len(views) == 3 and len({v.sequence_id for v in views}) == 3
    assert len({o.instance_id for v in views for o in v.objects}) == 1
    assert all(np.allclose(v.objects[0].scale, views[0].objects[0].scale) for v in views)
    assert not np.array_equal(views[0].image, views[1].image)
