#!/usr/bin/env bash
# Session 24 (only if rule 3 adopts a refit): the new default (SRC's bundled weights + decode.yaml, TrackerConfig
# defaults) on both test sets once, and the tracking test rows single-frame / + world, two lanes of one thread;
# then the paired bootstrap against session 23's default (runs/s23_final).
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:?set SRC to the frozen copy of src holding the final default}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
W=$SRC/catpose/assets/weights/cpu_nine_lite0/best.pt
O=runs/s24_final
syn_lane() {
 catpose val --weights $W --data data/synth9r/test --threads 1 --out $O/syn > $O/syn.log 2>&1
 python $SRC/benchmarks/track_cue_eval.py --data data/trk9/sequences/test --weights $W --threads 1 --world \
     --only single_frame,sf_world --out $O/track_syn > $O/track_syn.log 2>&1
}
photo_lane() {
 catpose val --weights $W --data data/photoreal9/test --threads 1 --out $O/photo > $O/photo.log 2>&1
 python $SRC/benchmarks/track_cue_eval.py --data data/photoreal9/sequences/test --weights $W --threads 1 --world \
     --only single_frame,sf_world --out $O/track_photo > $O/track_photo.log 2>&1
}
syn_lane & photo_lane; wait
catpose eval --compare runs/s23_final/syn/disp_heatmap/per_frame.jsonl $O/syn/disp_heatmap/per_frame.jsonl \
    --compare runs/s23_final/photo/disp_heatmap/per_frame.jsonl $O/photo/disp_heatmap/per_frame.jsonl \
    --names s23,s24 --set-names "in-domain test,photoreal check" --out $O/boot > $O/boot.log 2>&1
sed -n 3,7p $O/boot/bootstrap.md
echo DONE
