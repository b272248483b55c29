"""Geometric and photometric transforms applied jointly to image, camera and annotations.

All 2D affine maps here act on **continuous pixel coordinates** (pixel-corner model: the
centre of pixel index ``i`` is at ``i + 0.5``), the model :class:`~catpose.geometry.camera.Camera`
uses. ``A`` is ``(2, 3)`` with ``[u', v'] = A @ [u, v, 1]``, axis-aligned (scale + shift).
Every transform returns a new :class:`~catpose.structures.Sample` whose image, camera
(``Camera.affine`` / ``flipped_horizontally``), keypoints and 3D poses agree, so 3D poses,
projections and targets stay consistent after augmentation.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import cv2
import numpy as np

from catpose.config import IMAGENET_MEAN, IMAGENET_STD, DataConfig
from catpose.geometry.box import FLIP_PERMUTATION
from catpose.geometry.camera import Camera, cv_to_gl
from catpose.structures import ObjectAnnotation, Sample

#: Mirror about the camera's y-z plane (OpenCV frame).
_FLIP = np.diag([-1.0, 1.0, 1.0])


def letterbox_affine(
    src_size: tuple[int, int], dst_size: tuple[int, int], scale: float = 1.0,
    center: tuple[float, float] | None = None,
) -> np.ndarray:
    """(2, 3) map from source to destination pixels: centre → centre, aspect kept, fit inside.

    The source point ``center`` (default: the image centre) goes to the destination centre and
    the image is scaled by ``min(W/w, H/h) / scale`` (for a square destination that is
    CenterNet's ``W / max(h, w)``). ``scale > 1`` zooms out (shows more), ``< 1`` zooms in.
    The inverse map (:func:`invert_affine`) takes network pixels back to image pixels.

    Args:
        src_size: (w, h) of the source image.
        dst_size: (W, H) of the destination.
    """
    w, h = src_size
    W, H = dst_size
    cx, cy = (w / 2.0, h / 2.0) if center is None else center
    k = min(W / w, H / h) / scale
    return np.array([[k, 0.0, W / 2.0 - k * cx], [0.0, k, H / 2.0 - k * cy]])


def invert_affine(A: np.ndarray) -> np.ndarray:
    """Inverse of an axis-aligned (2, 3) affine map."""
    A = np.asarray(A, dtype=np.float64)
    sx, sy = A[0, 0], A[1, 1]
    return np.array([[1 / sx, 0.0, -A[0, 2] / sx], [0.0, 1 / sy, -A[1, 2] / sy]])


def apply_affine(A: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (..., 2) mapped by the (2, 3) affine ``A``."""
    p = np.asarray(points, dtype=np.float64)
    return p @ A[:, :2].T + A[:, 2]


def warp_image(image: np.ndarray, A: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Warp an (H, W, 3) image by the continuous-coordinate map ``A`` to ``size`` (W, H).

    Strong down-scaling (factor < 0.5) first resizes with INTER_AREA (anti-aliased), then
    applies the remaining shift/scale with a bilinear warp. Outside the source: black.
    """
    A = np.asarray(A, dtype=np.float64)
    if min(abs(A[0, 0]), abs(A[1, 1])) < 0.5:
        h, w = image.shape[:2]
        nw, nh = max(1, round(w * A[0, 0])), max(1, round(h * A[1, 1]))
        image = cv2.resize(image, (nw, nh), interpolation=cv2.INTER_AREA)
        # continuous map from the resized image: A ∘ diag(w/nw, h/nh)
        A = np.array([[A[0, 0] * w / nw, 0.0, A[0, 2]], [0.0, A[1, 1] * h / nh, A[1, 2]]])
    # Pixel indices: index' + 0.5 = k (index + 0.5) + b  →  index' = k index + b + 0.5 k − 0.5.
    M = A.copy()
    M[0, 2] += 0.5 * A[0, 0] - 0.5
    M[1, 2] += 0.5 * A[1, 1] - 0.5
    return cv2.warpAffine(image, M, (int(size[0]), int(size[1])), flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0))


def _object_affine(obj: ObjectAnnotation, A: np.ndarray) -> ObjectAnnotation:
    return dataclasses.replace(obj, keypoints_2d=apply_affine(A, obj.keypoints_2d))


def affine_sample(sample: Sample, A: np.ndarray, size: tuple[int, int]) -> Sample:
    """Warp image, camera and 2D keypoints by ``A`` into an image of ``size`` (W, H).

    3D annotations are unchanged: the warp is a change of intrinsics (``Camera.affine``).
    """
    image = warp_image(sample.image, A, size)
    camera = sample.camera.affine(A, int(size[0]), int(size[1]))
    objects = tuple(_object_affine(o, A) for o in sample.objects)
    return dataclasses.replace(sample, image=image, camera=camera, objects=objects)


def flip_sample(sample: Sample) -> Sample:
    """Mirror left-right: image, camera, and every object as a proper (det +1) mirrored box.

    The mirrored box has ``R' = F R F``, ``t' = F t`` (``F = diag(−1, 1, 1)``) and its corner
    ``j`` is the mirror of the old corner ``FLIP_PERMUTATION[j]`` (the −x/+x pairs swap).
    """
    W = sample.camera.width
    image = np.ascontiguousarray(sample.image[:, ::-1])
    camera = sample.camera.flipped_horizontally()
    perm = list(FLIP_PERMUTATION)
    objects = []
    for o in sample.objects:
        kp2 = o.keypoints_2d.copy()
        kp2[:, 0] = W - kp2[:, 0]
        kp_cv = o.keypoints_3d_cv @ _FLIP.T
        objects.append(
            dataclasses.replace(
                o,
                rotation_cv=_FLIP @ o.rotation_cv @ _FLIP,
                translation_cv=_FLIP @ o.translation_cv,
                keypoints_2d=kp2[perm],
                keypoints_3d_gl=cv_to_gl(kp_cv[perm]),
            )
        )
    return dataclasses.replace(sample, image=image, camera=camera, objects=tuple(objects))


# ---------------------------------------------------------------------------------------------
# Photometric

_EIGVAL = np.array([0.2141788, 0.01817699, 0.00341571], dtype=np.float32)
_EIGVEC = np.array(
    [[-0.58752847, -0.69563484, 0.41340352],
     [-0.5832747, 0.00994535, -0.81221408],
     [-0.56089297, 0.71832671, 0.41158938]], dtype=np.float32,
)  # fmt: skip


def color_jitter(image: np.ndarray, rng: np.random.Generator, amount: float = 0.4,
                 pca_std: float = 0.1) -> np.ndarray:
    """Brightness / contrast / saturation jitter (random order, each ×(1 ± amount)) and PCA
    lighting noise; (H, W, 3) uint8 RGB → uint8."""
    img = image.astype(np.float32) / 255.0
    if amount > 0:
        gray = img @ np.array([0.299, 0.587, 0.114], dtype=np.float32)
        for op in rng.permutation(3):
            a = 1.0 + rng.uniform(-amount, amount)
            if op == 0:
                img = img * a
            elif op == 1:
                img = img * a + (1 - a) * gray.mean()
            else:
                img = img * a + (1 - a) * gray[..., None]
    if pca_std > 0:
        alpha = rng.normal(0.0, pca_std, 3).astype(np.float32)
        img = img + _EIGVEC @ (_EIGVAL * alpha)
    return (np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


# ---------------------------------------------------------------------------------------------
# Pipelines


def image_to_tensor(image: np.ndarray, mean=IMAGENET_MEAN, std=IMAGENET_STD):
    """(H, W, 3) uint8 RGB → torch float32 (3, H, W) normalised ``(img/255 − mean)/std``."""
    import torch

    x = torch.from_numpy(np.ascontiguousarray(image)).permute(2, 0, 1).float().div_(255.0)
    m = torch.tensor(mean, dtype=torch.float32)[:, None, None]
    s = torch.tensor(std, dtype=torch.float32)[:, None, None]
    return (x - m) / s


def preprocess(image_rgb: np.ndarray, camera: Camera, input_size: tuple[int, int],
               mean=IMAGENET_MEAN, std=IMAGENET_STD):
    """Letterbox an image for the network (inference).

    Args:
        image_rgb: (h, w, 3) uint8 RGB.
        camera: intrinsics of ``image_rgb``.
        input_size: network (W, H).

    Returns:
        (tensor (3, H, W) float32 normalised, A (2, 3) image → network pixels, camera in network
        pixels).
    """
    if image_rgb.ndim != 3 or image_rgb.shape[2] != 3:
        raise ValueError(f"preprocess: expected an (H, W, 3) RGB image, got {image_rgb.shape}")
    h, w = image_rgb.shape[:2]
    A = letterbox_affine((w, h), input_size)
    warped = warp_image(image_rgb, A, input_size)
    cam = camera.affine(A, int(input_size[0]), int(input_size[1]))
    return image_to_tensor(warped, mean, std), A, cam


@dataclass(frozen=True)
class Augmenter:
    """Sample → letterboxed (and, if ``train``, augmented) Sample of size ``input_size``.

    Training: random zoom in [scale_min, scale_max], centre shift ±shift of the frame, flip
    with probability ``flip``, colour jitter and PCA lighting. Evaluation: letterbox only.
    """

    data: DataConfig
    input_size: tuple[int, int]
    train: bool = True

    def __call__(self, sample: Sample, rng: np.random.Generator | None = None) -> Sample:
        rng = rng if rng is not None else np.random.default_rng()
        w, h = sample.camera.size
        if self.train:
            s = rng.uniform(self.data.scale_min, self.data.scale_max)
            c = (w / 2 + rng.uniform(-1, 1) * self.data.shift * w,
                 h / 2 + rng.uniform(-1, 1) * self.data.shift * h)
            A = letterbox_affine((w, h), self.input_size, scale=s, center=c)
        else:
            A = letterbox_affine((w, h), self.input_size)
        out = affine_sample(sample, A, self.input_size)
        if self.train:
            if rng.random() < self.data.flip:
                out = flip_sample(out)
            if self.data.color_jitter > 0 or self.data.pca_lighting > 0:
                img = color_jitter(out.image, rng, self.data.color_jitter, self.data.pca_lighting)
                out = dataclasses.replace(out, image=img)
        return out
