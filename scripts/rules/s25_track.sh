#!/usr/bin/env bash
# Session 25, after rule 6: the tracking test rows (single-frame / + world) of the shipped default — stage 17 with
# rule 6's class thresholds (book 0.38, cereal_box 0.40) — two lanes of one thread. SRC: a frozen copy of src at
# the commit that bundles rule 6's decode.yaml.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc25c}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
W=$SRC/catpose/assets/weights/cpu_nine_lite0/best.pt
O=runs/s25_track
python $SRC/benchmarks/track_cue_eval.py --data data/trk9/sequences/test --weights $W --threads 1 --world \
    --only single_frame,sf_world --out $O/track_syn > $O/track_syn.log 2>&1 &
python $SRC/benchmarks/track_cue_eval.py --data data/photoreal9/sequences/test --weights $W --threads 1 --world \
    --only single_frame,sf_world --out $O/track_photo > $O/track_photo.log 2>&1
wait
grep -hE "^\| (single_frame|sf_world) " $O/track_syn.log $O/track_photo.log
echo DONE
