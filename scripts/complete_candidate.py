"""Give chosen weights their decode options by the stage rules and score the complete candidate.

The stage rules of docs/results.md ("Stage 7: the rule", as amended for stage 8), in order, on the
two val sets only (the synthetic val split and the nine-category photoreal val pool):

1. **threshold**: the lowest of 0.30 / 0.33 / 0.35 / 0.38 / 0.40 / 0.45 whose false positives per
   negative frame are <= 0.05 on both sets (flip test off, cross-category NMS);
2. **flip test**: on if it raises the mean of the two val APs by >= 0.005 with false positives
   <= 0.05 on both;
3. **per-category thresholds**: each category above 0.05 false positives per negative frame on
   either set gets the lowest of 0.35 / 0.38 / 0.40 / 0.45 / 0.50 above the global threshold
   that brings it to <= 0.05 on both (0.50 if none does); from stage 13 the limit of this step is
   0.04 (``--class-fp-limit 0.04``: a margin, so that a test split of ~1,400 negative frames per
   category stays within 0.05);
4. **corner spread**: factors fitted on training frames (``catpose calibrate-spread --data
   data/synth9r/train --every 10``) with the options above, kept if they raise the mean by
   >= 0.005 with false positives <= 0.05 on both.

Writes ``OUT/decode.yaml`` (the chosen options, ready to sit beside the weights) and
``OUT/summary.md`` (every number the choices used) and prints the complete candidate's mean.

    python scripts/complete_candidate.py runs/s15_full runs/nine_s14_ema/model.pt \\
        --off runs/s15_sel/last        # reuse choose_stage.sh's threshold-0.3, flip-off scoring
"""

from __future__ import annotations

import argparse
import functools
import json
import subprocess
import sys
from pathlib import Path

THRESHOLDS = (0.30, 0.33, 0.35, 0.38, 0.40, 0.45)
CLASS_THRESHOLDS = (0.35, 0.38, 0.40, 0.45, 0.50)
FP_LIMIT = 0.05
MIN_GAIN = 0.005
SETS = ("syn", "photo")
#: The decode options this script chooses (the others can be held fixed with --decode).
CHOSEN = ("hm_threshold", "cross_category_nms", "flip_test", "class_threshold", "corner_spread")


def lowest_within(thresholds, fp_by_set: dict[str, dict[float, float]], limit: float = FP_LIMIT) -> float:
    """The lowest threshold whose false-positive rate is <= ``limit`` on every set (the highest
    threshold if none is).

    >>> lowest_within((0.3, 0.33), {"syn": {0.3: 0.055, 0.33: 0.042}, "photo": {0.3: 0.01, 0.33: 0.01}})
    0.33
    """
    for t in sorted(thresholds):
        if all(fp[t] <= limit for fp in fp_by_set.values()):
            return t
    return max(thresholds)


def class_thresholds(global_thr: float, fp_by_set: dict[str, dict[float, dict[str, float]]],
                     options=CLASS_THRESHOLDS, limit: float = FP_LIMIT,
                     current: dict[str, float] | None = None) -> dict[str, float]:
    """Per-category thresholds for the categories above ``limit`` at their threshold on any set:
    ``current`` (category → threshold; the others at ``global_thr``) raised where needed, never
    lowered.

    ``fp_by_set[set][threshold][category]``: false positives per negative frame; it must hold
    ``global_thr``, every current threshold and every option above them.

    >>> fp = {"syn": {0.33: {"laptop": 0.02, "cup": 0.01}, 0.35: {"laptop": 0.02, "cup": 0.0}},
    ...       "photo": {0.33: {"laptop": 0.051, "cup": 0.0}, 0.35: {"laptop": 0.043, "cup": 0.0}}}
    >>> class_thresholds(0.33, fp, options=(0.35,))
    {'laptop': 0.35}
    >>> fp["syn"][0.38] = {"laptop": 0.03, "cup": 0.0}; fp["photo"][0.38] = {"laptop": 0.0, "cup": 0.0}
    >>> class_thresholds(0.33, fp, options=(0.35, 0.38), limit=0.04, current={"cup": 0.35})
    {'cup': 0.35, 'laptop': 0.38}
    """
    current = dict(current or {})
    cats = sorted({c for per in fp_by_set.values() for c in per[global_thr]})
    out = dict(current)
    for c in cats:
        now = current.get(c, global_thr)
        if all(per[now].get(c, 0.0) <= limit for per in fp_by_set.values()):
            continue
        above = [t for t in options if t > now]
        ok = [t for t in above if all(per[t].get(c, 0.0) <= limit for per in fp_by_set.values())]
        out[c] = min(ok) if ok else (max(above) if above else now)
    return out


