"""The tracking runtime on scripted scenes: oracle head maps (what a perfect network would output,
:mod:`catpose.inference.oracle`) with noise added and objects dropped on chosen frames."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from catpose.config import config_from_dict
from catpose.data.targets import build_targets
from catpose.data.transforms import affine_sample
from catpose.geometry.camera import Camera
from catpose.geometry.image import letterbox_affine
from catpose.inference.model_info import ModelInfo
from catpose.inference.oracle import maps_from_targets
from catpose.inference.predictor import Predictor
from catpose.structures import ObjectAnnotation, Sample
from catpose.tracking import CueConfig
from catpose.tracking.associate import AssociationConfig
from catpose.tracking.tracker import Tracker, TrackerConfig

CATS = ("cup", "shoe")
INPUT = (160, 128)
CAM = Camera(150.0, 150.0, 80.0, 64.0, 160, 128)


def _sample(t: int) -> Sample:
    """Frame t: a cup moving right and a shoe moving left, at constant velocity."""
    specs = [
        ("cup", (20, 30 + 2 * t, 0), (-0.35 + 0.02 * t, 0.05, 2.0), (0.3, 0.35, 0.3)),
        ("shoe", (15, -60, 0), (0.4 - 0.015 * t, 0.0, 2.3), (0.3, 0.3, 0.6)),
    ]
    objs = tuple(
        ObjectAnnotation.from_pose(c, Rotation.from_euler("xyz", e, degrees=True).as_matrix(),
                                   np.array(tr), np.array(s), CAM, object_id=k)
        for k, (c, e, tr, s) in enumerate(specs)
    )
    return Sample(np.zeros((128, 160, 3), np.uint8), CAM, objs, frame_id=t)


class OracleBackend:
    """Head maps of ``self.sample`` (set before each frame), with hps / hp_offset noise (output px)
    and the objects in ``self.drop`` (categories) suppressed."""

    name = "oracle"

    def __init__(self, noise: float = 0.0, seed: int = 0) -> None:
        self.cfg = config_from_dict({"model": {"categories": list(CATS), "input_size": list(INPUT)},
                                     "data": {"symmetry_variants": 1}})
        self.sample: Sample | None = None
        self.drop: set[str] = set()
        self.noise = noise
        self.rng = np.random.default_rng(seed)
        self.calls = 0

    def maps(self) -> dict[str, torch.Tensor]:
        s = self.sample
        objs = tuple(o for o in s.objects if o.category not in self.drop)
        s = Sample(s.image, s.camera, objs, frame_id=s.frame_id)
        A = letterbox_affine(s.camera.size, INPUT)
        maps = maps_from_targets(build_targets(affine_sample(s, A, INPUT), self.cfg))
        if self.noise:
            for k in ("hps", "hp_offset"):
                maps[k] = maps[k] + torch.from_numpy(self.rng.normal(0, self.noise, maps[k].shape)).float()
        return maps

    def __call__(self, x):
        self.calls += 1
        return self.maps()


def _tracker(noise=0.0, **cfg) -> tuple[Tracker, OracleBackend]:
    backend = OracleBackend(noise)
    info = ModelInfo.from_config(backend.cfg)
    pred = Predictor(None, info, backend=backend)
    return Tracker(pred, TrackerConfig(**cfg)), backend


def _run(tracker, backend, frames, drops=None):
    drops = drops or {}
    out = []
    for t in range(frames):
        backend.sample = _sample(t)
        backend.drop = drops.get(t, set())
        out.append(tracker.update(backend.sample.image, CAM))
    return out


def test_two_objects_keep_distinct_ids():
    tracker, backend = _tracker()
    frames = _run(tracker, backend, 10)
    ids = {}
    for t, res in enumerate(frames):
        assert sorted(r.pose.category for r in res) == ["cup", "shoe"]
        for r in res:
            assert isinstance(r.track_id, int)
            ids.setdefault(r.pose.category, set()).add(r.track_id)
            assert r.status == ("born" if t == 0 else "tracked")
    assert ids["cup"] != ids["shoe"] and all(len(v) == 1 for v in ids.values())
    # noise-free: the filtered pose is the ground truth
    gt = _sample(9)
    cup = next(r for r in frames[-1] if r.pose.category == "cup")
    np.testing.assert_allclose(cup.pose.keypoints_2d, gt.objects[0].keypoints_2d, atol=0.6)


def _corner_error(frames, start=3):
    errs = []
    for t, res in enumerate(frames[start:], start):
        gt = _sample(t)
        for r in res:
            g = next(o for o in gt.objects if o.category == r.pose.category)
            errs.append(np.linalg.norm(r.pose.keypoints_2d[1:] - g.keypoints_2d[1:], axis=1).mean())
    return float(np.mean(errs))


def test_kalman_reduces_keypoint_noise():
    kal, b1 = _tracker(noise=0.6, smoothing="kalman")
    raw, b2 = _tracker(noise=0.6, smoothing="none")
    e_kal = _corner_error(_run(kal, b1, 20))
    e_raw = _corner_error(_run(raw, b2, 20))
    assert e_kal < 0.8 * e_raw, (e_kal, e_raw)


def test_redetection_keeps_id_and_loss_gives_new_id():
    tracker, backend = _tracker(association=AssociationConfig(max_missed=3), output_coasting=True)
    frames = _run(tracker, backend, 14, drops={4: {"cup"}, 5: {"cup"}, 9: {"cup"}, 10: {"cup"},
                                                11: {"cup"}, 12: {"cup"}})
    cup = [[r for r in res if r.pose.category == "cup"] for res in frames]
    first = cup[0][0].track_id
    assert [c[0].status for c in cup[4:6]] == ["coasting", "coasting"]
    assert all(c[0].track_id == first for c in cup[:9])
    assert cup[6][0].status == "redetected"
    # dropped 4 frames > max_missed 3: lost, so frame 13 starts a new track
    assert [len(c) for c in cup[9:13]] == [1, 1, 1, 0]
    assert cup[13][0].status == "born" and cup[13][0].track_id != first
    shoe_ids = {r.track_id for res in frames for r in res if r.pose.category == "shoe"}
    assert len(shoe_ids) == 1


def test_reset_restarts_ids():
    tracker, backend = _tracker()
    _run(tracker, backend, 2)
    tracker.reset()
    assert not tracker.live_track_ids
    res = _run(tracker, backend, 1)[0]
    assert sorted(r.track_id for r in res) == [1, 2]


class OracleCueModel:
    """A test double of a cue-conditioned model: the oracle maps plus zero tracking offsets and
    constant log-variances; it records the cues it is given."""

    def __init__(self, backend: OracleBackend, cue_config: CueConfig, logvar: float = 0.0) -> None:
        self.backend = backend
        self.info = ModelInfo.from_config(backend.cfg)
        self.cue_config = cue_config
        self.logvar = logvar
        self.cues: list[torch.Tensor] = []

    def __call__(self, image, cues):
        assert image.shape == (1, 3, INPUT[1], INPUT[0])
        self.cues.append(cues)
        maps = self.backend.maps()
        h, w = maps["hm"].shape[-2:]
        maps["tracking"] = torch.zeros(1, 2, h, w)
        maps["hps_logvar"] = torch.full((1, 16, h, w), self.logvar)
        maps["scale_logvar"] = torch.full((1, 3, h, w), -4.0)
        return maps


@pytest.mark.parametrize("cue_set", ["seed", "centerposetrack"])
def test_cue_model_runs_after_first_frame_with_rendered_cues(cue_set):
    backend = OracleBackend()
    pred = Predictor(None, ModelInfo.from_config(backend.cfg), backend=backend)
    cue_cfg = CueConfig(cue_set=cue_set)
    model = OracleCueModel(backend, cue_cfg)
    tracker = Tracker(pred, TrackerConfig(redetect_every=4), cue_model=model)
    frames = _run(tracker, backend, 9)
    assert [r.source for r in frames[0]] == ["single_frame"] * 2
    assert all(r.source == "cue_model" for res in frames[1:] for r in res)
    assert len(model.cues) == 8
    assert backend.calls == 3  # the single-frame estimator ran at frames 0, 4 and 8 only
    c = model.cues[0]
    assert c.shape == (1, cue_cfg.num_channels, INPUT[1], INPUT[0])
    hm = c[0, 3:4] if cue_set == "centerposetrack" else c[0, :1]
    assert hm.max() > 0.9  # the previous estimates were rendered
    ids = {r.track_id for res in frames for r in res}
    assert ids == {1, 2}  # re-detection frames do not duplicate tracks


def test_reanchor_replaces_cue_detections_by_the_single_frame_ones_on_redetection_frames():
    """reanchor: on re-detection frames (4, 8) the tracks' measurements are the single-frame
    estimator's (same ids, no duplicates); elsewhere the cue model's; off by default."""
    backend = OracleBackend()
    pred = Predictor(None, ModelInfo.from_config(backend.cfg), backend=backend)
    model = OracleCueModel(backend, CueConfig())
    assert TrackerConfig().reanchor == "off" and TrackerConfig(reanchor=True).reanchor == "replace"
    tracker = Tracker(pred, TrackerConfig(redetect_every=4, reanchor=True), cue_model=model)
    frames = _run(tracker, backend, 9)
    for i, res in enumerate(frames):
        want = "single_frame" if i % 4 == 0 else "cue_model"
        assert [r.source for r in res] == [want] * 2, i
    assert {r.track_id for res in frames for r in res} == {1, 2}
    plain = _run(Tracker(pred, TrackerConfig(redetect_every=4), cue_model=OracleCueModel(backend, CueConfig())),
                 backend, 9)
    assert [r.source for r in plain[4]] == ["cue_model"] * 2
    fused = _run(Tracker(pred, TrackerConfig(redetect_every=4, reanchor="fuse"),
                         cue_model=OracleCueModel(backend, CueConfig())), backend, 9)
    assert [r.source for r in fused[4]] == ["cue_model"] * 2
    assert {r.track_id for res in fused for r in res} == {1, 2}
    with pytest.raises(ValueError, match="reanchor: expected 'off', 'replace' or 'fuse'"):
        TrackerConfig(reanchor="average")


def test_fused_reanchor_weighs_cue_and_single_frame_corners_by_inverse_variance():
    from catpose.tracking.tracker import Measurement

    backend = OracleBackend()
    tracker = Tracker(Predictor(None, ModelInfo.from_config(backend.cfg), backend=backend),
                      TrackerConfig(reanchor="fuse"), cue_model=OracleCueModel(backend, CueConfig()))
    a = np.arange(16, dtype=float).reshape(8, 2) + 40.0
    b = a + 8.0
    b[3] = np.nan                                                   # a corner the estimator lacks

    def meas(corners, var, dims, source):
        return Measurement("shoe", None, 0.9, corners, np.full((8, 2), var), np.asarray(dims, float),
                           np.full(3, var), np.zeros(2), 10.0, np.ones(2), None, source)

    cue, single = meas(a, 1.0, [1.0, 1.0, 2.0], "cue_model"), meas(b, 3.0, [2.0, 1.0, 2.0], "single_frame")
    m = tracker._fused(cue, single)
    want = 0.75 * a + 0.25 * b
    want[3] = a[3]                                                  # only the cue model's
    np.testing.assert_allclose(m.corners, want)
    np.testing.assert_allclose(m.corner_var[0], [0.75, 0.75])
    np.testing.assert_allclose(m.dims, [1.25, 1.0, 2.0])
    assert m.source == "cue_model" and np.array_equal(m.offset, np.ones(2))
    np.testing.assert_allclose(m.center, [(np.nanmax(want[:, 0]) + want[:, 0].min()) / 2,
                                          (np.nanmax(want[:, 1]) + want[:, 1].min()) / 2])


def test_cue_model_must_match_the_estimator():
    backend = OracleBackend()
    pred = Predictor(None, ModelInfo.from_config(backend.cfg), backend=backend)
    model = OracleCueModel(backend, CueConfig())
    model.info = ModelInfo((96, 64), CATS, (0.5,) * 3, (0.5,) * 3, model.info.heads)
    with pytest.raises(ValueError, match="input size"):
        Tracker(pred, cue_model=model)
    with pytest.raises(ValueError, match="must implement"):
        Tracker(pred, cue_model=object())


def test_bad_frame_input():
    tracker, _ = _tracker()
    with pytest.raises(ValueError, match="camera is for a 160x128 image but the image is 80x64"):
        tracker.update(np.zeros((64, 80, 3), np.uint8), CAM)
    with pytest.raises(ValueError, match="uint8"):
        tracker.update(np.zeros((128, 160, 3), np.float32), CAM)
    with pytest.raises(ValueError, match="smoothing"):
        TrackerConfig(smoothing="ema")


def test_symmetric_measurement_is_relabelled_to_the_track():
    from catpose.geometry.box import Box, rotation_y
    from catpose.tracking.tracker import Measurement, align_symmetric_measurement

    R = Rotation.from_euler("xyz", (20, 35, 0), degrees=True).as_matrix()
    dims = np.array([0.9, 1.0, 1.1])
    track = CAM.project(Box(R, np.array([0.0, 0.0, 3.0]), dims).keypoints)[1:]
    # the estimator describes the same cup rotated by 90° about its up axis (dims x, z swapped)
    flipped = CAM.project(Box(R @ rotation_y(np.pi / 2), np.array([0.0, 0.0, 3.0]), dims[[2, 1, 0]]).keypoints)[1:]
    assert np.abs(flipped - track).max() > 5
    var = np.arange(16.0).reshape(8, 2) + 1
    m = Measurement("cup", None, 0.9, flipped, var, dims[[2, 1, 0]], np.array([1.0, 2.0, 3.0]),
                    np.zeros(2), 10.0, None, None, "single_frame")
    a = align_symmetric_measurement(m, track + 0.5)
    np.testing.assert_allclose(a.corners, track, atol=1e-9)
    np.testing.assert_allclose(a.dims, dims)
    np.testing.assert_allclose(a.dims_var, [3.0, 2.0, 1.0])
    assert sorted(a.corner_var[:, 0].tolist()) == sorted(var[:, 0].tolist())
    same = align_symmetric_measurement(a, track)
    assert same is a


def test_an_unfiltered_kalman_tracker_reproduces_the_single_frame_poses():
    from catpose.tracking.kalman import KalmanConfig

    loose = KalmanConfig(accel_sigma_px=1e4, init_velocity_sigma_px=1e4, scale_process_var=1e6)
    kal, b1 = _tracker(noise=0.6, kalman=loose)
    raw, b2 = _tracker(noise=0.6, smoothing="none")
    for a, b in zip(_run(kal, b1, 6), _run(raw, b2, 6), strict=True):
        assert [r.track_id for r in a] == [r.track_id for r in b]
        for ra, rb in zip(a, b, strict=True):
            np.testing.assert_allclose(ra.pose.keypoints_2d, rb.pose.keypoints_2d, atol=0.05)
            np.testing.assert_allclose(ra.pose.dims, rb.pose.dims, atol=1e-3)


@pytest.mark.parametrize("smoothing", ["none", "kalman"])
def test_the_corner_spread_decode_option_reaches_the_tracker_measurements(smoothing):
    from catpose.config import DecodeConfig

    def spreads(decode_cfg):
        backend = OracleBackend()
        pred = Predictor(None, ModelInfo.from_config(backend.cfg), decode_cfg=decode_cfg, backend=backend)
        result = _run(Tracker(pred, TrackerConfig(smoothing=smoothing)), backend, 1)[0]
        return {r.pose.category: float(np.linalg.norm(r.pose.keypoints_2d[1:] - r.pose.keypoints_2d[0],
                                                      axis=1).mean()) for r in result}

    base = DecodeConfig()
    plain, wide = spreads(base), spreads(base.replace(corner_spread={"shoe": 1.2}))
    assert set(plain) == set(wide) == {"cup", "shoe"}
    assert wide["shoe"] / plain["shoe"] == pytest.approx(1.2, rel=0.03)
    assert wide["cup"] == pytest.approx(plain["cup"], rel=1e-6)


def test_the_upright_decode_option_reaches_the_tracker_poses():
    """A plane the cup stands on (frame 0): upright cup poses; the tilted shoe keeps its free pose."""
    from catpose.config import DecodeConfig
    from catpose.geometry.camera import cv_to_gl
    from catpose.structures import Plane

    R = Rotation.from_euler("xyz", (200, 30, 0), degrees=True).as_matrix()  # up (+y) toward the camera
    cup = ObjectAnnotation.from_pose("cup", R, np.array([-0.3, 0.05, 2.0]), np.array([0.3, 0.35, 0.3]), CAM,
                                     object_id=0)
    # a shoe tipped 30° off the plane's normal: standing upright it explains its keypoints ~7 px worse
    tipped = R @ Rotation.from_euler("z", 30, degrees=True).as_matrix()
    shoe = ObjectAnnotation.from_pose("shoe", tipped, np.array([0.35, 0.0, 2.3]), np.array([0.3, 0.3, 0.6]), CAM,
                                      object_id=1)
    gt = Sample(np.zeros((128, 160, 3), np.uint8), CAM, (cup, shoe), frame_id=0)
    bottom = cup.translation_cv - 0.5 * cup.scale[1] * cup.rotation_cv[:, 1]
    plane = Plane(cv_to_gl(bottom), cv_to_gl(cup.rotation_cv[:, 1]))

    def poses(**decode):
        backend = OracleBackend(noise=0.3)
        backend.sample = gt
        pred = Predictor(None, ModelInfo.from_config(backend.cfg), decode_cfg=DecodeConfig(**decode), backend=backend)
        return {r.pose.category: r.pose for r in Tracker(pred, TrackerConfig()).update(gt.image, CAM, plane=plane)}

    free, up, forced = poses(), poses(upright=True), poses(upright=True, upright_tolerance=1e9)
    assert abs(float(up["cup"].rotation_cv[:, 1] @ cup.rotation_cv[:, 1])) == pytest.approx(1.0, abs=1e-9)
    assert abs(float(free["cup"].rotation_cv[:, 1] @ cup.rotation_cv[:, 1])) < 1.0 - 1e-9
    np.testing.assert_allclose(up["shoe"].keypoints_3d_cv, free["shoe"].keypoints_3d_cv)  # too tilted: free
    assert np.abs(forced["shoe"].keypoints_3d_cv - free["shoe"].keypoints_3d_cv).max() > 1e-3


def test_upright_hold_changes_a_tracks_choice_only_after_consecutive_frames():
    from types import SimpleNamespace

    def choices(hold, decisions):
        tracker = Tracker(Predictor(None, ModelInfo.from_config(OracleBackend().cfg), backend=OracleBackend()),
                          TrackerConfig(upright_hold=hold))
        tr = SimpleNamespace(upright=None, upright_streak=0)
        return [tracker._hold_upright(tr, d) for d in decisions]

    seq = [True, False, False, True, False, False, False, True, True]
    assert choices(1, seq) == seq
    assert choices(3, seq) == [True, True, True, True, True, True, False, False, False]
    assert choices(3, [False, True, True, True]) == [False, False, False, True]
    with pytest.raises(ValueError, match="upright_hold"):
        TrackerConfig(upright_hold=0)


def test_upright_hold_keeps_a_track_standing_through_one_rejected_frame():
    """Frame 1's plane is tilted 30° under the cup: the frame rejects the upright fit, the held track does not."""
    from catpose.config import DecodeConfig
    from catpose.geometry.camera import cv_to_gl
    from catpose.structures import Plane

    R = Rotation.from_euler("xyz", (200, 30, 0), degrees=True).as_matrix()
    cup = ObjectAnnotation.from_pose("cup", R, np.array([-0.3, 0.05, 2.0]), np.array([0.3, 0.35, 0.3]), CAM,
                                     object_id=0)
    gt = Sample(np.zeros((128, 160, 3), np.uint8), CAM, (cup,), frame_id=0)
    bottom = cup.translation_cv - 0.5 * cup.scale[1] * cup.rotation_cv[:, 1]
    tilted = Rotation.from_rotvec(np.radians(30) * cup.rotation_cv[:, 0]).as_matrix() @ cup.rotation_cv[:, 1]
    planes = [Plane(cv_to_gl(bottom), cv_to_gl(n)) for n in (cup.rotation_cv[:, 1], tilted)]

    def second_up_axis(hold):
        backend = OracleBackend(noise=0.3)
        backend.sample = gt
        pred = Predictor(None, ModelInfo.from_config(backend.cfg), decode_cfg=DecodeConfig(upright=True),
                         backend=backend)
        tracker = Tracker(pred, TrackerConfig(upright_hold=hold))
        out = [tracker.update(gt.image, CAM, plane=p) for p in planes]
        assert [len(o) for o in out] == [1, 1]
        return out[1][0].pose.rotation_cv[:, 1]

    assert abs(float(second_up_axis(3) @ tilted)) == pytest.approx(1.0, abs=1e-9)  # held: stands on it
    assert abs(float(second_up_axis(1) @ tilted)) < 0.99  # decided by the frame: free


