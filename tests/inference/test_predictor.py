"""Predictor end to end on a tiny random-init model, and its errors on bad input."""

from __future__ import annotations

import numpy as np
import pytest

from catpose.config import DecodeConfig
from catpose.geometry.camera import Camera
from catpose.inference.predictor import STAGES, Predictor, output_to_image
from catpose.structures import ObjectPose, Plane
from tests.inference.helpers import tiny_config

CAM = Camera(150.0, 150.0, 80.0, 60.0, 160, 120)
IMG = np.random.default_rng(0).integers(0, 256, (120, 160, 3), dtype=np.uint8)
LOW = DecodeConfig(hm_threshold=0.0, max_objects=4)  # a random net: keep whatever it finds


@pytest.fixture(scope="module")
def predictor(tiny_model):
    model, cfg = tiny_model
    return Predictor(model, cfg, decode_cfg=LOW)


def test_predict_returns_object_poses(predictor):
    poses, times = predictor.predict_timed(IMG, CAM)
    assert set(times) == set(STAGES) and all(v >= 0 for v in times.values())
    assert 1 <= len(poses) <= 4
    for p in poses:
        assert isinstance(p, ObjectPose)
        assert p.category in ("cup", "shoe") and 0 <= p.score <= 1
        assert p.rotation_cv.shape == (3, 3) and p.translation_cv.shape == (3,)
        np.testing.assert_allclose(p.rotation_cv @ p.rotation_cv.T, np.eye(3), atol=1e-9)
        assert p.keypoints_2d.shape == (9, 2) and p.keypoints_3d_cv.shape == (9, 3)
        assert p.translation_cv[2] > 0 and p.frame == "opencv_camera" and p.scale_source == "none"
        assert p.dims[1] == pytest.approx(1.0)
        np.testing.assert_allclose(CAM.project(p.keypoints_3d_cv), p.keypoints_2d)
    assert [p.score for p in poses] == sorted((p.score for p in poses), reverse=True)


def test_predict_metric_scale_sources(predictor):
    rel = predictor.predict(IMG, CAM)
    metric = predictor.predict(IMG, CAM, object_height=0.2)
    assert all(p.scale_source == "object_height" for p in metric)
    np.testing.assert_allclose(metric[0].translation_cv, rel[0].translation_cv * 0.2)
    np.testing.assert_allclose(metric[0].scale[1], 0.2)
    # a plane 1 m below the camera (Objectron frame: portrait +x points down the rows)
    plane = Plane([1.0, 0.0, -2.0], [-1.0, 0.0, 0.0])
    on_plane = predictor.predict(IMG, CAM, plane=plane)
    assert {p.scale_source for p in on_plane} <= {"ground_plane", "none"}


def test_a_degenerate_box_is_dropped_not_reported(predictor, monkeypatch):
    import catpose.inference.predictor as module

    n = len(predictor.predict(IMG, CAM))
    monkeypatch.setattr(module, "metric_scale", lambda kp, h=None, plane=None: (0.0, "object_height"))
    assert n >= 1 and predictor.predict(IMG, CAM) == []  # scale 0 everywhere: no box is written


def test_from_checkpoint_matches_in_memory_model(predictor, tiny_checkpoint):
    loaded = Predictor.from_checkpoint(tiny_checkpoint, decode_cfg=LOW)
    a, b = predictor.predict(IMG, CAM), loaded.predict(IMG, CAM)
    assert len(a) == len(b)
    np.testing.assert_allclose(a[0].keypoints_2d, b[0].keypoints_2d, atol=1e-6)


@pytest.mark.parametrize(
    ("image", "match"),
    [
        ("image.png", "must be a numpy array"),
        (IMG[..., 0], r"shape \(H, W, 3\)"),
        (np.zeros((120, 160, 4), np.uint8), r"shape \(H, W, 3\)"),
        (IMG.astype(np.float32) / 255, "must be uint8"),
    ],
)
def test_bad_image_is_a_clear_error(predictor, image, match):
    with pytest.raises(ValueError, match=match):
        predictor.predict(image, CAM)


def test_missing_or_wrong_camera_is_a_clear_error(predictor):
    with pytest.raises(ValueError, match="camera intrinsics are required"):
        predictor.predict(IMG, None)
    with pytest.raises(ValueError, match="must be a catpose.geometry.Camera"):
        predictor.predict(IMG, (150, 150, 80, 60))
    with pytest.raises(ValueError, match=r"camera is for a 320x240 image but the image is 160x120"):
        predictor.predict(IMG, CAM.resized(320, 240))
    with pytest.raises(ValueError, match="object_height must be a positive"):
        predictor.predict(IMG, CAM, object_height=0)


