"""Training throughput (images/s) per model config: model step (fwd + loss + bwd + AdamW) and
data pipeline (augment + targets, per image, one process).

    .venv/bin/python benchmarks/bench_train.py            # all presets, prints a table
    .venv/bin/python benchmarks/bench_train.py --quick    # fewer steps, fewer presets
    .venv/bin/python benchmarks/bench_train.py --config configs/cpu_fast.yaml --threads 2

Inputs are fixture frames (``catpose.data.fixtures``) letterboxed to each config's input size;
speed does not depend on image content. CPU threads default to 2 (the project machine).
"CPU ms/img" is process CPU time (all threads) per image: less sensitive than wall-clock img/s
to other processes sharing the machine.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from catpose.config import config_from_dict, load_config
from catpose.data.fixtures import make_fixture_samples
from catpose.data.targets import build_targets
from catpose.data.transforms import Augmenter, image_to_tensor
from catpose.engine.losses import centerpose_loss
from catpose.models import build_model
from catpose.models.backbones import keep_unused_stages

CPU = {"deform": False, "head_conv": 64, "categories": ["cup", "shoe"]}

#: name → (model overrides, batch size)
PRESETS = {
    "dla34-paper-512": ({"backbone": "dla34", "deform": True, "head_conv": 256, "gru": True,
                         "input_size": [512, 512], "categories": ["cup", "shoe"]}, 4),
    "dla34-dcn-256": ({"backbone": "dla34", "deform": True, "head_conv": 256, "gru": True,
                       "input_size": [256, 256], "categories": ["cup", "shoe"]}, 8),
    "r18-fpn-192x256-h64": ({**CPU, "backbone": "resnet18", "neck": "fpn", "gru": False,
                             "input_size": [192, 256]}, 16),
    "r18-dla-gru-96x128": ({**CPU, "backbone": "resnet18", "neck": "dla_up", "gru": True,
                            "input_size": [96, 128]}, 16),
    "r18-fpn-96x128": ({**CPU, "backbone": "resnet18", "neck": "fpn", "gru": False,
                        "input_size": [96, 128]}, 16),
    "r18-fpn-128x160": ({**CPU, "backbone": "resnet18", "neck": "fpn", "gru": False,
                         "input_size": [128, 160]}, 16),
    "r18s16-fpn-96x128": ({**CPU, "backbone": "resnet18", "max_stride": 16, "neck": "fpn",
                           "gru": False, "input_size": [96, 128]}, 16),
    "r18s16-dla-96x128": ({**CPU, "backbone": "resnet18", "max_stride": 16, "neck": "dla_up",
                           "gru": False, "input_size": [96, 128]}, 16),
    "r18s16-dla-gru-96x128": ({**CPU, "backbone": "resnet18", "max_stride": 16, "neck": "dla_up",
                               "gru": True, "input_size": [96, 128]}, 16),
    "mnv3l-fpn-96x128": ({**CPU, "backbone": "mobilenetv3_large_100", "neck": "fpn",
                          "gru": False, "input_size": [96, 128]}, 16),
    "mnv3l-dla-gru-128x160": ({**CPU, "backbone": "mobilenetv3_large_100", "neck": "dla_up",
                               "gru": True, "input_size": [128, 160]}, 16),
    "effb0-fpn-96x128": ({**CPU, "backbone": "efficientnet_b0", "neck": "fpn", "gru": False,
                          "input_size": [96, 128]}, 16),
}

#: The nine-category default's model (configs/cpu_nine_lite0.yaml) with what is frozen varied,
#: Lite1 / Lite2 and the from-scratch ResNet-18 leg of the learning-speed table. ``pretrained``
#: is off here only to skip loading: speed does not depend on the weights' values.
NINE = {"categories": ["bike", "book", "bottle", "camera", "cereal_box", "chair", "cup", "mug",
                       "laptop", "shoe"], "deform": False, "neck": "dla_up", "neck_channels": 64,
        "head_conv": 64, "gru": False, "input_size": [160, 192], "max_stride": 16}
LITE = {**NINE, "backbone": "efficientnet_lite0", "pretrained": False}
PRESETS.update({
    "lite0-nine-160x192 (nothing frozen)": ({**LITE}, 16),
    "lite0-nine-160x192 frozen BN": ({**LITE, "frozen_bn": True}, 16),
    "lite0-nine-160x192 frozen BN + to stride 4 (default)": ({**LITE, "frozen_bn": True, "freeze_at": 4}, 16),
    "lite0-nine-160x192 frozen BN + to stride 8": ({**LITE, "frozen_bn": True, "freeze_at": 8}, 16),
    "lite1-nine-160x192 frozen BN + to stride 4": ({**LITE, "backbone": "efficientnet_lite1", "frozen_bn": True, "freeze_at": 4}, 16),
    "lite2-nine-160x192 frozen BN + to stride 4": ({**LITE, "backbone": "efficientnet_lite2", "frozen_bn": True, "freeze_at": 4}, 16),
    "r18s16-nine-160x192 (from scratch, nothing frozen)": ({**NINE, "backbone": "resnet18"}, 16),
    "objectron_chair-nine-160x192 frozen BN + to stride 4": ({**LITE, "backbone": "objectron_chair", "frozen_bn": True, "freeze_at": 4}, 16),
    # the default at larger inputs (input_size is (W, H); real frames are 480x640 portrait)
    "lite0-nine-192x256 frozen BN + to stride 4": ({**LITE, "input_size": [192, 256], "frozen_bn": True, "freeze_at": 4}, 16),
    "lite0-nine-224x288 frozen BN + to stride 4": ({**LITE, "input_size": [224, 288], "frozen_bn": True, "freeze_at": 4}, 16),
})
#: The same model as another preset, but with timm's own EfficientNetFeatures forward, which runs
#: every stage (the stride-32 ones too, though nothing uses them): what the early stop buys.
FULL_FORWARD = {"lite0-nine-160x192 default, every stage run (timm's forward)":
                "lite0-nine-160x192 frozen BN + to stride 4 (default)"}
QUICK = ("r18-dla-gru-96x128", "r18-fpn-96x128", "mnv3l-fpn-96x128")



def bench_config(cfg, batch: int, steps: int, warmup: int = 2, device: str = "cpu",
                 full_forward: bool = False) -> dict:
    frames = make_fixture_samples(batch, 2, seed=0, size=(120, 160), categories=["cup", "shoe"])
    aug = Augmenter(cfg.data, tuple(cfg.model.input_size), train=True)
    rng = np.random.default_rng(0)
    aug(frames[0], rng)  # warm-up (lazy imports, OpenCV init)
    t0 = time.perf_counter()
    items = []
    for f in frames:
        s = aug(f, rng)
        t = {k: torch.from_numpy(v) for k, v in build_targets(s, cfg).items()}
        t["image"] = image_to_tensor(s.image)
        items.append(t)
    data_ips = len(frames) / (time.perf_counter() - t0)
    b = {k: torch.stack([it[k] for it in items]).to(device) for k in items[0]}
    if full_forward:  # the stages past the last map kept, and timm's forward: every stage runs
        with keep_unused_stages():
            model = build_model(cfg.model)
        model.backbone._block_outputs = None
    else:
        model = build_model(cfg.model)
    model = model.to(device).train()
    cuda = device.startswith("cuda")
    if cuda:
        model = model.to(memory_format=torch.channels_last)
        b["image"] = b["image"].contiguous(memory_format=torch.channels_last)
    opt = torch.optim.AdamW(model.parameters(), lr=1e-4)
    times, cpu = [], []
    for i in range(warmup + steps):
        t0 = time.perf_counter()
        c0 = time.process_time()
        with torch.autocast("cuda", dtype=torch.bfloat16, enabled=cuda):
            out = model(b["image"])
        loss, _ = centerpose_loss(out, b, cfg.train.loss_weights)
        opt.zero_grad()
        loss.backward()
        opt.step()
        if cuda:
            torch.cuda.synchronize()
        if i >= warmup:
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
    step = float(np.median(times))
    return {
        "params_M": sum(p.numel() for p in model.parameters()) / 1e6,
        "step_s": step,
        "model_ips": batch / step,
        "cpu_ms_per_img": 1000 * float(np.median(cpu)) / batch,
        "data_ips": data_ips,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="3 presets, 3 steps each")
    ap.add_argument("--config", action="append", default=[], help="benchmark these YAML configs instead")
    ap.add_argument("--preset", action="append", default=[], help=f"only these presets: {', '.join((*PRESETS, *FULL_FORWARD))}")
    ap.add_argument("--nine", action="store_true",
                    help="only the nine-category Lite presets (what freezing buys on the CPU)")
    ap.add_argument("--steps", type=int, default=0)
    ap.add_argument("--batch", type=int, default=0, help="override the batch size")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--device", default="cpu", help="cpu or cuda (bf16 autocast + channels-last)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    steps = args.steps or (3 if args.quick else 6)
    jobs = []
    for path in args.config:
        cfg = load_config(path)
        jobs.append((path, cfg, args.batch or cfg.train.batch_size, False))
    nine = [n for n in (*PRESETS, *FULL_FORWARD) if "-nine-" in n]
    names = args.preset or (nine if args.nine else list(QUICK) if args.quick else list(PRESETS) if not args.config else [])
    for name in names:
        over, batch = PRESETS[FULL_FORWARD.get(name, name)]
        jobs.append((name, config_from_dict({"model": over}), args.batch or batch, name in FULL_FORWARD))
    dev = args.device
    print(f"device {dev}, torch threads {torch.get_num_threads()}, {steps} timed steps")
    print("| config | input (WxH) | batch | params (M) | step (s) | model img/s | CPU ms/img | data img/s (1 proc) |")
    print("|---|---|---|---|---|---|---|---|")
    for name, cfg, batch, full_forward in jobs:
        r = bench_config(cfg, batch, steps, device=dev, full_forward=full_forward)
        w, h = cfg.model.input_size
        print(f"| {name} | {w}x{h} | {batch} | {r['params_M']:.1f} | {r['step_s']:.3f} | "
              f"{r['model_ips']:.1f} | {r['cpu_ms_per_img']:.0f} | {r['data_ips']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
