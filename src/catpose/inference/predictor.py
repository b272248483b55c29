"""The single-frame predictor: image + intrinsics → list of :class:`~catpose.structures.ObjectPose`.

Stages (each timed by :meth:`Predictor.predict_timed`): ``preprocess`` (letterbox to the network
input, normalise), ``network`` (PyTorch or onnxruntime), ``decode`` (NMS, top-K, keypoint
strategy), ``zoom`` (``decode.zoom_fill``: small detections decoded again from a zoomed crop; 0
when off) and ``pnp`` (pose per detection, metric scale).

Example:
    >>> predictor = Predictor.from_checkpoint("runs/train/cup/best.pt")          # doctest: +SKIP
    >>> camera = Camera(fx=520, fy=520, cx=240, cy=320, width=480, height=640)  # doctest: +SKIP
    >>> poses = predictor.predict(image_rgb, camera, object_height=0.12)         # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import logging
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch

from catpose.config import DecodeConfig
from catpose.geometry.camera import Camera
from catpose.geometry.image import letterbox_affine, normalize_image, warp_image
from catpose.heads import REQUIRED_HEADS
from catpose.inference.decode import Detections, decode
from catpose.inference.flip import flip_average, mirror_input
from catpose.inference.keypoints import Correspondences, corner_spread_factor, select_keypoints
from catpose.inference.model_info import ModelInfo
from catpose.inference.pose import (
    PoseSolution,
    keypoint_size,
    lift_keypoints,
    metric_scale,
    solve_pnp,
    solve_pose_sampling,
    upright_fit,
)
from catpose.structures import SUBCLASSES, ObjectPose, Plane, class_category

log = logging.getLogger(__name__)

STAGES = ("preprocess", "network", "decode", "zoom", "pnp")

#: ``decode.zoom_fill``: centre-score threshold of the crop's detections, how many are kept, and how
#: far (a fraction of the detection's 2D size) the crop's detection may lie from the original.
ZOOM_THRESHOLD, ZOOM_TOPK, ZOOM_MATCH = 0.05, 10, 0.25


class Backend(Protocol):
    """Runs the network: x (1, 3, H, W) float32 normalised → head maps (torch tensors, CPU)."""

    name: str

    def __call__(self, x: np.ndarray) -> dict[str, torch.Tensor]: ...


class TorchBackend:
    """PyTorch backend (eval mode, no grad)."""

    name = "torch"

    def __init__(self, model: torch.nn.Module, device: str | torch.device = "cpu") -> None:
        self.device = torch.device(device)
        self.model = model.to(self.device).eval()

    def __call__(self, x: np.ndarray) -> dict[str, torch.Tensor]:
        with torch.inference_mode():
            out = self.model(torch.from_numpy(x).to(self.device))
            if self.device.type == "cuda":
                torch.cuda.synchronize(self.device)
        return {k: v.float().cpu() for k, v in out.items()}


@dataclass(frozen=True, eq=False)
class ZoomView:
    """One detection seen again in a zoomed crop (:meth:`Predictor.zoom_view`).

    Attributes:
        outputs: the crop's head maps (batch size 1).
        detections: the crop's detections, output px of the crop.
        index: the detection's match among them.
        affine: (2, 3) image px → network input px of the crop.
    """

    outputs: dict[str, torch.Tensor]
    detections: Detections
    index: int
    affine: np.ndarray


@dataclass(frozen=True)
class _Prepared:
    x: np.ndarray  # (1, 3, H, W) float32
    affine: np.ndarray  # (2, 3) image px → network input px


class Predictor:
    """Single-frame CenterPose predictor.

    Args:
        model: the network (``catpose.models.CenterPoseNet``), or None with ``backend`` given.
        cfg: the experiment config (or ``ModelConfig``) the model was built from, or a
            :class:`ModelInfo`.
        device: torch device of the PyTorch backend (``"cpu"``, ``"cuda"``).
        decode_cfg: decoding / PnP options; None: the ``decode`` section of ``cfg`` when it is
            an ``ExperimentConfig``, else the defaults.
        backend: a ready backend (e.g. :class:`catpose.inference.onnx.OnnxBackend`).
    """

    def __init__(
        self,
        model: torch.nn.Module | None,
        cfg,
        device: str | torch.device = "cpu",
        decode_cfg: DecodeConfig | None = None,
        *,
        backend: Backend | None = None,
    ) -> None:
        self.info = cfg if isinstance(cfg, ModelInfo) else ModelInfo.from_config(cfg)
        if backend is None:
            if model is None:
                raise ValueError("Predictor: give a model or a backend")
            backend = TorchBackend(model, device)
        self.backend = backend
        self.decode_cfg = decode_cfg or getattr(cfg, "decode", None) or DecodeConfig()
        if not isinstance(self.decode_cfg, DecodeConfig):
            raise ValueError(f"Predictor: decode_cfg must be a DecodeConfig, got {type(decode_cfg).__name__}")
        self._check_heads()

    def _check_heads(self) -> None:
        heads = set(self.info.heads)
        missing = set(REQUIRED_HEADS) - heads
        if missing:
            raise ValueError(f"Predictor: the model lacks the required heads {sorted(missing)}")
        if self.decode_cfg.strategy != "displacement" and "hm_hp" not in heads:
            raise ValueError(
                f"Predictor: keypoint strategy {self.decode_cfg.strategy!r} needs the corner "
                f"heatmap head 'hm_hp', which this model does not have; use strategy='displacement'"
            )
        if self.decode_cfg.dims_mode == "predicted" and "scale" not in heads:
            log.info("model has no 'scale' head: using keypoint lifting (dims_mode='lifting')")
            self.decode_cfg = self.decode_cfg.replace(dims_mode="lifting")

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_checkpoint(
        cls,
        path: str | Path,
        backend: str = "torch",
        device: str = "cpu",
        decode_cfg: DecodeConfig | Mapping[str, Any] | None = None,
    ) -> Predictor:
        """Load a predictor from a catpose checkpoint (``.pt``) or an exported ``.onnx`` file.

        Args:
            path: checkpoint written by training, or an ONNX file written by
                ``catpose export onnx`` (its model info is stored in the ONNX metadata).
            backend: ``"torch"`` or ``"onnx"``. ``"onnx"`` with a ``.pt`` checkpoint exports it
                to a temporary ONNX file first.
            device: torch device / onnxruntime device (``"cpu"`` or ``"cuda"``).
            decode_cfg: decoding options: None = the checkpoint config's ``decode`` section (for
                an ONNX file the options ``catpose export onnx`` stored in it, else the
                defaults), with the fields of a ``decode.yaml`` beside the file changed
                (:func:`beside_decode`); a mapping = that section with these
                fields changed (what command-line options override).

        Raises:
            FileNotFoundError: no such file.
            ValueError: not a readable checkpoint / ONNX model, or an unknown backend.
        """
        path = Path(path)
        if backend not in ("torch", "onnx"):
            raise ValueError(f"Predictor: unknown backend {backend!r}; expected 'torch' or 'onnx'")
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such checkpoint file")
        if path.suffix == ".onnx":
            if backend != "onnx":
                raise ValueError(f"{path}: an ONNX model needs backend='onnx' (--backend onnx)")
            from catpose.inference.onnx import OnnxBackend, read_decode_config

            onnx_backend = OnnxBackend(path, device=device)
            saved = read_decode_config(path) or DecodeConfig()
            decode = _resolve_decode(decode_cfg, beside_decode(path, saved))
            return cls(None, onnx_backend.info, decode_cfg=decode, backend=onnx_backend)
        from catpose.models.checkpoint import load_checkpoint

        try:
            model, cfg, _ = load_checkpoint(path, map_location="cpu")
        except (ValueError, FileNotFoundError):
            raise
        except Exception as exc:  # anything torch raises on a damaged file
            raise ValueError(f"{path}: not a readable catpose checkpoint ({type(exc).__name__}: {exc})") from None
        decode = _resolve_decode(decode_cfg, beside_decode(path, cfg.decode))
        if backend == "torch":
            return cls(model, cfg, device=device, decode_cfg=decode)
        from catpose.inference.onnx import OnnxBackend, export_onnx

        with tempfile.TemporaryDirectory(prefix="catpose-onnx-") as tmp:
            onnx_path = export_onnx(model, ModelInfo.from_config(cfg), Path(tmp) / (path.stem + ".onnx"))
            onnx_backend = OnnxBackend(onnx_path, device=device)  # the session holds the graph
        return cls(None, onnx_backend.info, decode_cfg=decode, backend=onnx_backend)

    @classmethod
    def pretrained(cls, name: str = "default", **kwargs) -> Predictor:
        """The bundled model ``name`` (``"default"``: :data:`catpose.zoo.DEFAULT_MODEL`),
        loaded offline; keyword arguments as for :meth:`from_checkpoint`."""
        from catpose.zoo import resolve_weights

        return cls.from_checkpoint(resolve_weights(name), **kwargs)

    # ------------------------------------------------------------------ inference
    def predict(
        self,
        image_rgb: np.ndarray,
        camera: Camera,
        object_height: float | None = None,
        plane: Plane | None = None,
    ) -> list[ObjectPose]:
        """Detect objects and estimate their 6-DoF poses.

        Args:
            image_rgb: (H, W, 3) uint8 RGB image.
            camera: OpenCV intrinsics in pixels of ``image_rgb`` (its size must match).
            object_height: known object height in metres (metric output, ``scale_source =
                "object_height"``), or None.
            plane: ground plane in the Objectron camera frame (metric output by putting the
                box on it, ``scale_source = "ground_plane"``), or None. ``object_height`` wins.

        Returns:
            Poses sorted by descending score; without a scale cue they are relative
            (height 1, ``scale_source = "none"``).
        """
        poses, _ = self.predict_timed(image_rgb, camera, object_height, plane)
        return poses

    def predict_timed(
        self,
        image_rgb: np.ndarray,
        camera: Camera,
        object_height: float | None = None,
        plane: Plane | None = None,
    ) -> tuple[list[ObjectPose], dict[str, float]]:
        """:meth:`predict` plus the seconds spent in each stage (:data:`STAGES`)."""
        self._check_input(image_rgb, camera, object_height, plane)
        times: dict[str, float] = {}
        t0 = time.perf_counter()
        prep = self.preprocess(image_rgb, camera)
        t1 = time.perf_counter()
        outputs = self.network_outputs(prep.x)
        t2 = time.perf_counter()
        dets, corrs = self.decode_outputs(outputs, prep.affine)
        t3 = time.perf_counter()
        dets, corrs = self.zoom_refine(image_rgb, dets, corrs, prep.affine)
        t4 = time.perf_counter()
        poses = self.poses_from_correspondences(dets, corrs, camera, object_height, plane)
        t5 = time.perf_counter()
        times.update(preprocess=t1 - t0, network=t2 - t1, decode=t3 - t2, zoom=t4 - t3, pnp=t5 - t4)
        return poses, times

    def network_outputs(self, x: np.ndarray) -> dict[str, torch.Tensor]:
        """The backend's head maps of the network input ``x`` (1, 3, H, W); with
        ``decode.flip_test`` averaged with those of its mirror (:mod:`catpose.inference.flip`)."""
        outputs = self.backend(x)
        if self.decode_cfg.flip_test:
            outputs = flip_average(outputs, self.backend(mirror_input(x)))
        return outputs

    def preprocess(self, image_rgb: np.ndarray, camera: Camera) -> _Prepared:
        """Letterbox ``image_rgb`` to the network input and normalise it ``(img/255 − mean)/std``,
        with the same :mod:`catpose.geometry.image` functions training's augmentation uses."""
        h, w = image_rgb.shape[:2]
        return self.warp_input(image_rgb, letterbox_affine((w, h), self.info.input_size))

    def warp_input(self, image_rgb: np.ndarray, affine: np.ndarray) -> _Prepared:
        """``image_rgb`` warped by ``affine`` (2, 3: image px → network input px) and normalised."""
        warped = warp_image(np.ascontiguousarray(image_rgb), affine, self.info.input_size)
        x = normalize_image(warped, self.info.mean, self.info.std)
        x = np.ascontiguousarray(x.transpose(2, 0, 1)[None])
        return _Prepared(x, np.asarray(affine, dtype=np.float64))

    def zoom_refine(
        self, image_rgb: np.ndarray, dets: Detections, corrs: list[Correspondences], affine: np.ndarray
    ) -> tuple[Detections, list[Correspondences]]:
        """``decode.zoom_fill``: each small detection's corners and dims decoded again from a crop.

        For detection ``i`` with corners (``corrs[i].keypoints_2d``, image px) spanning less than
        ``zoom_fill / zoom_min`` of the network input at the letterbox scale, the image is warped
        about the corners' 2D box centre at ``min(zoom_fill / span, zoom_max)`` times the letterbox
        scale (:func:`zoom_affine`), run through the network (with the flip test if on, unless
        ``zoom_flip`` is false) and
        decoded at a low threshold (``ZOOM_THRESHOLD``, no class table); the crop's detection of the
        same category group nearest to detection ``i``'s centre, within ``ZOOM_MATCH`` of its 2D
        size, gives its correspondences (the crop's corner-spread factor as for any detection), its
        dims and its sub-pixel centre (mapped into ``dets``' output px). Scores, classes and the
        number of detections are unchanged (so are the false positives at any threshold); where no
        crop detection matches, detection ``i`` is kept.

        Args:
            image_rgb: (H, W, 3) uint8 the detections are of.
            dets: the image's detections (output px of ``affine``).
            corrs: their correspondences, image px.
            affine: (2, 3) image px → network input px of ``dets``.

        Returns:
            ``(dets, corrs)`` with the refined detections' dims and correspondences replaced (the
            arguments themselves when none is).
        """
        cfg = self.decode_cfg
        stride = self.info.output_stride
        dims = None if dets.dims is None else dets.dims.copy()
        centers = dets.centers.copy()
        out = list(corrs)
        refined = 0
        for i, corr in enumerate(corrs):
            view = self.zoom_view(image_rgb, dets, i, corr.keypoints_2d, affine)
            if view is None:
                continue
            cd, j, crop = view.detections, view.index, view.affine
            out[i] = select_keypoints(cd, j, cfg, self.spread_factor(int(cd.categories[j]))).mapped(
                lambda p, a=crop: output_to_image(p, a, stride))
            if dims is not None and cd.dims is not None:
                dims[i] = cd.dims[j]
            centers[i] = image_to_output(output_to_image(cd.centers[j], crop, stride), affine, stride)
            refined += 1
        return (dataclasses.replace(dets, dims=dims, centers=centers), out) if refined else (dets, corrs)

    def zoom_view(
        self, image_rgb: np.ndarray, dets: Detections, i: int, keypoints_2d: np.ndarray, affine: np.ndarray
    ) -> ZoomView | None:
        """Detection ``i`` of ``dets`` seen again in ``decode.zoom_fill``'s crop (see :meth:`zoom_refine`).

        Args:
            image_rgb: (H, W, 3) uint8 the detections are of.
            dets: the image's detections (output px of ``affine``).
            i: which detection.
            keypoints_2d: (8, 2) its corners, image px (they set the crop).
            affine: (2, 3) image px → network input px of ``dets``.

        Returns:
            The crop's head maps, its detections, the index of detection ``i``'s match among them and
            the crop's affine; None when the option is off, the detection is not cropped
            (:func:`zoom_affine`) or no crop detection matches.
        """
        cfg = self.decode_cfg
        fill = self.zoom_fill(int(dets.categories[i]))
        if fill <= 0:
            return None
        h, w = image_rgb.shape[:2]
        crop = zoom_affine(keypoints_2d, (w, h), self.info.input_size, cfg, fill)
        if crop is None:
            return None
        stride = self.info.output_stride
        x = self.warp_input(image_rgb, crop).x
        outputs = self.network_outputs(x) if cfg.zoom_flip else self.backend(x)
        crop_cfg = cfg.replace(hm_threshold=ZOOM_THRESHOLD, class_threshold={}, max_objects=ZOOM_TOPK)
        cd = decode(outputs, crop_cfg, self.info.channel_groups)[0]
        if len(cd) == 0:
            return None
        groups = self.info.channel_groups or tuple(range(len(self.info.categories)))
        centre = output_to_image(dets.centers[i], affine, stride)
        found = output_to_image(cd.centers, crop, stride)
        same = np.array([groups[int(c)] == groups[int(dets.categories[i])] for c in cd.categories])
        dist = np.where(same, np.linalg.norm(found - centre, axis=1), np.inf)
        j = int(np.argmin(dist))
        if not dist[j] <= ZOOM_MATCH * keypoint_size(keypoints_2d):
            return None
        return ZoomView(outputs, cd, j, crop)

    def decode_outputs(
        self, outputs: Mapping[str, torch.Tensor], affine: np.ndarray
    ) -> tuple[Detections, list[Correspondences]]:
        """Detections (output px) of one image and their correspondences in image pixels.

        Args:
            outputs: head maps of one image (batch size 1).
            affine: (2, 3) image px → network input px (from :meth:`preprocess`).
        """
        self._check_output_size(outputs)
        dets = decode(outputs, self.decode_cfg, self.info.channel_groups, thresholds=self.channel_thresholds())[0]
        stride = self.info.output_stride
        corrs = [
            select_keypoints(dets, i, self.decode_cfg, self.spread_factor(int(dets.categories[i])))
            .mapped(lambda p: output_to_image(p, affine, stride))
            for i in range(len(dets))
        ]
        return dets, corrs

    def channel_thresholds(self) -> tuple[float, ...] | None:
        """The centre-score threshold of each ``hm`` channel (``decode_cfg.class_threshold``: the
        class's own, else its category's, else ``hm_threshold``); None without a table."""
        table = self.decode_cfg.class_threshold
        if not table:
            return None
        default = self.decode_cfg.hm_threshold
        return tuple(float(table.get(c, table.get(class_category(c), default))) for c in self.info.categories)

    def zoom_fill(self, channel: int) -> float:
        """``decode_cfg.zoom_fill`` for the class of centre-heatmap ``channel`` (``zoom_class_fill``: the
        class's own, else its category's, else the global one)."""
        cfg = self.decode_cfg
        table = cfg.zoom_class_fill
        if not table:
            return cfg.zoom_fill
        cls = self.info.categories[channel]
        return float(table.get(cls, table.get(class_category(cls), cfg.zoom_fill)))

    def spread_factor(self, channel: int) -> float:
        """``decode_cfg.corner_spread``'s factor for the class of centre-heatmap ``channel``."""
        if not self.decode_cfg.corner_spread:
            return 1.0
        if not 0 <= channel < len(self.info.categories):
            raise ValueError(f"predictor: centre-heatmap channel {channel} has no class in the model info "
                             f"({list(self.info.categories)})")
        return corner_spread_factor(self.decode_cfg, self.info.categories[channel])

    def _check_output_size(self, outputs: Mapping[str, torch.Tensor]) -> None:
        w, h = self.info.output_size
        got = tuple(outputs["hm"].shape[-2:]) if "hm" in outputs else None
        if got is not None and got != (h, w):
            raise ValueError(
                f"predictor: the network's maps are {got[1]}x{got[0]}, but the model info says "
                f"{w}x{h} (input {self.info.input_size} / output stride {self.info.output_stride})"
            )

    def poses_from_correspondences(
        self,
        dets: Detections,
        corrs: list[Correspondences],
        camera: Camera,
        object_height: float | None = None,
        plane: Plane | None = None,
    ) -> list[ObjectPose]:
        """PnP (or lifting) and metric scale for each detection; keypoints in image pixels."""
        poses = []
        for i, corr in enumerate(corrs):
            sol = self._solve(dets, i, corr, camera)
            if sol is not None and plane is not None and self.decode_cfg.upright:
                sol = self._upright(sol, corr, camera, plane)
            if sol is None:
                log.debug("detection %d (score %.3f): no valid pose", i, dets.scores[i])
                continue
            factor, source = metric_scale(sol.keypoints_3d_cv, object_height, plane)
            scale = sol.dims * factor
            t = sol.translation_cv * factor
            kp3 = sol.keypoints_3d_cv * factor
            if not (np.all(np.isfinite(kp3)) and np.all(np.isfinite(scale)) and np.all(scale > 0)):
                log.debug("detection %d (score %.3f): degenerate box (scale %s)", i, dets.scores[i], scale)
                continue
            channel = int(dets.categories[i])
            if channel >= len(self.info.categories):
                raise ValueError(f"predictor: the network's centre heatmap has more channels than the "
                                 f"model info names categories ({list(self.info.categories)})")
            cls = self.info.categories[channel]
            poses.append(
                ObjectPose(
                    category=class_category(cls),
                    subclass=cls if cls in SUBCLASSES else None,
                    score=float(dets.scores[i]),
                    rotation_cv=sol.rotation_cv,
                    translation_cv=t,
                    dims=sol.dims,
                    scale=scale,
                    keypoints_2d=camera.project(kp3),
                    keypoints_3d_cv=kp3,
                    scale_source=source,
                )
            )
        return poses

    def _solve(self, dets: Detections, i: int, corr: Correspondences, camera: Camera) -> PoseSolution | None:
        cfg = self.decode_cfg
        if corr.points_2d.shape[0] < cfg.min_points:
            return None
        if cfg.dims_mode == "lifting" or dets.dims is None:
            return lift_keypoints(corr.points_2d, corr.corner_ids, camera, method=cfg.pnp_method)
        dims = sanitize_dims(dets.dims[i])
        if cfg.strategy == "sampling":
            span = corr.keypoints_2d.max(axis=0) - corr.keypoints_2d.min(axis=0)
            return solve_pose_sampling(
                corr.points_2d, corr.corner_ids, corr.weights, dims, camera,
                num_samples=cfg.num_samples,
                inlier_px=max(cfg.inlier_fraction * float(span.max()), 1.0),
                method=cfg.pnp_method,
                seed=cfg.seed,
            )
        return solve_pnp(corr.points_2d, corr.corner_ids, dims, camera, method=cfg.pnp_method)

    def _upright(self, free: PoseSolution, corr: Correspondences, camera: Camera, plane: Plane) -> PoseSolution:
        """The upright fit of ``free``'s keypoints (``decode.upright``), if it explains them well enough."""
        up, ok = decoded_upright(free, corr.points_2d, corr.corner_ids, corr.keypoints_2d, camera, plane,
                                 self.decode_cfg)
        return up if ok else free

    def _check_input(self, image_rgb, camera, object_height, plane) -> None:
        check_image(image_rgb)
        if camera is None:
            raise ValueError(
                "Predictor.predict: camera intrinsics are required (a catpose.geometry.Camera with "
                "fx, fy, cx, cy in pixels of the image); without them no 3D pose can be computed"
            )
        if not isinstance(camera, Camera):
            raise ValueError(
                f"Predictor.predict: camera must be a catpose.geometry.Camera, got {type(camera).__name__}"
            )
        h, w = image_rgb.shape[:2]
        if (camera.width, camera.height) != (w, h):
            raise ValueError(
                f"Predictor.predict: camera is for a {camera.width}x{camera.height} image but the "
                f"image is {w}x{h}; use camera.resized({w}, {h}) if the image was resized"
            )
        if plane is not None and not isinstance(plane, Plane):
            raise ValueError(f"Predictor.predict: plane must be a catpose.structures.Plane, got {type(plane).__name__}")
        if object_height is not None:
            try:
                ok = float(object_height) > 0 and np.isfinite(float(object_height))
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ValueError(f"Predictor.predict: object_height must be a positive number of metres, got {object_height!r}")


