"""Dataset generation: splits, shards, resumability and parallel workers.

Layout of an output folder ``DIR`` (mimics Objectron's ``records_shuffled``)::

    DIR/manifest.json                                   the resolved generation config + plan
    DIR/{train,val,test}/{class}/{class}_{split}-NNNNN-of-NNNNN   TFRecord shards of tf.train.Example
    DIR/sequences/{split}/{class}/{class}_{split}-NNNNN-of-NNNNN  (with sequences=True) SequenceExample
    DIR/index/{class}_annotations_{split}               one sequence id per line (Objectron's index)

Every shard is a pure function of (config, split, category, shard index): a re-run skips the
shards whose file exists (the data layer writes atomically via ``.tmp`` + rename), so a killed run
resumes without duplicating or losing a shard, and the bytes equal those of an uninterrupted run.
The frames inside an Example shard are shuffled deterministically (like ``records_shuffled``).

Splits are disjoint in object instances: every video shows its own instance(s), whose seeds
come from the split's residue class (:func:`~catpose.data.synth.video.instance_seed`), so a test
instance is never seen in training, even with another ``seed``.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import multiprocessing as mp
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from catpose.data.objectron_records import write_example_shard, write_sequence_shard
from catpose.data.synth.scene import SceneOptions
from catpose.data.synth.video import VideoSpec, build_scene, instance_seed, render_scene
from catpose.structures import CATEGORIES, Sample

log = logging.getLogger(__name__)

SPLITS = ("train", "val", "test")
MANIFEST = "manifest.json"
FORMAT_VERSION = 1


@dataclass(frozen=True)
class UserMesh:
    """A user-supplied mesh file used as the instances of ``category``.

    Attributes:
        path: OBJ / GLB / PLY file (read with trimesh).
        category: the category it stands for.
        up: the file's up axis (``"y"``, ``"-z"``, ...), mapped to +y.
        front: the file's front axis, mapped to +z.
        scale: metres per file unit.
    """

    path: str
    category: str
    up: str = "y"
    front: str = "z"
    scale: float = 1.0


@dataclass(frozen=True)
class SynthConfig:
    """The resolved configuration of a generation run (saved in ``manifest.json``).

    Attributes:
        categories: categories to generate.
        videos: videos per category, all splits together.
        frames: frames per video (30 fps).
        size: (width, height) in pixels (portrait 3:4 like Objectron's 480x640 recommended).
        seed: global seed; the same seed gives the same bytes.
        split_fractions: fractions of videos in (train, val, test).
        videos_per_shard: videos per shard file.
        image_format: ``"jpeg"`` (fast, default) or ``"png"``.
        max_objects: up to this many annotated instances per video (same category).
        max_distractors: up to this many unannotated objects of other categories.
        occluder_prob: probability of an occluder per video.
        sequences: also write SequenceExample shards (one video per record).
        postprocess: camera post-processing (blur, noise; with ``camera_effects`` the phone
            pipeline).
        meshes: user meshes that replace the procedural family of their category.
        annotate_distractors: distractors (and occluders) of the nine categories are annotated
            instances of their own category (for multi-category training); off by default so
            that a category's shards hold only that category.
        max_clutter: up to this many unannotated clutter objects of none of the nine categories.
        shading: ``"pbr"`` or ``"phong"`` (:class:`~catpose.data.synth.scene.SceneOptions`).
        shadows: ``"map"`` or ``"footprint"``.
        camera_effects: motion blur, defocus, exposure, white balance, vignetting, tone, noise
            and JPEG re-compression (with ``postprocess``).
        plain_surfaces: probability of a plain floor / table top
            (:class:`~catpose.data.synth.scene.SceneOptions`); 0 keeps older data sets' bytes.
    """

    categories: tuple[str, ...] = CATEGORIES
    videos: int = 10
    frames: int = 30
    size: tuple[int, int] = (480, 640)
    seed: int = 0
    split_fractions: tuple[float, float, float] = (0.8, 0.1, 0.1)
    videos_per_shard: int = 2
    image_format: str = "jpeg"
    max_objects: int = 1
    max_distractors: int = 2
    occluder_prob: float = 0.3
    sequences: bool = False
    postprocess: bool = True
    meshes: tuple[UserMesh, ...] = field(default_factory=tuple)
    annotate_distractors: bool = False
    max_clutter: int = 3
    shading: str = "pbr"
    shadows: str = "map"
    camera_effects: bool = True
    plain_surfaces: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.plain_surfaces <= 1.0:
            raise ValueError(f"plain_surfaces: expected a probability in [0, 1], got {self.plain_surfaces}")
        if self.shading not in ("pbr", "phong"):
            raise ValueError(f"shading: expected 'pbr' or 'phong', got {self.shading!r}")
        if self.shadows not in ("map", "footprint"):
            raise ValueError(f"shadows: expected 'map' or 'footprint', got {self.shadows!r}")
        if not 0 <= self.max_clutter <= 16:
            raise ValueError(f"max_clutter: expected 0..16, got {self.max_clutter}")
        bad = [c for c in self.categories if c not in CATEGORIES]
        if bad or not self.categories:
            raise ValueError(f"categories: unknown {bad or '(none given)'}; expected some of {', '.join(CATEGORIES)} or 'all'")
        if self.videos < 1 or self.frames < 1:
            raise ValueError(f"videos and frames must be >= 1, got videos={self.videos}, frames={self.frames}")
        w, h = self.size
        if not (16 <= w <= 4096 and 16 <= h <= 4096):
            raise ValueError(f"size: expected W,H between 16 and 4096 pixels, got {w}x{h}")
        if len(self.split_fractions) != 3 or min(self.split_fractions) < 0 or sum(self.split_fractions) <= 0:
            raise ValueError(f"split_fractions: expected 3 non-negative numbers, got {self.split_fractions}")
        if self.image_format not in ("jpeg", "png"):
            raise ValueError(f"image_format: expected 'jpeg' or 'png', got {self.image_format!r}")
        if not 0.0 <= self.occluder_prob <= 1.0:
            raise ValueError(f"occluder_prob: expected a probability in [0, 1], got {self.occluder_prob}")
        if self.max_objects > 8 or self.max_distractors > 16:
            raise ValueError(f"at most 8 annotated objects and 16 distractors per video, got "
                             f"max_objects={self.max_objects}, max_distractors={self.max_distractors}")
        if self.videos_per_shard < 1 or self.max_objects < 1 or self.max_distractors < 0 or self.seed < 0:
            raise ValueError("videos_per_shard and max_objects must be >= 1, max_distractors and seed >= 0")

    def to_json(self) -> dict:
        d = dataclasses.asdict(self)
        d["categories"] = list(self.categories)
        d["size"] = list(self.size)
        d["split_fractions"] = list(self.split_fractions)
        d["meshes"] = [dataclasses.asdict(m) for m in self.meshes]
        return d

    @classmethod
    def from_json(cls, d: dict) -> SynthConfig:
        d = dict(d)
        d["categories"] = tuple(d["categories"])
        d["size"] = tuple(d["size"])
        d["split_fractions"] = tuple(d["split_fractions"])
        d["meshes"] = tuple(UserMesh(**m) for m in d.get("meshes", []))
        return cls(**d)


def split_counts(n: int, fractions: Sequence[float]) -> dict[str, int]:
    """Videos per split: val and test get ``round(n · f)`` (≥ 1 when f > 0 and n ≥ 3), train the rest."""
    f = np.asarray(fractions, dtype=float) / float(sum(fractions))
    val = int(round(n * f[1]))
    test = int(round(n * f[2]))
    if n >= 3:
        val = max(val, 1 if f[1] > 0 else 0)
        test = max(test, 1 if f[2] > 0 else 0)
    if f[0] > 0:
        while n - val - test < 1 and (val or test):
            if val >= test:
                val -= 1
            else:
                test -= 1
    train = n - val - test
    return {"train": train, "val": val, "test": test}


@dataclass(frozen=True)
class VideoJob:
    """One planned video: its global index within the category, split and seeds."""

    category: str
    split: str
    index: int          # global video index within the category (unique across splits)
    local_index: int    # index within the split
    instance_seeds: tuple[int, ...]
    video_seed: int
    mesh: int = -1      # index into config.meshes, or -1 for procedural instances

    @property
    def sequence_id(self) -> str:
        return f"{self.category}/batch-{self.index // 100}/{self.index}"


@dataclass(frozen=True)
class ShardJob:
    category: str
    split: str
    shard: int
    n_shards: int
    videos: tuple[VideoJob, ...]

    @property
    def name(self) -> str:
        return f"{self.category}_{self.split}-{self.shard:05d}-of-{self.n_shards:05d}"

    def example_path(self, out: Path) -> Path:
        return out / self.split / self.category / self.name

    def sequence_path(self, out: Path) -> Path:
        return out / "sequences" / self.split / self.category / self.name


def plan(config: SynthConfig) -> list[ShardJob]:
    """Every shard of the run, in a fixed order."""
    jobs = []
    for cat in config.categories:
        mesh_ids = [i for i, m in enumerate(config.meshes) if m.category == cat]
        counts = split_counts(config.videos, config.split_fractions)
        mesh_split = {}
        if mesh_ids:  # user meshes are split by mesh, so that splits stay instance-disjoint
            m_counts = split_counts(len(mesh_ids), config.split_fractions)
            k = 0
            for s in SPLITS:
                mesh_split[s] = mesh_ids[k:k + m_counts[s]]
                k += m_counts[s]
        start = 0
        for si, split in enumerate(SPLITS):
            n = counts[split]
            if mesh_ids and not mesh_split[split]:
                if n:
                    log.warning("%s: no user mesh left for the %s split; it gets no videos", cat, split)
                n = 0
            vids = []
            for k in range(n):
                g = start + k
                rng = np.random.default_rng([config.seed, CATEGORIES.index(cat), si, k, 0x71D])
                n_obj = int(rng.integers(1, config.max_objects + 1))
                seeds = (instance_seed(split, k, config.seed),) + tuple(
                    instance_seed(split, 500_000 + (k * 8 + j) % 500_000, config.seed) for j in range(n_obj - 1))
                mesh = mesh_split[split][k % len(mesh_split[split])] if mesh_ids else -1
                vids.append(VideoJob(cat, split, g, k, seeds, int(rng.integers(0, 2**62)), mesh))
            start += counts[split]
            n_shards = math.ceil(len(vids) / config.videos_per_shard)
            for s in range(n_shards):
                chunk = tuple(vids[s * config.videos_per_shard:(s + 1) * config.videos_per_shard])
                jobs.append(ShardJob(cat, split, s, n_shards, chunk))
    return jobs


def _scene_options(config: SynthConfig) -> SceneOptions:
    return SceneOptions(max_distractors=config.max_distractors, occluder_prob=config.occluder_prob,
                        shading=config.shading, shadows=config.shadows, max_clutter=config.max_clutter,
                        annotate_distractors=config.annotate_distractors, camera_effects=config.camera_effects,
                        plain_surfaces=config.plain_surfaces)


def render_video_job(config: SynthConfig, job: VideoJob) -> list[Sample]:
    """Render one planned video."""
    spec = VideoSpec(job.category, job.instance_seeds, job.video_seed, config.frames, tuple(config.size),
                     job.sequence_id, _scene_options(config), config.postprocess)
    models = None
    if job.mesh >= 0:
        from catpose.data.synth.user_mesh import load_user_mesh

        m = config.meshes[job.mesh]
        models = [load_user_mesh(m.path, m.category, m.up, m.front, m.scale, instance=job.mesh)]
    return render_scene(build_scene(spec, models), spec)


def render_shard(config: SynthConfig, job: ShardJob, out: Path) -> int:
    """Render and write one shard (both forms if configured); returns the frames written."""
    videos = [render_video_job(config, v) for v in job.videos]
    frames = [s for v in videos for s in v]
    order = np.random.default_rng([config.seed, CATEGORIES.index(job.category), SPLITS.index(job.split),
                                   job.shard, 0x5A]).permutation(len(frames))
    if config.sequences:
        seq_path = job.sequence_path(out)
        seq_path.parent.mkdir(parents=True, exist_ok=True)
        write_sequence_shard(seq_path, videos, image_format=config.image_format)
    path = job.example_path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_example_shard(path, [frames[i] for i in order], image_format=config.image_format)


def _is_done(config: SynthConfig, job: ShardJob, out: Path) -> bool:
    return job.example_path(out).exists() and (not config.sequences or job.sequence_path(out).exists())


def _worker_init(threads: int) -> None:
    from catpose.data.synth.render import get_renderer

    get_renderer(threads)


def _worker_run(args: tuple[dict, ShardJob, str]) -> tuple[str, int]:
    cfg, job, out = args
    return job.name, render_shard(SynthConfig.from_json(cfg), job, Path(out))


def _check_manifest(out: Path, config: SynthConfig, overwrite: bool) -> None:
    path = out / MANIFEST
    if path.exists() and not overwrite:
        try:
            old = json.loads(path.read_text())["config"]
        except (json.JSONDecodeError, KeyError) as exc:
            raise ValueError(f"{path}: not a catpose synth manifest ({exc}); use another --out") from exc
        new = config.to_json()
        # A key an older manifest lacks had its default then (options are added defaulting to
        # the old behaviour), so such a folder resumes.
        defaults = SynthConfig().to_json()
        diff = [k for k in sorted(set(old) | set(new)) if old.get(k, defaults.get(k)) != new.get(k)]
        if diff:
            k = diff[0]
            raise ValueError(
                f"{out} already holds a synthetic dataset made with a different configuration "
                f"({k}: {old.get(k)!r} there, {new.get(k)!r} now); use another --out or --overwrite")


def write_manifest(out: Path, config: SynthConfig, jobs: list[ShardJob]) -> None:
    counts: dict = {}
    for j in jobs:
        c = counts.setdefault(j.split, {}).setdefault(j.category, {"videos": 0, "frames": 0, "shards": 0})
        c["videos"] += len(j.videos)
        c["frames"] += len(j.videos) * config.frames
        c["shards"] += 1
    manifest = {
        "format": "objectron-records",
        "generator": "catpose.data.synth",
        "version": FORMAT_VERSION,
        "config": config.to_json(),
        "layout": "{split}/{class}/{class}_{split}-NNNNN-of-NNNNN (tf.train.Example TFRecord)",
        "instance_seed_rule": "4*(seed*10^6 + index) + {train:0, val:1, test:2}; distractors use residue 3",
        "counts": counts,
        "shards": [str(j.example_path(Path(""))) for j in jobs],
    }
    tmp = out / (MANIFEST + ".tmp")
    tmp.write_text(json.dumps(manifest, indent=2) + "\n")
    os.replace(tmp, out / MANIFEST)
    index = out / "index"
    index.mkdir(exist_ok=True)
    by_key: dict[tuple[str, str], list[str]] = {}
    for j in jobs:
        by_key.setdefault((j.category, j.split), []).extend(v.sequence_id for v in j.videos)
    for (cat, split), ids in by_key.items():
        (index / f"{cat}_annotations_{split}").write_text("".join(i + "\n" for i in ids))


def generate_dataset(config: SynthConfig, out: str | os.PathLike, workers: int = 2, overwrite: bool = False,
                     progress: bool = True, on_shard: Callable[[str, int], None] | None = None) -> dict:
    """Generate (or resume) a synthetic dataset in ``out``.

    Args:
        config: what to generate.
        out: output folder (created).
        workers: processes (each with its own GL context, ``LP_NUM_THREADS`` = 1 when > 1).
        overwrite: allow a folder whose manifest has another configuration (its shards are
            deleted first).
        progress: show a tqdm bar over frames.
        on_shard: called with (shard name, frames) after each shard is written.

    Returns:
        ``{"shards": total, "skipped": already complete, "written": new, "frames": new frames}``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _check_manifest(out, config, overwrite)
    jobs = plan(config)
    if overwrite and (out / MANIFEST).exists():
        for split in SPLITS + ("sequences",):
            for p in (out / split).rglob("*") if (out / split).exists() else []:
                if p.is_file():
                    p.unlink()
    write_manifest(out, config, jobs)
    for stale in out.rglob("*.tmp"):  # left by a killed writer
        stale.unlink()
    todo = [j for j in jobs if not _is_done(config, j, out)]
    skipped = len(jobs) - len(todo)
    if skipped:
        log.info("resuming: %d of %d shards already complete", skipped, len(jobs))
    frames = 0
    from tqdm import tqdm

    bar = tqdm(total=sum(len(j.videos) for j in todo) * config.frames, unit="frame", disable=not progress,
               desc="catpose synth")
    try:
        for name, n in _run_jobs(config, todo, out, workers):
            frames += n
            bar.update(n)
            if on_shard is not None:
                on_shard(name, n)
    finally:
        bar.close()
    return {"shards": len(jobs), "skipped": skipped, "written": len(todo), "frames": frames}


def _start_method() -> str:
    """``"fork"`` on Linux while this process holds no GL context (the workers then inherit the
    imported modules and the loaded photographs instead of re-importing them: ≈ 0.7 s of CPU per
    worker), else ``"spawn"`` (Mesa's state does not survive a fork)."""
    from catpose.data.synth import render

    if sys.platform.startswith("linux") and render._CONTEXT is None and "fork" in mp.get_all_start_methods():
        return "fork"
    return "spawn"


def _run_jobs(config: SynthConfig, todo: list[ShardJob], out: Path, workers: int) -> Iterator[tuple[str, int]]:
    if not todo:
        return
    if workers <= 1 or len(todo) == 1:
        _worker_init(int(os.environ.get("LP_NUM_THREADS", "0")) or None)
        for job in todo:
            yield job.name, render_shard(config, job, out)
        return
    method = _start_method()
    if method == "fork":
        from catpose.data.synth.materials import photos

        photos()  # loaded once here, shared copy-on-write by the workers
    ctx = mp.get_context(method)
    args = [(config.to_json(), j, str(out)) for j in todo]
    with ctx.Pool(min(workers, len(todo)), initializer=_worker_init, initargs=(1,)) as pool:
        yield from pool.imap_unordered(_worker_run, args)
