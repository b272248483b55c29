"""Target builder round trip: perfect targets → dense maps → decode → PnP recovers the GT pose.

The sparse targets of :func:`catpose.data.targets.build_targets` are scattered into dense head
maps by :func:`catpose.inference.oracle.maps_from_targets` (heatmap logits = inverse sigmoid of
the target heatmaps, clipped to [1e-4, 1 − 1e-4]),
fed to the :class:`~catpose.inference.predictor.Predictor` through a fake backend, and the
decoded poses (GT relative dims, GT metric height) are compared with the annotations.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from catpose.config import DecodeConfig, config_from_dict
from catpose.data.targets import build_targets
from catpose.data.transforms import affine_sample
from catpose.geometry.camera import Camera
from catpose.geometry.image import letterbox_affine
from catpose.inference.model_info import ModelInfo
from catpose.inference.oracle import maps_from_targets
from catpose.inference.predictor import Predictor
from catpose.structures import ObjectAnnotation, Sample

CATS = ("shoe", "camera", "cup")
INPUT = (256, 256)


def _scene() -> Sample:
    cam = Camera(520.0, 505.0, 236.0, 327.0, 480, 640)
    specs = [  # category, euler xyz (deg), t (m), scale (m)
        ("shoe", (25, 40, -5), (-0.25, -0.35, 2.2), (0.30, 0.33, 0.62)),
        ("camera", (-15, -120, 10), (0.30, 0.05, 2.6), (0.45, 0.30, 0.35)),
        ("cup", (35, 15, 0), (-0.15, 0.55, 2.0), (0.32, 0.38, 0.32)),
    ]
    objects = tuple(
        ObjectAnnotation.from_pose(c, Rotation.from_euler("xyz", e, degrees=True).as_matrix(),
                                   np.array(t), np.array(s), cam)
        for c, e, t, s in specs
    )
    img = np.zeros((640, 480, 3), np.uint8)
    return Sample(image=img, camera=cam, objects=objects)


class _MapsBackend:
    name = "maps"

    def __init__(self, maps):
        self.maps = maps

    def __call__(self, x):
        assert x.shape == (1, 3, INPUT[1], INPUT[0])
        return self.maps


@pytest.fixture(scope="module")
def roundtrip():
    sample = _scene()
    cfg = config_from_dict({"model": {"categories": list(CATS), "input_size": list(INPUT)}})
    A = letterbox_affine(sample.camera.size, INPUT)
    targets = build_targets(affine_sample(sample, A, INPUT), cfg)
    assert int(targets["mask"].sum()) == 3
    maps = maps_from_targets(targets)
    assert maps["hm"].shape == (1, 3, INPUT[1] // 4, INPUT[0] // 4)
    return sample, cfg, maps


@pytest.mark.parametrize("strategy", ["displacement", "heatmap", "disp_heatmap", "distance", "sampling"])
@pytest.mark.parametrize("pnp", ["iterative", "sqpnp"])
def test_perfect_targets_recover_gt_pose(roundtrip, strategy, pnp):
    sample, cfg, maps = roundtrip
    info = ModelInfo.from_config(cfg)
    pred = Predictor(None, info, decode_cfg=DecodeConfig(strategy=strategy, pnp_method=pnp),
                     backend=_MapsBackend(maps))
    poses = pred.predict(sample.image, sample.camera)
    assert sorted(p.category for p in poses) == sorted(CATS)
    for gt in sample.objects:
        (p,) = [p for p in poses if p.category == gt.category]
        assert p.scale_source == "none"
        np.testing.assert_allclose(p.dims, gt.relative_dims, atol=1e-5)
        # the detected keypoints are the GT projections (to float32 precision)
        np.testing.assert_allclose(p.keypoints_2d, gt.keypoints_2d, atol=2e-3)
        rot_err = np.degrees(Rotation.from_matrix(p.rotation_cv.T @ gt.rotation_cv).magnitude())
        assert rot_err < 0.1, (gt.category, rot_err)
        t_metric = p.translation_cv * gt.scale[1]
        rel = np.linalg.norm(t_metric - gt.translation_cv) / np.linalg.norm(gt.translation_cv)
        assert rel < 1e-3, (gt.category, rel)


def test_perfect_targets_with_object_height_and_lifting(roundtrip):
    sample, cfg, maps = roundtrip
    info = ModelInfo.from_config(cfg)
    pred = Predictor(None, info, decode_cfg=DecodeConfig(dims_mode="lifting"), backend=_MapsBackend(maps))
    gt = sample.objects[1]
    poses = pred.predict(sample.image, sample.camera, object_height=gt.scale[1])
    (p,) = [p for p in poses if p.category == gt.category]
    assert p.scale_source == "object_height"
    np.testing.assert_allclose(p.scale, gt.scale, rtol=1e-3)  # lifted dims, no scale head used
    np.testing.assert_allclose(p.translation_cv, gt.translation_cv, rtol=1e-3)
    np.testing.assert_allclose(p.keypoints_3d_cv, gt.keypoints_3d_cv, atol=2e-3)
