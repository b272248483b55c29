"""``decode.zoom_fill``: small detections decoded again from a zoomed crop (Predictor.zoom_refine)."""

from __future__ import annotations

import numpy as np
import pytest

from catpose.config import DecodeConfig
from catpose.geometry.camera import Camera
from catpose.inference.model_info import ModelInfo
from catpose.inference.predictor import Predictor, zoom_affine
from tests.inference.helpers import empty_maps, put_object

INFO = ModelInfo(input_size=(128, 96), categories=("cup", "shoe"), mean=(0.5, 0.5, 0.5), std=(0.5, 0.5, 0.5),
                 heads=("hm", "hps", "reg", "scale"))
W, H = 320, 240  # the image; letterbox scale 0.4
CAM = Camera(300.0, 300.0, W / 2, H / 2, W, H)
#: One colour per keypoint: the centre (white), then corners 1..8.
COLOURS = np.array([[255, 255, 255], [255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 0], [255, 0, 255],
                    [0, 255, 255], [255, 128, 0], [128, 0, 255]], dtype=np.float64)
DOT = 4  # half-size of a painted keypoint, image px


class DotBackend:
    """A 'network' that reads painted keypoints off its input: each of the 9 colours' pixels (within a
    tolerance) give one keypoint, their centroid in output px; one ``cup`` detection with the corners as
    displacements, rounded to ``quantum`` output px when given (a network's finite precision)."""

    name = "dots"

    def __init__(self, quantum: float | None = None) -> None:
        self.quantum = quantum
        self.inputs: list[np.ndarray] = []

    def __call__(self, x: np.ndarray):
        self.inputs.append(x)
        img = (x[0].transpose(1, 2, 0) * 0.5 + 0.5) * 255.0
        pts = []
        for c in COLOURS:
            ys, xs = np.nonzero(np.abs(img - c).max(axis=2) < 40)
            if len(xs) == 0:
                return empty_maps(2, 24, 32, heads=INFO.heads)
            pts.append([(xs.mean() + 0.5) / 4.0, (ys.mean() + 0.5) / 4.0])  # pixel centres → output px
        pts = np.array(pts)
        maps = empty_maps(2, 24, 32, heads=INFO.heads)
        ci = np.floor(pts[0]).astype(int)
        rel = pts[1:] - ci
        if self.quantum is not None:
            rel = np.round(rel / self.quantum) * self.quantum
        put_object(maps, int(ci[0]), int(ci[1]), 0.9, rel, reg=tuple(pts[0] - ci), dims=(0.8, 1.0, 0.6))
        return maps


