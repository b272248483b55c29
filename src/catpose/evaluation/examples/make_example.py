"""Generate the bundled evaluation example (``gt.jsonl``, ``pred.jsonl``) from random scenes.

Each frame is a 480x640 portrait camera looking down at a ground plane with one or two boxes of
one category standing on it (ground truth, metric). Predictions are the same boxes with noise
in yaw, tilt, position and dimensions, given **up to scale** (height 1, ``scale_source =
"none"``) like a monocular detector's, with 2D keypoints = projection + pixel noise, a score that
drops with the yaw error, some missed objects and some low-score false positives, a few of them
of another category than the frame shows (false positives on a negative frame). A few objects get
visibility < 0.1 (they do not count).

Usage: ``python -m catpose.evaluation.examples.make_example [--out DIR] [--seed N]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from catpose.evaluation.formats import (
    FrameRecord,
    frame_record_from_poses,
    frame_record_from_sample,
    write_jsonl,
)
from catpose.geometry.box import Box
from catpose.geometry.camera import Camera, cv_to_gl, gl_to_cv
from catpose.structures import ObjectAnnotation, ObjectPose, Plane, Sample, is_symmetric

#: Category → typical [sx, sy, sz] in metres.
DIMENSIONS = {
    "bottle": (0.08, 0.24, 0.08),
    "chair": (0.55, 0.85, 0.6),
    "cup": (0.09, 0.11, 0.09),
    "shoe": (0.1, 0.11, 0.27),
}
SEED = 529
FRAMES_PER_CATEGORY = 8
CAMERA = Camera(500.0, 500.0, 240.0, 320.0, 480, 640)


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues rotation (3, 3) about unit ``axis``."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def _ground_point(up: np.ndarray, height: float, u: float, v: float) -> np.ndarray:
    ray = np.array([(u - CAMERA.cx) / CAMERA.fx, (v - CAMERA.cy) / CAMERA.fy, 1.0])
    return ray * (-height / float(up @ ray))


def _standing_pose(up: np.ndarray, base: np.ndarray, yaw: float, dims: np.ndarray):
    """R_cv, t_cv of a box whose bottom face centre is ``base`` with +y = ``up``."""
    fwd = np.array([0.0, 0.0, 1.0]) - up * up[2]
    z0 = -fwd / np.linalg.norm(fwd)  # facing the camera
    z = _rot(up, yaw) @ z0
    x = np.cross(up, z)
    R = np.stack([x, up, z], axis=1)
    return R, base + up * dims[1] / 2


def _scene(rng: np.random.Generator, cat: str, seq: int, fid: int) -> Sample:
    far = cat == "chair"
    height = rng.uniform(1.2, 1.6) if far else rng.uniform(0.5, 0.9)
    pitch = np.radians(rng.uniform(25, 45))
    up = np.array([0.0, -np.cos(pitch), -np.sin(pitch)])
    n_obj = 2 if rng.random() < 0.3 else 1
    objects = []
    us = [240.0] if n_obj == 1 else [150.0, 330.0]
    for u in us:
        dims = np.array(DIMENSIONS[cat]) * rng.uniform(0.85, 1.15, 3)
        base = _ground_point(up, height, u + rng.normal(0, 15), rng.uniform(360, 430))
        R, t = _standing_pose(up, base, rng.uniform(-np.pi, np.pi), dims)
        visibility = 0.05 if rng.random() < 0.1 else float(rng.uniform(0.4, 1.0))
        objects.append(
            ObjectAnnotation.from_pose(
                cat,
                R,
                t,
                dims,
                CAMERA,
                visibility=round(visibility, 3),
                symmetric=is_symmetric(cat),
                object_id=len(objects),
            )
        )
    plane = Plane(cv_to_gl(_ground_point(up, height, 240.0, 400.0)), cv_to_gl(up))
    image = np.zeros((CAMERA.height, CAMERA.width, 3), np.uint8)
    return Sample(image, CAMERA, tuple(objects), plane, f"{cat}/batch-{seq}/{seq}", fid)


def _noisy_pose(rng: np.random.Generator, obj: ObjectAnnotation, up: np.ndarray) -> ObjectPose:
    sigma_yaw = 12.0 if obj.category == "shoe" else 6.0
    dyaw = rng.normal(0, sigma_yaw)
    if rng.random() < 0.1:
        dyaw += rng.choice([-1, 1]) * rng.uniform(40, 120)  # gross orientation error
    tilt_axis = np.cross(up, rng.normal(size=3))
    tilt_axis /= np.linalg.norm(tilt_axis)
    R = _rot(tilt_axis, np.radians(rng.normal(0, 2))) @ _rot(up, np.radians(dyaw)) @ obj.rotation_cv
    dims = obj.scale * (1 + rng.normal(0, 0.07, 3))
    t = obj.translation_cv * (1 + rng.normal(0, 0.03)) + rng.normal(0, 0.01, 3) * obj.scale[1]
    box = Box(R, t, dims)
    h = dims[1]
    kp2 = CAMERA.project(box.keypoints) + rng.normal(0, 2.0, (9, 2))
    score = float(np.clip(0.95 - 0.01 * abs(dyaw) + rng.normal(0, 0.05), 0.05, 0.99))
    return ObjectPose(
        obj.category,
        round(score, 3),
        R,
        t / h,
        dims / h,
        dims / h,
        kp2,
        box.keypoints / h,
        scale_source="none",
    )


def _false_positive(
    rng: np.random.Generator, cat: str, up: np.ndarray, height: float
) -> ObjectPose:
    dims = np.array(DIMENSIONS[cat])
    base = _ground_point(up, height, rng.uniform(60, 420), rng.uniform(340, 600))
    R, t = _standing_pose(up, base, rng.uniform(-np.pi, np.pi), dims)
    box = Box(R, t, dims)
    h = dims[1]
    return ObjectPose(
        cat,
        round(float(rng.uniform(0.05, 0.4)), 3),
        R,
        t / h,
        dims / h,
        dims / h,
        CAMERA.project(box.keypoints),
        box.keypoints / h,
        scale_source="none",
    )


def make_example(seed: int = SEED) -> tuple[list[FrameRecord], list[FrameRecord]]:
    """(ground-truth records, prediction records), deterministic for a given seed."""
    rng = np.random.default_rng(seed)
    # false detections of other categories (on frames negative for them) draw from their own
    # stream, so the frames, boxes and in-category predictions do not depend on them
    rng_other = np.random.default_rng(seed + 1)
    gts, preds = [], []
    for cat in DIMENSIONS:
        for i in range(FRAMES_PER_CATEGORY):
            sample = _scene(rng, cat, seq=i // 4, fid=10 * (i % 4))
            up = gl_to_cv(sample.plane.normal_gl)
            height = float(-(gl_to_cv(sample.plane.center_gl) @ up))
            poses = [_noisy_pose(rng, o, up) for o in sample.objects if rng.random() > 0.1]
            if rng.random() < 0.2:
                poses.append(_false_positive(rng, cat, up, height))
            if rng_other.random() < 0.15:
                other = str(rng_other.choice([c for c in DIMENSIONS if c != cat]))
                poses.append(_false_positive(rng_other, other, up, height))
            gts.append(frame_record_from_sample(sample))
            preds.append(frame_record_from_poses(sample, poses))
    return gts, preds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    parser.add_argument("--seed", type=int, default=SEED)
    args = parser.parse_args(argv)
    gts, preds = make_example(args.seed)
    write_jsonl(args.out / "gt.jsonl", gts)
    write_jsonl(args.out / "pred.jsonl", preds)
    print(f"wrote {len(gts)} frames to {args.out / 'gt.jsonl'} and {args.out / 'pred.jsonl'}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
