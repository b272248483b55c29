"""Contact sheets: several instances per category with their ground-truth cuboids drawn (tiled and
drawn by :mod:`catpose.viz.overlay`, the one contact-sheet and cuboid-drawing code)."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from catpose.data.synth.scene import SceneOptions
from catpose.data.synth.video import generate_video, instance_seed
from catpose.structures import CATEGORIES, Sample
from catpose.viz.overlay import contact_sheet as tile_images
from catpose.viz.overlay import draw_cuboid


def annotate(sample: Sample, label: str = "") -> np.ndarray:
    """The sample's image with every object's cuboid and an optional label."""
    img = sample.image
    for obj in sample.objects:
        img = draw_cuboid(img.copy(), obj.keypoints_2d, (255, 255, 0), 1, draw_indices=False)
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
    cells = []
    for cat in categories:
        for k in range(per_category):
            s = instance_seed(split, k, seed)
            frame = generate_video(cat, s, seed * 7919 + 31 * k + CATEGORIES.index(cat), 1, size,
                                   options=SceneOptions(max_distractors=1, occluder_prob=0.0), postprocess=postprocess)[0]
            from catpose.data.synth.shapes import make_object

            variant = make_object(cat, s).variant
            cells.append(annotate(frame, f"{cat} {variant}"))
    return tile_images(cells, cols=per_category, pad=0)