def painted(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A black W x H image with keypoint ``k`` of ``points`` (9, 2) painted in ``COLOURS[k]``, and the
    painted keypoints (9, 2): a dot of pixels around index ``round(p)`` is centred at ``round(p) + 0.5``."""
    img = np.zeros((H, W, 3), np.uint8)
    idx = np.round(points).astype(int)
    for (x, y), c in zip(idx, COLOURS, strict=True):
        img[y - DOT:y + DOT + 1, x - DOT:x + DOT + 1] = c
    return img, idx + 0.5


def object_points(centre=(150.0, 110.0), half=(24.0, 20.0)) -> np.ndarray:
    """(9, 2): a centre and 8 corners spread inside a box of ``half`` around it, 10+ px apart."""
    cx, cy = centre
    hx, hy = half
    offsets = np.array([[-1, -1], [-1, 1], [1, -1], [1, 1], [-0.45, -0.55], [-0.45, 0.45], [0.55, -0.45],
                        [0.45, 0.55]])
    return np.vstack([[cx, cy], np.c_[cx + offsets[:, 0] * hx, cy + offsets[:, 1] * hy]])


def predictor(zoom: float, backend: DotBackend) -> Predictor:
    cfg = DecodeConfig(strategy="displacement", hm_threshold=0.3, zoom_fill=zoom, zoom_max=3.0, zoom_min=1.25)
    return Predictor(None, INFO, decode_cfg=cfg, backend=backend)


def detect(pred: Predictor, image: np.ndarray):
    prep = pred.preprocess(image, CAM)
    dets, corrs = pred.decode_outputs(pred.network_outputs(prep.x), prep.affine)
    return dets, corrs, pred.zoom_refine(image, dets, corrs, prep.affine)


def test_zoom_affine_centres_and_scales_the_crop():
    cfg = DecodeConfig(zoom_fill=0.5, zoom_max=3.0, zoom_min=1.25)
    k0 = 0.4
    corners = object_points((100.0, 80.0), (20.0, 10.0))[1:]  # 40 x 20 px: span 40 * 0.4 / 128 = 0.125
    A = zoom_affine(corners, (W, H), (128, 96), cfg)
    assert A[0, 0] == pytest.approx(k0 * 3.0) and A[1, 1] == pytest.approx(k0 * 3.0)  # 0.5 / 0.125 = 4 > zoom_max
    np.testing.assert_allclose(A @ [100.0, 80.0, 1.0], [64.0, 48.0])  # the box centre → the input centre
    A2 = zoom_affine(corners, (W, H), (128, 96), cfg.replace(zoom_fill=0.3))  # gain 0.3 / 0.125 = 2.4
    assert A2[0, 0] == pytest.approx(k0 * 2.4)
    big = object_points((160.0, 120.0), (100.0, 60.0))[1:]  # span 0.5: gain 1 < zoom_min
    assert zoom_affine(big, (W, H), (128, 96), cfg) is None
    assert zoom_affine(np.full((8, 2), np.nan), (W, H), (128, 96), cfg) is None
    # zoom_max_scale: at most that many input px per image px (here 1.0 / 0.4 = 2.5 > 2.4: no effect; 0.8: 2.0)
    assert zoom_affine(corners, (W, H), (128, 96), cfg.replace(zoom_fill=0.3, zoom_max_scale=1.0))[0, 0] == \
        pytest.approx(k0 * 2.4)
    assert zoom_affine(corners, (W, H), (128, 96), cfg.replace(zoom_max_scale=0.8))[0, 0] == pytest.approx(0.8)
    assert zoom_affine(corners, (W, H), (128, 96), cfg.replace(zoom_max_scale=0.45)) is None  # gain 1.125
    small = corners / 3.0  # a 107 x 80 image: letterbox scale 1.2, already beyond 1.0
    assert zoom_affine(small, (107, 80), (128, 96), cfg.replace(zoom_max_scale=1.0)) is None
    assert zoom_affine(small, (107, 80), (128, 96), cfg) is not None
    with pytest.raises(ValueError, match="zoom_max_scale"):
        DecodeConfig(zoom_max_scale=-1.0)
    with pytest.raises(ValueError, match="zoom_fill"):
        DecodeConfig(zoom_fill=1.5)
    with pytest.raises(ValueError, match="zoom_max"):
        DecodeConfig(zoom_max=0.5)


def test_zoom_refine_maps_the_crop_back_to_image_pixels():
    """An exact 'network': the crop's corners, mapped back, are the painted ones, as the letterboxed
    pass's are; the crop is a second network pass at the zoomed scale; scores and classes stay."""
    image, truth = painted(object_points())
    backend = DotBackend()
    dets, corrs, (zdets, zcorrs) = detect(predictor(0.5, backend), image)
    assert len(backend.inputs) == 2 and len(zdets) == len(dets) == 1
    np.testing.assert_array_equal(zdets.scores, dets.scores)
    np.testing.assert_array_equal(zdets.categories, dets.categories)
    np.testing.assert_allclose(corrs[0].keypoints_2d, truth[1:], atol=1.5)
    np.testing.assert_allclose(zcorrs[0].keypoints_2d, truth[1:], atol=0.5)


def test_zoom_refine_gains_the_crops_precision():
    """With corners known to a whole output pixel (4 input px), the zoomed crop's are nearer the truth."""
    rng = np.random.default_rng(0)
    errs = {False: [], True: []}
    for _ in range(6):
        image, truth = painted(object_points(tuple(rng.uniform([110, 90], [210, 150])), (24.0, 20.0)))
        _, corrs, (_, zcorrs) = detect(predictor(0.5, DotBackend(quantum=1.0)), image)
        errs[False].append(np.abs(corrs[0].keypoints_2d - truth[1:]).mean())
        errs[True].append(np.abs(zcorrs[0].keypoints_2d - truth[1:]).mean())
    assert np.mean(errs[True]) < 0.6 * np.mean(errs[False])


def test_zoom_refine_off_large_or_unmatched_keeps_the_detection():
    image, _ = painted(object_points())
    for zoom in (0.0, 0.05):  # off; on, but the detection already spans more than 0.05 / 1.25
        backend = DotBackend()
        dets, corrs, (zdets, zcorrs) = detect(predictor(zoom, backend), image)
        assert len(backend.inputs) == 1 and zdets is dets and zcorrs == corrs
    # the crop finds nothing (a backend that sees the object only at the letterbox scale)
    class FirstPassOnly(DotBackend):
        def __call__(self, x):
            maps = super().__call__(x)
            return maps if len(self.inputs) == 1 else empty_maps(2, 24, 32, heads=INFO.heads)

    backend = FirstPassOnly()
    dets, corrs, (zdets, zcorrs) = detect(predictor(0.5, backend), image)
    assert len(backend.inputs) == 2
    np.testing.assert_array_equal(zcorrs[0].keypoints_2d, corrs[0].keypoints_2d)
    np.testing.assert_array_equal(zdets.dims, dets.dims)


def test_predict_with_zoom_times_the_stage():
    poses, times = predictor(0.5, DotBackend()).predict_timed(painted(object_points())[0], CAM)
    assert len(poses) == 1 and times["zoom"] > 0


def test_zoom_refine_moves_the_centre_to_the_crops():
    """The refined detection's sub-pixel centre is the crop's, in the letterboxed pass's output px."""
    from catpose.inference.predictor import image_to_output, output_to_image

    image, truth = painted(object_points((151.0, 109.0)))
    pred = predictor(0.5, DotBackend())
    prep = pred.preprocess(image, CAM)
    dets, corrs, (zdets, _) = detect(pred, image)
    np.testing.assert_allclose(output_to_image(zdets.centers[0], prep.affine, 4), truth[0], atol=0.5)
    np.testing.assert_allclose(image_to_output(output_to_image(dets.centers, prep.affine, 4), prep.affine, 4),
                               dets.centers)


def test_the_tracker_measures_single_frame_detections_from_the_crop():
    """With smoothing off the tracker's pose of a detection is the predictor's own, crop included."""
    from catpose.tracking.tracker import Tracker, TrackerConfig

    image, _ = painted(object_points())
    got = {}
    for zoom in (0.0, 0.5):
        pred = predictor(zoom, DotBackend(quantum=1.0))
        (want,) = pred.predict(image, CAM)
        backend = pred.backend
        (tracked,) = Tracker(pred, TrackerConfig(smoothing="none")).update(image, CAM)
        assert len(backend.inputs) == (2 if zoom == 0 else 4)  # predict, then the tracker: each 1 + 1 crop
        np.testing.assert_allclose(tracked.pose.keypoints_2d, want.keypoints_2d, atol=1e-6)
        assert tracked.pose.score == want.score
        got[zoom] = want.keypoints_2d
    assert np.abs(got[0.5] - got[0.0]).max() > 0.5  # the crop changed the corners


def test_zoom_class_fill_sets_the_crop_per_class():
    """``zoom_class_fill``: a class's own fill (0 = no crop), its category's for a sub-class, else the global."""
    image, _ = painted(object_points())
    for table, crops in (({}, True), ({"cup": 0.0}, False), ({"shoe": 0.0}, True), ({"mug": 0.0}, True)):
        backend = DotBackend()
        pred = Predictor(None, INFO, backend=backend, decode_cfg=DecodeConfig(
            strategy="displacement", zoom_fill=0.5, zoom_class_fill=table))
        detect(pred, image)
        assert len(backend.inputs) == (2 if crops else 1), table
    backend = DotBackend()  # the global option off, one class on
    pred = Predictor(None, INFO, backend=backend, decode_cfg=DecodeConfig(strategy="displacement",
                                                                          zoom_class_fill={"cup": 0.5}))
    assert pred.zoom_fill(0) == 0.5 and pred.zoom_fill(1) == 0.0
    detect(pred, image)
    assert len(backend.inputs) == 2
    mug = ModelInfo(input_size=(128, 96), categories=("mug", "shoe"), mean=(0.5,) * 3, std=(0.5,) * 3,
                    heads=INFO.heads)
    assert Predictor(None, mug, backend=backend, decode_cfg=DecodeConfig(
        strategy="displacement", zoom_fill=0.4, zoom_class_fill={"cup": 0.0})).zoom_fill(0) == 0.0  # its category's
    with pytest.raises(ValueError, match="zoom_class_fill: unknown class 'chiar'"):
        DecodeConfig(zoom_class_fill={"chiar": 0.0})
    with pytest.raises(ValueError, match=r"zoom_class_fill.cup: expected a value in \[0.0, 1.0\]"):
        DecodeConfig(zoom_class_fill={"cup": 2.0})


def test_predict_shared_with_a_zooming_predictor_equals_its_own_predict():
    from catpose.inference.predictor import predict_shared

    image, _ = painted(object_points())
    backend = DotBackend(quantum=1.0)
    preds = [predictor(z, backend) for z in (0.0, 0.5)]
    shared = predict_shared(preds, image, CAM)
    assert len(backend.inputs) == 2  # one pass for both, plus the zooming predictor's crop
    for p, got in zip(preds, shared, strict=True):
        (want,) = p.predict(image, CAM)
        np.testing.assert_array_equal(got[0].keypoints_2d, want.keypoints_2d)
    assert np.abs(shared[0][0].keypoints_2d - shared[1][0].keypoints_2d).max() > 0.5


def test_zoom_flip_false_runs_each_crop_once():
    """With the flip test on, a crop costs two passes (the crop and its mirror), one with ``zoom_flip: false``."""
    from catpose.inference.flip import mirror_input

    image, _ = painted(object_points())
    for zoom_flip, calls in ((True, 4), (False, 3)):
        backend = DotBackend()
        cfg = DecodeConfig(strategy="displacement", zoom_fill=0.5, flip_test=True, zoom_flip=zoom_flip)
        Predictor(None, INFO, decode_cfg=cfg, backend=backend).predict(image, CAM)
        assert len(backend.inputs) == calls  # the letterboxed input and its mirror, then the crop (and its mirror)
        assert np.array_equal(backend.inputs[1], mirror_input(backend.inputs[0]))
        assert np.array_equal(backend.inputs[-1], mirror_input(backend.inputs[-2])) == zoom_flip
    with pytest.raises(ValueError, match="zoom_flip: expected true or false"):
        DecodeConfig(zoom_flip="no")
