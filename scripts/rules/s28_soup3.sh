#!/usr/bin/env bash
# Session 28, rule 14 (docs/results.md): U = the uniform soup of D (stage 17), F (rule 12's fine-tune) and F2 (rule
# 13's, scripts/rules/s28_fine.sh), on both val sets at one threshold 0.1, read at the bundled decode.yaml, with the
# paired bootstrap against S (the default, stage 18; rule 12's val runs). SRC: a frozen copy of src and scripts.
# D17: stage 17's weights (the bundled best.pt before stage 18: git show 2f5975a:src/catpose/assets/weights/
# cpu_nine_lite0/best.pt). Resumable.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc28}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=runs/s28_soup3
B=$SRC/catpose/assets/weights/cpu_nine_lite0
GIVEN=$B/decode.yaml STRATEGY=disp_heatmap
D17=${D17:-/work/runsrc27b/catpose/assets/weights/cpu_nine_lite0/best.pt}
F=${F:-runs/s27_fine/F/model.pt} F2=${F2:-runs/s28_fine/F2/model.pt}
mkdir -p $O/U
[[ -e $O/U/model.pt ]] || catpose average $D17 $F $F2 --out $O/U/model.pt > $O/U.log 2>&1
cp $GIVEN $O/U/decode.yaml
val() { [[ -e $O/U/$1/$STRATEGY/metrics.md ]] || catpose val --weights $O/U/model.pt --data $2 --threads 1 \
    --threshold 0.1 --strategy $STRATEGY --out $O/U/$1 > $O/U.$1.log 2>&1; }
val syn data/synth9r/val & a=$!; val photo data/photoreal9_val16/test & b=$!; wait $a; wait $b
python $SRC/scripts/class_margin.py $O/U $GIVEN --given $GIVEN --strategy $STRATEGY --write $O/read/U | tee $O/U.txt
pf() { echo $1/$2/$STRATEGY/per_frame.jsonl; }
S=runs/s28_fine/read/S
catpose eval --compare $(pf $S syn) $(pf $O/read/U syn) --compare $(pf $S photo) $(pf $O/read/U photo) \
    --names S,U --set-names "synthetic val,photoreal val16" --out $O/boot > $O/boot.log 2>&1
head -12 $O/boot/bootstrap.md
echo DONE
