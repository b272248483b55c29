"""The tracking runtime: frames in, poses with integer track ids out.

Per frame (:meth:`Tracker.update`):

1. **Estimate.** The first frame, every frame without live tracks and every re-detection frame
   run the single-frame estimator (:class:`catpose.inference.Predictor`). With a cue-conditioned
   model (:class:`~catpose.tracking.model.CueModel`) the other frames run it on the image and the
   cues rendered from the previous frame's estimates (:mod:`~catpose.tracking.cues`); on a
   re-detection frame (``redetect_every``) the single-frame detections that no cue-model detection
   explains are added, so new objects are found. Without a cue model every frame is single-frame:
   the runtime is then "single-frame + Kalman", CenterPoseTrack's baseline.
2. **Measure.** Per detection, each corner's displacement keypoint and (when one matches) its
   heatmap keypoint are fused by inverse variance (:func:`~catpose.tracking.kalman.fuse_inverse_variance`),
   with variances from the model's log-variance heads when it has them, else from the object's
   size (``disp_sigma_rel``, ``heatmap_sigma_rel``). The estimator's ``decode.corner_spread``
   factors apply to single-frame measurements only (they were fitted for its maps, not the cue
   network's).
3. **Associate** (:class:`~catpose.tracking.associate.TrackBook`): detection centres (plus the
   model's ``tracking`` offsets when given) against the tracks' Kalman-predicted centres (or their
   previous centres with offsets); birth, loss after ``max_missed`` frames, re-detection.
4. **Filter** (``smoothing="kalman"``): each track's 8 corners go through its
   :class:`~catpose.tracking.kalman.CornerKalman`, its relative dims through
   :class:`~catpose.tracking.kalman.ScaleFusion`; the pose is PnP on the filtered corners with the
   fused dims, then metric scale as the predictor does. ``smoothing="none"`` outputs the
   single-frame estimator's own poses with the same track ids (the comparison baseline).
   ``smoothing="world"`` (the default; with the camera's pose, ``update(..., T_world_from_cam=)``): each
   frame's single-frame pose of a track is carried into the world frame and averaged there with
   the track's earlier ones (:mod:`~catpose.tracking.world`: static objects, a moving camera);
   the output is the averaged box seen from this frame's camera. The corner filter still runs,
   for association, and gives the output of frames without a camera pose or a metric pose.

Example:
    >>> tracker = Tracker("best.pt")                                  # doctest: +SKIP
    >>> for image in frames:                                          # doctest: +SKIP
    ...     for t in tracker.update(image, camera):
    ...         print(t.track_id, t.pose.translation_cv)
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import torch

from catpose.config import DecodeConfig
from catpose.geometry.camera import Camera
from catpose.inference.decode import Detections, decode
from catpose.inference.keypoints import (
    CORNER_IDS,
    match_heatmap_keypoints,
    select_keypoints,
    spread_points,
)
from catpose.inference.pose import cuboid_keypoints, metric_scale, solve_pnp
from catpose.inference.predictor import (
    Predictor,
    check_image,
    decoded_upright,
    output_to_image,
    sanitize_dims,
)
from catpose.structures import SUBCLASSES, SYMMETRIC_CATEGORIES, ObjectPose, Plane, class_category
from catpose.tracking.associate import AssociationConfig, TrackBook
from catpose.tracking.cues import render_cues
from catpose.tracking.kalman import (
    CornerKalman,
    KalmanConfig,
    ScaleFusion,
    corners_size,
    fuse_inverse_variance,
)
from catpose.tracking.model import CueModel, check_cue_model
from catpose.tracking.world import WorldBox, WorldFusionConfig, to_world, world_from_cv

log = logging.getLogger(__name__)

Smoothing = Literal["kalman", "none", "world"]
TrackStatusName = Literal["born", "tracked", "redetected", "coasting"]


@dataclass(frozen=True)
class TrackerConfig:
    """Options of the runtime (association and filter options in their own dataclasses).

    Attributes:
        smoothing: ``"world"`` (default since session 23; the single-frame poses averaged per
            track in the world frame, given each frame's camera pose; ``"kalman"``'s output where
            a frame has no camera pose or a pose is not metric — on the tracking val pools AP
            0.445 → 0.515 and rotation jitter 5.29° → 0.74° over ``"kalman"``, docs/results.md),
            ``"kalman"`` (filtered corners + fused scale → PnP) or ``"none"`` (the single-frame
            poses, with track ids).
        world: options of ``smoothing="world"``.
        association: matching and life cycle.
        kalman: filter noise model and scale fusion.
        disp_sigma_rel: σ of a displacement keypoint without an uncertainty head, as a fraction of
            the object's projected size s (pixels).
        heatmap_sigma_rel: σ of a heatmap keypoint without an uncertainty head (fraction of s).
        sigma_min_px: lower bound of both σ.
        redetect_every: with a cue model, run the single-frame estimator every this many frames to
            find new objects (0 = only when no track is alive).
        output_coasting: also report tracks that were not matched this frame, at their predicted
            pose (status ``"coasting"``, score × ``coast_score_decay`` per missed frame).
        coast_score_decay: see ``output_coasting``.
        align_symmetric: for objects symmetric about their up axis (bottle, cup; not a ``mug``
            sub-class), relabel each measurement's corners by the rotation about the up axis
            (0°, 90°, 180°, 270°; dims x and z swapped at 90° and 270°) that brings them closest to
            the track's predicted corners before the filter update, so that a yaw flip of the
            single-frame estimate (ambiguous for such objects) is not averaged across.
        measurement: what the corner filter measures: ``"reprojected"`` (default) = the 8 corners
            of the estimator's own pose (PnP on its keypoint strategy's correspondences, e.g. the
            16 of displacement + heatmap), and its dims; ``"fused"`` = the 8 inverse-variance fused
            displacement/heatmap keypoints and the ``scale`` head (CenterPoseTrack's, natural with
            a cue model's uncertainty heads). The variances are the fused ones in both cases.
        sparse_heads: with a cue model that offers ``run_sparse`` (catpose's own), evaluate its
            tracking and uncertainty heads only at the detections' centres instead of as dense
            maps (same values, five fewer stride-4 head convolutions per frame); False = dense,
            as the ONNX export.
        reanchor: on re-detection frames, what happens to a cue-model detection with a
            single-frame detection of its category within the association gate: ``"off"`` (the
            cue-model detection stands; single-frame ones only add new objects), ``"replace"``
            (it is replaced by that single-frame detection, keeping the cue model's ``tracking``
            offset, so a track the cue network let drift is pulled back to the estimator's own
            estimate every ``redetect_every`` frames), ``"fuse"`` (its corners and dims are fused
            with the single-frame detection's by inverse variance, the single-frame corners
            first relabelled to the cue ones for symmetric objects as ``align_symmetric``).
            ``True`` / ``False`` mean ``"replace"`` / ``"off"``.
        share_backbone: on re-detection frames, when the cue network's RGB encoder has exactly
            the single-frame estimator's weights (a frozen warm start, checked tensor by tensor
            when the tracker is made) and both run in PyTorch, the estimator reuses the encoder
            maps the cue network just computed on the same input instead of running its own
            (same outputs, one backbone pass fewer per re-detection).
        upright_hold: with the estimator's ``decode.upright`` and a ground plane, each frame
            decides whether a track's filtered pose stands on the plane (the upright fit is
            within its tolerance) or stays free; a track changes between the two only once the
            other decision has held for this many consecutive frames (1 = follow every frame's
            decision, as the single-frame estimator), so that a box near the tolerance does not
            flip between two poses from frame to frame. Default 8, chosen on the tracking val
            pools (docs/results.md, session 22: mean rotation jitter 4.73° → 4.36°, AP 0.386 →
            0.392 over hold 1).
    """

    smoothing: Smoothing = "world"
    association: AssociationConfig = field(default_factory=AssociationConfig)
    kalman: KalmanConfig = field(default_factory=KalmanConfig)
    world: WorldFusionConfig = field(default_factory=WorldFusionConfig)
    disp_sigma_rel: float = 0.06
    heatmap_sigma_rel: float = 0.06
    sigma_min_px: float = 0.5
    redetect_every: int = 10
    output_coasting: bool = False
    coast_score_decay: float = 0.8
    align_symmetric: bool = True
    measurement: Literal["reprojected", "fused"] = "reprojected"
    sparse_heads: bool = True
    share_backbone: bool = True
    reanchor: Literal["off", "replace", "fuse"] = "off"
    upright_hold: int = 8

    def __post_init__(self) -> None:
        if isinstance(self.reanchor, bool):
            object.__setattr__(self, "reanchor", "replace" if self.reanchor else "off")
        if self.reanchor not in ("off", "replace", "fuse"):
            raise ValueError(
                f"TrackerConfig.reanchor: expected 'off', 'replace' or 'fuse', got {self.reanchor!r}"
            )
        if self.measurement not in ("reprojected", "fused"):
            raise ValueError(
                f"TrackerConfig.measurement: expected 'reprojected' or 'fused', got {self.measurement!r}"
            )
        if self.smoothing not in ("kalman", "none", "world"):
            raise ValueError(
                f"TrackerConfig.smoothing: expected 'kalman', 'none' or 'world', got {self.smoothing!r}"
            )
        for name in ("disp_sigma_rel", "heatmap_sigma_rel", "sigma_min_px"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"TrackerConfig.{name}: expected a finite number >= 0, got {v}")
        if self.disp_sigma_rel <= 0 and self.sigma_min_px <= 0:
            raise ValueError("TrackerConfig: disp_sigma_rel and sigma_min_px cannot both be 0")
        if int(self.upright_hold) != self.upright_hold or self.upright_hold < 1:
            raise ValueError(f"TrackerConfig.upright_hold: expected an integer >= 1, got {self.upright_hold}")
        if int(self.redetect_every) != self.redetect_every or self.redetect_every < 0:
            raise ValueError(f"TrackerConfig.redetect_every: expected an integer >= 0, got {self.redetect_every}")
        if not 0 <= self.coast_score_decay <= 1:
            raise ValueError(f"TrackerConfig.coast_score_decay: expected a value in [0, 1], got {self.coast_score_decay}")

    def replace(self, **kw) -> TrackerConfig:
        return dataclasses.replace(self, **kw)


@dataclass(frozen=True, eq=False)
class TrackedPose:
    """One tracked object in one frame.

    Attributes:
        track_id: integer id, stable while the track lives.
        pose: the (filtered) pose; its ``keypoints_2d`` are pixels of the frame.
        status: ``"born"`` (first frame of the track), ``"tracked"``, ``"redetected"`` (matched
            again after missed frames) or ``"coasting"`` (not matched: predicted pose).
        hits: frames the track was matched so far.
        missed: consecutive frames it has not been matched (0 unless coasting).
        source: ``"single_frame"`` or ``"cue_model"``: which network gave the measurement.
    """

    track_id: int
    pose: ObjectPose
    status: TrackStatusName
    hits: int
    missed: int
    source: str

    def to_json(self) -> dict:
        return {"track_id": self.track_id, "status": self.status, "hits": self.hits,
                "missed": self.missed, "source": self.source, **self.pose.to_json()}


@dataclass(frozen=True, eq=False)
class Measurement:
    """One detection turned into what the filter consumes (image pixels).

    Attributes:
        category / subclass / score: as :class:`~catpose.structures.ObjectPose`.
        corners: (8, 2) fused corner keypoints; ``corner_var`` (8, 2) their variances, px².
        dims: (3,) relative dims (height 1); ``dims_var`` (3,) their variances.
        center: (2,) centre of the corners' 2D box; ``size``: ``sqrt(w·h)`` of that box.
        offset: (2,) the model's offset to the previous-frame centre, or None.
        raw_pose: the single-frame estimator's own pose of this detection (``smoothing="none"``
            only), or None.
        source: which network produced it.
    """

    category: str
    subclass: str | None
    score: float
    corners: np.ndarray
    corner_var: np.ndarray
    dims: np.ndarray
    dims_var: np.ndarray
    center: np.ndarray
    size: float
    offset: np.ndarray | None
    raw_pose: ObjectPose | None
    source: str


@dataclass
class _Track:
    kalman: CornerKalman
    scale: ScaleFusion
    category: str
    subclass: str | None
    score: float
    center: np.ndarray
    keypoints_2d: np.ndarray | None = None  # last output's projected cuboid (9, 2), for the cues
    pose: ObjectPose | None = None
    upright: bool | None = None  # the track's current choice (TrackerConfig.upright_hold)
    upright_streak: int = 0  # consecutive frames that decided otherwise
    world: WorldBox | None = None  # smoothing="world": the box averaged in the world frame
    world_source: str = "none"  # the scale cue of the poses fused into ``world``


def _corner_permutations() -> list[tuple[np.ndarray, bool]]:
    """For rotations of the box description by k·90° about its up (y) axis, k = 0..3: the index
    (0..7 into corners 1..8) of the old corner each new corner is, and whether dims x/z swap.

    Corner id = 1 + 4·[x>0] + 2·[y>0] + [z>0]. A description rotated by R_y(θ) has corner with signs
    s' at the old corner with signs (s'z, s'y, −s'x) for θ = 90°, (−s'x, s'y, −s'z) for 180°.
    """
    signs = np.array([[(i >> 2) & 1, (i >> 1) & 1, i & 1] for i in range(8)]) * 2 - 1
    index = {tuple(s): i for i, s in enumerate(signs)}
    turn = [index[(s[2], s[1], -s[0])] for s in signs]  # 90°
    out, perm = [], np.arange(8)
    for k in range(4):
        out.append((perm.copy(), k % 2 == 1))
        perm = perm[turn]
    return out


_PERMUTATIONS = _corner_permutations()


def align_symmetric_measurement(m: Measurement, predicted: np.ndarray) -> Measurement:
    """``m`` with its corners relabelled by the up-axis rotation closest to ``predicted`` (8, 2)."""
    best, best_d = None, np.inf
    for perm, swap in _PERMUTATIONS:
        d = np.nansum(np.linalg.norm(m.corners[perm] - predicted, axis=1))
        if d < best_d:
            best, best_d = (perm, swap), d
    perm, swap = best
    if not swap and np.array_equal(perm, np.arange(8)):
        return m
    dims = m.dims[[2, 1, 0]] if swap else m.dims
    dims_var = m.dims_var[[2, 1, 0]] if swap else m.dims_var
    return dataclasses.replace(m, corners=m.corners[perm], corner_var=m.corner_var[perm], dims=dims, dims_var=dims_var)


def _take(dets: Detections, i: int) -> Detections:
    """Detection ``i`` alone (same corner peaks)."""
    s = slice(i, i + 1)
    return Detections(
        dets.scores[s], dets.categories[s], dets.centers_int[s], dets.centers[s], dets.sizes[s],
        dets.keypoints_disp[s], None if dets.dims is None else dets.dims[s], dets.corner_peaks,
        dets.output_size,
    )


def _shared_backbone_estimator(predictor: Predictor, cue_model) -> torch.nn.Module | None:
    """The estimator's network if it can reuse the cue network's RGB-encoder maps: both PyTorch
    modules on one device, with backbones of identical keys, shapes and values; else None."""
    est = getattr(predictor.backend, "model", None)
    net = getattr(cue_model, "net", None)
    if not (isinstance(est, torch.nn.Module) and hasattr(est, "forward_from_backbone")
            and isinstance(net, torch.nn.Module) and hasattr(net, "backbone") and hasattr(est, "backbone")):
        return None
    a, b = est.backbone.state_dict(), net.backbone.state_dict()
    if a.keys() != b.keys():
        return None
    for k, v in a.items():
        w = b[k]
        if v.shape != w.shape or v.dtype != w.dtype or v.device != w.device or not torch.equal(v, w):
            return None
    return est


def _box_center(corners: np.ndarray) -> np.ndarray:
    return (np.nanmax(corners, axis=0) + np.nanmin(corners, axis=0)) / 2.0


class Tracker:
    """Multi-object 6-DoF pose tracker.

    Args:
        weights: the single-frame estimator: a checkpoint / ONNX path or a ready
            :class:`~catpose.inference.Predictor`.
        config: runtime options (defaults when None).
        cue_model: an optional :class:`~catpose.tracking.model.CueModel` used after the first
            frame, or the path of a cue-model checkpoint (``catpose train-track``'s ``model.pt``;
            with the onnx backend its ONNX export), loaded by
            :func:`catpose.tracking.network.load_cue_model`; None = single-frame + Kalman.
        device / backend / decode_cfg: passed to :meth:`Predictor.from_checkpoint` for a path.
    """

    def __init__(
        self,
        weights: str | Path | Predictor,
        config: TrackerConfig | None = None,
        cue_model: CueModel | str | Path | None = None,
        *,
        device: str = "cpu",
        backend: str = "torch",
        decode_cfg: DecodeConfig | None = None,
    ) -> None:
        if isinstance(weights, Predictor):
            self.predictor = weights
        else:
            self.predictor = Predictor.from_checkpoint(weights, backend=backend, device=device, decode_cfg=decode_cfg)
        self.config = config or TrackerConfig()
        if not isinstance(self.config, TrackerConfig):
            raise ValueError(f"Tracker: config must be a TrackerConfig, got {type(config).__name__}")
        if isinstance(cue_model, (str, Path)):
            from catpose.tracking.network import load_cue_model

            backend_name = getattr(self.predictor.backend, "name", "torch")  # the estimator's runtime
            cue_model = load_cue_model(cue_model, device, backend=backend_name)
        if cue_model is not None:
            check_cue_model(cue_model, self.predictor.info)
        self.cue_model = cue_model
        self._estimator_net = _shared_backbone_estimator(self.predictor, cue_model) if self.config.share_backbone else None
        if self.config.smoothing != "none" and self.predictor.decode_cfg.dims_mode != "predicted":
            raise ValueError(
                f"Tracker: smoothing={self.config.smoothing!r} needs a model with the 'scale' (relative dims) head"
            )
        self._cue_device = torch.device(device)
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Start a new sequence: forget every track and the previous frame (ids restart at 1)."""
        self.book = TrackBook(self.config.association)
        self._tracks: dict[int, _Track] = {}
        self._prev_x: np.ndarray | None = None
        self.frame_index = 0

    @property
    def live_track_ids(self) -> tuple[int, ...]:
        return tuple(self._tracks)

    # ------------------------------------------------------------------ one frame
    def update(
        self,
        image_rgb: np.ndarray,
        camera: Camera,
        object_height: float | None = None,
        plane: Plane | None = None,
        T_world_from_cam: np.ndarray | None = None,
    ) -> list[TrackedPose]:
        """Process the next frame of the sequence.

        Args:
            image_rgb: (H, W, 3) uint8 RGB.
            camera: OpenCV intrinsics in pixels of ``image_rgb``.
            object_height / plane: metric-scale cues, as :meth:`Predictor.predict`.
            T_world_from_cam: (4, 4) this frame's camera pose, camera frame = Objectron's
                (:attr:`catpose.structures.Sample.T_world_from_cam`), metres;
                used by ``smoothing="world"`` only (None: that frame's output is the Kalman one).

        Returns:
            The tracked objects of this frame (coasting tracks only with ``output_coasting``),
            by descending score.
        """
        self._check_input(image_rgb, camera)
        cfg = self.config
        world = None
        if cfg.smoothing == "world" and T_world_from_cam is not None:
            world = world_from_cv(T_world_from_cam)
        prep = self.predictor.preprocess(image_rgb, camera)
        use_cue = self.cue_model is not None and bool(self._tracks) and self._prev_x is not None
        if use_cue:
            outputs, sampler = self._run_cue_model(prep)
            meas = self._measure(outputs, prep.affine, camera, "cue_model", object_height, plane, sampler)
            due = cfg.redetect_every > 0 and self.frame_index % cfg.redetect_every == 0
            if due:
                single = self._measure(self._single_frame_outputs(prep, sampler), prep.affine, camera,
                                       "single_frame", object_height, plane, image_rgb=image_rgb)
                if cfg.reanchor != "off":
                    meas = self._reanchored(meas, single, cfg.reanchor)
                meas += self._unexplained(single, meas)
        else:
            meas = self._measure(self.predictor.network_outputs(prep.x), prep.affine, camera, "single_frame",
                                 object_height, plane, image_rgb=image_rgb)
        for tr in self._tracks.values():
            tr.kalman.predict()
            tr.scale.predict()
        with_offsets = use_cue and all(m.offset is not None for m in meas)
        points = np.array([m.center + m.offset if with_offsets else m.center for m in meas]).reshape(-1, 2)
        track_points = {
            tid: (tr.center if with_offsets else tr.kalman.center) for tid, tr in self._tracks.items()
        }
        track_sizes = {tid: tr.kalman.size for tid, tr in self._tracks.items()}
        step = self.book.step(
            points, np.array([m.size for m in meas]), np.array([m.score for m in meas]),
            [m.category for m in meas], track_points, track_sizes,
        )
        for tid in step.lost:
            self._tracks.pop(tid, None)
        out: list[TrackedPose] = []
        redetected = set(step.redetected)
        for di, tid in step.born:
            m = meas[di]
            self._tracks[tid] = _Track(
                CornerKalman(m.corners, m.corner_var, cfg.kalman),
                ScaleFusion(m.dims, m.dims_var, cfg.kalman),
                m.category, m.subclass, m.score, m.center.copy(),
            )
            self._emit(out, tid, m, "born", camera, object_height, plane, world)
        for di, tid in step.matched:
            m = meas[di]
            tr = self._tracks[tid]
            if cfg.align_symmetric and m.category in SYMMETRIC_CATEGORIES and m.subclass is None:
                m = align_symmetric_measurement(m, tr.kalman.positions)
            tr.kalman.update(m.corners, m.corner_var)
            tr.scale.update(m.dims, m.dims_var)
            tr.score, tr.subclass, tr.center = m.score, m.subclass, m.center.copy()
            self._emit(out, tid, m, "redetected" if tid in redetected else "tracked", camera, object_height, plane,
                       world)
        if cfg.output_coasting:
            for tid in step.missed:
                self._emit_coasting(out, tid, camera, object_height, plane, world)
        self._prev_x = prep.x
        self.frame_index += 1
        out.sort(key=lambda t: -t.pose.score)
        return out

    # ------------------------------------------------------------------ internals
    def _check_input(self, image_rgb, camera) -> None:
        check_image(image_rgb)
        if not isinstance(camera, Camera):
            raise ValueError(f"Tracker.update: camera must be a catpose.geometry.Camera, got {type(camera).__name__}")
        h, w = image_rgb.shape[:2]
        if (camera.width, camera.height) != (w, h):
            raise ValueError(
                f"Tracker.update: camera is for a {camera.width}x{camera.height} image but the image is "
                f"{w}x{h}; use camera.resized({w}, {h}) if the image was resized"
            )

    def _run_cue_model(self, prep) -> tuple[dict[str, torch.Tensor], Callable | None]:
        """The cue model's head maps and, when it evaluates point heads sparsely (``run_sparse``),
        the sampler of those heads (else None)."""
        model = self.cue_model
        assert model is not None
        w_in, h_in = self.predictor.info.input_size
        A = np.asarray(prep.affine, dtype=np.float64)
        kps = [tr.keypoints_2d for tr in self._tracks.values() if tr.keypoints_2d is not None]
        kp = np.stack(kps) if kps else np.zeros((0, 9, 2))
        kp_in = kp @ A[:, :2].T + A[:, 2]
        dev = self._cue_device
        prev = torch.from_numpy(self._prev_x).to(dev)
        cues = render_cues(torch.from_numpy(kp_in[None]).float().to(dev), None, (h_in, w_in),
                           model.cue_config, prev_image=prev)
        x = torch.from_numpy(prep.x).to(dev)
        run_sparse = getattr(model, "run_sparse", None) if self.config.sparse_heads else None
        with torch.inference_mode():
            if run_sparse is not None:  # point heads only at the detections' centres
                out, sampler = run_sparse(x, cues)
            else:
                out, sampler = model(x, cues), None
        return {k: v.float().cpu() for k, v in out.items()}, sampler

    def _single_frame_outputs(self, prep, sampler) -> dict[str, torch.Tensor]:
        """The single-frame estimator's head maps on this frame; from the cue network's encoder
        maps when they can be shared (``TrackerConfig.share_backbone``)."""
        feats = getattr(sampler, "backbone_features", None)
        if self._estimator_net is not None and feats is not None and not self.predictor.decode_cfg.flip_test:
            with torch.inference_mode():
                out = self._estimator_net.forward_from_backbone(feats)
            return {k: v.float().cpu() for k, v in out.items()}
        return self.predictor.network_outputs(prep.x)

    def _near(self, a: Measurement, b: Measurement) -> bool:
        gate = self.config.association.gate
        return a.category == b.category and np.linalg.norm(a.center - b.center) <= gate * max(a.size, b.size)

    def _reanchored(self, cue: list[Measurement], single: list[Measurement], mode: str) -> list[Measurement]:
        """``TrackerConfig.reanchor``: each cue-model detection replaced by (``"replace"``, with the
        cue model's offset) or fused with (``"fuse"``) the nearest single-frame detection of its
        category within the gate, if any."""
        out = []
        for m in cue:
            near = [s for s in single if self._near(s, m)]
            if near:
                s = min(near, key=lambda s: float(np.linalg.norm(s.center - m.center)))
                m = dataclasses.replace(s, offset=m.offset) if mode == "replace" else self._fused(m, s)
            out.append(m)
        return out

    def _fused(self, cue: Measurement, single: Measurement) -> Measurement:
        """``cue``'s corners and dims fused with ``single``'s by inverse variance (``cue``'s
        category, score, offset and source)."""
        if self.config.align_symmetric and single.category in SYMMETRIC_CATEGORIES and single.subclass is None:
            single = align_symmetric_measurement(single, cue.corners)
        corners, var = fuse_inverse_variance(cue.corners, cue.corner_var, single.corners, single.corner_var)
        dims, dims_var = fuse_inverse_variance(cue.dims, cue.dims_var, single.dims, single.dims_var)
        return dataclasses.replace(cue, corners=corners, corner_var=var, dims=dims, dims_var=dims_var,
                                   center=_box_center(corners), size=corners_size(corners), raw_pose=None)

    def _unexplained(self, single: list[Measurement], cue: list[Measurement]) -> list[Measurement]:
        """Single-frame detections not near any cue-model detection of their category."""
        return [m for m in single if not any(self._near(c, m) for c in cue)]

    def _gather(self, outputs: Mapping[str, torch.Tensor], name: str, xy: np.ndarray, channels: int,
                sampler: Callable | None):
        t = outputs.get(name)
        if t is None:
            v = sampler(name, xy) if sampler is not None else None
            if v is not None and v.shape != (channels,):
                raise ValueError(f"Tracker: head {name!r} has {v.shape[0]} channels, expected {channels}")
            return v
        if t.shape[1] != channels:
            raise ValueError(f"Tracker: head {name!r} has {t.shape[1]} channels, expected {channels}")
        x, y = int(xy[0]), int(xy[1])
        return t[0, :, y, x].double().numpy()

    def _measure(self, outputs, affine, camera, source, object_height, plane,
                 sampler: Callable | None = None, image_rgb: np.ndarray | None = None) -> list[Measurement]:
        """The measurements of one network pass's detections; with ``image_rgb`` and the estimator's
        ``decode.zoom_fill``, each single-frame detection measured from its zoomed crop
        (:meth:`~catpose.inference.predictor.Predictor.zoom_view`; its score and class kept), as the
        predictor's :meth:`~catpose.inference.predictor.Predictor.zoom_refine` does."""
        pred = self.predictor
        dcfg = pred.decode_cfg
        dets = decode(outputs, dcfg, pred.info.channel_groups,
                      point_heads=getattr(sampler, "at", None), thresholds=pred.channel_thresholds())[0]
        stride = pred.info.output_stride  # the model info is the one source of the stride
        zoom = source == "single_frame" and image_rgb is not None
        result = []
        for i in range(len(dets)):
            # the corner-spread factors were fitted for the estimator's maps, not the cue network's
            spread = pred.spread_factor(int(dets.categories[i])) if source == "single_frame" else 1.0
            view = (outputs, dets, i, affine, sampler, spread)
            if zoom and pred.zoom_fill(int(dets.categories[i])) > 0:
                corners = select_keypoints(dets, i, dcfg, spread).keypoints_2d
                z = pred.zoom_view(image_rgb, dets, i, output_to_image(corners, affine, stride), affine)
                if z is not None:
                    one = dataclasses.replace(_take(z.detections, z.index), scores=dets.scores[i:i + 1],
                                              categories=dets.categories[i:i + 1])
                    view = (z.outputs, one, 0, z.affine, None,
                            pred.spread_factor(int(z.detections.categories[z.index])))
            m = self._measurement(*view, camera, source, object_height, plane)
            if m is not None:
                result.append(m)
        return result

    def _measurement(self, outputs, dets: Detections, i: int, affine, sampler: Callable | None, spread: float,
                     camera, source, object_height, plane) -> Measurement | None:
        """Detection ``i`` of ``dets`` (output px of ``affine``, head maps ``outputs``) as a measurement;
        None when the raw pose it needs has no solution."""
        cfg = self.config
        pred = self.predictor
        dcfg = pred.decode_cfg
        stride = pred.info.output_stride
        inv = np.linalg.inv(np.vstack([np.asarray(affine, dtype=np.float64), [0.0, 0.0, 1.0]]))
        lin = inv[:2, :2]
        px_per_out = stride * math.sqrt(abs(np.linalg.det(lin)))  # image px per output px

        def to_img(p):
            return output_to_image(p, affine, stride)

        disp = to_img(spread_points(dets.keypoints_disp[i], dets.centers[i], spread))
        if dets.corner_peaks is not None:
            match = match_heatmap_keypoints(dets.keypoints_disp[i], dets.boxes[i], dets.corner_peaks, dcfg)
            hm = to_img(spread_points(match.points, dets.centers[i], spread))
        else:
            hm = np.full((8, 2), np.nan)
        s = corners_size(disp)
        xy = dets.centers_int[i]
        lv = self._gather(outputs, "hps_logvar", xy, 16, sampler)
        if lv is not None:
            var_d = np.exp(lv).reshape(8, 2) * px_per_out**2
        else:
            var_d = np.full((8, 2), max(cfg.disp_sigma_rel * s, cfg.sigma_min_px) ** 2)
        lv = self._gather(outputs, "hm_hp_logvar", xy, 16, sampler)
        if lv is not None:
            var_h = np.exp(lv).reshape(8, 2) * px_per_out**2
        else:
            var_h = np.full((8, 2), max(cfg.heatmap_sigma_rel * s, cfg.sigma_min_px) ** 2)
        corners, var = fuse_inverse_variance(disp, var_d, hm, var_h)
        dims = sanitize_dims(dets.dims[i]) if dets.dims is not None else np.ones(3)
        lv = self._gather(outputs, "scale_logvar", xy, 3, sampler)
        dims_var = np.exp(lv) if lv is not None else np.full(3, cfg.kalman.scale_meas_var)
        off = self._gather(outputs, "tracking", xy, 2, sampler)
        offset = None if off is None else off @ lin.T * stride
        cls = pred.info.categories[int(dets.categories[i])]
        raw = None
        if cfg.smoothing != "kalman" or cfg.measurement == "reprojected":
            corr = select_keypoints(dets, i, dcfg, spread).mapped(to_img)
            poses = pred.poses_from_correspondences(_take(dets, i), [corr], camera, object_height, plane)
            if not poses:
                return None
            raw = poses[0]
            if cfg.measurement == "reprojected":
                corners, dims = np.asarray(raw.keypoints_2d[1:], dtype=np.float64), raw.dims
        return Measurement(
            class_category(cls), cls if cls in SUBCLASSES else None, float(dets.scores[i]),
            corners, var, dims, dims_var, _box_center(corners), corners_size(corners), offset,
            raw, source,
        )

    def _pose(self, tr: _Track, score: float, camera, object_height, plane) -> ObjectPose | None:
        dcfg = self.predictor.decode_cfg
        sol = solve_pnp(tr.kalman.positions, CORNER_IDS, tr.scale.dims, camera, method=dcfg.pnp_method)
        if sol is None:
            return None
        if dcfg.upright and plane is not None:  # as the predictor does (decode.upright), per track
            up, ok = decoded_upright(sol, tr.kalman.positions, CORNER_IDS, tr.kalman.positions, camera, plane, dcfg)
            if self._hold_upright(tr, ok) and up is not None:
                sol = up
        factor, src = metric_scale(sol.keypoints_3d_cv, object_height, plane)
        kp3 = sol.keypoints_3d_cv * factor
        return ObjectPose(
            category=tr.category, subclass=tr.subclass, score=float(score),
            rotation_cv=sol.rotation_cv, translation_cv=sol.translation_cv * factor, dims=sol.dims,
            scale=sol.dims * factor, keypoints_2d=camera.project(kp3), keypoints_3d_cv=kp3,
            scale_source=src,
        )

    def _hold_upright(self, tr: _Track, ok: bool) -> bool:
        """The track's upright choice after this frame's decision ``ok`` (``upright_hold``)."""
        if tr.upright is None or ok == tr.upright:
            tr.upright, tr.upright_streak = ok, 0
        else:
            tr.upright_streak += 1
            if tr.upright_streak >= self.config.upright_hold:
                tr.upright, tr.upright_streak = ok, 0
        return tr.upright

    def _world_pose(self, tr: _Track, m: Measurement | None, score: float, camera: Camera,
                    world: tuple[np.ndarray, np.ndarray]) -> ObjectPose | None:
        """``smoothing="world"``: fuse the measurement's own metric pose (if any) into the track's
        world box and return that box seen from this camera; None without a box."""
        raw = None if m is None else m.raw_pose
        if raw is not None and raw.scale_source != "none":
            R_w, c_w = to_world(raw.rotation_cv, raw.translation_cv, *world)
            if tr.world is None:
                symmetric = tr.category in SYMMETRIC_CATEGORIES and tr.subclass is None
                tr.world = WorldBox(R_w, c_w, raw.scale, score, symmetric, self.config.world)
            else:
                tr.world.update(R_w, c_w, raw.scale, score)
            tr.world_source = raw.scale_source
        if tr.world is None:
            return None
        R, t, scale = tr.world.in_camera(*world)
        kp3 = cuboid_keypoints(scale) @ R.T + t
        return ObjectPose(
            category=tr.category, subclass=tr.subclass, score=float(score), rotation_cv=R, translation_cv=t,
            dims=scale / scale[1], scale=scale, keypoints_2d=camera.project(kp3), keypoints_3d_cv=kp3,
            scale_source=tr.world_source,
        )

    def _emit(self, out, tid, m: Measurement, status, camera, object_height, plane, world=None) -> None:
        tr = self._tracks[tid]
        st = self.book.tracks[tid]
        pose = None
        if self.config.smoothing == "none":
            pose = m.raw_pose
        elif world is not None:
            pose = self._world_pose(tr, m, m.score, camera, world)
        if pose is None and self.config.smoothing != "none":
            pose = self._pose(tr, m.score, camera, object_height, plane)
        if pose is None:
            log.debug("track %d: no valid pose this frame", tid)
            return
        tr.pose, tr.keypoints_2d = pose, pose.keypoints_2d
        out.append(TrackedPose(tid, pose, status, st.hits, st.missed, m.source))

    def _emit_coasting(self, out, tid, camera, object_height, plane, world=None) -> None:
        tr = self._tracks[tid]
        st = self.book.tracks[tid]
        score = tr.score * self.config.coast_score_decay ** st.missed
        pose = self._world_pose(tr, None, score, camera, world) if world is not None else None
        if pose is None:
            pose = self._pose(tr, score, camera, object_height, plane)
        if pose is None:
            return
        tr.keypoints_2d = pose.keypoints_2d
        out.append(TrackedPose(tid, pose, "coasting", st.hits, st.missed, "prediction"))
