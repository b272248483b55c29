#!/usr/bin/env bash
# Session 26, rule 9 (docs/results.md; written after rule 8's result): the corner-spread factors refitted for R
# (stage 18's candidate, runs/s26_res/R) and, as the control, for D (the default), each with the rest of the bundled
# decode.yaml, by `catpose calibrate-spread --data data/synth9r/train --every 10` (the bundled factors' own command);
# then both val sets for each, two lanes of one thread, and the paired bootstrap against D as bundled
# (runs/s26_res/D6). SRC: a frozen copy of src. Resumable: finished files are kept.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc26}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=runs/s26_spread
B=$SRC/catpose/assets/weights/cpu_nine_lite0
mkdir -p $O/RS $O/DS
cp runs/s26_res/R/model.pt $O/RS/model.pt; cp $B/best.pt $O/DS/model.pt
for m in RS DS; do [[ -e $O/$m/spread.yaml ]] || cp $B/decode.yaml $O/$m/decode.yaml; done
fit() {  # fit NAME: factors on training frames with the bundled options, written into NAME/decode.yaml
    [[ -e $O/$1/spread.yaml ]] || catpose calibrate-spread --weights $O/$1/model.pt --data data/synth9r/train --every 10 --threads 1 --out $O/$1/spread.yaml > $O/$1.fit.log 2>&1
    python - $B/decode.yaml $O/$1/spread.yaml $O/$1/decode.yaml <<'PY'
import sys, yaml
opts = yaml.safe_load(open(sys.argv[1])); new = yaml.safe_load(open(sys.argv[2]))
opts["corner_spread"] = new["corner_spread"] if "corner_spread" in new else new
yaml.safe_dump(opts, open(sys.argv[3], "w"), sort_keys=False)
PY
}
fit RS & fit DS; wait
val() { [[ -e $O/$1/$3/disp_heatmap/metrics.md ]] || catpose val --weights $O/$1/model.pt --data $2 --threads 1 --out $O/$1/$3 > $O/$1.$3.log 2>&1; }
(val RS data/synth9r/val syn; val DS data/synth9r/val syn) &
(val RS data/photoreal9_val16/test photo; val DS data/photoreal9_val16/test photo)
wait
for m in RS DS; do
    echo "$m $(grep -h 'AP @ 0.5 3D IoU ↑' $O/$m/syn/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}') $(grep -h 'AP @ 0.5 3D IoU ↑' $O/$m/photo/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}')"
done | tee $O/table.txt
catpose eval --compare runs/s26_res/D6/syn/disp_heatmap/per_frame.jsonl $O/RS/syn/disp_heatmap/per_frame.jsonl $O/DS/syn/disp_heatmap/per_frame.jsonl \
    --compare runs/s26_res/D6/photo/disp_heatmap/per_frame.jsonl $O/RS/photo/disp_heatmap/per_frame.jsonl $O/DS/photo/disp_heatmap/per_frame.jsonl \
    --names D,RS,DS --set-names "synthetic val,photoreal val" --out $O/boot > $O/boot.log 2>&1
head -9 $O/boot/bootstrap.md
echo DONE
