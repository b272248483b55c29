"""Small, exactly consistent fixture samples for tests (any area) and benchmarks.

A fixture sequence is a static scene seen by a moving camera, as in Objectron: objects stand on
the ground plane ``y = 0`` of a world frame whose +y is up; the camera orbits the origin. Every
Sample carries ``T_world_from_cam`` (Objectron ``camera/extrinsics``: the Objectron/OpenGL
camera frame → world), the ground plane in the camera frame and per object the OpenCV pose,
both keypoint sets (``ObjectAnnotation.from_pose``), visibility and symmetry/mug flags.

The intrinsics are deliberately asymmetric (fx ≠ fy, principal point off centre) so that a
swapped landscape/portrait conversion cannot pass a projection check. Written out (any form),
a fixture frame carries a landscape ``camera/intrinsics`` K and the ``camera/projection`` P that
ARKit builds from that K (``docs/conventions.md``), so K and P agree, the reader takes the
camera from P, and its check that ``point_3d`` reprojects onto ``point_2d`` is exercised.
:func:`objectron_record_camera` is the camera of a published Objectron record, for tests of the
portrait conversion at Objectron's own sizes.

Example:
    >>> samples = make_fixture_samples(4, 2, seed=0)
    >>> samples[0].image.shape, len(samples[0].objects)
    ((64, 48, 3), 2)
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from catpose.geometry.camera import M_CV_TO_GL, Camera
from catpose.geometry.se3 import rigid_transform, rotation_y
from catpose.structures import MUG_CATEGORY, ObjectAnnotation, Plane, Sample, is_symmetric

#: Default categories cycled through by the fixtures: two symmetric ones first.
FIXTURE_CATEGORIES = (
    "cup",
    "bottle",
    "chair",
    "shoe",
    "book",
    "camera",
    "laptop",
    "cereal_box",
    "bike",
)

#: Typical metric sizes [sx, sy, sz] per category (m), randomly perturbed per instance.
_TYPICAL_SCALE = {
    "bike": (0.6, 1.0, 1.7),
    "book": (0.16, 0.04, 0.23),
    "bottle": (0.08, 0.25, 0.08),
    "camera": (0.12, 0.08, 0.08),
    "cereal_box": (0.2, 0.3, 0.07),
    "chair": (0.5, 0.9, 0.5),
    "cup": (0.09, 0.1, 0.09),
    "laptop": (0.33, 0.22, 0.23),
    "shoe": (0.1, 0.11, 0.28),
}


#: Landscape ``camera/intrinsics`` of a published Objectron cup record (1920x1440 sensor).
OBJECTRON_CUP_K = np.array([[1589.2, 0.0, 941.26], [0.0, 1589.2, 716.09], [0.0, 0.0, 1.0]])
OBJECTRON_CUP_K.setflags(write=False)


def objectron_record_camera(size: tuple[int, int] = (480, 640), convention: str = "arkit") -> Camera:
    """Portrait intrinsics of :data:`OBJECTRON_CUP_K` for a frame of ``size = (width, height)``."""
    return Camera.from_objectron(OBJECTRON_CUP_K, *size, convention=convention)


def fixture_camera(size: tuple[int, int] = (48, 64)) -> Camera:
    """Asymmetric pinhole intrinsics for an image of ``size = (width, height)`` pixels."""
    w, h = size
    f = 1.3 * max(w, h)
    return Camera(fx=f * 0.97, fy=f * 1.03, cx=w * 0.47, cy=h * 0.53, width=w, height=h)


def _look_at_world_from_cam_cv(position: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(3, 3) rotation OpenCV camera frame → world (+y up) for a camera at ``position``."""
    fwd = target - position
    fwd /= np.linalg.norm(fwd)
    down = np.array([0.0, -1.0, 0.0])
    right = np.cross(down, fwd)
    right /= np.linalg.norm(right)
    down = np.cross(fwd, right)
    return np.stack([right, down, fwd], axis=1)


