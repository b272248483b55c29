"""Contact sheets: several instances per category with their ground-truth cuboids drawn."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from catpose.data.synth.scene import SceneOptions
from catpose.data.synth.video import generate_video, instance_seed
from catpose.geometry.box import EDGES
from catpose.structures import CATEGORIES, Sample


def _draw_cuboid(image: np.ndarray, keypoints_2d: np.ndarray, color=(255, 255, 0), thickness: int = 1) -> np.ndarray:
    """Draw the 12 box edges (and the front face in another colour) on an RGB image."""
    try:
        from catpose.viz.overlay import draw_cuboid
    except ImportError:
        draw_cuboid = None
    out = image.copy()
    if draw_cuboid is not None:  # the project's overlay (may draw in place or return a copy)
        res = draw_cuboid(out, keypoints_2d, color, thickness, draw_indices=False)
        return res if isinstance(res, np.ndarray) else out
    kp = np.round(np.asarray(keypoints_2d) * 4).astype(np.int32)  # 2 bits of sub-pixel precision
    for i, j in EDGES:
        front = i in (2, 4, 6, 8) and j in (2, 4, 6, 8)
        cv2.line(out, tuple(kp[i]), tuple(kp[j]), (255, 80, 80) if front else color, thickness, cv2.LINE_AA, 2)
    cv2.circle(out, tuple(kp[0]), 2 * 4, color, -1, cv2.LINE_AA, 2)
    return out


def annotate(sample: Sample, label: str = "") -> np.ndarray:
    """The sample's image with every object's cuboid and an optional label."""
    img = sample.image
    for obj in sample.objects:
        img = _draw_cuboid(img, obj.keypoints_2d)
    if label:
        img = img.copy()
        (tw, th), _ = cv2.getTextSize(label, cv2.FONT_HERSHEY_SIMPLEX, 0.4, 1)
        img[: th + 8, : tw + 6] = (img[: th + 8, : tw + 6] * 0.35).astype(np.uint8)
        cv2.putText(img, label, (3, th + 3), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
    return img


def contact_sheet(categories: Sequence[str], per_category: int = 4, size: tuple[int, int] = (192, 256),
                  seed: int = 0, split: str = "train", postprocess: bool = True) -> np.ndarray:
    """(rows·H, cols·W, 3) uint8: one row per category, ``per_category`` instances per row.

    Each cell is one frame of a fresh scene of that instance with its GT cuboid (front face marked),
    as training sees it (shading, shadows, clutter, the phone-camera pipeline with
    ``postprocess``), but no occluders and at most one distractor, so that the objects are easy
    to see.
    """
    rows = []
    for cat in categories:
        cells = []
        for k in range(per_category):
            s = instance_seed(split, k, seed)
            frame = generate_video(cat, s, seed * 7919 + 31 * k + CATEGORIES.index(cat), 1, size,
                                   options=SceneOptions(max_distractors=1, occluder_prob=0.0), postprocess=postprocess)[0]
            from catpose.data.synth.shapes import make_object

            variant = make_object(cat, s).variant
            cells.append(annotate(frame, f"{cat} {variant}"))
        rows.append(np.concatenate(cells, axis=1))
    return np.concatenate(rows, axis=0)