def keep(off: dict[str, tuple[float, float]], on: dict[str, tuple[float, float]],
         gain: float = MIN_GAIN, limit: float = FP_LIMIT) -> bool:
    """``on`` (set → (AP, FP per negative frame)) is kept over ``off`` if the mean AP rises by
    >= ``gain`` and every set's false positives stay <= ``limit``.

    >>> keep({"syn": (0.20, 0.03), "photo": (0.34, 0.01)}, {"syn": (0.22, 0.03), "photo": (0.34, 0.01)})
    True
    >>> keep({"syn": (0.20, 0.03), "photo": (0.34, 0.01)}, {"syn": (0.30, 0.06), "photo": (0.34, 0.01)})
    False
    """
    def mean(r):
        return sum(ap for ap, _ in r.values()) / len(r)
    return mean(on) >= mean(off) + gain and all(fp <= limit for _, fp in on.values())


@functools.cache
def _read_per_frame(per_frame: Path):
    """A ``per_frame.jsonl``, read once however many thresholds are swept on it."""
    from catpose.evaluation import read_per_frame_file

    return read_per_frame_file(per_frame)


def sweep(per_frame: Path, thresholds) -> dict[float, tuple[float, float, dict[str, float], dict[str, float]]]:
    """Threshold → (mean AP@0.5, mean FP per negative frame, per-category FP per negative
    frame, per-category AP@0.5), from a ``catpose val`` run's ``per_frame.jsonl`` (as ``catpose
    eval --rescore --min-score``)."""
    from catpose.evaluation import above_score, aggregate

    frames, census = _read_per_frame(Path(per_frame))
    out = {}
    for t in thresholds:
        fs, cs = above_score(frames, census, t)
        r = aggregate(fs, census=cs, fp_threshold=t)
        fp, ap = r.fp_rate("negative"), r.ap("iou3d")
        out[t] = (float(ap["mean"]), float(fp["mean"]), {k: float(v) for k, v in fp.items() if k != "mean"},
                  {k: float(v) for k, v in ap.items() if k != "mean"})
    return out


def _decode_args(opts: dict) -> list[str]:
    """``catpose val`` arguments for ``opts``: the four options this script chooses, then every
    other key (the ``--decode`` base options) as ``--decode key=<JSON>``.

    >>> _decode_args({"hm_threshold": 0.3, "cross_category_nms": True, "flip_test": False, "upright": True})[-2:]
    ['--decode', 'upright=true']
    """
    args = ["--threshold", str(opts["hm_threshold"])]
    for key in ("cross_category_nms", "flip_test"):
        args += ["--decode", f"{key}={'true' if opts[key] else 'false'}"]
    for key in ("class_threshold", "corner_spread"):
        args += ["--decode", f"{key}={json.dumps(opts.get(key, {}))}"]
    for key, value in opts.items():
        if key not in CHOSEN:
            args += ["--decode", f"{key}={json.dumps(value)}"]
    return args


def _val(weights: str, data: dict[str, str], out: Path, opts: dict, threads: int) -> dict[str, Path]:
    """``catpose val`` on both sets with ``opts``, the sets side by side (``threads`` each);
    returns set → per_frame.jsonl (reused if there)."""
    paths, running = {}, []
    for s, d in data.items():
        run = out / s
        per_frame = run / "disp_heatmap" / "per_frame.jsonl"
        if not per_frame.is_file():
            cmd = ["catpose", "val", "--weights", weights, "--data", d, "--out", str(run),
                   "--threads", str(threads), *_decode_args(opts)]
            log = (out.parent / f"{out.name}_{s}.log").open("w")
            running.append((subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT), log, cmd))
        paths[s] = per_frame
    failed = []
    for proc, log, cmd in running:
        if proc.wait() != 0:
            failed.append(f"{' '.join(cmd)} (exit {proc.returncode}, log {log.name})")
        log.close()
    if failed:
        raise SystemExit("catpose val failed: " + "; ".join(failed))
    return paths


def _at(paths: dict[str, Path], thr: float) -> dict[str, tuple[float, float]]:
    return {s: sweep(p, [thr])[thr][:2] for s, p in paths.items()}


def _fmt(r: dict[str, tuple[float, float]]) -> str:
    """set → (AP, FP) as 'syn 0.2172 @ 0.0302, photo ... (mean 0.2784)'."""
    mean = sum(ap for ap, _ in r.values()) / len(r)
    return ", ".join(f"{s} {ap:.4f} @ {fp:.4f}" for s, (ap, fp) in r.items()) + f" (mean {mean:.4f})"


