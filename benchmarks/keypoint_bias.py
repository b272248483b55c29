"""Systematic keypoint and depth bias of an estimator (the numbers behind docs/results.md's error budget).

From a ground-truth / prediction file pair (``catpose val`` writes both):

- per category, the median ratio of the matched prediction's (metric, rescaled) centre distance to
  the ground truth's, its median |log|, and the |log ratio| by the angle between the camera ray
  and the ground plane (grazing views amplify a bottom-corner error);
- the spread of the predicted 2D cuboid (mean corner distance from the corner centroid) over the
  ground truth's, and the image-y error of the four bottom corners (after PnP).

With ``--weights W --data DIR`` it also runs the predictor on every ``--every``-th frame and
reports, per class, the spread of the **decoded** corner keypoints (about the detection's centre,
before PnP) over the truth's, matched as ``catpose calibrate-spread`` matches them. (Session 11's
figures in docs/results.md came from an earlier matching of this script: nearest object of any
category, spread about the keypoints' centroid, symmetric categories left out.)

    python benchmarks/keypoint_bias.py --gt runs/v/gt.jsonl --pred runs/v/pred_disp_heatmap.jsonl \\
        [--weights default --data data/synth9r/val --every 15 --decode flip_test=false]

Symmetric categories (bottle, cup) are left out of the 2D statistics (their corner order is free).
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np

from catpose.evaluation import read_jsonl
from catpose.evaluation.budget import matched_objects
from catpose.evaluation.evaluator import rescale_factor
from catpose.structures import SYMMETRIC_CATEGORIES

BOTTOM = [1, 2, 5, 6]  # keypoints with object y = -0.5


def spread(points: np.ndarray) -> float:
    """Mean distance of (8, 2) corners from their centroid."""
    return float(np.linalg.norm(points - points.mean(0), axis=1).mean())


def matched_pairs(gt_path, pred_path):
    """(gt frame, gt object, predicted object) for every matched prediction (the evaluator's rule)."""
    gts = {f.key: f for f in read_jsonl(gt_path)}
    for frame in read_jsonl(pred_path, kind="pred"):
        g = gts.get(frame.key)
        if g is not None:
            for k, o in matched_objects(g, frame):
                yield g, o, frame.objects[k]


def file_stats(gt_path, pred_path) -> None:
    depth: dict[str, list[tuple[float, float]]] = {}
    spreads, bottom = [], []
    for g, o, p in matched_pairs(gt_path, pred_path):
        s = rescale_factor(p, o, g, "auto")
        ratio = np.linalg.norm(p.keypoints_3d[0] * s) / np.linalg.norm(o.keypoints_3d[0])
        angle = np.nan
        if g.plane is not None:
            c = o.keypoints_3d[0]
            angle = np.degrees(np.arcsin(abs(c @ g.plane.normal_gl) / np.linalg.norm(c)))
        depth.setdefault(o.category, []).append((ratio, angle))
        if o.category not in SYMMETRIC_CATEGORIES:
            spreads.append(spread(p.keypoints_2d[1:]) / spread(o.keypoints_2d[1:]))
            bottom.append(float((p.keypoints_2d[BOTTOM, 1] - o.keypoints_2d[BOTTOM, 1]).mean()))
    print(f"{pred_path}: centre distance / ground truth's (matched, after rescaling)")
    print("| category | n | median ratio | median abs log | p10 | p90 |")
    print("|---|---:|---:|---:|---:|---:|")
    for cat, v in sorted(depth.items()):
        r = np.array(v)[:, 0]
        print(f"| {cat} | {len(r)} | {np.median(r):.3f} | {np.median(np.abs(np.log(r))):.3f} | "
              f"{np.percentile(r, 10):.3f} | {np.percentile(r, 90):.3f} |")
    allv = np.concatenate([np.array(v) for v in depth.values()])
    for lo, hi in ((0, 10), (10, 20), (20, 35), (35, 90)):
        sel = (allv[:, 1] >= lo) & (allv[:, 1] < hi)
        if sel.any():
            print(f"ray-to-plane angle {lo}-{hi} deg: n={sel.sum()}, median abs log ratio "
                  f"{np.median(np.abs(np.log(allv[sel, 0]))):.3f}")
    print(f"2D cuboid spread / ground truth's (after PnP, non-symmetric): median {np.median(spreads):.4f}, "
          f"mean {np.mean(spreads):.4f}, n={len(spreads)}; bottom corners' image-y error median "
          f"{np.median(bottom):.3f} px, mean {np.mean(bottom):.3f} px")


def decoded_stats(weights: str, data: str, every: int, decode: dict) -> None:
    """Per class, the decoded corners' spread over the truth's: the measurement that
    ``catpose calibrate-spread`` fits its factors with (:func:`catpose.inference.calibrate.fit_corner_spread`;
    the predictor's own ``corner_spread`` is ignored, so this is the uncorrected bias)."""
    from catpose import Predictor
    from catpose.data.read import read_samples
    from catpose.inference.calibrate import fit_corner_spread

    predictor = Predictor.pretrained(weights, decode_cfg=decode)  # "default", a bundled name or a path
    fit = fit_corner_spread(predictor, itertools.islice(read_samples(data), 0, None, every), min_count=1)
    print(f"{data} (every {every}th frame, {fit.frames} frames, decode {decode}): decoded corner spread / "
          f"ground truth's (matched, fully visible), per class:")
    print(fit.table())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gt", required=True)
    ap.add_argument("--pred", required=True)
    ap.add_argument("--weights")
    ap.add_argument("--data")
    ap.add_argument("--every", type=int, default=15)
    ap.add_argument("--decode", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()
    file_stats(args.gt, args.pred)
    if args.weights and args.data:
        import yaml

        decode = {k: yaml.safe_load(v) for k, v in (d.split("=", 1) for d in args.decode)}
        decoded_stats(args.weights, args.data, args.every, decode)


if __name__ == "__main__":
    main()
