#!/usr/bin/env bash
# The real-images issue's learning-speed table: ImageNet EfficientNet-Lite0 (configs/cpu_nine_lite0.yaml)
# vs ResNet-18 from random weights (configs/cpu_nine_r18.yaml) on the same nine-category data,
# trained side by side (one thread each, so on a 2-core machine each has one core and load changes
# hit both alike) for MINUTES training minutes with weights-only snapshots at 15/30/60/120, then
# every snapshot scored on the in-domain test split (unseen instances) and on the photoreal check.
#
#   scripts/learning_speed_nine.sh                 # 120 minutes, then the two tables
#   EVAL_ONLY=1 scripts/learning_speed_nine.sh     # just the tables
#   PAIR=objectron scripts/learning_speed_nine.sh  # ImageNet Lite0 vs MediaPipe Objectron's chair
#                                                  # encoder (model.backbone=objectron_chair), same config
#
# Environment (defaults): MINUTES (120), DATA (data/synth9r; generated with the command in
# configs/cpu_nine_lite0.yaml when missing), PHOTOREAL (data/photoreal9/test; `catpose photoreal`,
# docs/photoreal.md), TEST_FRAMES (864: evenly sampled from DATA/test), OUT (runs/ls).
# Resumable: a run with last.pt continues (`catpose train --resume`).
set -euo pipefail
cd "$(dirname "$0")/.."

PY=${PY:-.venv/bin/python}
CATPOSE=${CATPOSE:-.venv/bin/catpose}
MINUTES=${MINUTES:-120}
DATA=${DATA:-data/synth9r}
PHOTOREAL=${PHOTOREAL:-data/photoreal9/test}
TEST_FRAMES=${TEST_FRAMES:-864}
OUT=${OUT:-runs/ls}
case "${PAIR:-r18}" in
  r18) RUNS=(ls_nine_lite0 ls_nine_r18)
       CONFIGS=(configs/cpu_nine_lite0.yaml configs/cpu_nine_r18.yaml)
       EXTRA=(model.backbone=efficientnet_lite0 model.backbone=resnet18) ;;
  objectron) RUNS=(ls13_nine_lite0 ls13_nine_objectron_chair)
       CONFIGS=(configs/cpu_nine_lite0.yaml configs/cpu_nine_lite0.yaml)
       EXTRA=(model.backbone=efficientnet_lite0 model.backbone=objectron_chair) ;;
  *) echo "learning_speed_nine.sh: PAIR must be r18 or objectron, got '$PAIR'" >&2; exit 2 ;;
esac

if [ -z "${EVAL_ONLY:-}" ]; then
  if [ ! -d "$DATA/train" ]; then
    "$CATPOSE" synth --categories all --videos 160 --frames 12 --size 144,192 --max-objects 2 \
      --annotate-distractors --out "$DATA" --workers 2 --seed 0
  fi
  mkdir -p runs
  for i in 0 1; do
    resume=()
    [ -f "runs/${RUNS[$i]}/last.pt" ] && resume=(--resume)
    OMP_NUM_THREADS=1 "$CATPOSE" train --config "${CONFIGS[$i]}" "${resume[@]}" name="${RUNS[$i]}" "${EXTRA[$i]}" \
      "data.train=[$DATA/train]" "data.val=[$DATA/val]" train.num_threads=1 \
      "train.time_budget_min=$MINUTES" "train.snapshot_min=[15,30,60,120]" eval.every_min=30 \
      > "runs/${RUNS[$i]}.log" 2>&1 &
  done
  wait
fi

mkdir -p "$OUT"
"$PY" benchmarks/learning_speed.py --run "runs/${RUNS[0]}" --run "runs/${RUNS[1]}" --data "$DATA/test" \
  --max-frames "$TEST_FRAMES" --out "$OUT/${PAIR:-r18}_nine_test.md"
if [ -d "$PHOTOREAL" ]; then
  "$PY" benchmarks/learning_speed.py --run "runs/${RUNS[0]}" --run "runs/${RUNS[1]}" --data "$PHOTOREAL" \
    --out "$OUT/${PAIR:-r18}_nine_photoreal.md"
else
  echo "== no photoreal check at $PHOTOREAL (make photoreal-env && catpose photoreal ...): skipped"
fi
