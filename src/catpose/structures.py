"""Typed structures that cross module boundaries: annotations, samples and predicted poses.

The one home of the categories, which of them are symmetric and the sub-classes (mug):
evaluation, training targets, synthesis, fixtures, examples and the CLI defaults read them here.

Imports only :mod:`catpose.geometry` and numpy. Frames are named in the field names:
``*_cv`` = OpenCV camera frame (x right, y down, z forward), ``*_gl`` = Objectron camera frame
(objects in front have z < 0). Pixels are pixels of the sample's own image.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from catpose.geometry.box import NUM_KEYPOINTS, UNIT_KEYPOINTS, Box
from catpose.geometry.camera import Camera, cv_to_gl, gl_to_cv, rotation_cv_to_gl

#: The nine Objectron categories.
CATEGORIES = (
    "bike",
    "book",
    "bottle",
    "camera",
    "cereal_box",
    "chair",
    "cup",
    "laptop",
    "shoe",
)

#: Categories treated as rotationally symmetric about the object's y axis (mugs excepted).
SYMMETRIC_CATEGORIES = frozenset({"bottle", "cup"})

#: Sub-classes a model may give their own centre-heatmap channel, and their category. As in
#: CenterPose's cup/mug split: Objectron's cup class holds symmetric cups and mugs (a handle, not
#: symmetric), which need different targets; a "mug" channel is reported as category "cup".
SUBCLASSES = {"mug": "cup"}

#: What ``model.categories`` may list: the nine categories and the sub-classes.
MODEL_CLASSES = CATEGORIES + tuple(SUBCLASSES)

#: The category whose objects may be mugs (cups with a handle: not symmetric).
MUG_CATEGORY = SUBCLASSES["mug"]


def is_symmetric(category: str, mug: bool = False) -> bool:
    """Whether an object of ``category`` is rotationally symmetric about its y axis: bottles and
    cups, mugs (a cup with a handle) excepted."""
    return category in SYMMETRIC_CATEGORIES and not mug


def class_category(name: str) -> str:
    """The category a model class (heatmap channel) is reported as: ``"mug"`` → ``"cup"``."""
    return SUBCLASSES.get(name, name)


def class_groups(classes) -> tuple[tuple[str, ...], tuple[int, ...]]:
    """The categories ``classes`` (heatmap channels) report, in order, and each channel's index
    into them: ``("cup", "mug", "shoe")`` → ``(("cup", "shoe"), (0, 0, 1))``."""
    cats = [class_category(c) for c in classes]
    order = tuple(dict.fromkeys(cats))
    return order, tuple(order.index(c) for c in cats)


def annotation_class(category: str, mug: bool, classes) -> str | None:
    """The model class an annotated object trains, or None if ``classes`` has none for it.

    A mug (``mug`` flag, or category ``"mug"`` as the raw form stores it) uses the ``"mug"``
    class where the model has one, else ``"cup"``.
    """
    if category == "mug" or (mug and category == "cup"):
        for c in ("mug", "cup"):
            if c in classes:
                return c
        return None
    return category if category in classes else None

ScaleSource = Literal["none", "object_height", "ground_plane", "ground_truth"]


def _arr(x, shape: tuple[int, ...], name: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {a.shape}")
    return a


@dataclass(frozen=True)
class Plane:
    """A ground plane in the Objectron camera frame: point ``center_gl`` and unit ``normal_gl``."""

    center_gl: np.ndarray
    normal_gl: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_gl", _arr(self.center_gl, (3,), "plane.center"))
        n = _arr(self.normal_gl, (3,), "plane.normal")
        norm = np.linalg.norm(n)
        if not np.isfinite(norm) or norm < 1e-9:
            raise ValueError(f"plane.normal: expected a non-zero vector, got {n.tolist()}")
        object.__setattr__(self, "normal_gl", n / norm)


@dataclass(frozen=True, eq=False)
class ObjectAnnotation:
    """One ground-truth object in one frame.

    Attributes:
        category: category name (e.g. ``"cup"``).
        rotation_cv: (3, 3) R_cam_from_obj, OpenCV camera frame.
        translation_cv: (3,) box centre in the OpenCV camera frame, metres.
        scale: (3,) metric side lengths [sx, sy, sz], metres (sy = height).
        keypoints_2d: (9, 2) projected keypoints, pixels of the sample's image.
        keypoints_3d_gl: (9, 3) keypoints in the Objectron camera frame, metres.
        visibility: fraction of the object visible (Objectron's ``object/visibility``).
        symmetric: rotationally symmetric about y (bottle, cup without handle).
        mug: a cup with a handle (so not symmetric).
        object_id: id of the object within its sequence.
        instance_id: identity of the physical/synthetic instance (for instance-disjoint splits).
    """

    category: str
    rotation_cv: np.ndarray
    translation_cv: np.ndarray
    scale: np.ndarray
    keypoints_2d: np.ndarray
    keypoints_3d_gl: np.ndarray
    visibility: float = 1.0
    symmetric: bool = False
    mug: bool = False
    object_id: int = 0
    instance_id: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "rotation_cv", _arr(self.rotation_cv, (3, 3), "rotation_cv"))
        object.__setattr__(self, "translation_cv", _arr(self.translation_cv, (3,), "translation_cv"))
        object.__setattr__(self, "scale", _arr(self.scale, (3,), "scale"))
        object.__setattr__(
            self, "keypoints_2d", _arr(self.keypoints_2d, (NUM_KEYPOINTS, 2), "keypoints_2d")
        )
        object.__setattr__(
            self, "keypoints_3d_gl", _arr(self.keypoints_3d_gl, (NUM_KEYPOINTS, 3), "keypoints_3d_gl")
        )

    @classmethod
    def from_pose(
        cls,
        category: str,
        rotation_cv: np.ndarray,
        translation_cv: np.ndarray,
        scale: np.ndarray,
        camera: Camera,
        **kwargs,
    ) -> ObjectAnnotation:
        """Build an annotation from an OpenCV-frame pose, deriving both keypoint sets."""
        box = Box(rotation_cv, translation_cv, scale)
        kp_cv = box.keypoints
        return cls(
            category=category,
            rotation_cv=box.rotation,
            translation_cv=box.translation,
            scale=box.scale,
            keypoints_2d=camera.project(kp_cv),
            keypoints_3d_gl=cv_to_gl(kp_cv),
            **kwargs,
        )

    @property
    def box_cv(self) -> Box:
        """The metric box in the OpenCV camera frame."""
        return Box(self.rotation_cv, self.translation_cv, self.scale)

    @property
    def box_gl(self) -> Box:
        """The metric box in the Objectron camera frame."""
        return Box(rotation_cv_to_gl(self.rotation_cv), cv_to_gl(self.translation_cv), self.scale)

    @property
    def relative_dims(self) -> np.ndarray:
        """(3,) [sx/sy, 1, sz/sy] — what the network predicts."""
        return self.scale / self.scale[1]

    @property
    def keypoints_3d_cv(self) -> np.ndarray:
        """(9, 3) keypoints in the OpenCV camera frame."""
        return gl_to_cv(self.keypoints_3d_gl)


@dataclass(frozen=True, eq=False)
class Sample:
    """One annotated RGB frame, the same whatever form it was read from.

    Attributes:
        image: (H, W, 3) uint8 RGB.
        camera: intrinsics in pixels of ``image`` (OpenCV convention; portrait for Objectron).
        objects: ground-truth objects.
        plane: ground plane (Objectron camera frame) or None.
        sequence_id: e.g. ``"cup/batch-3/12"``.
        frame_id: frame index within the sequence.
        timestamp_us: capture time in microseconds.
        T_world_from_cam: optional (4, 4) camera pose (Objectron ``camera/extrinsics``).
    """

    image: np.ndarray
    camera: Camera
    objects: tuple[ObjectAnnotation, ...] = ()
    plane: Plane | None = None
    sequence_id: str = ""
    frame_id: int = 0
    timestamp_us: float = 0.0
    T_world_from_cam: np.ndarray | None = None

    def __post_init__(self) -> None:
        img = self.image
        if not isinstance(img, np.ndarray) or img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
            desc = f"{type(img).__name__} {getattr(img, 'shape', '')} {getattr(img, 'dtype', '')}"
            raise ValueError(f"Sample.image: expected (H, W, 3) uint8 RGB, got {desc}")
        h, w = img.shape[:2]
        if (self.camera.width, self.camera.height) != (w, h):
            raise ValueError(
                f"Sample.camera: size {self.camera.width}x{self.camera.height} does not match "
                f"image {w}x{h}"
            )
        object.__setattr__(self, "objects", tuple(self.objects))


@dataclass(frozen=True, eq=False)
class ObjectPose:
    """One detected object: what the predictor returns.

    Attributes:
        category: category name.
        score: detection confidence in [0, 1].
        rotation_cv: (3, 3) R_cam_from_obj in the OpenCV camera frame.
        translation_cv: (3,) box centre in the OpenCV camera frame. Metres if
            ``scale_source != "none"``; otherwise in units of the object's height.
        dims: (3,) relative dimensions [sx/sy, 1, sz/sy].
        scale: (3,) side lengths in the units of ``translation_cv`` (= dims · height).
        keypoints_2d: (9, 2) detected keypoints, pixels of the input image.
        keypoints_3d_cv: (9, 3) box keypoints in the OpenCV camera frame (same units as t).
        scale_source: which cue fixed the metric scale ("none" = relative, height = 1).
        frame: name of the 3D frame, always ``"opencv_camera"``.
        subclass: the model's sub-class when it has one for this category (``"mug"``), else None.
    """

    category: str
    score: float
    rotation_cv: np.ndarray
    translation_cv: np.ndarray
    dims: np.ndarray
    scale: np.ndarray
    keypoints_2d: np.ndarray
    keypoints_3d_cv: np.ndarray
    scale_source: ScaleSource = "none"
    frame: str = field(default="opencv_camera")
    subclass: str | None = None

    @property
    def box_cv(self) -> Box:
        return Box(self.rotation_cv, self.translation_cv, self.scale)

    @property
    def keypoints_3d_gl(self) -> np.ndarray:
        return cv_to_gl(self.keypoints_3d_cv)

    def to_json(self) -> dict:
        return {
            "category": self.category,
            "score": float(self.score),
            "rotation_cv": np.asarray(self.rotation_cv).tolist(),
            "translation_cv": np.asarray(self.translation_cv).tolist(),
            "dims": np.asarray(self.dims).tolist(),
            "scale": np.asarray(self.scale).tolist(),
            "keypoints_2d": np.asarray(self.keypoints_2d).tolist(),
            "keypoints_3d_cv": np.asarray(self.keypoints_3d_cv).tolist(),
            "scale_source": self.scale_source,
            "frame": self.frame,
            **({"subclass": self.subclass} if self.subclass else {}),
        }


def unit_box_keypoints(dims: np.ndarray) -> np.ndarray:
    """(9, 3) keypoints of an axis-aligned box with side lengths ``dims`` centred at 0."""
    return UNIT_KEYPOINTS * np.asarray(dims, dtype=np.float64)
