"""Objectron-style hand-held camera paths around an object.

The world frame has +y up and the ground plane at y = 0. A path orbits a target point (the
object's box centre) over a random arc of azimuth, with slowly varying elevation and distance,
plus small hand-held jitter of position, aim and roll (sums of a few random sinusoids, so the
motion is smooth at 30 fps). The camera always looks at the target (± jitter), so the object
stays in view.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catpose.geometry.camera import Camera
from catpose.geometry.se3 import rigid_transform

#: Objectron's typical focal length relative to the portrait image height (1578 px / 1920 px).
OBJECTRON_FOCAL_OVER_HEIGHT = 0.822
FPS = 30.0


@dataclass(frozen=True, eq=False)
class CameraPath:
    """Per-frame cameras of one video.

    Attributes:
        camera: intrinsics (constant over the video, stored per frame).
        T_cv_from_world: (F, 4, 4) world → OpenCV camera frame of each frame.
        timestamps_us: (F,) capture times (30 fps).
    """

    camera: Camera
    T_cv_from_world: np.ndarray
    timestamps_us: np.ndarray

    def __len__(self) -> int:
        return len(self.T_cv_from_world)

    def eye(self, i: int) -> np.ndarray:
        """(3,) camera centre of frame ``i`` in the world."""
        T = self.T_cv_from_world[i]
        return -T[:3, :3].T @ T[:3, 3]


def random_intrinsics(rng: np.random.Generator, width: int, height: int) -> Camera:
    """Objectron-like intrinsics: f ≈ 0.82·H (± 15 %), principal point near the centre."""
    f = OBJECTRON_FOCAL_OVER_HEIGHT * max(width * 4 / 3, height) * rng.uniform(0.85, 1.15)
    cx = width / 2 + rng.normal(0, 0.01 * width)
    cy = height / 2 + rng.normal(0, 0.01 * height)
    return Camera(f, f, cx, cy, width, height)


def look_at(eye: np.ndarray, target: np.ndarray, roll: float = 0.0) -> np.ndarray:
    """(4, 4) T_cv_from_world of a camera at ``eye`` looking at ``target`` (world +y up)."""
    fwd = target - eye
    fwd = fwd / np.linalg.norm(fwd)
    up = np.array([0.0, 1.0, 0.0])
    right = np.cross(fwd, up)
    if np.linalg.norm(right) < 1e-6:
        right = np.array([1.0, 0.0, 0.0])
    right /= np.linalg.norm(right)
    down = np.cross(fwd, right)
    c, s = np.cos(roll), np.sin(roll)
    right, down = c * right + s * down, -s * right + c * down
    R_world_from_cv = np.stack([right, down, fwd], axis=1)
    return rigid_transform(R_world_from_cv.T, -R_world_from_cv.T @ eye)


def look_at_many(eye: np.ndarray, target: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """(F, 4, 4) T_cv_from_world for eyes (F, 3), targets (F, 3) and rolls (F,) (vectorised)."""
    fwd = target - eye
    fwd /= np.linalg.norm(fwd, axis=1, keepdims=True)
    right = np.cross(fwd, np.array([0.0, 1.0, 0.0]))
    degenerate = np.linalg.norm(right, axis=1) < 1e-6
    right[degenerate] = [1.0, 0.0, 0.0]
    right /= np.linalg.norm(right, axis=1, keepdims=True)
    down = np.cross(fwd, right)
    c, s = np.cos(roll)[:, None], np.sin(roll)[:, None]
    right, down = c * right + s * down, -s * right + c * down
    R_cv_from_world = np.stack([right, down, fwd], axis=1)  # rows = camera axes in the world
    T = np.tile(np.eye(4), (len(eye), 1, 1))
    T[:, :3, :3] = R_cv_from_world
    T[:, :3, 3] = -np.einsum("fij,fj->fi", R_cv_from_world, eye)
    return T


def _wobble(rng: np.random.Generator, t: np.ndarray, dims: int, freq=(0.1, 1.2)) -> np.ndarray:
    """(len(t), dims) smooth zero-mean noise with unit-ish amplitude (3 sinusoids per dim)."""
    out = np.zeros((len(t), dims))
    for _ in range(3):
        f = rng.uniform(*freq, size=dims)
        ph = rng.uniform(0, 2 * np.pi, size=dims)
        a = rng.uniform(0.3, 1.0, size=dims)
        out += a * np.sin(2 * np.pi * f * t[:, None] + ph)
    return out / 1.5


def orbit_path(rng: np.random.Generator, target: np.ndarray, radius: float, n_frames: int,
               width: int, height: int, fill: tuple[float, float] = (0.35, 0.75),
               elevation_deg: tuple[float, float] = (8.0, 60.0)) -> CameraPath:
    """A smooth hand-held orbit around ``target`` (world, metres).

    Args:
        target: (3,) point the camera aims at (the object's box centre).
        radius: radius of a sphere about ``target`` that encloses the object(s), metres.
        n_frames: number of frames (30 fps).
        width, height: image size in pixels.
        fill: range of the fraction of the image's smaller side the sphere should span.
        elevation_deg: range of the mean camera elevation above the horizon.
    """
    cam = random_intrinsics(rng, width, height)
    t = np.arange(n_frames) / FPS
    duration = max(t[-1], 1e-3) if n_frames > 1 else 1.0
    s = t / duration
    az0 = rng.uniform(0, 2 * np.pi)
    sweep = np.deg2rad(rng.uniform(30.0, 200.0)) * rng.choice([-1.0, 1.0])
    sweep *= min(1.0, duration / 6.0) ** 0.5  # shorter clips sweep less
    ease = 0.5 - 0.5 * np.cos(np.pi * s) if rng.random() < 0.5 else s
    az = az0 + sweep * ease
    elev0 = np.deg2rad(rng.uniform(*elevation_deg))
    elev = elev0 + np.deg2rad(rng.uniform(2.0, 12.0)) * _wobble(rng, s, 1, (0.2, 0.8))[:, 0]
    elev = np.clip(elev, np.deg2rad(2.0), np.deg2rad(80.0))
    half_px = min(width, height) / 2
    frac = rng.uniform(*fill)
    d0 = radius / np.sin(np.arctan(frac * half_px / cam.fx))
    dist = d0 * (1.0 + rng.uniform(0.03, 0.18) * _wobble(rng, s, 1, (0.2, 0.9))[:, 0])
    dist = np.maximum(dist, radius * 1.3)
    eye = target[None] + dist[:, None] * np.stack(
        [np.cos(elev) * np.sin(az), np.sin(elev), np.cos(elev) * np.cos(az)], -1)
    eye += radius * rng.uniform(0.0, 0.06) * _wobble(rng, t, 3, (0.3, 2.0))
    eye[:, 1] = np.maximum(eye[:, 1], 0.05)
    # Aim jitter; one video in five frames loosely, so the object drifts towards the borders
    # and is sometimes cut by them (as in hand-held captures).
    sloppy = rng.random() < 0.2
    aim = target[None] + radius * rng.uniform(*((0.25, 0.6) if sloppy else (0.0, 0.15))) * _wobble(rng, t, 3, (0.1, 1.0))
    roll = np.deg2rad(rng.uniform(0.0, 4.0)) * _wobble(rng, t, 1, (0.1, 1.0))[:, 0]
    T = look_at_many(eye, aim, roll)
    return CameraPath(cam, T, np.round(t * 1e6))
