"""Generate the photoreal check: plan videos, render them with Blender, write Objectron shards.

Layout of an output folder ``DIR``::

    DIR/manifest.json                                  config, plan, provenance, timing
    DIR/test/{class}/{class}_test-NNNNN-of-NNNNN       tf.train.Example TFRecord, one video each
    DIR/sequences/test/{class}/{class}_test-NNNNN-of-NNNNN   tf.train.SequenceExample, one video each
    DIR/index/{class}_annotations_test                 the sequence ids (Objectron's index form)
    DIR/render/{class}/{k}/                            scene.json, part_*.ply, frame_*.png, render_log.json

Everything is a test split: the set is never for training. Resumable per video: a video whose
two shards exist is skipped; a half-rendered video keeps its finished frames (the Blender side
skips them); shards are written atomically (``.tmp`` + rename) by the project's writers.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from catpose.data.objectron_records import write_example_shard, write_sequence_shard
from catpose.data.photoreal.scene import (
    HELDOUT_TAG,
    PhotorealVideo,
    annotate,
    build_video,
    write_scene,
)
from catpose.structures import CATEGORIES, Sample

log = logging.getLogger(__name__)

MANIFEST = "manifest.json"
SPLIT = "test"
BLENDER_SCRIPT = Path(__file__).with_name("blender_render.py")
#: Where ``make photoreal-env`` puts the bpy virtual environment (relative to the repository).
DEFAULT_VENV = ".venv-bpy"


class BlenderNotFound(RuntimeError):
    """No Python with the ``bpy`` module was found."""


@dataclass(frozen=True)
class PhotorealConfig:
    """The resolved configuration of a photoreal generation run (saved in ``manifest.json``).

    Attributes:
        categories: categories to render.
        videos_per_category: videos per category (one held-out instance each).
        frames: frames per video (30 fps).
        size: (width, height) in pixels (Objectron: 480x640 portrait).
        samples: Cycles samples per pixel (denoised).
        seed: global seed (the same seed gives the same scenes).
        image_format: ``"jpeg"`` (as Objectron's records) or ``"png"``.
    """

    categories: tuple[str, ...] = CATEGORIES
    videos_per_category: int = 4
    frames: int = 8
    size: tuple[int, int] = (480, 640)
    samples: int = 16
    seed: int = 0
    image_format: str = "jpeg"

    def __post_init__(self) -> None:
        bad = [c for c in self.categories if c not in CATEGORIES]
        if bad or not self.categories:
            raise ValueError(f"categories: unknown {bad or '(none given)'}; expected some of {', '.join(CATEGORIES)}")
        if self.videos_per_category < 1 or self.frames < 1:
            raise ValueError(f"videos_per_category and frames must be >= 1, got {self.videos_per_category}, "
                             f"{self.frames}")
        w, h = self.size
        if not (16 <= w <= 4096 and 16 <= h <= 4096):
            raise ValueError(f"size: expected W,H between 16 and 4096 pixels, got {w}x{h}")
        if not 1 <= self.samples <= 4096:
            raise ValueError(f"samples: expected 1..4096, got {self.samples}")
        if self.seed < 0:
            raise ValueError(f"seed: expected >= 0, got {self.seed}")
        if self.image_format not in ("jpeg", "png"):
            raise ValueError(f"image_format: expected 'jpeg' or 'png', got {self.image_format!r}")

    def to_json(self) -> dict:
        d = dataclasses.asdict(self)
        d["categories"] = list(self.categories)
        d["size"] = list(self.size)
        return d


def find_bpy_python(explicit: str | os.PathLike | None = None) -> Path:
    """The Python interpreter that has ``bpy``: ``explicit``, ``$CATPOSE_BPY_PYTHON``, then
    ``.venv-bpy/bin/python`` in the current folder or the repository root.

    Raises:
        BlenderNotFound: none exists (the message says how to make one).
    """
    candidates = []
    if explicit:
        candidates.append(Path(explicit))
    elif os.environ.get("CATPOSE_BPY_PYTHON"):
        candidates.append(Path(os.environ["CATPOSE_BPY_PYTHON"]))
    else:
        repo = Path(__file__).resolve().parents[4]
        candidates += [Path.cwd() / DEFAULT_VENV / "bin" / "python", repo / DEFAULT_VENV / "bin" / "python"]
    for c in candidates:
        if c.is_file():
            return c
    raise BlenderNotFound(
        f"no Python with Blender's bpy module found (looked for {', '.join(str(c) for c in candidates)}); "
        "run `make photoreal-env` (builds .venv-bpy with the bpy wheel from PyPI), or pass --bpy-python / "
        "set CATPOSE_BPY_PYTHON to a Python 3.11 that has `bpy`")


def hdri_dir(bpy_python: Path) -> Path:
    """Blender's bundled HDR environments (``<bpy>/<version>/datafiles/studiolights/world``)."""
    code = ("import bpy, os; print(os.path.join(bpy.utils.system_resource('DATAFILES'), "
            "'studiolights', 'world'))")
    try:
        res = subprocess.run([str(bpy_python), "-c", code], capture_output=True, text=True, timeout=300,
                             check=False)
    except OSError as exc:
        raise BlenderNotFound(f"{bpy_python}: cannot run ({exc}); run `make photoreal-env`") from exc
    if res.returncode != 0:
        raise BlenderNotFound(f"{bpy_python}: `import bpy` failed ({res.stderr.strip()[-300:]}); "
                              "run `make photoreal-env`")
    path = Path(res.stdout.strip().splitlines()[-1])
    if not path.is_dir() or not any(path.glob("*.exr")):
        raise BlenderNotFound(f"{path}: Blender's studio-light HDRIs (*.exr) are missing from this bpy install")
    return path


@dataclass(frozen=True)
class VideoJob:
    category: str
    index: int
    n_videos: int

    @property
    def shard_name(self) -> str:
        return f"{self.category}_{SPLIT}-{self.index:05d}-of-{self.n_videos:05d}"

    def example_path(self, out: Path) -> Path:
        return out / SPLIT / self.category / self.shard_name

    def sequence_path(self, out: Path) -> Path:
        return out / "sequences" / SPLIT / self.category / self.shard_name

    def render_dir(self, out: Path) -> Path:
        return out / "render" / self.category / str(self.index)


def plan(config: PhotorealConfig) -> list[VideoJob]:
    """Every video, round-robin over categories (video 0 of each category first), so that a
    partly rendered set already covers every category."""
    return [VideoJob(c, k, config.videos_per_category) for k in range(config.videos_per_category)
            for c in config.categories]


def plan_video(config: PhotorealConfig, job: VideoJob) -> PhotorealVideo:
    return build_video(job.category, job.index, config.frames, tuple(config.size), config.seed, config.samples)


def visibilities(video: PhotorealVideo) -> list[float]:
    """Per-frame visibility (fraction of the object inside the image; nothing occludes it in
    these scenes), measured with the project's GL id renderer like the generator's."""
    from catpose.data.synth.materials import Material
    from catpose.data.synth.render import Lighting, get_renderer
    from catpose.data.synth.scene import PlacedObject
    from catpose.data.synth.video import visibility

    obj = PlacedObject(video.model, tuple(Material(np.ones(3)) for _ in video.model.roles), video.yaw,
                       video.position, 1, True, video.instance_id)
    renderer = get_renderer()
    renderer.load_scene([obj.drawable()], Lighting(np.array([0.0, 1.0, 0.0]), np.ones(3), np.ones(3)))
    cam = video.path.camera
    try:
        out = []
        for T in video.path.T_cv_from_world:
            ids = renderer.render_ids(cam, T, [1])
            out.append(visibility(renderer, ids, obj, T, cam))
        return out
    finally:
        renderer.release_scene()


def _read_frames(folder: Path, n: int) -> list[np.ndarray]:
    import cv2

    frames = []
    for i in range(n):
        p = folder / f"frame_{i:04d}.png"
        img = cv2.imread(str(p), cv2.IMREAD_COLOR)
        if img is None:
            raise RuntimeError(f"{p}: Blender did not write this frame (see the render output above)")
        frames.append(cv2.cvtColor(img, cv2.COLOR_BGR2RGB))
    return frames


def render_video(bpy_python: Path, scene_file: Path, frames_dir: Path, log_file: Path | None = None) -> dict:
    """Run the Blender side on ``scene_file``; returns its render log (seconds per frame)."""
    env = dict(os.environ)
    env.setdefault("OMP_NUM_THREADS", "1")
    cmd = [str(bpy_python), str(BLENDER_SCRIPT), str(scene_file), str(frames_dir)]
    with open(log_file, "a") if log_file else open(os.devnull, "w") as sink:
        res = subprocess.run(cmd, stdout=sink, stderr=subprocess.PIPE, text=True, env=env, check=False)
    if res.returncode != 0:
        raise RuntimeError(f"Blender render of {scene_file} failed (exit {res.returncode}): "
                           f"{res.stderr.strip()[-1500:]}")
    return json.loads((frames_dir / "render_log.json").read_text())


def process_video(config: PhotorealConfig, job: VideoJob, out: Path, bpy_python: Path, hdris: Path,
                  threads: int = 0) -> tuple[list[Sample], dict]:
    """Plan, render and annotate one video; writes its two shards. Returns (samples, render log)."""
    video = plan_video(config, job)
    rdir = job.render_dir(out)
    scene_file = write_scene(video, rdir, hdris, threads)
    frames_dir = rdir / "frames"
    done = frames_dir / "render_log.json"
    if done.exists() and all((frames_dir / f"frame_{i:04d}.png").exists() for i in range(len(video.path))):
        rlog = json.loads(done.read_text())  # rendered by an earlier run (same scene)
        rlog["seconds"] = []
    else:
        rlog = render_video(bpy_python, scene_file, frames_dir, rdir / "blender.log")
    samples = annotate(video, _read_frames(rdir / "frames", len(video.path)), visibilities(video))
    write_video_shards(config, job, out, samples)
    return samples, rlog


def write_video_shards(config: PhotorealConfig, job: VideoJob, out: Path, samples: list[Sample]) -> None:
    """The video's SequenceExample shard, then its Example shard (frames shuffled, as in
    Objectron's ``records_shuffled``); the Example shard's existence marks the video done."""
    for path in (job.example_path(out), job.sequence_path(out)):
        path.parent.mkdir(parents=True, exist_ok=True)
    write_sequence_shard(job.sequence_path(out), [samples], image_format=config.image_format)
    order = np.random.default_rng([config.seed, CATEGORIES.index(job.category), job.index, 0x5A]).permutation(
        len(samples))
    write_example_shard(job.example_path(out), [samples[i] for i in order], image_format=config.image_format)


def _check_manifest(out: Path, config: PhotorealConfig, overwrite: bool) -> None:
    path = out / MANIFEST
    if not path.exists() or overwrite:
        return
    try:
        old = json.loads(path.read_text())["config"]
    except (json.JSONDecodeError, KeyError) as exc:
        raise ValueError(f"{path}: not a catpose photoreal manifest ({exc}); use another --out") from exc
    new = config.to_json()
    diff = [k for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]
    if diff:
        k = diff[0]
        raise ValueError(f"{out} already holds a photoreal set made with another configuration ({k}: "
                         f"{old.get(k)!r} there, {new.get(k)!r} now); use another --out or --overwrite")


def write_manifest(out: Path, config: PhotorealConfig, jobs: list[VideoJob], timing: dict,
                   blender_version: str | None = None) -> None:
    seq_ids: dict[str, list[str]] = {}
    for j in jobs:
        seq_ids.setdefault(j.category, []).append(plan_video(config, j).sequence_id)
    manifest = {
        "format": "objectron-records",
        "generator": "catpose.data.photoreal",
        "config": config.to_json(),
        "split": SPLIT,
        "layout": "test/{class}/{class}_test-NNNNN-of-NNNNN (tf.train.Example, one video per shard); "
                  "sequences/test/... (tf.train.SequenceExample)",
        "renderer": f"Blender {blender_version or '?'} Cycles (CPU path tracer), OpenImageDenoise, AgX view",
        "held_out": {
            "shapes": f"FAMILIES[category](default_rng([k, category_index, 0x5EED, {HELDOUT_TAG:#x}, seed])) "
                      "stretched 0.88-1.12 per axis; training uses default_rng([s, category_index, 0x5EED])",
            "materials": "Blender procedural shader textures on a principled BSDF",
            "backgrounds": "Blender's bundled studio-light HDRIs (CC0, Poly Haven) + procedural table/floor",
        },
        "counts": {c: {"videos": config.videos_per_category, "frames": config.videos_per_category * config.frames}
                   for c in config.categories},
        "timing": timing,
    }
    tmp = out / (MANIFEST + ".tmp")
    tmp.write_text(json.dumps(manifest, indent=2) + "\n")
    os.replace(tmp, out / MANIFEST)
    index = out / "index"
    index.mkdir(exist_ok=True)
    for cat, ids in seq_ids.items():
        tmp = index / f"{cat}_annotations_{SPLIT}.tmp"
        tmp.write_text("".join(i + "\n" for i in ids))
        os.replace(tmp, index / f"{cat}_annotations_{SPLIT}")


def generate_photoreal(config: PhotorealConfig, out: str | os.PathLike, bpy_python: str | os.PathLike | None = None,
                       threads: int = 0, overwrite: bool = False, progress: bool = True, keep_renders: bool = True,
                       on_video: Callable[[VideoJob, dict], None] | None = None) -> dict:
    """Render (or resume) the photoreal check into ``out``.

    Args:
        config: what to render.
        out: output folder (created).
        bpy_python: the Python with ``bpy`` (default: :func:`find_bpy_python`).
        threads: Cycles render threads (0 = all cores).
        overwrite: allow a folder made with another configuration (its shards are replaced).
        progress: show a tqdm bar over frames.
        keep_renders: keep ``render/`` (scenes, meshes, PNG frames) after the shards are written.
        on_video: called with (job, render log) after each video.

    Returns:
        ``{"videos": total, "skipped": already complete, "frames": new frames,
        "s_per_frame": mean Blender seconds per rendered frame (None if none rendered)}``.
    """
    out = Path(out)
    python = find_bpy_python(bpy_python)
    hdris = hdri_dir(python)
    out.mkdir(parents=True, exist_ok=True)
    _check_manifest(out, config, overwrite)
    jobs = plan(config)
    if overwrite:
        for sub in (SPLIT, "sequences", "render"):
            shutil.rmtree(out / sub, ignore_errors=True)
    for stale in out.rglob("*.tmp"):  # left by a killed writer
        stale.unlink()
    old_timing = {}
    if (out / MANIFEST).exists() and not overwrite:
        old_timing = json.loads((out / MANIFEST).read_text()).get("timing", {})
    seconds = list(old_timing.get("blender_seconds_per_frame_all", []))
    write_manifest(out, config, jobs, old_timing)
    todo = [j for j in jobs if not (j.example_path(out).exists() and j.sequence_path(out).exists())]
    skipped = len(jobs) - len(todo)
    if skipped:
        log.info("resuming: %d of %d videos already complete", skipped, len(jobs))
    from tqdm import tqdm

    bar = tqdm(total=len(todo) * config.frames, unit="frame", disable=not progress, desc="catpose photoreal")
    frames, new_seconds, version = 0, [], None
    t0 = time.perf_counter()
    try:
        for job in todo:
            samples, rlog = process_video(config, job, out, python, hdris, threads)
            new_seconds += rlog["seconds"]
            version = rlog.get("blender", version)
            frames += len(samples)
            bar.update(len(samples))
            if not keep_renders:
                shutil.rmtree(job.render_dir(out), ignore_errors=True)
            if on_video is not None:
                on_video(job, rlog)
    finally:
        bar.close()
        seconds += new_seconds
        timing = {"blender_seconds_per_frame_all": [round(s, 3) for s in seconds],
                  "mean_blender_seconds_per_frame": round(float(np.mean(seconds)), 3) if seconds else None,
                  "wall_seconds_last_run": round(time.perf_counter() - t0, 1),
                  "machine": f"{os.cpu_count()} CPU cores ({sys.platform})",
                  "blender_version": version or old_timing.get("blender_version")}
        write_manifest(out, config, jobs, timing, timing["blender_version"])
    return {"videos": len(jobs), "skipped": skipped, "frames": frames,
            "s_per_frame": float(np.mean(new_seconds)) if new_seconds else None}


def contact_sheet(data: str | os.PathLike, out_png: str | os.PathLike, per_category: int = 3,
                  tile_size: tuple[int, int] = (144, 192), cols: int | None = None) -> tuple[int, int]:
    """A PNG of ``per_category`` frames per category of the set at ``data`` (read back through
    :func:`catpose.data.read.read_samples` from ``data/test``), GT cuboids drawn with
    :func:`catpose.viz.overlay.draw_sample`; one video per tile where there are enough.
    Returns the sheet's (width, height)."""
    import cv2

    from catpose.data.read import read_samples
    from catpose.viz.overlay import contact_sheet as tile
    from catpose.viz.overlay import draw_sample

    root = Path(data) / SPLIT
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: no photoreal test records here (run `catpose photoreal --out {data}`)")
    picked: dict[str, list] = {}
    seen: set[tuple[str, str]] = set()
    for s in read_samples(root):
        cat = s.objects[0].category if s.objects else "?"
        if (cat, s.sequence_id) in seen or len(picked.get(cat, [])) >= per_category:
            continue
        seen.add((cat, s.sequence_id))
        picked.setdefault(cat, []).append(s)
    images, labels = [], []
    for cat in CATEGORIES:
        for s in picked.get(cat, []):
            images.append(draw_sample(s, axes=False, draw_indices=False, labels=False))
            labels.append(f"{cat} {s.sequence_id.rsplit('/', 1)[-1]}")
    if not images:
        raise ValueError(f"{root}: no annotated frames found")
    sheet = tile(images, cols=cols or per_category * 3, tile_size=tile_size, labels=labels)
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    tmp = out_png.with_name(out_png.name + ".tmp" + out_png.suffix)
    if not cv2.imwrite(str(tmp), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, 9]):
        raise ValueError(f"{out_png}: could not write the contact sheet (use a .png or .jpg name)")
    os.replace(tmp, out_png)
    return sheet.shape[1], sheet.shape[0]
