"""Free PnP (+ ground-plane scale) vs the upright fit on the plane: time and accuracy per box.

    .venv/bin/python benchmarks/bench_upright.py            # 400 boxes per noise level
    .venv/bin/python benchmarks/bench_upright.py --quick    # 100 boxes

Boxes of random size and yaw stand on a plane seen from 15-75 degrees above it, 0.6-3 m away,
480x640 portrait intrinsics. Their 8 projected corners get Gaussian pixel noise and optionally
the measured pull toward the centre (``--shrink``: the decoded corners' spread is ~0.9 of the
truth, docs/results.md "Where the AP goes"). Both solvers get the same keypoints and the true
relative dims; the free pose is rescaled onto the plane, as the evaluator does. Printed per noise
level: milliseconds per box (median), median rotation error (degrees), median |depth ratio - 1|
of the box centre, and the mean 3D IoU with the truth (``catpose.geometry.iou``); the upright
fit also with its options (``decode.upright_robust``'s Cauchy loss, ``decode.upright_yaw_starts``),
and a last noise level moves one corner far off (a misplaced or occluded corner).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from scipy.spatial.transform import Rotation

from catpose.geometry.box import Box
from catpose.geometry.camera import Camera, cv_to_gl
from catpose.geometry.iou import iou3d
from catpose.inference.pose import keypoint_size, metric_scale, solve_pnp, solve_upright
from catpose.structures import Plane

CAM = Camera(520.0, 520.0, 240.0, 320.0, 480, 640)
IDS = np.arange(1, 9)


def scene(rng: np.random.Generator) -> tuple[Box, Plane]:
    """A box standing on a plane in front of the camera (OpenCV frame)."""
    elev = rng.uniform(15, 75)
    tip = Rotation.from_euler("x", elev, degrees=True).as_matrix()
    up = tip @ np.array([0.0, -1.0, 0.0])  # image up, tipped toward the camera
    R = tip @ Rotation.from_euler("x", 180, degrees=True).as_matrix()
    R = R @ Rotation.from_euler("y", rng.uniform(-180, 180), degrees=True).as_matrix()
    scale = rng.uniform(0.1, 0.6, 3)
    dist = rng.uniform(0.6, 3.0)
    foot = dist * np.array([rng.uniform(-0.15, 0.15), rng.uniform(-0.1, 0.2), 1.0])
    box = Box(R, foot + 0.5 * scale[1] * up, scale)
    return box, Plane(cv_to_gl(foot), cv_to_gl(up))


VARIANTS = {  # name -> solve_upright options given the detection's 2D size (None = free PnP only)
    "free PnP + plane scale": None,
    "free PnP, then upright fit": lambda span: {},
    "  … with the Cauchy loss (0.05 × size)": lambda span: {"robust_scale_px": 0.05 * span},
    "  … with 4 yaw starts": lambda span: {"yaw_starts": 4},
}


def run(boxes: int, noise: float, shrink: float, outlier: float = 0.0, seed: int = 0) -> dict[str, dict[str, list]]:
    """Per variant: ms (PnP + fit), rotation error, |depth ratio - 1| and 3D IoU of each box.

    ``outlier``: one random corner moved by this fraction of the 2D size (a misplaced corner).
    """
    rng = np.random.default_rng(seed)
    out: dict[str, dict[str, list]] = {v: {"ms": [], "rot": [], "depth": [], "iou": []} for v in VARIANTS}
    for _ in range(boxes):
        box, plane = scene(rng)
        uv = CAM.project(box.keypoints)
        uv = uv[0] + (uv[1:] - uv[0]) * shrink + rng.normal(0, noise, (8, 2))
        span = keypoint_size(uv)
        if outlier > 0:
            angle = rng.uniform(0, 2 * np.pi)
            uv[rng.integers(8)] += outlier * span * np.array([np.cos(angle), np.sin(angle)])
        dims = box.scale / box.scale[1]
        sols = {}
        for name, options in VARIANTS.items():
            t0 = time.perf_counter()
            free = solve_pnp(uv, IDS, dims, CAM)
            sol = free if options is None or free is None else solve_upright(uv, IDS, dims, CAM, plane, free,
                                                                              **options(span))
            sols[name] = (sol, time.perf_counter() - t0)
        if any(sol is None for sol, _ in sols.values()):
            continue
        for name, (sol, dt) in sols.items():
            factor, _ = metric_scale(sol.keypoints_3d_cv, plane=plane)
            est = Box(sol.rotation_cv, sol.translation_cv * factor, sol.dims * factor)
            r = out[name]
            r["ms"].append(1e3 * dt)
            r["rot"].append(float(np.degrees(Rotation.from_matrix(est.rotation.T @ box.rotation).magnitude())))
            r["depth"].append(abs(np.linalg.norm(est.translation) / np.linalg.norm(box.translation) - 1))
            r["iou"].append(float(iou3d(est.keypoints, box.keypoints)))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--boxes", type=int, default=400)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quick", action="store_true", help="100 boxes per noise level")
    a = p.parse_args()
    if a.quick:
        a.boxes = 100
    print("| corner noise | solver | ms / box (median) | rotation error, ° (median) | |depth ratio − 1| (median) | mean 3D IoU |")
    print("|---|---|---:|---:|---:|---:|")
    for noise, shrink, outlier in ((1.0, 1.0, 0.0), (3.0, 1.0, 0.0), (6.0, 1.0, 0.0), (3.0, 0.9, 0.0), (3.0, 1.0, 0.3)):
        res = run(a.boxes, noise, shrink, outlier, a.seed)
        label = f"σ = {noise:g} px" + ("" if shrink == 1.0 else f", spread × {shrink:g}")
        label += "" if outlier == 0 else f", one corner off by {outlier:g} × size"
        for name, r in res.items():
            print(f"| {label} | {name} | {statistics.median(r['ms']):.2f} | {statistics.median(r['rot']):.2f} "
                  f"| {statistics.median(r['depth']):.4f} | {np.mean(r['iou']):.3f} |")


if __name__ == "__main__":
    main()
