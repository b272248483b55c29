#!/usr/bin/env bash
# One command, one GPU, about ten minutes: synthesize cup + shoe videos on this machine's CPUs,
# then train configs/gpu_recipe.yaml on the GPU and print the checkpoint sizes.
#
#   scripts/gpu_recipe.sh                   # defaults below
#   MINUTES=4 VIDEOS=600 scripts/gpu_recipe.sh train.lr=1e-3   # extra args: config overrides
#
# Environment (defaults): CATPOSE (.venv/bin/catpose, else catpose on PATH), DATA
# (data/synth_gpu), VIDEOS per category (800), FRAMES per video (12), SIZE (240,320),
# WORKERS (CPU cores - 2), MINUTES of training (6), NAME of the run (gpu_recipe), CONFIG
# (configs/gpu_recipe.yaml; e.g. CONFIG=configs/cpu_cup_mug_shoe.yaml trains the CPU config on
# the GPU with the same data and budget).
# PRESET=nine: the nine-category model instead (configs/gpu_nine_lite0.yaml, ImageNet
# EfficientNet-Lite0): CATEGORIES=all, VIDEOS=300, SYNTH_ARGS="--max-objects 2
# --annotate-distractors", DATA=data/synth_gpu9, MINUTES=20, NAME=gpu_nine_lite0 (each still
# overridable). CATEGORIES and SYNTH_ARGS also work without a preset.
# Re-running resumes both steps: the generator skips finished shards, training continues
# runs/$NAME/last.pt if it exists.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ "${PRESET:-}" = nine ]; then
  CATEGORIES=${CATEGORIES:-all}; VIDEOS=${VIDEOS:-300}; DATA=${DATA:-data/synth_gpu9}
  SYNTH_ARGS=${SYNTH_ARGS:---max-objects 2 --annotate-distractors}; MINUTES=${MINUTES:-20}
  NAME=${NAME:-gpu_nine_lite0}; CONFIG=${CONFIG:-configs/gpu_nine_lite0.yaml}
elif [ -n "${PRESET:-}" ]; then
  echo "gpu_recipe.sh: PRESET=$PRESET unknown (expected: nine, or unset)" >&2; exit 2
fi
CATEGORIES=${CATEGORIES:-cup,shoe}
SYNTH_ARGS=${SYNTH_ARGS:-}
CATPOSE=${CATPOSE:-.venv/bin/catpose}
[ -x "$CATPOSE" ] || CATPOSE=catpose
DATA=${DATA:-data/synth_gpu}
VIDEOS=${VIDEOS:-800}
FRAMES=${FRAMES:-12}
SIZE=${SIZE:-240,320}
NCPU=$(nproc)
WORKERS=${WORKERS:-$(( NCPU > 3 ? NCPU - 2 : 1 ))}
MINUTES=${MINUTES:-6}
NAME=${NAME:-gpu_recipe}
CONFIG=${CONFIG:-configs/gpu_recipe.yaml}

t0=$(date +%s)
echo "== 1/2 synthesize: $CATEGORIES, $VIDEOS videos x $FRAMES frames per category at $SIZE, $WORKERS workers"
# shellcheck disable=SC2086  # SYNTH_ARGS is a list of options
LP_NUM_THREADS=1 "$CATPOSE" synth --categories "$CATEGORIES" --videos "$VIDEOS" --frames "$FRAMES" \
  --size "$SIZE" --out "$DATA" --seed 0 --workers "$WORKERS" --no-progress $SYNTH_ARGS
t1=$(date +%s)
echo "== data ready in $(( t1 - t0 )) s"

RESUME=()
[ -f "runs/$NAME/last.pt" ] && RESUME=(--resume)
echo "== 2/2 train: $CONFIG, $MINUTES training minutes"
"$CATPOSE" train --config "$CONFIG" "${RESUME[@]}" name="$NAME" \
  "data.train=[$DATA/train]" "data.val=[$DATA/val]" "data.workers=$WORKERS" \
  "train.time_budget_min=$MINUTES" "$@"
t2=$(date +%s)
echo "== trained in $(( t2 - t1 )) s (total $(( t2 - t0 )) s)"
ls -l "runs/$NAME"/*.pt
tail -n 3 "runs/$NAME/val_log.csv" 2>/dev/null || true