def _base_options(items: list[str]) -> dict:
    """``KEY=VALUE`` items (YAML values) → dict; a chosen option cannot be fixed.

    >>> _base_options(["upright=true", "upright_robust=0.05"])
    {'upright': True, 'upright_robust': 0.05}
    """
    import yaml

    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise SystemExit(f"--decode: expected KEY=VALUE, got {item!r}")
        if key in CHOSEN:
            raise SystemExit(f"--decode {key}: this script chooses {key}; it cannot be fixed")
        out[key] = yaml.safe_load(value)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", type=Path)
    p.add_argument("weights")
    p.add_argument("--syn", default="data/synth9r/val")
    p.add_argument("--photo", default="data/photoreal9_val/test")
    p.add_argument("--train", default="data/synth9r/train", help="frames the corner spread is fitted on")
    p.add_argument("--off", type=Path, help="a choose_stage.sh candidate folder (syn/, photo/) to reuse")
    p.add_argument("--threads", type=int, default=1, help="threads of each catpose val (the two sets run side by side)")
    p.add_argument("--class-fp-limit", type=float, default=FP_LIMIT,
                   help=f"false positives per negative frame allowed per category in step 3 [{FP_LIMIT}]")
    p.add_argument("--decode", action="append", default=[], metavar="KEY=VALUE",
                   help="a decode option held fixed through every step (YAML value; repeatable), "
                        "e.g. --decode upright=true; written to decode.yaml with the chosen ones")
    a = p.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    data = {"syn": a.syn, "photo": a.photo}
    opts = {"hm_threshold": 0.3, "cross_category_nms": True, "flip_test": False, **_base_options(a.decode)}
    lines = [f"# complete candidate: {a.weights}", ""]
    if a.decode:
        lines += ["fixed decode options: " + ", ".join(a.decode), ""]

    off = ({s: a.off / s / "disp_heatmap" / "per_frame.jsonl" for s in SETS} if a.off
           else _val(a.weights, data, a.out / "off", opts, a.threads))
    table = {s: sweep(pf, THRESHOLDS) for s, pf in off.items()}
    thr = lowest_within(THRESHOLDS, {s: {t: v[1] for t, v in tab.items()} for s, tab in table.items()})
    lines += ["threshold (flip test off): " + "; ".join(
        f"{t:g}: " + ", ".join(f"{s} {table[s][t][0]:.4f} @ {table[s][t][1]:.4f}" for s in SETS) for t in THRESHOLDS),
        f"-> hm_threshold {thr:g}"]
    opts["hm_threshold"] = thr

    flip = _val(a.weights, data, a.out / "flip", {**opts, "flip_test": True}, a.threads)
    off_at, flip_at = _at(off, thr), _at(flip, thr)
    opts["flip_test"] = keep(off_at, flip_at)
    lines += [f"flip test: off {_fmt(off_at)}; on {_fmt(flip_at)} -> {opts['flip_test']}"]

    chosen = flip if opts["flip_test"] else off
    per_cat = {s: {t: v[2] for t, v in sweep(pf, (thr, *CLASS_THRESHOLDS)).items()} for s, pf in chosen.items()}
    opts["class_threshold"] = class_thresholds(thr, per_cat, limit=a.class_fp_limit)
    lines += [f"per-category thresholds (limit {a.class_fp_limit:g}): {opts['class_threshold'] or 'none'}"]

    spread_yaml = a.out / "spread.yaml"
    if not spread_yaml.is_file():
        cmd = ["catpose", "calibrate-spread", "--weights", a.weights, "--data", a.train, "--every", "10",
               "--out", str(spread_yaml), "--threads", str(a.threads * len(data)), *_decode_args(opts)]
        with (a.out / "spread.log").open("w") as log:
            subprocess.run(cmd, check=True, stdout=log, stderr=subprocess.STDOUT)
    import yaml

    factors = yaml.safe_load(spread_yaml.read_text())["corner_spread"]
    base = _val(a.weights, data, a.out / "full_off", opts, a.threads)
    spread = _val(a.weights, data, a.out / "full_on", {**opts, "corner_spread": factors}, a.threads)
    base_at, spread_at = _at(base, thr), _at(spread, thr)
    if keep(base_at, spread_at):
        opts["corner_spread"] = factors
    lines += [f"corner spread: off {_fmt(base_at)}; on {_fmt(spread_at)} -> "
              f"{'kept' if 'corner_spread' in opts else 'not kept'}"]

    final = spread_at if "corner_spread" in opts else base_at
    mean = sum(ap for ap, _ in final.values()) / len(final)
    lines += ["", f"complete candidate: synthetic val {final['syn'][0]:.4f} (FP {final['syn'][1]:.4f}), "
              f"photoreal val {final['photo'][0]:.4f} (FP {final['photo'][1]:.4f}), mean {mean:.4f} "
              f"(of the unrounded APs)"]
    (a.out / "decode.yaml").write_text(yaml.safe_dump(opts, sort_keys=False))
    (a.out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
