"""Draw the tracker's prior-frame cues for one annotated frame: docs/images/tracker_cues.png.

Panels: the frame with its cuboid; the seed's 9 keypoint heatmaps (max over channels); its 16
affinity fields (hue = direction of the corner→centre unit vector, summed over the 8 corners);
CenterPoseTrack's centre + 8 corner heatmaps.

Usage:
    python scripts/tracker_cues_figure.py DATA --out docs/images/tracker_cues.png [--frame 5] [--upscale 2]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np
import torch

from catpose.tracking.cues import (
    CueConfig,
    affinity_fields,
    centerposetrack_heatmaps,
    keypoint_heatmaps,
)
from catpose.tracking.sources import iter_objectron
from catpose.viz.overlay import GT_COLOR, draw_cuboid, write_png


def _heat(h: np.ndarray) -> np.ndarray:
    return cv2.applyColorMap((np.clip(h, 0, 1) * 255).astype(np.uint8), cv2.COLORMAP_INFERNO)[:, :, ::-1]


def _field(f: np.ndarray) -> np.ndarray:
    u, v = f[0::2].sum(0), f[1::2].sum(0)
    mag = np.clip(np.hypot(u, v), 0, 1)
    hue = ((np.arctan2(v, u) + np.pi) / (2 * np.pi) * 179).astype(np.uint8)
    hsv = np.stack([hue, np.full_like(hue, 255), (mag * 255).astype(np.uint8)], axis=-1)
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--frame", type=int, default=0, help="index of the annotated frame to draw")
    ap.add_argument("--upscale", type=int, default=2)
    args = ap.parse_args(argv)
    frame = next((f for i, f in enumerate(iter_objectron(args.data)) if i >= args.frame and f.sample.objects), None)
    if frame is None:
        print(f"{args.data}: no annotated frame at or after index {args.frame}", file=sys.stderr)
        return 2
    k = args.upscale
    img = cv2.resize(frame.image, None, fx=k, fy=k, interpolation=cv2.INTER_NEAREST)
    kp = torch.tensor(np.stack([o.keypoints_2d for o in frame.sample.objects]) * k, dtype=torch.float32)[None]
    size = img.shape[:2]
    cfg = CueConfig()
    panels = [img.copy()]
    for o in frame.sample.objects:
        panels[0] = draw_cuboid(panels[0], o.keypoints_2d * k, GT_COLOR, 1, draw_indices=False)
    panels.append(_heat(keypoint_heatmaps(kp, None, size, cfg)[0].amax(0).numpy()))
    panels.append(_field(affinity_fields(kp, None, size, cfg)[0].numpy()))
    panels.append(_heat(centerposetrack_heatmaps(kp, None, size)[0].amax(0).numpy()))
    gap = np.full((size[0], 4, 3), 255, np.uint8)
    sheet = np.concatenate([x for p in panels for x in (p, gap)][:-1], axis=1)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_png(args.out, sheet)
    print(f"wrote {args.out} ({sheet.shape[1]}x{sheet.shape[0]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
