"""Single-frame latency per stage (preprocess, network, decode, PnP), PyTorch vs onnxruntime.

    .venv/bin/python benchmarks/bench_latency.py             # all backbones, 256 and 512
    .venv/bin/python benchmarks/bench_latency.py --quick     # resnet18 at 256, few iterations
    .venv/bin/python benchmarks/bench_latency.py --backbones dla34 --sizes 512 --variants paper
    .venv/bin/python benchmarks/bench_latency.py --config configs/cpu_nine_lite0.yaml \
        --sizes 160x192,192x256                              # a project config at W x H inputs

Rows: backbone × input size × model variant × runtime × device. Variants: ``paper`` = DLA-up
neck with deformable conv, convGRU, 256-wide heads (the seed's network, any backbone);
``cpu`` = FPN neck, plain conv, no GRU, 64-wide heads; with ``--config`` the model of that
experiment config replaces the backbone x variant grid (its categories too). Weights are random
(latency does not depend on them). A size is ``N`` (square) or ``WxH``.

Stages, milliseconds per 480x640 frame (median over iterations):
- preprocess: letterbox + normalise (``Predictor.preprocess``);
- network: the backend call (PyTorch eval/inference mode, or an onnxruntime session of the model
  exported by ``catpose.inference.onnx.export_onnx``);
- decode and pnp: NMS/top-K/keypoints (``disp_heatmap``) and PnP (``iterative``) on the oracle
  maps of a fixture frame with 3 objects (``catpose.inference.oracle``), so that the detections
  and their keypoints are realistic; these two do not depend on the runtime.
CPU threads default to 2 (the project machine); CUDA rows are added when a GPU is visible.
"""

from __future__ import annotations

import argparse
import logging
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from catpose.config import DecodeConfig, config_from_dict, load_config
from catpose.data.fixtures import make_fixture_samples
from catpose.data.targets import build_targets
from catpose.data.transforms import affine_sample
from catpose.geometry.image import letterbox_affine
from catpose.inference.model_info import ModelInfo
from catpose.inference.onnx import OnnxBackend, export_onnx
from catpose.inference.oracle import maps_from_targets
from catpose.inference.predictor import Predictor
from catpose.models import build_model

CATEGORIES = ["cup", "shoe"]
VARIANTS = {
    "paper": {"neck": "dla_up", "deform": True, "gru": True, "head_conv": 256},
    "cpu": {"neck": "fpn", "deform": False, "gru": False, "head_conv": 64},
}


def _median_ms(times: list[float]) -> float:
    return 1000.0 * statistics.median(times)


def _timed(fn, iters: int, warmup: int) -> tuple[float, object]:
    out = None
    for _ in range(warmup):
        out = fn()
    ts = []
    for _ in range(iters):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return _median_ms(ts), out


def parse_size(text: str) -> tuple[int, int]:
    """``"256"`` → (256, 256); ``"192x256"`` → (192, 256) (W, H)."""
    parts = text.lower().split("x")
    try:
        w, h = (int(parts[0]), int(parts[0])) if len(parts) == 1 else (int(parts[0]), int(parts[1]))
    except (ValueError, IndexError):
        raise SystemExit(f"--sizes: expected N or WxH (e.g. 256 or 192x256), got {text!r}") from None
    if len(parts) > 2 or w <= 0 or h <= 0 or w % 32 or h % 32:
        raise SystemExit(f"--sizes: {text!r} must be N or WxH with positive multiples of 32")
    return w, h


def model_grid(args) -> list[tuple[str, str, object]]:
    """(backbone label, variant label, ExperimentConfig) for every row group of the table."""
    sizes = [parse_size(s) for s in args.sizes.split(",")]
    rows = []
    if args.config:
        base = load_config(args.config)
        for w, h in sizes:
            cfg = load_config(args.config, [f"model.input_size=[{w},{h}]", "model.pretrained=false"])
            rows.append((base.model.backbone, Path(args.config).stem, cfg))
        return rows
    for backbone in args.backbones.split(","):
        for w, h in sizes:
            for variant in args.variants.split(","):
                cfg = config_from_dict({"model": {**VARIANTS[variant], "backbone": backbone,
                                                  "input_size": [w, h], "categories": CATEGORIES}})
                rows.append((backbone, variant, cfg))
    return rows


def bench_post(cfg, sample, iters: int) -> tuple[float, float, int]:
    """(decode ms, pnp ms, detections) on the oracle maps of ``sample`` at ``cfg``'s input size."""
    size = tuple(cfg.model.input_size)
    A = letterbox_affine(sample.camera.size, size)
    maps = maps_from_targets(build_targets(affine_sample(sample, A, size), cfg))
    pred = Predictor(None, ModelInfo.from_config(cfg), decode_cfg=DecodeConfig(), backend=lambda x: maps)
    t_dec, (dets, corrs) = _timed(lambda: pred.decode_outputs(maps, A), iters, 2)
    t_pnp, poses = _timed(lambda: pred.poses_from_correspondences(dets, corrs, sample.camera), iters, 2)
    return t_dec, t_pnp, len(poses)