DECODE_FILE = "decode.yaml"


def predict_shared(
    predictors: Sequence[Predictor],
    image_rgb: np.ndarray,
    camera: Camera,
    object_height: float | None = None,
    plane: Plane | None = None,
) -> list[list[ObjectPose]]:
    """Every predictor's :meth:`Predictor.predict` of one image from **one** network pass.

    For predictors that differ only in how they decode (keypoint strategy, dimensions,
    thresholds, corner spread, upright fit ...): they must share the backend, the model's input
    size and normalisation, and ``decode_cfg.flip_test`` (which changes the network outputs).
    Decoding reads the head maps without changing them, so each result equals that predictor's
    own ``predict`` (tested), at the cost of one network pass instead of ``len(predictors)``
    (plus, for a predictor with ``decode.zoom_fill``, its own passes of the zoomed crops).

    Returns:
        One list of poses per predictor, in order.
    """
    if not predictors:
        raise ValueError("predict_shared: no predictors")
    first = predictors[0]
    for i, p in enumerate(predictors[1:], start=1):
        same = (p.backend is first.backend and p.info.input_size == first.info.input_size
                and p.info.mean == first.info.mean and p.info.std == first.info.std
                and p.decode_cfg.flip_test == first.decode_cfg.flip_test)
        if not same:
            raise ValueError(f"predict_shared: predictor {i} runs another network pass than predictor 0 "
                             "(expected the same backend, input size, normalisation and flip_test)")
    first._check_input(image_rgb, camera, object_height, plane)
    prep = first.preprocess(image_rgb, camera)
    outputs = first.network_outputs(prep.x)
    out = []
    for p in predictors:
        dets, corrs = p.decode_outputs(outputs, prep.affine)
        dets, corrs = p.zoom_refine(image_rgb, dets, corrs, prep.affine)
        out.append(p.poses_from_correspondences(dets, corrs, camera, object_height, plane))
    return out


