#!/usr/bin/env bash
# Session 26, rule 8 (docs/results.md): stage 18 candidate R = D (the default's weights) trained further at the input
# 256x320 (W x H; the photoreal frames, 240x320, at their own scale — sizes are multiples of 32 — 1.67x the pixels of
# 192x256), the whole network, lr 2e-4 cosine,
# warmup 50, moving average, 75 training minutes, two threads, data.frames=encoded, on the four new 240x320 sets
# synth9t_{a,b,c,d} (scripts/make_nine_data.sh synth18) plus stage 16's five 192x256 sets. Then both val sets (bundled
# decode.yaml; the checkpoint's own input size) in two lanes of one thread, and the paired bootstrap against D with the
# same thresholds (D's val predictions filtered by rule 6's class thresholds: exact, thresholds apply after NMS).
# SRC: a frozen copy of src (>= the commit adding synth18). Resumable: a finished run is skipped, an interrupted one
# resumes from its last.pt; finished val folders are kept.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc26}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC
R=runs/s26_res
B=$SRC/catpose/assets/weights/cpu_nine_lite0
run=runs/nine_s26_R
sets='[data/synth9t_a/train,data/synth9t_b/train,data/synth9t_c/train,data/synth9t_d/train,data/synth9p_a/train,data/synth9p_b/train,data/synth9p_c/train,data/synth9s_a/train,data/synth9s_b/train]'
if [[ ! -e $run/model.pt ]]; then
    resume=(); [[ -e $run/last.pt ]] && resume=(--resume)
    OMP_NUM_THREADS=2 /usr/bin/time -v catpose train --config $B/config.yaml "${resume[@]}" name=nine_s26_R \
        train.init_from=$B/best.pt "data.train=$sets" data.frames=encoded 'train.trainable=[]' train.num_threads=2 \
        'model.input_size=[256,320]' train.time_budget_min=75 'train.snapshot_min=[]' eval.every_min=0 \
        train.lr=2e-4 train.warmup_steps=50 >> $R/train_R.log 2>&1
fi
mkdir -p $R/R && cp $run/model.pt $R/R/model.pt && cp $B/decode.yaml $R/R/decode.yaml
export OMP_NUM_THREADS=1
val() { [[ -e $R/R/$2/disp_heatmap/metrics.md ]] || catpose val --weights $R/R/model.pt --data $1 --threads 1 --out $R/R/$2 > $R/R.$2.log 2>&1; }
val data/synth9r/val syn & val data/photoreal9_val16/test photo; wait
# D with rule 6's class thresholds on val (the bundled decode.yaml), from its val predictions
python - "$B/decode.yaml" <<'PY'
import json, sys, yaml
from pathlib import Path
thr = yaml.safe_load(open(sys.argv[1]))
for s in ("syn", "photo"):
    src = Path(f"runs/s24_scale2/D/{s}/disp_heatmap/per_frame.jsonl")
    dst = Path(f"runs/s26_res/D6/{s}/disp_heatmap/per_frame.jsonl"); dst.parent.mkdir(parents=True, exist_ok=True)
    with src.open() as f, dst.open("w") as g:
        for line in f:
            r = json.loads(line)
            at = lambda c: thr["class_threshold"].get(c, thr["hm_threshold"])
            if r.get("kind") == "frame":  # the false-positive census: scores on negative frames
                r["negative_scores"] = {c: k for c, v in r["negative_scores"].items() if (k := [x for x in v if x >= at(c)])}
            else:
                r["predictions"] = [p for p in r["predictions"] if p["score"] >= at(r["category"])]
            g.write(json.dumps(r) + "\n")
PY
for s in syn photo; do echo "R $s $(grep -h 'AP @ 0.5 3D IoU ↑' $R/R/$s/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}')"; done | tee $R/table.txt
catpose eval --compare $R/D6/syn/disp_heatmap/per_frame.jsonl $R/R/syn/disp_heatmap/per_frame.jsonl \
    --compare $R/D6/photo/disp_heatmap/per_frame.jsonl $R/R/photo/disp_heatmap/per_frame.jsonl \
    --names D,R --set-names "synthetic val,photoreal val" --out $R/boot > $R/boot.log 2>&1
head -20 $R/boot/bootstrap.md
grep -h "Maximum resident" $R/train_R.log || true
echo DONE
