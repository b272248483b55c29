#!/usr/bin/env bash
# Apply a stage rule of docs/results.md to a finished training run: wait for the run to end,
# score its 30- and 45-minute snapshots and last weights on both val sets (choose_stage.sh),
# give the chosen weights their decode options (complete_candidate.py, false-positive limit 0.04),
# and print the paired bootstrap against the default's complete candidate (catpose eval --compare).
#
#   scripts/apply_stage_rule.sh RUN OUT DEFAULT_SYN DEFAULT_PHOTO
#   e.g. PHOTO=data/photoreal9_val16/test scripts/apply_stage_rule.sh runs/nine_s20_q runs/s21 \
#            runs/s19_full/full_on/syn runs/s20_default16/photo
#
# RUN: the training run folder; OUT: writes OUT_sel, OUT_full and OUT_boot; DEFAULT_SYN /
# DEFAULT_PHOTO: the default's scored val folders (with disp_heatmap/per_frame.jsonl), on the same
# val sets. environment: PHOTO (photoreal val pool, default data/photoreal9_val16/test), CATPOSE.
set -euo pipefail
[[ $# -eq 4 ]] || { echo "usage: $0 RUN OUT DEFAULT_SYN DEFAULT_PHOTO" >&2; exit 2; }
RUN=$1 OUT=$2 DSYN=$3 DPHOTO=$4
PHOTO=${PHOTO:-data/photoreal9_val16/test}
CATPOSE=${CATPOSE:-catpose}
here=$(cd "$(dirname "$0")" && pwd)
for f in "$DSYN/disp_heatmap/per_frame.jsonl" "$DPHOTO/disp_heatmap/per_frame.jsonl"; do
    [[ -f $f ]] || { echo "no $f (the default's scored val set)" >&2; exit 2; }
done
while pgrep -f "name=$(basename "$RUN")( |$)" >/dev/null; do sleep 20; done  # still training
for w in snap_030min.pt snap_045min.pt model.pt; do
    [[ -f $RUN/$w ]] || { echo "no $RUN/$w: has the run finished?" >&2; exit 2; }
done
mkdir -p "${OUT}_sel"
PHOTO=$PHOTO "$here/choose_stage.sh" "${OUT}_sel" s30="$RUN/snap_030min.pt" s45="$RUN/snap_045min.pt" \
    last="$RUN/model.pt" | tee "${OUT}_sel/table.md"
best=$(sed -n 's/^| \([a-z0-9]*\) (chosen) .*/\1/p' "${OUT}_sel/table.md")
case $best in s30) W=$RUN/snap_030min.pt ;; s45) W=$RUN/snap_045min.pt ;; last) W=$RUN/model.pt ;;
    *) echo "no chosen candidate in ${OUT}_sel/table.md" >&2; exit 1 ;; esac
echo "chosen: $best ($W)"
python "$here/complete_candidate.py" "${OUT}_full" "$W" --off "${OUT}_sel/$best" --photo "$PHOTO" \
    --class-fp-limit 0.04
final=full_off  # the complete candidate's scored folders: with the corner spread if it was kept
grep -q '^corner_spread:' "${OUT}_full/decode.yaml" && final=full_on
"$CATPOSE" eval --compare "$DSYN/disp_heatmap/per_frame.jsonl" "${OUT}_full/$final/syn/disp_heatmap/per_frame.jsonl" \
    --compare "$DPHOTO/disp_heatmap/per_frame.jsonl" "${OUT}_full/$final/photo/disp_heatmap/per_frame.jsonl" \
    --names default,candidate --set-names "synthetic val,photoreal val" --out "${OUT}_boot"
