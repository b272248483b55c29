"""Sessions 29–30 (docs/results.md): the pictures docs/images/zoom_s29.jpg and boxfit_s30.jpg — on the 480x640 val
pool, the first frame of each category (every 7th of its first 600) whose box a decoding option moves by 4 px or
more, cut around the object: ground truth green, the bundled decoding without the option blue, with it red. Val
frames only. Each picture was made with the bundle of its session (zoom_s29.jpg before the box fit was bundled).

    .venv/bin/python scripts/rules/s29_sheet.py                 # the zoomed crop: runs/s29_zoom_tiles.png
    .venv/bin/python scripts/rules/s29_sheet.py --option box_fit  # the box fit: runs/s30_boxfit_tiles.png
"""

from __future__ import annotations

import argparse
import itertools

import cv2
import numpy as np

from catpose.data.read import read_samples
from catpose.inference.predictor import Predictor
from catpose.viz.overlay import contact_sheet, draw_cuboid, write_png

CATEGORIES = ("bike", "bottle", "camera", "cup", "laptop", "shoe", "cereal_box", "book")
#: The bundle without each option: the zoomed crop off (session 29), the box fit off with stage 18's spread (session 30).
WITHOUT = {
    "zoom": {"zoom_fill": 0.0, "zoom_class_fill": {}},
    "box_fit": {"box_fit": "none", "corner_spread": {
        "bike": 1.1359, "book": 1.751, "bottle": 1.0095, "camera": 1.1059, "cereal_box": 1.0037, "chair": 1.098,
        "cup": 1.0325, "laptop": 1.0277, "mug": 1.3152, "shoe": 1.0562}},
}
OUT = {"zoom": "runs/s29_zoom_tiles.png", "box_fit": "runs/s30_boxfit_tiles.png"}


def first_changed(cat: str, plain: Predictor, zoom: Predictor) -> np.ndarray | None:
    """The tile of ``cat``'s first frame whose box ``zoom``'s decoding moves by >= 4 px from ``plain``'s, or None."""
    for s in itertools.islice(read_samples(f"data/synth9r_hr/val/{cat}"), 0, 600, 7):
        a = [p for p in plain.predict(s.image, s.camera, plane=s.plane) if p.category == cat]
        b = [p for p in zoom.predict(s.image, s.camera, plane=s.plane) if p.category == cat]
        if not a or not b or np.abs(a[0].keypoints_2d - b[0].keypoints_2d).max() < 4:
            continue
        gt = min(s.objects, key=lambda o: np.linalg.norm(np.asarray(o.keypoints_2d)[0] - a[0].keypoints_2d[0]))
        boxes = [(np.asarray(gt.keypoints_2d), (0, 255, 0)), (a[0].keypoints_2d, (60, 140, 255)),
                 (b[0].keypoints_2d, (255, 40, 40))]
        img = s.image.copy()
        for k, colour in boxes:
            img = draw_cuboid(img, k, colour, 1, False)
        pts = np.vstack([k for k, _ in boxes])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        c, half = (lo + hi) / 2, max(float((hi - lo).max()) * 0.65, 40.0)
        h, w = img.shape[:2]
        x0, y0 = int(max(c[0] - half * 0.75, 0)), int(max(c[1] - half, 0))
        x1, y1 = int(min(c[0] + half * 0.75, w)), int(min(c[1] + half, h))
        return cv2.resize(img[y0:y1, x0:x1], (240, 320), interpolation=cv2.INTER_CUBIC)
    return None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--option", choices=sorted(WITHOUT), default="zoom")
    option = ap.parse_args().option
    plain = Predictor.pretrained()
    plain.decode_cfg = plain.decode_cfg.replace(**WITHOUT[option])
    bundled = Predictor.pretrained()
    tiles = {c: first_changed(c, plain, bundled) for c in CATEGORIES}
    tiles = {c: t for c, t in tiles.items() if t is not None}
    write_png(OUT[option], contact_sheet(list(tiles.values()), cols=4, tile_size=(240, 320), labels=list(tiles)))
    print(f"{OUT[option]}: {len(tiles)} tiles")


if __name__ == "__main__":
    main()