def _orbit_frame(k: int):
    """Frame k of a camera orbiting a cup that stands still on the floor (world y up, metres):
    (Sample with the cup, T_world_from_cam of the Objectron camera frame, ground plane)."""
    from catpose.geometry.camera import M_CV_TO_GL, cv_to_gl
    from catpose.structures import Plane

    az = np.radians(3.0 * k)
    pos = np.array([2.0 * np.sin(az), 0.9, -2.0 * np.cos(az)])
    f = -pos / np.linalg.norm(pos)  # looking at the origin
    r = np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    R_w_cv = np.stack([r, np.cross(f, r), f], axis=1)  # columns: x right, y down, z forward
    R_obj = Rotation.from_euler("y", 25, degrees=True).as_matrix()
    scale = np.array([0.3, 0.35, 0.3])
    R_c, t_c = R_w_cv.T @ R_obj, R_w_cv.T @ (np.array([0.0, 0.175, 0.0]) - pos)
    cup = ObjectAnnotation.from_pose("cup", R_c, t_c, scale, CAM, object_id=0)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R_w_cv @ M_CV_TO_GL, pos
    plane = Plane(cv_to_gl(R_w_cv.T @ (np.zeros(3) - pos)), cv_to_gl(R_w_cv.T @ np.array([0.0, 1.0, 0.0])))
    return Sample(np.zeros((128, 160, 3), np.uint8), CAM, (cup,), frame_id=k), T, plane


