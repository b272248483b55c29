"""One synthetic video → a list of annotated :class:`~catpose.structures.Sample` (in memory).

Ground truth per frame:

- the object's pose: ``R_cv = R_cv_from_world · R_world_from_obj``; the box centre is the tight
  box's centre mapped to the camera; ``scale`` is the tight box's side lengths;
- ``Plane``: the ground plane (world y = 0) in the Objectron camera frame, through the point
  below the first target;
- ``T_world_from_cam``: the camera pose with the **Objectron** camera frame (as
  ``camera/extrinsics``): ``T[:3, :3] = R_world_from_cv · M``;
- ``visibility``: fraction of the object that is unoccluded and inside the frame, measured by
  rendering: ``visible / alone · inside``, where ``visible`` counts the object's pixels in the
  id image of the full scene, ``alone`` counts them with the object drawn alone (same camera;
  that pass is skipped, ``alone = visible``, when no other object's pixel touches the object's
  visible region, since scenery never hides an object standing on it) and ``inside`` is the fraction of the object's pixels inside the image window of a 3x wider
  field-of-view render of the object alone (computed only when a box corner leaves the image;
  otherwise exactly 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from catpose.data.synth.camera_path import CameraPath
from catpose.data.synth.materials import sample_materials
from catpose.data.synth.render import GLRenderer, get_renderer
from catpose.data.synth.scene import (
    Scene,
    SceneOptions,
    compose_scene,
    random_distractor_categories,
)
from catpose.data.synth.shapes import ObjectModel, make_object
from catpose.geometry.box import Box
from catpose.geometry.camera import M_CV_TO_GL, Camera
from catpose.geometry.se3 import rigid_transform
from catpose.structures import CATEGORIES, ObjectAnnotation, Plane, Sample

DEFAULT_OPTIONS = SceneOptions()
#: No distractors, no occluders (e.g. for views of one instance).
CLEAN_OPTIONS = SceneOptions(max_distractors=0, occluder_prob=0.0)

#: Residue of instance seeds modulo 4 per use: splits (and distractors) never share an instance.
SPLIT_RESIDUE = {"train": 0, "val": 1, "test": 2, "distractor": 3}


def instance_seed(split: str, index: int, seed: int = 0) -> int:
    """The instance seed of the ``index``-th instance of ``split`` under global ``seed``.

    ``4 · (seed · 10^6 + index) + residue(split)``: disjoint sets per split, whatever the seeds.
    """
    if split not in SPLIT_RESIDUE:
        raise ValueError(f"split: expected one of {', '.join(SPLIT_RESIDUE)}, got {split!r}")
    if not 0 <= index < 1_000_000:
        raise ValueError(f"instance index: expected 0 <= index < 1e6, got {index}")
    if seed < 0:
        raise ValueError(f"seed: expected >= 0, got {seed}")
    return 4 * (int(seed) * 1_000_000 + int(index)) + SPLIT_RESIDUE[split]


def split_of_instance_seed(s: int) -> str:
    return {v: k for k, v in SPLIT_RESIDUE.items()}[int(s) % 4]


def instance_id(category: str, seed: int) -> str:
    """``"synth:<category>:<instance seed>"``."""
    return f"synth:{category}:{int(seed)}"


def instance_materials(model: ObjectModel):
    """Materials of an instance (part of its identity, so drawn from its own seed)."""
    rng = np.random.default_rng([abs(model.instance_seed), CATEGORIES.index(model.category)
                                 if model.category in CATEGORIES else 99, 0xC0108])
    return sample_materials(rng, model.roles)


@dataclass(frozen=True)
class VideoSpec:
    """Everything that determines one video.

    Attributes:
        category: target category.
        instance_seeds: seeds of the annotated instances (≥ 1), or () with ``models`` given.
        video_seed: seed of scene, lights, camera path and distractors.
        n_frames: frames (30 fps).
        size: (width, height) in pixels.
        sequence_id: e.g. ``"cup/batch-0/3"``.
        options: scene composition knobs.
        postprocess: apply mild blur and sensor noise.
    """

    category: str
    instance_seeds: tuple[int, ...]
    video_seed: int
    n_frames: int
    size: tuple[int, int]
    sequence_id: str = ""
    options: SceneOptions = SceneOptions()
    postprocess: bool = True


def build_scene(spec: VideoSpec, models: list[ObjectModel] | None = None) -> Scene:
    """The :class:`Scene` of ``spec`` (targets from ``models`` if given, else from the seeds)."""
    if models is None:
        if not spec.instance_seeds:
            raise ValueError("VideoSpec.instance_seeds: expected at least one instance seed")
        models = [make_object(spec.category, s) for s in spec.instance_seeds]
    rng = np.random.default_rng([int(spec.video_seed), 0x5CE4E])
    targets = [(m, instance_materials(m), instance_id(spec.category, m.instance_seed)
                if m.instance_seed >= 0 else f"mesh:{-1 - m.instance_seed}:{m.variant}") for m in models]
    n_d = spec.options.max_distractors
    radius = max(m.radius for m in models)
    cats = random_distractor_categories(rng, spec.category, n_d, max_radius=2.5 * radius)
    d_seeds = rng.integers(0, 10**9, size=n_d)
    distractors = [make_object(c, 4 * int(s) + SPLIT_RESIDUE["distractor"]) for c, s in zip(cats, d_seeds, strict=True)]
    w, h = spec.size
    return compose_scene(rng, targets, distractors, spec.n_frames, w, h, spec.options)


def _annotation(obj, T_cv_from_world: np.ndarray, camera: Camera, visibility: float, object_id: int):
    R_cw, t_cw = T_cv_from_world[:3, :3], T_cv_from_world[:3, 3]
    R_cv = R_cw @ obj.R_world_from_obj
    t_cv = R_cw @ obj.box_center_world + t_cw
    m = obj.model
    return ObjectAnnotation.from_pose(
        m.category, R_cv, t_cv, m.box_scale, camera, visibility=float(visibility), symmetric=bool(m.symmetric),
        mug=bool(m.mug), object_id=object_id, instance_id=obj.instance_id)


def _corners_inside(obj, T: np.ndarray, camera: Camera) -> bool:
    box = Box(T[:3, :3] @ obj.R_world_from_obj, T[:3, :3] @ obj.box_center_world + T[:3, 3], obj.model.box_scale)
    kp = box.keypoints
    if np.any(kp[:, 2] <= 1e-3):
        return False
    uv = camera.project(kp)
    return bool(np.all((uv >= 0) & (uv <= [camera.width, camera.height])))


def _touches_other_objects(ids: np.ndarray, mask: np.ndarray, rid: int) -> bool:
    """Whether any pixel of another object (id ∉ {0, rid}) borders or lies in ``mask`` (H, W)."""
    x, y, w, h = cv2.boundingRect(mask.view(np.uint8))
    y0, x0 = max(y - 1, 0), max(x - 1, 0)
    crop_ids = ids[y0:y + h + 1, x0:x + w + 1]
    grown = cv2.dilate(mask[y0:y + h + 1, x0:x + w + 1].view(np.uint8), np.ones((3, 3), np.uint8)) > 0
    return bool(np.any(grown & (crop_ids != 0) & (crop_ids != rid)))


def visibility(renderer: GLRenderer, ids: np.ndarray, obj, T: np.ndarray, camera: Camera,
               exact: bool = False) -> float:
    """Fraction of ``obj`` unoccluded and inside the frame (see the module docstring).

    Scenery (ground, table, backdrop) never hides an object standing on it, so when no other
    object's pixel touches the object's visible region, drawing it alone would give the same
    pixels: ``alone = visible`` without the extra pass (``exact=True`` always renders it).
    """
    rid = obj.render_id
    mask = ids == rid
    visible = int(np.count_nonzero(mask))
    if not exact and visible and not _touches_other_objects(ids, mask, rid):
        alone = visible
    else:
        alone = int(np.count_nonzero(renderer.render_ids(camera, T, [rid]) == rid))
    if alone == 0:
        return 0.0
    inside = 1.0
    if not _corners_inside(obj, T, camera):
        W, H = camera.width, camera.height
        wide = Camera(camera.fx / 3, camera.fy / 3, camera.cx / 3 + W / 3, camera.cy / 3 + H / 3, W, H)
        wide_ids = renderer.render_ids(wide, T, [rid]) == rid
        total = int(np.count_nonzero(wide_ids))
        x0, x1, y0, y1 = round(W / 3), round(2 * W / 3), round(H / 3), round(2 * H / 3)
        inner = int(np.count_nonzero(wide_ids[y0:y1, x0:x1]))
        inside = inner / total if total else 0.0
    return float(np.clip(visible / alone * inside, 0.0, 1.0))


class _Sensor:
    """Mild lens blur and sensor noise; the noise field is drawn once per video and shifted
    by a random offset every frame (cheap, and deterministic from the video seed)."""

    PAD = 32

    def __init__(self, rng: np.random.Generator, width: int, height: int) -> None:
        self.rng = rng
        self.sigma = float(rng.uniform(0.0, 0.9))
        std = float(rng.uniform(0.0, 4.0))
        self.noise = None
        if std > 0.5:
            self.noise = (rng.standard_normal((height + self.PAD, width + self.PAD, 3), dtype=np.float32)
                          * std).astype(np.int16)

    def __call__(self, img: np.ndarray) -> np.ndarray:
        if self.sigma > 0.3:
            img = cv2.GaussianBlur(img, (0, 0), self.sigma)
        if self.noise is not None:
            h, w = img.shape[:2]
            dy, dx = (int(v) for v in self.rng.integers(0, self.PAD, 2))
            img = cv2.add(img, self.noise[dy:dy + h, dx:dx + w], dtype=cv2.CV_8U)
        return img


def _world_from_cam_objectron(T_cv_from_world: np.ndarray) -> np.ndarray:
    R_wc = T_cv_from_world[:3, :3].T
    return rigid_transform(R_wc @ M_CV_TO_GL, -R_wc @ T_cv_from_world[:3, 3])


def ground_plane(T_cv_from_world: np.ndarray, point_world: np.ndarray) -> Plane:
    """The world ground plane (y = 0) in the Objectron camera frame through ``point_world``."""
    R, t = T_cv_from_world[:3, :3], T_cv_from_world[:3, 3]
    c_cv = R @ np.array([point_world[0], 0.0, point_world[2]]) + t
    n_cv = R @ np.array([0.0, 1.0, 0.0])
    return Plane(M_CV_TO_GL @ c_cv, M_CV_TO_GL @ n_cv)


def render_scene(scene: Scene, spec: VideoSpec, renderer: GLRenderer | None = None,
                 with_ids: bool = False) -> list[Sample] | tuple[list[Sample], list[np.ndarray]]:
    """Render every frame of ``scene`` into annotated samples (and optionally the id images)."""
    renderer = renderer or get_renderer()
    renderer.load_scene(scene.drawables(), scene.lighting, scene.casters())
    path: CameraPath = scene.path
    cam = path.camera
    sensor = _Sensor(np.random.default_rng([int(spec.video_seed), 0xB1]), cam.width, cam.height) \
        if spec.postprocess else None
    samples, id_images = [], []
    targets = scene.targets
    try:
        for i in range(len(path)):
            T = path.T_cv_from_world[i]
            rgb, ids = renderer.render(cam, T)
            objs = tuple(_annotation(o, T, cam, visibility(renderer, ids, o, T, cam), k)
                         for k, o in enumerate(targets))
            if sensor is not None:
                rgb = sensor(rgb)
            samples.append(Sample(
                image=rgb, camera=cam, objects=objs, plane=ground_plane(T, targets[0].position),
                sequence_id=spec.sequence_id, frame_id=i, timestamp_us=float(path.timestamps_us[i]),
                T_world_from_cam=_world_from_cam_objectron(T)))
            if with_ids:
                id_images.append(ids)
    finally:
        renderer.release_scene()
    return (samples, id_images) if with_ids else samples


def generate_video(category: str, instance_seed: int, video_seed: int, n_frames: int,
                   size: tuple[int, int] = (192, 256), *, sequence_id: str = "",
                   options: SceneOptions = DEFAULT_OPTIONS, postprocess: bool = True,
                   extra_instance_seeds: tuple[int, ...] = ()) -> list[Sample]:
    """Render one synthetic video in memory.

    Args:
        category: one of the nine Objectron categories.
        instance_seed: the target instance (see :func:`instance_seed` for split-disjoint seeds).
        video_seed: scene / lights / camera path / distractors.
        n_frames: number of frames (30 fps).
        size: (width, height) in pixels (portrait 3:4 like Objectron, or any other).
        extra_instance_seeds: more annotated instances of the same category in the scene.

    Returns:
        ``n_frames`` samples with ground truth.

    Example:
        >>> frames = generate_video("cup", 0, 7, 4)  # doctest: +SKIP
    """
    if category not in CATEGORIES:
        raise ValueError(f"unknown category {category!r}; expected one of {', '.join(CATEGORIES)}")
    if n_frames < 1:
        raise ValueError(f"n_frames: expected >= 1, got {n_frames}")
    spec = VideoSpec(category, (int(instance_seed),) + tuple(int(s) for s in extra_instance_seeds), int(video_seed),
                     int(n_frames), (int(size[0]), int(size[1])), sequence_id or f"{category}/synth/{video_seed}",
                     options, postprocess)
    return render_scene(build_scene(spec), spec)


def render_instance_views(category: str, instance_seed: int, n_views: int, size: tuple[int, int] = (192, 256),
                          seed: int = 0, options: SceneOptions = CLEAN_OPTIONS
                          ) -> list[Sample]:
    """``n_views`` independent random views of one instance (a new scene per view)."""
    out = []
    for k in range(n_views):
        out += generate_video(category, instance_seed, seed * 100_003 + k, 1, size, options=options,
                              sequence_id=f"{category}/views-{instance_seed}/{k}")
    return out
