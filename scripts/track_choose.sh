#!/usr/bin/env bash
# Choose the tracker's cue network and filter setting on val videos only (issue 10), never on
# test or the photoreal check: every candidate cue network (NAME=PATH) with the Kalman filter
# and "raw" (no filter), beside single-frame, on the pooled synthetic val videos and on the pooled
# photoreal val videos, one benchmark run per pool; then scripts/track_choose.py applies the rule
# (to this run, or to several: `python scripts/track_choose.py OUT1 OUT2 ...`).
#
#   scripts/track_choose.sh seed110=runs/track_seed_long/model.pt frozen90=runs/track_seed_frozen90/model.pt
#   EXTRA="--variant loose:kalman.accel_sigma_rel=0.1,kalman.scale_process_var=1.0" scripts/track_choose.sh ...
#
# Environment: OUT (runs/track_choose); SYN_SOURCES / PHOTO_SOURCES: the folders pooled (by
# symlinks, into OUT/pool_syn and OUT/pool_photo) — defaults: the synthetic val split
# of data/trk plus data/trk_val2, and the photoreal renders data/photoreal_val{,2,3} (commands in
# docs/tracking.md); WEIGHTS (the bundled cup/shoe estimator).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
OUT=${OUT:-runs/track_choose}
SYN_SOURCES=${SYN_SOURCES:-"data/trk/sequences/val data/trk_val2/sequences/val"}
PHOTO_SOURCES=${PHOTO_SOURCES:-"data/photoreal_val/sequences/test data/photoreal_val2/sequences/test data/photoreal_val3/sequences/test"}
WEIGHTS=${WEIGHTS:-src/catpose/assets/weights/cpu_cup_mug_shoe/best.pt}
EXTRA=${EXTRA:-}

# shellcheck disable=SC2086
scripts/pool_videos.sh "$OUT/pool_syn" $SYN_SOURCES
# shellcheck disable=SC2086
scripts/pool_videos.sh "$OUT/pool_photo" $PHOTO_SOURCES
cues=()
for item in "$@"; do cues+=(--cue "$item"); done
for split in syn:$OUT/pool_syn photo:$OUT/pool_photo; do
    name=${split%%:*}; data=${split#*:}
    # shellcheck disable=SC2086
    "$PY" benchmarks/track_cue_eval.py --data "$data" --weights "$WEIGHTS" "${cues[@]}" --raw \
        $EXTRA --out "$OUT/$name"
done
"$PY" scripts/track_choose.py "$OUT"
