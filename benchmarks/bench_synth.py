"""End-to-end speed of synthetic data generation (render + ground truth + Objectron shards).

Runs ``generate_dataset`` (the code behind ``catpose synth``) for all 9 categories into a
temporary folder, writing tf.train.Example TFRecord shards, and reports frames per second of
wall-clock time, worker start-up included. Then the **whole process**: the command
``catpose synth --categories cup,shoe --videos 10 --frames 30 --size 256,256`` (600 frames) as a
fresh Python process, interpreter start, imports, GL contexts and workers included (issue 11's
figure), optionally side by side with another source tree (``--compare-src``, e.g. the main
checkout's ``src``), alternating runs so that both see the same load. Then a single-process
breakdown per stage.

    .venv/bin/python benchmarks/bench_synth.py            # full: 256x256, 512x512, 480x640
    .venv/bin/python benchmarks/bench_synth.py --quick    # a few seconds
    .venv/bin/python benchmarks/bench_synth.py --whole-only --compare-src ../main/src --repeats 3

Targets on the 2-core machine (issue 4): >= 100 frames/s at 256x256, >= 40 frames/s at 512x512;
(issue 11) >= 100 frames/s for the whole 600-frame process at 256x256.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

STAGES = ("scene (per frame)", "render", "visibility", "full frame incl. GT", "encode+proto")
TARGETS = {(256, 256): 100.0, (512, 512): 40.0}


def _size(text: str) -> tuple[int, int]:
    w, h = (int(v) for v in text.split(","))
    return w, h


def end_to_end(size, videos, frames, workers, image_format) -> tuple[float, int]:
    from catpose.data.synth import SynthConfig, generate_dataset

    cfg = SynthConfig(videos=videos, frames=frames, size=size, image_format=image_format, seed=0,
                      videos_per_shard=1)
    out = tempfile.mkdtemp(prefix="bench_synth_")
    try:
        c0 = _cpu_seconds()
        t0 = time.perf_counter()
        res = generate_dataset(cfg, out, workers=workers, progress=False)
        dt = time.perf_counter() - t0
        cpu = _cpu_seconds() - c0
    finally:
        shutil.rmtree(out, ignore_errors=True)
    return res["frames"] / dt, res["frames"], cpu / res["frames"]


WHOLE_JOB = ["synth", "--categories", "cup,shoe", "--videos", "10", "--frames", "30", "--size", "256,256",
             "--no-progress"]
WHOLE_FRAMES = 600


def whole_process(src: str | None, workers: int) -> tuple[float, float]:
    """(frames/s of wall-clock time, CPU ms per frame) of ``catpose synth`` for :data:`WHOLE_JOB`
    as a fresh process (``src``: the source tree on ``PYTHONPATH``, default this checkout's)."""
    src = src or str(Path(__file__).resolve().parents[1] / "src")
    out = tempfile.mkdtemp(prefix="bench_synth_whole_")
    env = dict(os.environ, PYTHONPATH=src, OMP_NUM_THREADS=os.environ.get("OMP_NUM_THREADS", "1"))
    code = "import sys; from catpose.cli import main; sys.exit(main(sys.argv[1:]))"
    try:
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code, *WHOLE_JOB, "--out", os.path.join(out, "ds"), "--workers",
                        str(workers)], env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        dt = time.perf_counter() - t0
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    finally:
        shutil.rmtree(out, ignore_errors=True)
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    return WHOLE_FRAMES / dt, 1000 * cpu / WHOLE_FRAMES


