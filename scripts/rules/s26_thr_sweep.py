"""Session 26 diagnostic: R's val AP and FP/neg frame at thresholds other than the bundled ones, from the
threshold-0.1 predictions of runs/s26_thr (R) or runs/s26_thr/D (D) (exact up to NMS order). Prints a markdown table."""
import importlib.util, json, sys, tempfile
from pathlib import Path
import yaml

spec = importlib.util.spec_from_file_location("cc", "scripts/complete_candidate.py")  # run from the repository root
cc = importlib.util.module_from_spec(spec); spec.loader.exec_module(cc)
dec = yaml.safe_load(open(sys.argv[1]))
root = sys.argv[2] if len(sys.argv) > 2 else "runs/s26_thr"  # the folder with syn/ and photo/


def filtered(src: Path, g: float, table: dict) -> Path:
    at = lambda c: table.get(c, g)
    out = Path(tempfile.mkdtemp()) / "per_frame.jsonl"
    with src.open() as f, out.open("w") as h:
        for line in f:
            r = json.loads(line)
            if r.get("kind") == "frame":
                r["negative_scores"] = {c: k for c, v in r["negative_scores"].items() if (k := [x for x in v if x >= at(c)])}
            else:
                r["predictions"] = [p for p in r["predictions"] if p["score"] >= at(r["category"])]
            h.write(json.dumps(r) + "\n")
    return out


rows = [("bundled (0.30 + class table)", 0.30, dec["class_threshold"])]
rows += [(f"one threshold {t:.2f}", t, {}) for t in (0.10, 0.15, 0.20, 0.25, 0.30)]
rows.append(("class table − 0.05, rest 0.25", 0.25, {k: round(v - 0.05, 3) for k, v in dec["class_threshold"].items()}))
print(f"| {root}: thresholds | synthetic val AP | FP/neg | photoreal val16 AP | FP/neg | mean AP |")
print("|---|---:|---:|---:|---:|---:|")
for name, g, table in rows:
    res = []
    for s in ("syn", "photo"):
        pf = filtered(Path(f"{root}/{s}/disp_heatmap/per_frame.jsonl"), g, table)
        ap, fp, *_ = cc.sweep(pf, [0.0])[0.0]
        res.append((ap, fp))
    print(f"| {name} | {res[0][0]:.4f} | {res[0][1]:.3f} | {res[1][0]:.4f} | {res[1][1]:.3f} | {(res[0][0] + res[1][0]) / 2:.4f} |")
