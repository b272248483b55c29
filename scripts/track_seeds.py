"""The seed-to-seed spread of tracker recipes: ΔAP and jitter per network, mean ± sd per recipe.

Each FOLDER holds one sub-folder per evaluation set (``syn``, ``photo``, ``syn_pool`` ...) with
the ``results.json`` of ``benchmarks/track_cue_eval.py``. Per set, the single-frame rows come
from the first folder that has them, and every other folder's results must be on the same
frames. A network is a Kalman-filtered cue mode ``cue:NAME``; its recipe is NAME without a
trailing training-seed suffix ``_sN`` (``seed350_augcam_s2`` → ``seed350_augcam``).

    python scripts/track_seeds.py --sets syn,photo runs/s7_choose_a runs/s7_choose_b ...
    python scripts/track_seeds.py --sets syn,photo --recipes seed350_augcam,centerposetrack350_augcam ...
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
from pathlib import Path

_SEED = re.compile(r"_s\d+$")


def recipe_of(name: str) -> str:
    """``seed350_augcam_s2`` → ``seed350_augcam``; a name without a seed suffix is seed 0."""
    return _SEED.sub("", name)


def load_set(folders: list[str], name: str) -> tuple[float, float, dict[str, tuple[float, float]]]:
    """(single-frame AP, its jitter, {network: (ΔAP, jitter / single-frame's)}) for one set."""
    sf, frames, nets = None, None, {}
    for folder in folders:
        path = Path(folder) / name / "results.json"
        if not path.is_file():
            continue
        r = json.loads(path.read_text())
        if frames is None:
            frames = r["frames"]
        elif r["frames"] != frames:
            raise SystemExit(f"track_seeds: {path} is on {r['frames']} frames, the first folder of "
                             f"set {name!r} on {frames}")
        modes = r["modes"]
        if sf is None and "single_frame" in modes:
            sf = modes["single_frame"]["ap_iou3d_0.5"]["mean"], modes["sf_ids"]["temporal"]["jitter_rot_deg"]
        for mode, v in modes.items():
            if mode.startswith("cue:"):
                nets[mode[4:]] = v["ap_iou3d_0.5"]["mean"], v["temporal"]["jitter_rot_deg"]
    if sf is None:
        raise SystemExit(f"track_seeds: no folder has single-frame rows for set {name!r}")
    return sf[0], sf[1], {k: (ap - sf[0], jit / sf[1]) for k, (ap, jit) in nets.items()}


def _mean_sd(values: list[float]) -> str:
    if len(values) == 1:
        return f"{values[0]:+.3f} (n=1)"
    return f"{statistics.mean(values):+.3f} ± {statistics.stdev(values):.3f} (n={len(values)})"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--sets", required=True, help="comma-separated set sub-folders, e.g. syn,photo")
    ap.add_argument("--recipes", default="", help="only these recipes (comma-separated)")
    args = ap.parse_args(argv)
    sets = [s for s in args.sets.split(",") if s]
    keep = {r for r in args.recipes.split(",") if r}
    data = {s: load_set(args.folders, s) for s in sets}
    nets = sorted({n for s in sets for n in data[s][2] if not keep or recipe_of(n) in keep})
    for s in sets:
        print(f"single-frame on {s}: AP@0.5 {data[s][0]:.3f}, rotation jitter {data[s][1]:.2f}°")
    print()
    print("| network | " + " | ".join(f"ΔAP {s}" for s in sets) + " | jitter / SF (" + ", ".join(sets) + ") |")
    print("|---|" + "---:|" * len(sets) + "---|")
    for n in nets:
        cells = [f"{data[s][2][n][0]:+.3f}" if n in data[s][2] else "–" for s in sets]
        jit = ", ".join(f"{data[s][2][n][1]:.2f}" if n in data[s][2] else "–" for s in sets)
        print(f"| {n} | " + " | ".join(cells) + f" | {jit} |")
    print()
    print("| recipe (Kalman) | " + " | ".join(f"ΔAP {s}, mean ± sd over seeds" for s in sets) + " |")
    print("|---|" + "---:|" * len(sets))
    for r in sorted({recipe_of(n) for n in nets}):
        cells = []
        for s in sets:
            vals = [data[s][2][n][0] for n in nets if recipe_of(n) == r and n in data[s][2]]
            cells.append(_mean_sd(vals) if vals else "–")
        print(f"| {r} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
