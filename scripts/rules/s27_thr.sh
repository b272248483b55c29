#!/usr/bin/env bash
# Session 27, rule 10 (docs/results.md): D (the bundled weights, every other option bundled) on both val sets at one
# threshold 0.1, then the class table fitted from scratch at base 0.25 with the 0.04 margin
# (scripts/class_margin.py --base), the bundled table read off the same predictions (the reproduction on this machine),
# and the paired bootstrap of the two. Two lanes of one thread. SRC: a frozen copy of src (>= the commit adding
# class_margin.py --base; it holds catpose/ and scripts/). STRATEGIES: the strategies decoded (default all), STRATEGY:
# the one read (default disp_heatmap). Resumable: finished val folders are kept.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc27b}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=${O:-runs/s27_thr}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
SYN=${SYN:-data/synth9r/val} PHOTO=${PHOTO:-data/photoreal9_val16/test}
mkdir -p $O
val() { [[ -e $O/$2/${STRATEGY:-disp_heatmap}/metrics.md ]] || catpose val --weights $B/best.pt --data $1 --threads 1 --threshold 0.1 --strategy ${STRATEGIES:-all} --out $O/$2 > $O/$2.log 2>&1; }
val $SYN syn & a=$!; val $PHOTO photo; wait $a  # a failed lane fails the script
CM="python $SRC/scripts/class_margin.py --strategy ${STRATEGY:-disp_heatmap}"  # the frozen copy holds scripts/ beside catpose/
$CM $O $B/decode.yaml --given $B/decode.yaml --write $O/bundled | tee $O/bundled.txt
if [[ -n ${GIVEN:-} ]]; then  # the test sets: read at a table fitted on val
    $CM $O $B/decode.yaml --given $GIVEN --write $O/rule10 | tee $O/rule10.txt
else
    $CM $O $B/decode.yaml --base 0.25 --limit 0.04 --out $O/decode_rule10.yaml --write $O/rule10 | tee $O/rule10.txt
fi
S=${STRATEGY:-disp_heatmap}
catpose eval --compare $O/bundled/syn/$S/per_frame.jsonl $O/rule10/syn/$S/per_frame.jsonl \
    --compare $O/bundled/photo/$S/per_frame.jsonl $O/rule10/photo/$S/per_frame.jsonl \
    --names bundled,rule10 --set-names "${SETNAMES:-synthetic val,photoreal val16}" --out $O/boot > $O/boot.log 2>&1
head -20 $O/boot/bootstrap.md
echo DONE
