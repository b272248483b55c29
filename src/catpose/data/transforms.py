"""Geometric and photometric transforms applied jointly to image, camera and annotations.

The image-level helpers (letterbox, affine maps, warping, normalisation) live in
:mod:`catpose.geometry.image`, shared with the predictor. All 2D affine maps act on **continuous pixel coordinates** (pixel-corner model: the
centre of pixel index ``i`` is at ``i + 0.5``), the model :class:`~catpose.geometry.camera.Camera`
uses. ``A`` is ``(2, 3)`` with ``[u', v'] = A @ [u, v, 1]``, axis-aligned (scale + shift).
Every transform returns a new :class:`~catpose.structures.Sample` whose image, camera
(``Camera.affine`` / ``flipped_horizontally``), keypoints and 3D poses agree, so 3D poses,
projections and targets stay consistent after augmentation.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from catpose.config import IMAGENET_MEAN, IMAGENET_STD, DataConfig
from catpose.geometry.box import FLIP_PERMUTATION
from catpose.geometry.camera import cv_to_gl
from catpose.geometry.image import apply_affine, letterbox_affine, normalize_image, warp_image
from catpose.structures import ObjectAnnotation, Sample

#: Mirror about the camera's y-z plane (OpenCV frame).
_FLIP = np.diag([-1.0, 1.0, 1.0])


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


#: Range of the Gaussian blur σ (pixels of the network input) drawn by :func:`camera_noise`.
BLUR_SIGMA = (0.4, 1.5)


def camera_noise(image: np.ndarray, rng: np.random.Generator, blur: float = 0.0,
                 noise: float = 0.0) -> np.ndarray:
    """Phone-camera softness and sensor noise; (H, W, 3) uint8 RGB → uint8.

    With probability ``blur`` a Gaussian blur of σ uniform in :data:`BLUR_SIGMA` pixels; then,
    if ``noise`` > 0, additive Gaussian noise of std uniform in [0, ``noise``]·255 per pixel and
    channel. Draws nothing from ``rng`` for a disabled effect (so a config without them keeps its
    random stream).
    """
    import cv2

    out = image
    if blur > 0 and rng.random() < blur:
        out = cv2.GaussianBlur(out, (0, 0), float(rng.uniform(*BLUR_SIGMA)))
    if noise > 0:
        std = 255.0 * float(rng.uniform(0.0, noise))
        n = rng.normal(0.0, std, out.shape).astype(np.float32)
        out = np.clip(out.astype(np.float32) + n + 0.5, 0, 255).astype(np.uint8)
    return out


# ---------------------------------------------------------------------------------------------
# Pipelines


def image_to_tensor(image: np.ndarray, mean=IMAGENET_MEAN, std=IMAGENET_STD):
    """(H, W, 3) uint8 RGB → torch float32 (3, H, W) normalised ``(img/255 − mean)/std``, by the
    predictor's own :func:`~catpose.geometry.image.normalize_image`."""
    import torch

    return torch.from_numpy(np.ascontiguousarray(normalize_image(image, mean, std).transpose(2, 0, 1)))


@dataclass(frozen=True)
class Augmenter:
    """Sample → letterboxed (and, if ``train``, augmented) Sample of size ``input_size``.

    Training: random zoom in [scale_min, scale_max], centre shift ±shift of the frame, flip
    with probability ``flip``, colour jitter and PCA lighting, blur and sensor noise
    (:func:`camera_noise`). Evaluation: letterbox only.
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
            if self.data.blur > 0 or self.data.noise > 0:
                out = dataclasses.replace(out, image=camera_noise(out.image, rng, self.data.blur, self.data.noise))
        return out