def test_world_smoothing_averages_a_static_object_seen_from_a_moving_camera():
    """Noisy keypoints, an orbiting camera: the world-fused box is nearer the truth than the
    single-frame and the Kalman poses; without camera poses it is the Kalman tracker."""
    def run(smoothing, with_poses=True, frames=24):
        backend = OracleBackend(noise=0.5, seed=1)
        pred = Predictor(None, ModelInfo.from_config(backend.cfg), backend=backend)
        tracker = Tracker(pred, TrackerConfig(smoothing=smoothing))
        errors, outputs = [], []
        for k in range(frames):
            backend.sample, T, plane = _orbit_frame(k)
            out = tracker.update(backend.sample.image, CAM, plane=plane, T_world_from_cam=T if with_poses else None)
            assert [t.pose.category for t in out] == ["cup"] and out[0].track_id == 1
            outputs.append(out[0].pose)
            if k >= 4:
                errors.append(np.linalg.norm(out[0].pose.translation_cv - backend.sample.objects[0].translation_cv))
        return float(np.mean(errors)), outputs

    e_world, world = run("world")
    e_none, _ = run("none")
    e_kalman, kalman = run("kalman")
    assert e_world < 0.4 * e_none and e_world < 0.6 * e_kalman, (e_world, e_none, e_kalman)  # measured 0.006 / 0.025 / 0.016 m
    assert all(p.scale_source == "ground_plane" for p in world)
    np.testing.assert_allclose(world[-1].dims, world[-1].scale / world[-1].scale[1])
    _, no_poses = run("world", with_poses=False, frames=6)
    for a, b in zip(no_poses, kalman[:6], strict=True):
        np.testing.assert_allclose(a.keypoints_3d_cv, b.keypoints_3d_cv)
    with pytest.raises(ValueError, match="smoothing"):
        TrackerConfig(smoothing="average")
    backend = OracleBackend()
    backend.sample, T, plane = _orbit_frame(0)
    tracker = Tracker(Predictor(None, ModelInfo.from_config(backend.cfg), backend=backend), TrackerConfig())
    with pytest.raises(ValueError, match=r"T_world_from_cam: its \(3, 3\) block is not a rotation"):
        tracker.update(backend.sample.image, CAM, plane=plane, T_world_from_cam=np.diag([2.0, 2.0, 2.0, 1.0]))
