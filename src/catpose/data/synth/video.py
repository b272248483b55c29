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
    TYPICAL_RADIUS,
    Scene,
    SceneOptions,
    compose_scene,
    random_distractor_categories,
)
from catpose.data.synth.shapes import ObjectModel, make_clutter, make_object
from catpose.geometry.box import Box
from catpose.geometry.camera import M_CV_TO_GL, Camera
from catpose.geometry.se3 import rigid_transform
from catpose.structures import CATEGORIES, ObjectAnnotation, Plane, Sample

DEFAULT_OPTIONS = SceneOptions()
#: No distractors, clutter or occluders (e.g. for views of one instance).
CLEAN_OPTIONS = SceneOptions(max_distractors=0, occluder_prob=0.0, max_clutter=0)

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


#: Distractor instance seeds ``4 · (p · N + k) + 3`` with ``p`` = 0, 1, 2 for videos of the
#: train, val and test splits: distractors (annotated with ``annotate_distractors``) are disjoint
#: between splits too, and from every target instance.
DISTRACTOR_SEEDS_PER_SPLIT = 333_333_333


def distractor_seed(split: str, k: int) -> int:
    """The ``k``-th distractor instance seed of videos of ``split`` (0 <= k < 333,333,333)."""
    p = {"train": 0, "val": 1, "test": 2}[split]
    if not 0 <= k < DISTRACTOR_SEEDS_PER_SPLIT:
        raise ValueError(f"distractor index: expected 0 <= k < {DISTRACTOR_SEEDS_PER_SPLIT}, got {k}")
    return 4 * (p * DISTRACTOR_SEEDS_PER_SPLIT + int(k)) + SPLIT_RESIDUE["distractor"]