def bench_solvers(sample, iters: int) -> list[tuple[str, float]]:
    """(label, µs per object) of each PnP solver / strategy: oracle maps at 256, 1 px keypoint noise."""
    cfg = config_from_dict({"model": {"input_size": [256, 256], "categories": CATEGORIES}})
    A = letterbox_affine(sample.camera.size, (256, 256))
    maps = maps_from_targets(build_targets(affine_sample(sample, A, (256, 256)), cfg))
    out = []
    for strategy, pnp, dims in [("disp_heatmap", "iterative", "predicted"), ("disp_heatmap", "epnp", "predicted"),
                                ("disp_heatmap", "sqpnp", "predicted"), ("displacement", "iterative", "predicted"),
                                ("sampling", "iterative", "predicted"), ("disp_heatmap", "iterative", "lifting")]:
        dc = DecodeConfig(strategy=strategy, pnp_method=pnp, dims_mode=dims)
        pred = Predictor(None, ModelInfo.from_config(cfg), decode_cfg=dc, backend=lambda x: maps)
        dets, corrs = pred.decode_outputs(maps, A)
        rng = np.random.default_rng(0)  # 1 px keypoint noise, so that no solver has it too easy
        corrs = [c.mapped(lambda p, r=rng: p + r.normal(0.0, 1.0, p.shape)) for c in corrs]
        t, poses = _timed(lambda p=pred, d=dets, c=corrs: p.poses_from_correspondences(d, c, sample.camera), iters, 2)
        out.append((f"{strategy} / {pnp} / dims {dims}", 1000.0 * t / max(len(poses), 1)))
    return out


def bench_network(pred: Predictor, sample, iters: int, warmup: int) -> tuple[float, float]:
    """(preprocess ms, network ms)."""
    t_pre, prep = _timed(lambda: pred.preprocess(sample.image, sample.camera), iters, 1)
    t_net, _ = _timed(lambda: pred.backend(prep.x), iters, warmup)
    return t_pre, t_net


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--backbones", default="resnet18,mobilenetv3_large_100,dla34")
    ap.add_argument("--sizes", default="256,512", help="input sizes, N (square) or WxH")
    ap.add_argument("--config", help="an experiment config whose model replaces --backbones/--variants")
    ap.add_argument("--variants", default="paper,cpu", help=f"model variants: {', '.join(VARIANTS)}")
    ap.add_argument("--runtimes", default="torch,onnx")
    ap.add_argument("--devices", default="auto", help="cpu, cuda or auto (cpu + cuda if available)")
    ap.add_argument("--iters", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--threads", type=int, default=2, help="CPU threads (torch and onnxruntime)")
    ap.add_argument("--quick", action="store_true", help="resnet18 at 256, cpu variant, 3 iterations")
    args = ap.parse_args()
    logging.basicConfig(level=logging.WARNING)
    if args.quick:
        args.backbones, args.sizes, args.variants, args.iters, args.warmup = "resnet18", "256", "cpu", 3, 1
    torch.set_num_threads(args.threads)
    devices = ["cpu", "cuda"] if args.devices == "auto" else args.devices.split(",")
    devices = [d for d in devices if d != "cuda" or torch.cuda.is_available()]
    sample = make_fixture_samples(1, 3, seed=0, size=(480, 640), categories=CATEGORIES)[0]
    os.environ.setdefault("CATPOSE_ORT_THREADS", str(args.threads))

    header = ("| backbone | input | variant | runtime | device | preprocess ms | network ms | decode ms "
              "| pnp ms | total ms | fps |")
    print("PnP per object (oracle keypoints + 1 px noise, 256 input):")
    print("| strategy / solver / dims | µs per object |\n|---|---|")
    for label, us in bench_solvers(sample, max(args.iters, 20)):
        print(f"| {label} | {us:.0f} |")
    print()
    print(f"threads={args.threads}, torch {torch.__version__}, frame 480x640, 3 objects (oracle maps)")
    print(header)
    print("|" + "---|" * 11)
    for backbone, variant, cfg in model_grid(args):
        w, h = cfg.model.input_size
        size = f"{w}x{h}" if w != h else str(w)
        torch.manual_seed(0)
        model = build_model(cfg.model).eval()
        t_dec, t_pnp, n = bench_post(cfg, sample, max(args.iters, 5))
        onnx_dir = tempfile.TemporaryDirectory(prefix="bench-onnx-")
        onnx_path = None
        for runtime in args.runtimes.split(","):
            for device in devices:
                if runtime == "torch":
                    pred = Predictor(model, cfg, device=device)
                else:
                    try:
                        if onnx_path is None:
                            onnx_path = export_onnx(model.cpu(), ModelInfo.from_config(cfg),
                                                    Path(onnx_dir.name) / "m.onnx")
                        backend = OnnxBackend(onnx_path, device=device)
                    except ValueError as exc:
                        print(f"| {backbone} | {size} | {variant} | onnx | {device} | skipped: {exc} |")
                        continue
                    pred = Predictor(None, backend.info, backend=backend)
                t_pre, t_net = bench_network(pred, sample, args.iters, args.warmup)
                total = t_pre + t_net + t_dec + t_pnp
                row = (f"| {backbone} | {size} | {variant} | {runtime} | {device} | {t_pre:.1f} | "
                       f"{t_net:.1f} | {t_dec:.2f} | {t_pnp:.2f} | {total:.1f} | {1000 / total:.1f} |")
                print(row, flush=True)
                model.cpu()
        onnx_dir.cleanup()
        if n != len(sample.objects):
            print(f"(note: {n} of {len(sample.objects)} oracle objects got a pose at {size})")


if __name__ == "__main__":
    main()