def _cpu_seconds() -> float:
    """CPU time of this process and its finished children (user + system)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def stages(size, frames, image_format) -> dict[str, float]:
    """Milliseconds per frame of each stage, one process, ``LP_NUM_THREADS`` as set."""
    from catpose.data.objectron_records import encode_example
    from catpose.data.synth.render import get_renderer
    from catpose.data.synth.video import VideoSpec, build_scene, render_scene, visibility

    r = get_renderer()
    acc = dict.fromkeys(STAGES, 0.0)
    cats = ("cup", "shoe", "chair", "laptop")
    for k, cat in enumerate(cats):
        spec = VideoSpec(cat, (4 * k,), k, frames, size, f"{cat}/b/0")
        t0 = time.perf_counter()
        scene = build_scene(spec)
        acc["scene (per frame)"] += (time.perf_counter() - t0) / frames
        r.load_scene(scene.drawables(), scene.lighting, scene.casters())
        cam = scene.path.camera
        t0 = time.perf_counter()
        out = [r.render(cam, T) for T in scene.path.T_cv_from_world]
        acc["render"] += (time.perf_counter() - t0) / frames
        t0 = time.perf_counter()
        for (_, ids), T in zip(out, scene.path.T_cv_from_world, strict=True):
            visibility(r, ids, scene.targets[0], T, cam)
        acc["visibility"] += (time.perf_counter() - t0) / frames
        r.release_scene()
        t0 = time.perf_counter()
        samples = render_scene(scene, spec, r)
        acc["full frame incl. GT"] += (time.perf_counter() - t0) / frames
        t0 = time.perf_counter()
        for s in samples:
            encode_example(s, image_format)
        acc["encode+proto"] += (time.perf_counter() - t0) / frames
    return {k: 1000 * v / len(cats) for k, v in acc.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="small run (a few seconds)")
    ap.add_argument("--sizes", type=str, default=None, help="semicolon list of W,H (default 256,256;512,512;480,640)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--format", default="jpeg", choices=("jpeg", "png"))
    ap.add_argument("--whole-only", action="store_true", help="only the whole-process figure")
    ap.add_argument("--compare-src", default=None, help="also time the whole process with this src folder")
    ap.add_argument("--repeats", type=int, default=1, help="whole-process runs per source tree")
    args = ap.parse_args()
    n_cpu = os.cpu_count() or 1
    print(f"whole process: catpose {' '.join(WHOLE_JOB)} ({WHOLE_FRAMES} frames), {args.workers} workers, "
          f"load average {os.getloadavg()[0]:.2f}")
    print("| source | run | frames/s (wall, whole process) | target | CPU ms/frame | frames/s if the cores were free |")
    print("|---|---|---|---|---|---|")
    trees = [("this checkout", None)] + ([(args.compare_src, args.compare_src)] if args.compare_src else [])
    for r in range(args.repeats):
        for name, src in trees[::-1] if r % 2 else trees:
            fps, cpu = whole_process(src, args.workers)
            free = min(args.workers, n_cpu) * 1000 / cpu
            print(f"| {name} | {r + 1} | {fps:.1f} | 100 {'ok' if fps >= 100 else 'missed'} | {cpu:.1f} | {free:.0f} |",
                  flush=True)
    if args.whole_only:
        return
    sizes = [_size(s) for s in args.sizes.split(";")] if args.sizes else [(256, 256), (512, 512), (480, 640)]
    videos, frames = (1, 10) if args.quick else (4, 30)
    if args.quick and not args.sizes:
        sizes = sizes[:2]
    print(f"catpose synth end-to-end: 9 categories x {videos} video(s) x {frames} frames, "
          f"{args.workers} workers, {args.format}, {os.cpu_count()} CPUs")
    print(f"load average before: {os.getloadavg()[0]:.2f} (other processes share the cores)")
    print("| size | frames | frames/s (wall) | target | CPU ms/frame | frames/s if the cores were free |")
    print("|---|---|---|---|---|---|")
    for size in sizes:
        fps, n, cpu = end_to_end(size, videos, frames, args.workers, args.format)
        target = TARGETS.get(size)
        mark = "" if target is None else (f"{target:.0f} {'ok' if fps >= target else 'missed'}")
        free = min(args.workers, os.cpu_count() or 1) / cpu
        print(f"| {size[0]}x{size[1]} | {n} | {fps:.1f} | {mark} | {1000 * cpu:.1f} | {free:.0f} |", flush=True)
    os.environ.setdefault("LP_NUM_THREADS", "1")
    print(f"\nsingle process breakdown (ms per frame, LP_NUM_THREADS={os.environ['LP_NUM_THREADS']}):")
    print("| size | " + " | ".join(STAGES) + " |")
    print("|---" * 6 + "|")
    for size in sizes:
        st = stages(size, 8 if args.quick else 20, args.format)
        print(f"| {size[0]}x{size[1]} | " + " | ".join(f"{st[k]:.2f}" for k in STAGES) + " |", flush=True)


if __name__ == "__main__":
    main()
