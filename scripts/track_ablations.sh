#!/usr/bin/env bash
# The cue network's ablations (issue 10): every variant trained by the same command from the same
# config, seed and budget, then all compared with the single-frame estimator and single-frame +
# Kalman in one benchmark run per test set (benchmarks/track_cue_eval.py: AP, 2D error, viewpoint
# AP, jitter, id switches, frames/s), on the synthetic test videos and the photoreal check.
#
#   scripts/track_ablations.sh                       # all variants, MINUTES=30 each, PARALLEL=2
#   MINUTES=60 VARIANTS="seed rgb_only" scripts/track_ablations.sh
#   EVAL_ONLY=1 scripts/track_ablations.sh           # just the tables, from what is trained
#
# Variants (overrides of configs/track_cpu.yaml; runs/abl_<name>/):
#   rgb_only         no cues (the RGB encoder + tracking heads alone)
#   prev_image       the previous image only
#   heatmaps         the seed's 9 keypoint heatmaps only
#   seed             heatmaps + 16 affinity fields (the seed paper's cue set)
#   seed_prev_image  heatmaps + fields + the previous image
#   fusion1          seed cues fused at the finest level only (fusion depth 1 instead of all)
#   transformer0     seed cues, no bottleneck transformer
#   transformer2     seed cues, two transformer layers
#   estimator_share  seed cues, 30 % of the priors from the single-frame estimator's own output
#   centerposetrack  CenterPoseTrack's cue set (previous image + centre + 8 corner heatmaps)
#
# Environment (defaults): MINUTES per variant (30), PARALLEL trainings at once, one thread each
# (2), VARIANTS (all), DATA (data/trk/sequences/test), PHOTOREAL (data/photoreal_trk: the cup and
# shoe videos of data/photoreal/sequences/test, copied there when missing), WEIGHTS (the bundled
# estimator), OUT (runs/track_ablations), PREFIX of the run folders (abl: runs/abl_<name>; give
# each budget its own, e.g. PREFIX=abl8 for MINUTES=8), STEPS (0: a variant stops at MINUTES of
# training; N: at N steps, or MINUTES if that comes first — equal steps for every variant when the
# machine's load changes between them). Resumable: a variant with model.pt is not retrained, one
# with last.pt continues; the data for training (data/trk) comes from the command in
# configs/track_cpu.yaml.
set -euo pipefail
cd "$(dirname "$0")/.."

PY=${PY:-.venv/bin/python}
CATPOSE=${CATPOSE:-.venv/bin/catpose}
MINUTES=${MINUTES:-30}
PARALLEL=${PARALLEL:-2}
DATA=${DATA:-data/trk/sequences/test}
PHOTOREAL=${PHOTOREAL:-data/photoreal_trk}
WEIGHTS=${WEIGHTS:-src/catpose/assets/weights/cpu_cup_mug_shoe/best.pt}
OUT=${OUT:-runs/track_ablations}
PREFIX=${PREFIX:-abl}
STEPS=${STEPS:-0}
ALL="rgb_only prev_image heatmaps seed seed_prev_image fusion1 transformer0 transformer2 estimator_share centerposetrack"
VARIANTS=${VARIANTS:-$ALL}

overrides() {
  case "$1" in
    rgb_only) echo "tracknet.cues.cue_set=none" ;;
    prev_image) echo "tracknet.cues.prev_image=true tracknet.cues.heatmaps=false tracknet.cues.fields=false" ;;
    heatmaps) echo "tracknet.cues.fields=false" ;;
    seed) echo "" ;;
    seed_prev_image) echo "tracknet.cues.prev_image=true" ;;
    fusion1) echo "tracknet.fusion_depth=1" ;;
    transformer0) echo "tracknet.transformer_depth=0" ;;
    transformer2) echo "tracknet.transformer_depth=2" ;;
    estimator_share) echo "track.estimator_share=0.3" ;;
    centerposetrack) echo "tracknet.cues.cue_set=centerposetrack" ;;
    *) echo "track_ablations.sh: unknown variant '$1' (known: $ALL)" >&2; return 2 ;;
  esac
}

for v in $VARIANTS; do overrides "$v" > /dev/null; done  # unknown names fail before any work

train_one() {
  local v=$1 run=runs/${PREFIX}_$1 resume=()
  if [ -f "$run/model.pt" ]; then echo "== $v: trained ($run/model.pt)"; return 0; fi
  [ -f "$run/last.pt" ] && resume=(--resume)
  echo "== $v: training $MINUTES min -> $run (log $run.log)"
  # shellcheck disable=SC2046  # the overrides are separate words
  OMP_NUM_THREADS=1 "$CATPOSE" train-track --config configs/track_cpu.yaml "${resume[@]}" --no-progress \
    name="${PREFIX}_$v" train.num_threads=1 train.time_budget_min="$MINUTES" train.max_steps="$STEPS" $(overrides "$v") > "$run.log" 2>&1
}

if [ -z "${EVAL_ONLY:-}" ]; then
  mkdir -p runs
  running=0
  for v in $VARIANTS; do
    train_one "$v" &
    running=$((running + 1))
    if [ "$running" -ge "$PARALLEL" ]; then wait -n; running=$((running - 1)); fi
  done
  wait
fi

if [ ! -d "$PHOTOREAL" ] && [ -d data/photoreal/sequences/test/cup ]; then
  mkdir -p "$PHOTOREAL" && cp -r data/photoreal/sequences/test/cup data/photoreal/sequences/test/shoe "$PHOTOREAL/"
fi
cues=()
for v in $VARIANTS; do
  [ -f "runs/${PREFIX}_$v/model.pt" ] && cues+=(--cue "$v=runs/${PREFIX}_$v/model.pt")
done
[ ${#cues[@]} -gt 0 ] || { echo "track_ablations.sh: no trained variant in runs/${PREFIX}_*" >&2; exit 1; }
mkdir -p "$OUT"
for pair in "synthetic=$DATA" "photoreal=$PHOTOREAL"; do
  name=${pair%%=*} set=${pair#*=}
  [ -d "$set" ] || { echo "== skip $name: $set is missing"; continue; }
  echo "== evaluate on $set"
  "$PY" benchmarks/track_cue_eval.py --data "$set" --weights "$WEIGHTS" "${cues[@]}" --raw --out "$OUT/$name" \
    | tee "$OUT/$name.md"
done