def split_of_distractor_seed(s: int) -> str:
    """The split whose videos hold the distractor of seed ``s`` (see :func:`distractor_seed`)."""
    if int(s) % 4 != SPLIT_RESIDUE["distractor"]:
        raise ValueError(f"{s} is not a distractor seed (residue 3 modulo 4)")
    return ("train", "val", "test")[(int(s) // 4) // DISTRACTOR_SEEDS_PER_SPLIT]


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
    opts = spec.options
    n_d = opts.max_distractors
    radius = max(m.radius for m in models)
    cats = random_distractor_categories(rng, spec.category, n_d, max_radius=max(2.5 * radius, 0.35))
    split = split_of_instance_seed(spec.instance_seeds[0]) if spec.instance_seeds else "train"
    split = split if split in ("val", "test") else "train"  # (a distractor instance as the target)
    d_seeds = rng.integers(0, DISTRACTOR_SEEDS_PER_SPLIT, size=n_d + 1)
    distractors = [make_object(c, distractor_seed(split, int(s))) for c, s in zip(cats, d_seeds, strict=False)]
    # Clutter (none of the nine) and occluder candidates: an object of another category small
    # enough to stand in front of the target, and a clutter object.
    c_seeds = rng.integers(0, 2**62, size=opts.max_clutter + 1)
    clutter = [make_clutter(int(s)) for s in c_seeds[:-1]]
    occluders = [make_clutter(int(c_seeds[-1]))]
    small = [c for c in CATEGORIES if c != spec.category and TYPICAL_RADIUS[c] <= 1.2 * radius]
    if small:
        occluders.append(make_object(str(rng.choice(small)), distractor_seed(split, int(d_seeds[-1]))))
    w, h = spec.size
    return compose_scene(rng, targets, distractors, spec.n_frames, w, h, opts, clutter, occluders)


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

    def __call__(self, img: np.ndarray, motion_px: np.ndarray | None = None) -> np.ndarray:
        if self.sigma > 0.3:
            img = cv2.GaussianBlur(img, (0, 0), self.sigma)
        if self.noise is not None:
            h, w = img.shape[:2]
            dy, dx = (int(v) for v in self.rng.integers(0, self.PAD, 2))
            img = cv2.add(img, self.noise[dy:dy + h, dx:dx + w], dtype=cv2.CV_8U)
        return img


class _PhoneCamera(_Sensor):
    """A phone camera's image pipeline, parameters drawn once per video (deterministic from the
    video seed), applied in this order:

    - **motion blur** along the image motion of the camera path: a line kernel of the image
      displacement of the target during the exposure (a shutter of 20–100 % of the 1/30 s frame
      interval) plus a random hand shake (per video up to 1.2 % of the width), applied when
      longer than 1.5 px;
    - **defocus**: a disc (out of focus, 25 % of the videos, radius 0.8–2 px) or the mild
      Gaussian lens blur of :class:`_Sensor` (σ ≤ 0.9 px);
    - **exposure**: auto exposure towards a mean of 105 grey levels (gain 0.5–2.5, adapting
      over a few frames) with a per-video bias of −0.5 to +0.4 stops and a slow ±6 % drift,
      **white balance** (per-channel gains, ±8 % and a warm/cool shift) and **vignetting**
      (radial fall-off to 60–100 % in the corners), as one gain map;
    - a **tone curve** (contrast / gamma), as a lookup table;
    - **sensor noise**: Gaussian, σ 0.5–5 grey levels, stronger when the exposure gain is high,
      with some chroma noise (a shifted field per frame, as :class:`_Sensor`);
    - **JPEG** re-compression at quality 45–95 (half of the videos; the record itself is then
      encoded at the writer's quality).
    """

    def __init__(self, rng: np.random.Generator, width: int, height: int) -> None:
        self.rng = rng
        self.shutter = float(rng.uniform(0.2, 1.0))
        self.defocus = 0
        self.sigma = 0.0
        if rng.random() < 0.25:
            r = float(rng.uniform(0.8, 2.0))
            k = 2 * int(np.ceil(r)) + 1
            yy, xx = np.mgrid[:k, :k] - k // 2
            disc = np.clip(r + 0.5 - np.hypot(xx, yy), 0.0, 1.0).astype(np.float32)
            self.defocus_kernel = disc / disc.sum()
            self.defocus = 1
        else:
            self.sigma = float(rng.uniform(0.0, 0.9))
        stops = float(rng.uniform(-0.5, 0.4))
        self.exposure = 2.0 ** stops  # bias of the auto exposure's target
        self.ae: float | None = None
        self.drift = float(rng.uniform(0.0, 0.06))
        self.drift_f, self.drift_ph = float(rng.uniform(0.05, 0.4)), float(rng.uniform(0, 2 * np.pi))
        warm = float(rng.uniform(-0.08, 0.08))
        wb = rng.normal(1.0, 0.04, 3) * np.array([1 + warm, 1.0, 1 - warm])
        corner = float(rng.uniform(0.6, 1.0))
        yy, xx = np.mgrid[:height, :width].astype(np.float32)
        r2 = ((xx + 0.5 - width / 2) ** 2 + (yy + 0.5 - height / 2) ** 2) / ((width / 2) ** 2 + (height / 2) ** 2)
        vig = 1.0 - (1.0 - corner) * r2 ** rng.uniform(0.8, 1.5)
        # Fixed point (x 128) so that the per-frame multiply stays in integers.
        self.gain = np.clip(np.round(128 * vig[..., None] * wb[None, None]), 0, 255).astype(np.uint8)
        contrast, gamma = float(rng.uniform(0.85, 1.2)), float(rng.uniform(0.85, 1.15))
        x = np.arange(256, dtype=np.float64) / 255.0
        y = np.clip(0.5 + contrast * (x ** gamma - 0.5), 0.0, 1.0)
        self.lut = np.round(255 * y).astype(np.uint8)
        std = float(rng.uniform(0.5, 5.0)) * max(1.0, self.exposure) ** 0.5
        chroma = float(rng.uniform(0.0, 0.5))
        n = rng.standard_normal((height + self.PAD, width + self.PAD, 1), dtype=np.float32)
        c = rng.standard_normal((height + self.PAD, width + self.PAD, 3), dtype=np.float32)
        self.noise = ((n * (1 - chroma) + c * chroma) * std).astype(np.int16)
        self.jpeg = int(rng.integers(45, 96)) if rng.random() < 0.5 else 0
        # Hand shake during the exposure (uniform image motion), on top of the path's motion.
        self.shake = float(width * 0.012 * rng.uniform(0.0, 1.0) ** 2)
        self.frame = 0

    def __call__(self, img: np.ndarray, motion_px: np.ndarray | None = None) -> np.ndarray:
        if motion_px is not None:
            d = np.asarray(motion_px, float) * self.shutter + self.rng.normal(0.0, self.shake + 1e-9, 2)
            length = float(np.hypot(*d))
            if length > 1.5:
                k = int(min(np.ceil(length), 31)) | 1
                kern = np.zeros((k, k), np.float32)
                c = k // 2
                u = d / length * (k - 1) / 2
                cv2.line(kern, (int(round(c - u[0])), int(round(c - u[1]))),
                         (int(round(c + u[0])), int(round(c + u[1]))), 1.0, 1, cv2.LINE_AA)
                img = cv2.filter2D(img, -1, kern / kern.sum(), borderType=cv2.BORDER_REFLECT)
        if self.defocus:
            img = cv2.filter2D(img, -1, self.defocus_kernel, borderType=cv2.BORDER_REFLECT)
        elif self.sigma > 0.3:
            img = cv2.GaussianBlur(img, (0, 0), self.sigma)
        # Auto exposure: towards a mean of 105 grey levels (times the video's bias), adapting
        # over a few frames, plus a slow drift.
        mean = float(np.mean(cv2.mean(img)[:3]))
        want = float(np.clip(105.0 * self.exposure / max(mean, 1.0), 0.5, 2.5))
        self.ae = want if self.ae is None else self.ae + 0.3 * (want - self.ae)
        e = self.ae * (1.0 + self.drift * np.sin(2 * np.pi * self.drift_f * self.frame / 30.0 + self.drift_ph))
        self.frame += 1
        img = cv2.multiply(img, self.gain, scale=float(e) / 128.0)
        img = cv2.LUT(img, self.lut)
        h, w = img.shape[:2]
        dy, dx = (int(v) for v in self.rng.integers(0, self.PAD, 2))
        img = cv2.add(img, self.noise[dy:dy + h, dx:dx + w], dtype=cv2.CV_8U)
        if self.jpeg:
            ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg])
            img = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
        return img


