"""Session 26 diagnostic: a model's val AP and false positives per negative frame at thresholds other than the
bundled ones, from its threshold-0.1 val predictions (runs/s26_thr for R, runs/s26_thr/D for D). Prints a markdown
table. Run from the repository root:

    python scripts/rules/s26_thr_sweep.py src/catpose/assets/weights/cpu_nine_lite0/decode.yaml runs/s26_thr

A category's AP and false positives depend only on its own predictions, so a per-class table is read off one
threshold sweep per set (as scripts/class_margin.py does): category c at its threshold t_c.
"""
import importlib.util
import sys

import yaml

spec = importlib.util.spec_from_file_location("cc", "scripts/complete_candidate.py")
cc = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cc)
dec = yaml.safe_load(open(sys.argv[1]))
root = sys.argv[2] if len(sys.argv) > 2 else "runs/s26_thr"  # the folder with syn/ and photo/
table = dec["class_threshold"]
rows = [("bundled (0.30 + class table)", 0.30, table)]
rows += [(f"one threshold {t:.2f}", t, {}) for t in (0.10, 0.15, 0.20, 0.25, 0.30)]
rows.append(("class table − 0.05, rest 0.25", 0.25, {k: round(v - 0.05, 3) for k, v in table.items()}))
ts = sorted({t for _, g, tab in rows for t in (g, *tab.values())})
sweeps = {s: cc.sweep(f"{root}/{s}/disp_heatmap/per_frame.jsonl", ts) for s in cc.SETS}


def at(s: str, g: float, tab: dict) -> tuple[float, float]:
    """(mean AP, mean FP per negative frame) of set s with category c at threshold tab.get(c, g)."""
    cats = sweeps[s][g][3]
    ap = [sweeps[s][tab.get(c, g)][3][c] for c in cats]
    fp = [v for c in sweeps[s][g][2] if (v := sweeps[s][tab.get(c, g)][2][c]) == v]  # NaN-free, as fp_rate's mean
    return sum(ap) / len(ap), sum(fp) / len(fp)


print(f"| {root}: thresholds | synthetic val AP | FP/neg | photoreal val16 AP | FP/neg | mean AP |")
print("|---|---:|---:|---:|---:|---:|")
for name, g, tab in rows:
    (a1, f1), (a2, f2) = at("syn", g, tab), at("photo", g, tab)
    print(f"| {name} | {a1:.4f} | {f1:.3f} | {a2:.4f} | {f2:.3f} | {(a1 + a2) / 2:.4f} |")