def decoded_upright(
    free: PoseSolution,
    points_2d: np.ndarray,
    corner_ids: np.ndarray,
    keypoints_2d: np.ndarray,
    camera: Camera,
    plane: Plane,
    cfg: DecodeConfig,
) -> tuple[PoseSolution | None, bool]:
    """:func:`~catpose.inference.pose.upright_fit` with ``cfg``'s upright options.

    The tolerance and the robust loss's scale are fractions of the detection's 2D size, the span
    of ``keypoints_2d`` (one keypoint per corner, pixels); ``points_2d`` / ``corner_ids``: the
    correspondences the free pose was solved from.
    """
    size = keypoint_size(keypoints_2d)
    robust = cfg.upright_robust * size if cfg.upright_robust > 0 and size > 0 else None
    return upright_fit(free, points_2d, corner_ids, camera, plane, cfg.upright_tolerance * size,
                       robust, cfg.upright_yaw_starts)


def zoom_affine(
    keypoints_2d: np.ndarray, image_size: tuple[int, int], input_size: tuple[int, int], cfg: DecodeConfig,
    fill: float | None = None,
) -> np.ndarray | None:
    """The (2, 3) image px → network input px map of ``decode.zoom_fill``'s crop of one detection.

    The detection's span is the larger of its corners' 2D box width / input width and height /
    input height at the letterbox scale ``k0``; the crop is centred on that box at ``k0 · g``
    with ``g = min(zoom_fill / span, zoom_max, zoom_max_scale / k0)`` (the last only when
    ``zoom_max_scale > 0``). None when ``g < zoom_min`` (the detection is large enough already, or
    the image has no pixels to spare) or the corners are not finite.

    Args:
        keypoints_2d: (8, 2) corners, image px.
        image_size: (w, h) of the image; input_size: (W, H) of the network input.
        fill: the detection's class's ``zoom_fill`` (:meth:`Predictor.zoom_fill`); None: ``cfg.zoom_fill``.
    """
    k = np.asarray(keypoints_2d, dtype=np.float64)
    if not np.isfinite(k).all():
        return None
    (w, h), (W, H) = image_size, input_size
    k0 = min(W / w, H / h)
    lo, hi = k.min(axis=0), k.max(axis=0)
    span = max((hi[0] - lo[0]) * k0 / W, (hi[1] - lo[1]) * k0 / H, 1e-6)
    gain = min((cfg.zoom_fill if fill is None else fill) / span, cfg.zoom_max)
    if cfg.zoom_max_scale > 0:
        gain = min(gain, cfg.zoom_max_scale / k0)
    if gain < cfg.zoom_min:
        return None
    cx, cy = (lo + hi) / 2.0
    return letterbox_affine((w, h), (W, H), scale=1.0 / gain, center=(float(cx), float(cy)))