def test_corrupt_or_missing_checkpoint_is_a_clear_error(tmp_path, tiny_checkpoint):
    with pytest.raises(FileNotFoundError, match="no such checkpoint"):
        Predictor.from_checkpoint(tmp_path / "missing.pt")
    bad = tmp_path / "corrupt.pt"
    bad.write_bytes(tiny_checkpoint.read_bytes()[:5000])
    with pytest.raises(ValueError, match="corrupt.pt: not a readable"):
        Predictor.from_checkpoint(bad)
    text = tmp_path / "notes.pt"
    text.write_text("hello")
    with pytest.raises(ValueError, match="notes.pt"):
        Predictor.from_checkpoint(text)
    with pytest.raises(ValueError, match="unknown backend 'tensorrt'"):
        Predictor.from_checkpoint(tiny_checkpoint, backend="tensorrt")


def test_missing_heads_heatmap_strategy_error_and_lifting_fallback():
    from catpose.models.centerpose import build_model

    cfg = tiny_config(heads=["hm", "wh", "reg", "hps"])
    model = build_model(cfg.model).eval()
    with pytest.raises(ValueError, match="needs the corner heatmap head 'hm_hp'"):
        Predictor(model, cfg)
    pred = Predictor(model, cfg, decode_cfg=LOW.replace(strategy="displacement"))
    assert pred.decode_cfg.dims_mode == "lifting"  # no 'scale' head
    for p in pred.predict(IMG, CAM):
        assert p.dims[1] == pytest.approx(1.0)


def test_output_to_image_inverts_the_letterbox():
    from catpose.geometry.image import apply_affine, letterbox_affine

    A = letterbox_affine((160, 120), (96, 64))
    pts = np.array([[0.0, 0.0], [160.0, 120.0], [33.3, 71.0]])
    out = apply_affine(A, pts) / 4
    np.testing.assert_allclose(output_to_image(out, A, 4), pts, atol=1e-9)


def test_preprocess_equals_the_evaluation_mode_training_input(predictor, tiny_model):
    """The predictor's input is exactly what training's dataset gives without augmentation."""
    from catpose.data.fixtures import make_fixture_samples
    from catpose.engine.training_data import TrainingDataset

    sample = make_fixture_samples(1, 1, size=(CAM.width, CAM.height))[0]
    prep = predictor.preprocess(sample.image, sample.camera)
    ref = TrainingDataset([sample], tiny_model[1], train=False)[0]["image"]
    assert prep.x.shape == (1, 3, 64, 96) and prep.x.dtype == np.float32
    np.testing.assert_array_equal(prep.x[0], ref.numpy())


def test_mug_subclass_is_reported_as_cup():
    import torch

    from catpose.inference.model_info import ModelInfo
    from catpose.models.centerpose import build_model

    torch.manual_seed(1)
    cfg = tiny_config(categories=("cup", "mug", "shoe"))
    info = ModelInfo.from_config(cfg)
    assert info.channel_groups == (0, 0, 1)
    assert ModelInfo.from_config(tiny_config()).channel_groups is None
    model = build_model(cfg.model).eval()
    with torch.no_grad():  # make the mug channel win everywhere
        last = model.heads["hm"].body[-1]
        last.weight.zero_()
        last.bias[:] = torch.tensor([-4.0, 4.0, -8.0])
    poses = Predictor(model, cfg, decode_cfg=LOW).predict(IMG, CAM)
    assert poses and all(p.category == "cup" and p.subclass == "mug" for p in poses)
    assert poses[0].to_json()["subclass"] == "mug"


def test_predictor_decodes_with_the_config_decode_section():
    import dataclasses

    from catpose.config import config_from_dict
    from catpose.models import build_model

    cfg = config_from_dict({"model": {"backbone": "resnet18", "max_stride": 16, "deform": False,
                                      "gru": False, "input_size": [64, 64], "head_conv": 32}},
                           ["decode.hm_threshold=0.05", "decode.strategy=heatmap"])
    pred = Predictor(build_model(cfg.model), cfg)
    assert pred.decode_cfg == cfg.decode
    given = DecodeConfig(strategy="displacement")
    assert Predictor(build_model(cfg.model), cfg, decode_cfg=given).decode_cfg == given
    assert Predictor(build_model(cfg.model), cfg.model).decode_cfg == DecodeConfig()
    assert dataclasses.replace(cfg, decode=given).decode.strategy == "displacement"


def test_decode_yaml_beside_a_checkpoint_overrides_its_decode_section(tmp_path, tiny_checkpoint):
    import shutil

    from catpose.zoo import resolve_weights

    ckpt = shutil.copy(tiny_checkpoint, tmp_path / "best.pt")
    saved = Predictor.from_checkpoint(ckpt).decode_cfg
    (tmp_path / "decode.yaml").write_text("# chosen on val\ncross_category_nms: true\nhm_threshold: 0.2\n")
    got = Predictor.from_checkpoint(ckpt).decode_cfg
    assert got == saved.replace(cross_category_nms=True, hm_threshold=0.2)
    # command-line style overrides still win
    assert Predictor.from_checkpoint(ckpt, decode_cfg={"hm_threshold": 0.5}).decode_cfg.hm_threshold == 0.5
    (tmp_path / "decode.yaml").write_text("cross_nms: true\n")
    with pytest.raises(ValueError, match=r"decode\.yaml: DecodeConfig: unknown option 'cross_nms'"):
        Predictor.from_checkpoint(ckpt)
    (tmp_path / "decode.yaml").write_text("- a list\n")
    with pytest.raises(ValueError, match=r"decode\.yaml: expected a mapping"):
        Predictor.from_checkpoint(ckpt)
    # the bundled default ships the option chosen on its validation split
    assert (resolve_weights("default").parent / "decode.yaml").is_file()
    assert Predictor.pretrained().decode_cfg.cross_category_nms


