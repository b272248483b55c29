"""Benchmark: vectorised exact 3D IoU (iou3d_batch) vs the per-pair Qhull reference, one core.

Both run in the same process on the same evaluation-like pairs (a box and a perturbed copy of it,
like a prediction and its ground truth); the reference runs on a subset. Prints a table with
seconds, pairs/s and the speed ratio, plus the largest |batch − reference| on the subset.

    .venv/bin/python benchmarks/bench_iou.py            # 20,000 batch pairs, 300 reference
    .venv/bin/python benchmarks/bench_iou.py --quick    # a few seconds
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: must be set before numpy is imported

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from catpose.geometry import UNIT_KEYPOINTS, iou3d_batch, iou3d_reference, symmetric_iou3d  # noqa: E402


def make_pairs(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(n, 9, 3) ground-truth-like boxes in front of a camera and perturbed "predictions"."""
    rng = np.random.default_rng(seed)
    R = Rotation.random(n, random_state=rng).as_matrix()
    t = rng.normal(size=(n, 3)) * [0.3, 0.3, 0.5] + [0.0, 0.0, -2.0]
    s = rng.uniform(0.1, 1.0, size=(n, 3))
    turn = Rotation.from_rotvec(rng.normal(size=(n, 3)) * np.radians(10)).as_matrix()
    R2 = R @ turn
    t2 = t + rng.normal(size=(n, 3)) * 0.08
    s2 = s * rng.uniform(0.8, 1.25, size=(n, 3))
    gt = (UNIT_KEYPOINTS[None] * s[:, None]) @ R.transpose(0, 2, 1) + t[:, None]
    pred = (UNIT_KEYPOINTS[None] * s2[:, None]) @ R2.transpose(0, 2, 1) + t2[:, None]
    return pred, gt


def best_of(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=20_000, help="pairs for iou3d_batch")
    parser.add_argument("--ref-pairs", type=int, default=300, help="pairs for iou3d_reference")
    parser.add_argument("--sym-pairs", type=int, default=200, help="pairs for symmetric_iou3d")
    parser.add_argument("--repeats", type=int, default=3, help="best-of repeats for the batch")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="2,000 / 50 / 20 pairs, 1 repeat")
    args = parser.parse_args(argv)
    if args.quick:
        args.pairs, args.ref_pairs, args.sym_pairs, args.repeats = 2_000, 50, 20, 1
    pred, gt = make_pairs(max(args.pairs, args.ref_pairs), args.seed)

    ref_out = np.empty(args.ref_pairs)

    def run_reference():
        for i in range(args.ref_pairs):
            ref_out[i] = iou3d_reference(pred[i], gt[i])

    t_ref = best_of(run_reference, 1)
    batch_out = iou3d_batch(pred[: args.pairs], gt[: args.pairs])  # warm-up + result
    t_batch = best_of(lambda: iou3d_batch(pred[: args.pairs], gt[: args.pairs]), args.repeats)
    t_sym = best_of(lambda: [symmetric_iou3d(pred[i], gt[i]) for i in range(args.sym_pairs)], 1)
    max_diff = float(np.max(np.abs(batch_out[: args.ref_pairs] - ref_out)))

    rate_ref = args.ref_pairs / t_ref
    # The symmetric row counts box pairs (100 IoUs each); its ratio is against 100 reference calls.
    rows = [
        ("iou3d_reference (loops + Qhull)", args.ref_pairs, t_ref, rate_ref, 1.0),
        ("iou3d_batch (vectorised)", args.pairs, t_batch, args.pairs / t_batch, None),
        ("symmetric_iou3d (100 rotations)", args.sym_pairs, t_sym, args.sym_pairs / t_sym, 100.0),
    ]
    print(f"{'impl':34s} {'pairs':>7s} {'seconds':>9s} {'pairs/s':>10s} {'ratio':>7s}")
    for name, n, sec, rate, ious_per_pair in rows:
        ratio = rate * (ious_per_pair or 1.0) / rate_ref
        print(f"{name:34s} {n:7d} {sec:9.3f} {rate:10.0f} {ratio:6.1f}x")
    overlap = float(np.mean(batch_out > 0))
    print(f"max |batch - reference| on {args.ref_pairs} pairs: {max_diff:.2e}; "
          f"pairs with IoU > 0: {overlap:.0%}; mean IoU {batch_out.mean():.3f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
