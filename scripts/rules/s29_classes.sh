#!/usr/bin/env bash
# Session 29, rule 18 (docs/results.md): Z3 = Z2 (scripts/rules/s29_zoom2.sh) with zoom_class_fill {chair: 0}, read
# exactly from rule 17's val runs: chair records from S's per-frame files, every other from Z2's
# (scripts/rules/s29_compose.py), on the three val pools; the paired bootstrap against S.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc29c}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC
O=${O:-runs/s29_classes} R=runs/s29_zoom2/read STRATEGY=disp_heatmap
pf() { echo $1/$2/$STRATEGY/per_frame.jsonl; }
declare -A SRUN=([syn]=runs/s28_fine/read/S [photo]=runs/s28_fine/read/S [hr]=$R/S)
for set in syn photo hr; do
    python $SRC/scripts/rules/s29_compose.py $(pf ${SRUN[$set]} $set) $(pf $R/Z2 $set) --take chair \
        --out $(pf $O/Z3 $set)
done
catpose eval --compare $(pf ${SRUN[syn]} syn) $(pf $O/Z3 syn) --compare $(pf ${SRUN[photo]} photo) $(pf $O/Z3 photo) \
    --compare $(pf $R/S hr) $(pf $O/Z3 hr) --names S,Z3 \
    --set-names "synthetic val,photoreal val16,synthetic val 480x640" --out $O/boot > $O/boot.log 2>&1
head -14 $O/boot/bootstrap.md
grep -A4 'per category' $O/boot/bootstrap.md | grep -v '^--'
echo DONE