def test_flip_test_runs_the_mirror_and_averages(tiny_model):
    """decode.flip_test: two network passes (the input and its mirror), their maps averaged."""
    import dataclasses

    import torch

    from catpose.inference.flip import flip_average, mirror_input

    model, cfg = tiny_model
    flip = Predictor(model, cfg, decode_cfg=dataclasses.replace(LOW, flip_test=True))
    calls = []
    backend = flip.backend
    flip.backend = lambda x: calls.append(x.copy()) or backend(x)
    poses = flip.predict(IMG, CAM)
    assert len(calls) == 2 and np.array_equal(calls[1], calls[0][..., ::-1])
    assert all(isinstance(p, ObjectPose) for p in poses)
    x = flip.preprocess(IMG, CAM).x
    want = flip_average(backend(x), backend(mirror_input(x)))
    got = flip.network_outputs(x)
    for k in want:
        torch.testing.assert_close(got[k], want[k])
    with pytest.raises(ValueError, match="flip_test: expected true or false"):
        DecodeConfig(flip_test="yes")


def test_predict_shared_equals_each_predictors_own_predict_from_one_pass(tiny_model):
    """Decoding variants of one network pass (``catpose val --strategy all``): each result is that predictor's own
    ``predict``, and the backend runs once per image (twice with the flip test), not once per predictor."""
    from catpose.inference.predictor import TorchBackend, predict_shared

    model, cfg = tiny_model

    class Counting(TorchBackend):
        calls = 0

        def __call__(self, x):
            Counting.calls += 1
            return super().__call__(x)

    for flip in (False, True):
        backend = Counting(model)
        variants = [LOW.replace(strategy=s, flip_test=flip) for s in ("disp_heatmap", "displacement", "sampling")]
        variants.append(variants[0].replace(dims_mode="lifting", hm_threshold=0.2))
        preds = [Predictor(None, cfg, decode_cfg=d, backend=backend) for d in variants]
        plane = Plane(center_gl=np.array([0.0, -0.5, -2.0]), normal_gl=np.array([0.0, 1.0, 0.0]))
        for pl in (None, plane):
            Counting.calls = 0
            shared = predict_shared(preds, IMG, CAM, plane=pl)
            assert Counting.calls == (2 if flip else 1)
            own = [p.predict(IMG, CAM, plane=pl) for p in preds]
            assert len(shared) == len(own) == 4
            for a, b in zip(shared, own, strict=True):
                assert len(a) == len(b)
                for pa, pb in zip(a, b, strict=True):
                    assert pa.category == pb.category and pa.score == pb.score
                    np.testing.assert_array_equal(pa.keypoints_2d, pb.keypoints_2d)
                    np.testing.assert_array_equal(pa.translation_cv, pb.translation_cv)
    other = Predictor(None, cfg, decode_cfg=LOW.replace(flip_test=True), backend=preds[0].backend)
    with pytest.raises(ValueError, match="another network pass"):
        predict_shared([Predictor(None, cfg, decode_cfg=LOW, backend=preds[0].backend), other], IMG, CAM)
    with pytest.raises(ValueError, match="another network pass"):  # another backend
        predict_shared([preds[0], Predictor(model, cfg, decode_cfg=LOW.replace(flip_test=True))], IMG, CAM)
    with pytest.raises(ValueError, match="no predictors"):
        predict_shared([], IMG, CAM)


def test_predict_and_score_variants_refuses_uneven_variants(frames):
    from catpose.evaluation import ObjectronEvaluator
    from catpose.evaluation.scoring import predict_and_score_variants

    with pytest.raises(ValueError, match="returned 2 pose lists for 1 variants"):
        predict_and_score_variants(lambda i, c, p: [[], []], frames[:1], [ObjectronEvaluator()])
    with pytest.raises(ValueError, match="returned 1 pose lists for 2 variants"):
        predict_and_score_variants(lambda i, c, p: [[]], frames[:1], [ObjectronEvaluator(), ObjectronEvaluator()])
    with pytest.raises(ValueError, match="no evaluators"):
        predict_and_score_variants(lambda i, c, p: [], frames[:1], [])
    runs = predict_and_score_variants(lambda i, c, p: [[], []], frames[:2], [ObjectronEvaluator(), ObjectronEvaluator()])
    assert len(runs) == 2 and all(r.num_detections == 0 and len(r.gt) == 2 for r in runs)
