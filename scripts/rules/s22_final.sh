#!/usr/bin/env bash
# Session 22: the final default (SRC's bundled weights + decode.yaml, TrackerConfig defaults) on both test
# sets once, and the tracking test rows, in two lanes of one thread.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:?set SRC to the frozen copy of src holding the final default}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
W=$SRC/catpose/assets/weights/cpu_nine_lite0/best.pt
CUE=nine350=runs/track_nine350_s21/model.pt
O=runs/s22_final
(catpose val --weights $W --data data/synth9r/test --threads 1 --out $O/syn > $O/syn.log 2>&1
 python benchmarks/track_cue_eval.py --data data/trk9/sequences/test --weights $W --threads 1 --cue $CUE --raw \
     --out $O/track_syn > $O/track_syn.log 2>&1) &
(catpose val --weights $W --data data/photoreal9/test --threads 1 --out $O/photo > $O/photo.log 2>&1
 python benchmarks/track_cue_eval.py --data data/photoreal9/sequences/test --weights $W --threads 1 --cue $CUE --raw \
     --out $O/track_photo > $O/track_photo.log 2>&1)
wait
catpose eval --compare runs/s21_test/syn/disp_heatmap/per_frame.jsonl $O/syn/disp_heatmap/per_frame.jsonl \
    --compare runs/s21_test/photo/disp_heatmap/per_frame.jsonl $O/photo/disp_heatmap/per_frame.jsonl \
    --names s21,s22 --set-names "in-domain test,photoreal check" --out $O/boot > $O/boot.log 2>&1
echo DONE
