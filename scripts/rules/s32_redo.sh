#!/usr/bin/env bash
# Session 32, rule 23 again on a new machine (docs/results.md "Session 32"): session 31 trained and read G but was cut
# off before its weights were bundled, and the machine went with them (data/ and runs/ too). This script makes the data
# again (scripts/make_nine_data.sh's commands and seeds: synth22 for training, synth9r and hires for val, the photoreal
# val pool photoreal9_val16), trains G again exactly as scripts/rules/s30_boxobj.sh but for a fixed 1,381 steps (the
# step count of session 31's 45 training minutes; cosine by step, so the schedule no longer depends on how busy the
# machine is while the val pool renders beside it), and reads G on the three val pools at the bundled decode.yaml,
# with the default (Wa) re-read on the re-rendered photoreal pool and on synthetic val for the paired bootstrap. The
# soup SG is not read (time); the controls F2 and S2 (session 28's runs) are gone and not trained again. Resumable.
# As run in session 32, the render lane was stopped (SIGSTOP) during most of the training and let go after it: the
# two together slowed the training to a third of its speed.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc32}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC
O=${O:-runs/s32_redo}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
GIVEN=$B/decode.yaml STRATEGY=disp_heatmap
run=runs/nine_s32_G
mkdir -p $O data
# the photoreal val pool renders in its own lane from the start (one thread, beside everything else)
rm -f $O/val16.rc
{ rc=0; catpose photoreal --out data/photoreal9_val16 --categories all --videos-per-category 16 --frames 8 \
    --size 240,320 --samples 4 --seed 1 --threads 1 > $O/ph_val16.log 2>&1 || rc=$?; echo $rc > $O/val16.rc; } &
syn() {  # syn OUT SEED SIZE [extra]
    local out=$1 seed=$2 size=$3; shift 3
    catpose synth --categories all --videos 160 --frames 12 --size "$size" --max-objects 2 --annotate-distractors \
        --workers 2 --out "$out" --seed "$seed" "$@" >> $O/synth.log 2>&1
}
for spec in a:22 b:23 c:24 d:25; do syn "data/synth9u_${spec%%:*}" "${spec##*:}" 240,320 --split 1,0,0; done
syn data/synth9r 0 144,192  # its val split is also the training's own val (data.val)
sets='[data/synth9u_a/train,data/synth9u_b/train,data/synth9u_c/train,data/synth9u_d/train]'
if [[ ! -e $run/model.pt ]]; then
    resume=(); [[ -e $run/last.pt ]] && resume=(--resume)
    OMP_NUM_THREADS=2 /usr/bin/time -v catpose train --config $B/config.yaml "${resume[@]}" name=nine_s32_G \
        train.init_from=$B/best.pt "data.train=$sets" data.frames=encoded 'train.trainable=[]' train.num_threads=2 \
        train.time_budget_min=0 train.max_steps=1381 'train.snapshot_min=[]' eval.every_min=0 train.lr=1e-4 \
        train.warmup_steps=50 data.box_objects=2 >> $O/train_G.log 2>&1
fi
syn data/synth9r_hr 0 480,640
mkdir -p $O/G $O/Wa
cp $run/model.pt $O/G/model.pt
cp $B/best.pt $O/Wa/model.pt
for m in G Wa; do cp $GIVEN $O/$m/decode.yaml; done
export OMP_NUM_THREADS=1
val() {  # val MODEL POOL DATA
    [[ -e $O/$1/$2/$STRATEGY/metrics.md ]] || catpose val --weights $O/$1/model.pt --data $3 --threads 1 \
        --threshold 0.1 --strategy $STRATEGY --out $O/$1/$2 > $O/$1.$2.log 2>&1
}
photo() {  # photo MODEL: once the pool is rendered
    until [[ -e $O/val16.rc ]]; do sleep 20; done
    [[ $(cat $O/val16.rc) == 0 ]] || { echo "photoreal val16 render failed: $O/ph_val16.log" >&2; return 1; }
    val $1 photo data/photoreal9_val16/test
}
# SG is not read this session (time: see docs/results.md "Session 32"); two lanes: G's 480x640 val, and the rest
val G hr data/synth9r_hr/val & a=$!
{ val G syn data/synth9r/val; val Wa syn data/synth9r/val; photo G; photo Wa; } & b=$!
wait $a; wait $b
CM="python $SRC/scripts/class_margin.py"
$CM $O/G $GIVEN --given $GIVEN --strategy $STRATEGY --sets syn,photo,hr --write $O/read/G | tee $O/G.txt
$CM $O/Wa $GIVEN --given $GIVEN --strategy $STRATEGY --sets syn,photo --write $O/read/Wa | tee $O/Wa.txt
pf() { echo $O/read/$1/$2/$STRATEGY/per_frame.jsonl; }
catpose eval --compare $(pf Wa syn) $(pf G syn) --compare $(pf Wa photo) $(pf G photo) \
    --names Wa,G --set-names "synthetic val,photoreal val16" --out $O/boot > $O/boot.log 2>&1
head -14 $O/boot/bootstrap.md
grep -h "Maximum resident\|Elapsed (wall" $O/train_G.log || true
echo DONE
