#!/usr/bin/env bash
# Session 23: the final default (SRC's bundled weights + decode.yaml, TrackerConfig defaults) on both test
# sets once, and the tracking test rows (with the world-frame rows), in two lanes of one thread.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:?set SRC to the frozen copy of src holding the final default}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
W=$SRC/catpose/assets/weights/cpu_nine_lite0/best.pt
CUE=nine350=runs/track_nine350_s21/model.pt
O=runs/s23_final
LANE=${1:-both}   # syn, photo or both (two lanes side by side), then the bootstrap once both are there
syn_lane() {
 catpose val --weights $W --data data/synth9r/test --threads 1 --out $O/syn > $O/syn.log 2>&1
 python $SRC/benchmarks/track_cue_eval.py --data data/trk9/sequences/test --weights $W --threads 1 --cue $CUE --world \
     --out $O/track_syn > $O/track_syn.log 2>&1
}
photo_lane() {
 catpose val --weights $W --data data/photoreal9/test --threads 1 --out $O/photo > $O/photo.log 2>&1
 python $SRC/benchmarks/track_cue_eval.py --data data/photoreal9/sequences/test --weights $W --threads 1 --cue $CUE --world \
     --out $O/track_photo > $O/track_photo.log 2>&1
}
case $LANE in
    syn) syn_lane ;;
    photo) photo_lane ;;
    both) syn_lane & photo_lane; wait ;;
esac
[[ -f $O/track_syn/results.json && -f $O/track_photo/results.json ]] || exit 0
catpose eval --compare runs/s22_final/syn/disp_heatmap/per_frame.jsonl $O/syn/disp_heatmap/per_frame.jsonl \
    --compare runs/s22_final/photo/disp_heatmap/per_frame.jsonl $O/photo/disp_heatmap/per_frame.jsonl \
    --names s22,s23 --set-names "in-domain test,photoreal check" --out $O/boot > $O/boot.log 2>&1
echo DONE
