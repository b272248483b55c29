#!/usr/bin/env bash
# Session 30, rule 22 (docs/results.md): the bundled decoding (rule 21's Wa) with the keypoint strategies
# displacement, heatmap and distance on synthetic val and photoreal val16 (one network pass for the three), read at
# the bundled thresholds; the best of them by the mean of those two pools also on the 480x640 val pool; the paired
# bootstrap against Wa (runs/s30_boxfit/read/Wa). SRC: a frozen copy of src and scripts holding rule 21's bundle.
# Resumable. Two lanes of one thread, then one.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc30b}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=${O:-runs/s30_strategy}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
GIVEN=$B/decode.yaml
STRATEGIES=displacement,heatmap,distance
mkdir -p $O/K
cp $B/best.pt $O/K/model.pt; cp $GIVEN $O/K/decode.yaml
val() {  # val POOL DATA STRATEGIES
    [[ -e $O/K/$1/${3%%,*}/metrics.md ]] || catpose val --weights $O/K/model.pt --data $2 --threads 1 \
        --threshold 0.1 --strategy $3 --out $O/K/$1 > $O/K.$1.log 2>&1
}
val syn data/synth9r/val $STRATEGIES & a=$!; val photo data/photoreal9_val16/test $STRATEGIES & b=$!; wait $a; wait $b
CM="python $SRC/scripts/class_margin.py"
best="" best_mean=-1
for s in ${STRATEGIES//,/ }; do
    $CM $O/K $GIVEN --given $GIVEN --strategy $s --sets syn,photo --write $O/read/$s > $O/$s.txt
    m=$(python - "$O/$s.txt" <<'PY'
import re, sys
aps = [float(x) for x in re.findall(r"mean AP [0-9.]+ -> ([0-9.]+)", open(sys.argv[1]).read())]
print(f"{sum(aps) / len(aps):.4f}")
PY
)
    echo "$s: mean of synthetic val and photoreal val16 $m"
    if python -c "import sys; sys.exit(0 if $m > $best_mean else 1)"; then best=$s best_mean=$m; fi
done
echo "best of step 1: $best ($best_mean)" | tee $O/best.txt
val hr data/synth9r_hr/val $best
$CM $O/K $GIVEN --given $GIVEN --strategy $best --sets syn,photo,hr --write $O/read/$best | tee $O/$best.txt
pf() { echo $1/$2/$3/per_frame.jsonl; }
W=runs/s30_boxfit/read/Wa R=$O/read/$best
catpose eval --compare $(pf $W syn disp_heatmap) $(pf $R syn $best) --compare $(pf $W photo disp_heatmap) \
    $(pf $R photo $best) --compare $(pf $W hr disp_heatmap) $(pf $R hr $best) --names Wa,$best \
    --set-names "synthetic val,photoreal val16,synthetic val 480x640" --out $O/boot > $O/boot.log 2>&1
head -12 $O/boot/bootstrap.md
echo DONE