def beside_decode(path: Path, saved: DecodeConfig) -> DecodeConfig:
    """``saved`` with the fields of ``decode.yaml`` beside the checkpoint ``path`` changed.

    Decoding options chosen after training (on a validation split), without rewriting the
    weights file: e.g. the bundled ``cpu_nine_lite0/decode.yaml`` sets ``cross_category_nms``.

    Raises:
        ValueError: the file is not a YAML mapping of DecodeConfig fields (names the file).
    """
    import yaml

    file = Path(path).parent / DECODE_FILE
    if not file.is_file():
        return saved
    try:
        values = yaml.safe_load(file.read_text(encoding="utf-8"))
        if not isinstance(values, Mapping):
            raise ValueError(f"expected a mapping of decode options, got {type(values).__name__}")
        cfg = saved.replace(**values)
    except (ValueError, yaml.YAMLError) as exc:
        raise ValueError(f"{file}: {exc}") from None
    log.info("decode options from %s: %s", file, dict(values))
    return cfg


def _resolve_decode(given: DecodeConfig | Mapping[str, Any] | None, saved: DecodeConfig) -> DecodeConfig:
    """``given`` itself, or ``saved`` with the fields of the mapping ``given`` changed."""
    if given is None:
        return saved
    if isinstance(given, Mapping):
        return saved.replace(**given)
    return given