def _image(rng: np.random.Generator, size: tuple[int, int]) -> np.ndarray:
    w, h = size
    low = rng.integers(0, 256, size=(max(2, h // 8), max(2, w // 8), 3), dtype=np.uint8)
    img = cv2.resize(low, (w, h), interpolation=cv2.INTER_LINEAR)
    noise = rng.integers(-12, 13, size=img.shape)
    return np.clip(img.astype(np.int16) + noise, 0, 255).astype(np.uint8)


def make_fixture_sequence(
    n_frames: int,
    n_objects: int,
    seed: int = 0,
    size: tuple[int, int] = (48, 64),
    *,
    categories: Sequence[str] | None = None,
    sequence_id: str | None = None,
    camera: Camera | None = None,
) -> list[Sample]:
    """One video: ``n_frames`` consistent frames of ``n_objects`` static objects.

    Args:
        n_frames: frames in the sequence.
        n_objects: objects in every frame (multi-object frames when > 1).
        seed: RNG seed (deterministic output).
        size: (width, height) of the images; (48, 64) is a 3:4 portrait like Objectron.
        categories: categories to cycle through (default :data:`FIXTURE_CATEGORIES`, starting
            with the symmetric cup and bottle; seeds 2k and 2k+1 share a category set and
            start at category 2k); the cups of every odd seed are mugs.
        sequence_id: e.g. ``"cup/batch-1/3"`` (default from the first category and the seed).
        camera: intrinsics (default :func:`fixture_camera`).
    """
    rng = np.random.default_rng(seed)
    cats = list(categories or FIXTURE_CATEGORIES)
    cam = camera or fixture_camera(size)

    # Objects in the world: standing side by side on y = 0 (no interpenetration), with
    # the proportions of their category; the camera orbits at a distance fitting the row.
    specs = []
    for k in range(n_objects):
        cat = cats[(k + 2 * (seed // 2)) % len(cats)] if categories is None else cats[k % len(cats)]
        typical = np.asarray(_TYPICAL_SCALE.get(cat, (0.2, 0.2, 0.2)))
        # category proportions, sizes pulled towards 0.3 m so that small and large classes
        # both stay visible in tiny images
        size = typical * np.sqrt(0.3 / typical.max()) * rng.uniform(0.85, 1.15, 3)
        specs.append((cat, size, rng.uniform(-np.pi, np.pi)))
    footprints = [float(np.hypot(sz[0], sz[2])) for _, sz, _ in specs]  # diameter of the xz circle
    gap = 0.03
    row = sum(footprints) + gap * max(len(specs) - 1, 0)
    x = -row / 2
    objects_world = []
    for k, ((cat, size, yaw), d) in enumerate(zip(specs, footprints, strict=True)):
        pos = np.array([x + d / 2, size[1] / 2, rng.uniform(-0.02, 0.02)])
        x += d + gap
        mug = cat == MUG_CATEGORY and seed % 2 == 1
        objects_world.append((cat, rotation_y(yaw), pos, size, bool(mug), f"{cat}-{seed}-{k}"))

    first = objects_world[0][0] if objects_world else cats[0]
    seq_id = sequence_id or f"{first}/batch-{seed % 7 + 1}/{seed}"
    tallest = max((sz[1] for _, sz, _ in specs), default=0.2)
    extent = max(row, tallest, 0.2)
    # fit the scene into the narrower field of view of the image (with margin)
    half_fov = np.arctan2(0.5 * min(cam.width / cam.fx, cam.height / cam.fy), 1.0)
    radius = rng.uniform(1.15, 1.35) * (extent / 2) / np.tan(half_fov) + extent / 2
    height = radius * rng.uniform(0.3, 0.5)
    target = np.array([0.0, tallest / 3, 0.0])
    theta0 = rng.uniform(-0.6, 0.6)  # look at the row from its front side
    samples = []
    for i in range(n_frames):
        theta = theta0 + 0.04 * i
        c = np.array([radius * np.sin(theta), height, radius * np.cos(theta)])
        R_w_cv = _look_at_world_from_cam_cv(c, target)
        R_w_gl = R_w_cv @ M_CV_TO_GL  # p_world = R_w_cv · p_cv = R_w_cv · M · p_gl
        T_wc = rigid_transform(R_w_gl, c)
        R_cv_w, t_cv_w = R_w_cv.T, -R_w_cv.T @ c  # world → OpenCV camera
        objs = []
        for k, (cat, R_o, p_o, s, mug, inst) in enumerate(objects_world):
            objs.append(
                ObjectAnnotation.from_pose(
                    cat,
                    R_cv_w @ R_o,
                    R_cv_w @ p_o + t_cv_w,
                    s,
                    cam,
                    visibility=float(np.round(rng.uniform(0.5, 1.0), 3)),
                    symmetric=is_symmetric(cat, mug),
                    mug=mug,
                    object_id=k,
                    instance_id=inst,
                )
            )
        R_gl_w = R_w_gl.T
        plane = Plane(R_gl_w @ (np.zeros(3) - c), R_gl_w @ np.array([0.0, 1.0, 0.0]))
        samples.append(
            Sample(
                image=_image(rng, (cam.width, cam.height)),
                camera=cam,
                objects=tuple(objs),
                plane=plane,
                sequence_id=seq_id,
                frame_id=i,
                timestamp_us=float(i * 33333),
                T_world_from_cam=T_wc,
            )
        )
    return samples


def make_fixture_samples(
    n_frames: int,
    n_objects: int = 2,
    seed: int = 0,
    size: tuple[int, int] = (48, 64),
    **kwargs,
) -> list[Sample]:
    """``n_frames`` fixture frames of one sequence (see :func:`make_fixture_sequence`)."""
    return make_fixture_sequence(n_frames, n_objects, seed, size, **kwargs)


def make_fixture_sequences(
    n_sequences: int,
    frames_per_sequence: int,
    n_objects: int = 2,
    seed: int = 0,
    size: tuple[int, int] = (48, 64),
    **kwargs,
) -> list[list[Sample]]:
    """Several fixture videos with distinct sequence ids (seeds ``seed .. seed+n-1``)."""
    return [
        make_fixture_sequence(frames_per_sequence, n_objects, seed + j, size, **kwargs)
        for j in range(n_sequences)
    ]


def assert_samples_close(
    a: Sample, b: Sample, *, exact_image: bool = True, raw: bool = False
) -> None:
    """Assert that ``b`` (read back) carries the same frame as ``a`` (written); for tests.

    Checks image (bit-exact unless ``exact_image=False``), intrinsics, ids, timestamp, plane,
    camera pose and per object category/flags/pose/keypoints, and that ``point_3d`` projected
    with the converted portrait intrinsics lands on ``point_2d`` within 0.5 px. ``raw=True``
    skips ``instance_id`` (the raw form has no instance field).
    """
    assert b.image.shape == a.image.shape, (b.image.shape, a.image.shape)
    if exact_image:
        assert np.array_equal(a.image, b.image), "image differs"
    else:
        diff = np.abs(a.image.astype(int) - b.image.astype(int)).mean()
        assert diff < 8, f"image differs by {diff:.2f} on average"
    np.testing.assert_allclose(
        [b.camera.fx, b.camera.fy, b.camera.cx, b.camera.cy],
        [a.camera.fx, a.camera.fy, a.camera.cx, a.camera.cy],
        rtol=1e-6,
    )
    assert b.camera.size == a.camera.size
    assert (b.sequence_id, b.frame_id) == (a.sequence_id, a.frame_id)
    assert abs(b.timestamp_us - a.timestamp_us) <= 1.0
    assert (a.plane is None) == (b.plane is None)
    if a.plane is not None:
        np.testing.assert_allclose(b.plane.center_gl, a.plane.center_gl, atol=1e-5)
        np.testing.assert_allclose(b.plane.normal_gl, a.plane.normal_gl, atol=1e-6)
    if a.T_world_from_cam is not None:
        np.testing.assert_allclose(b.T_world_from_cam, a.T_world_from_cam, atol=1e-5)
    assert len(b.objects) == len(a.objects)
    for oa, ob in zip(a.objects, b.objects, strict=True):
        assert (ob.category, ob.mug, ob.symmetric, ob.object_id) == (
            oa.category,
            oa.mug,
            oa.symmetric,
            oa.object_id,
        )
        if not raw:
            assert ob.instance_id == oa.instance_id
        assert abs(ob.visibility - oa.visibility) < 1e-6
        np.testing.assert_allclose(ob.rotation_cv, oa.rotation_cv, atol=1e-5)
        np.testing.assert_allclose(ob.translation_cv, oa.translation_cv, atol=1e-5)
        np.testing.assert_allclose(ob.scale, oa.scale, atol=1e-6)
        np.testing.assert_allclose(ob.keypoints_2d, oa.keypoints_2d, atol=1e-3)
        np.testing.assert_allclose(ob.keypoints_3d_gl, oa.keypoints_3d_gl, atol=1e-5)
        err = float(np.abs(b.camera.project_gl(ob.keypoints_3d_gl) - ob.keypoints_2d).max())
        assert err <= 0.5, f"projection cross-check: point_3d lands {err:.3f} px from point_2d"