def _image_motion(path: CameraPath, i: int, point: np.ndarray) -> np.ndarray:
    """(2,) pixels the world ``point`` moves in the image over one frame interval around frame
    ``i`` (central difference of the camera path)."""
    n = len(path)
    if n < 2:
        return np.zeros(2)
    a, b = max(i - 1, 0), min(i + 1, n - 1)
    uv = []
    for k in (a, b):
        T = path.T_cv_from_world[k]
        p = T[:3, :3] @ point + T[:3, 3]
        uv.append(path.camera.project(p[None])[0] if p[2] > 1e-3 else np.zeros(2))
    return (uv[1] - uv[0]) / (b - a)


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
    sensor = None
    if spec.postprocess:
        kind = _PhoneCamera if spec.options.camera_effects else _Sensor
        sensor = kind(np.random.default_rng([int(spec.video_seed), 0xB1]), cam.width, cam.height)
    targets_centre = np.mean([o.box_center_world for o in scene.targets], axis=0)
    samples, id_images = [], []
    targets = scene.targets
    n_primary = sum(o.model.category == spec.category for o in targets)  # distractors are of other categories
    try:
        for i in range(len(path)):
            T = path.T_cv_from_world[i]
            rgb, ids = renderer.render(cam, T)
            objs = []
            for k, o in enumerate(targets):
                vis = visibility(renderer, ids, o, T, cam)
                if k >= n_primary and vis <= 0.0:  # an annotated distractor out of view
                    continue
                objs.append(_annotation(o, T, cam, vis, k))
            objs = tuple(objs)
            if sensor is not None:
                rgb = sensor(rgb, _image_motion(path, i, targets_centre))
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