def check_image(image_rgb) -> None:
    """Raise a clear ValueError unless ``image_rgb`` is an (H, W, 3) uint8 numpy array."""
    if not isinstance(image_rgb, np.ndarray):
        raise ValueError(
            f"Predictor.predict: image must be a numpy array (H, W, 3) uint8 RGB, got {type(image_rgb).__name__}"
        )
    if image_rgb.ndim != 3 or image_rgb.shape[2] != 3:
        raise ValueError(f"Predictor.predict: image must have shape (H, W, 3) (RGB), got {image_rgb.shape}")
    if image_rgb.dtype != np.uint8:
        raise ValueError(f"Predictor.predict: image must be uint8 (0..255), got dtype {image_rgb.dtype}")
    if min(image_rgb.shape[:2]) < 1:
        raise ValueError(f"Predictor.predict: empty image {image_rgb.shape}")


def sanitize_dims(dims: np.ndarray, floor: float = 1e-3) -> np.ndarray:
    """Relative dims from the ``scale`` head, clamped positive and renormalised to height 1."""
    d = np.maximum(np.asarray(dims, dtype=np.float64).reshape(3), floor)
    return d / d[1]


def image_to_output(points: np.ndarray, affine: np.ndarray, stride: float) -> np.ndarray:
    """Pixels of the original image (..., 2) → output-map pixels (the inverse of :func:`output_to_image`)."""
    A = np.asarray(affine, dtype=np.float64)
    return (np.asarray(points, dtype=np.float64) @ A[:, :2].T + A[:, 2]) / stride


def output_to_image(points: np.ndarray, affine: np.ndarray, stride: float) -> np.ndarray:
    """Output-map pixels (..., 2) → pixels of the original image.

    ``affine`` (2, 3) maps image pixels to network-input pixels; output pixel ``o`` is input
    pixel ``o · stride``.
    """
    A = np.vstack([np.asarray(affine, dtype=np.float64), [0.0, 0.0, 1.0]])
    inv = np.linalg.inv(A)
    p = np.asarray(points, dtype=np.float64) * stride
    return p @ inv[:2, :2].T + inv[:2, 2]
