#!/usr/bin/env bash
# Regenerate, on a new machine, every data set the nine-category stages train, select and test on
# (docs/results.md): the synthetic shards synth9r{,_b,_c,_d,_e,_f} and synth9r_cal, the photoreal
# val pools (photoreal9_val, and photoreal9_val8 twice as large) and the photoreal check, and
# optionally the tracking videos trk9. Each command is deterministic given its seed. catpose synth
# and catpose photoreal keep what a folder already holds (finished shards, rendered frames), so
# running this again resumes an interrupted run.
#
#   scripts/make_nine_data.sh [synth] [synth13] [synth15] [synth16] [synth18] [synth22] [photoreal] [trk] [evalsets] [hires]
#   (default: synth photoreal)
#
# synth13: stage 13's training sets synth9p_{a,b,c} (rendered at the model's 192x256, half of the
# floors and table tops plain).
# synth15: stage 15's synth9q_{a,b} (the older textured floors and table tops, at 192x256).
# synth16: two more sets made as synth15's, new seeds: synth9s_{a,b} (made in session 22 for a
# later stage; rule 4 of session 24 and after train on them).
# synth18: four sets made as synth16's but rendered at 240x320 (the photoreal frames' size; seeds
# 18-21, synth9t_{a,b,c,d}) for session 26's rule 8 (a stage trained at the input 256x320).
# synth22: four more sets made as synth18's, new seeds 22-25 (synth9u_{a,b,c,d}), for session 28's rule 13
# (a second fine-tune on new instances).
#
# hires: synth9r made again at Objectron's 480x640 (seed 0, the same split; data/synth9r_hr) for session 29's rule
# 17: val and test pools at the resolution of real phone frames (its train split is never used).
# evalsets: only what scoring the default needs, on a new machine: synth9r (its val and test splits; the
# training sets synth9r_b..f are not made) and the photoreal check photoreal9 and val pool photoreal9_val16, the two
# rendered side by side in one thread each (the same frames as the photoreal part makes; ~50 min on 2 cores).
#
# environment: WORKERS (synth workers, default 2), CATPOSE (default catpose).
# photoreal needs `make photoreal-env` first.
set -euo pipefail
WORKERS=${WORKERS:-2}
CATPOSE=${CATPOSE:-catpose}
parts=("$@"); [[ ${#parts[@]} -gt 0 ]] || parts=(synth photoreal)
for part in "${parts[@]}"; do  # refuse a bad part before any work
    case $part in synth|synth13|synth15|synth16|synth18|synth22|photoreal|trk|evalsets|hires) ;; *) echo "unknown part '$part' (expected synth, synth13, synth15, synth16, synth18, synth22, photoreal, trk, evalsets or hires)" >&2; exit 2 ;; esac
done
synth() {  # synth OUT SEED [extra args]
    local out=$1 seed=$2; shift 2
    "$CATPOSE" synth --categories all --videos 160 --frames 12 --size "${SIZE:-144,192}" --max-objects 2 \
        --annotate-distractors --workers "$WORKERS" --out "$out" --seed "$seed" "$@"
}
photoreal() {  # photoreal NAME SEED VIDEOS_PER_CATEGORY
    "$CATPOSE" photoreal --out "data/$1" --categories all --videos-per-category "$3" --frames 8 \
        --size 240,320 --samples 4 --seed "$2" --threads 1
}
for part in "${parts[@]}"; do
    case $part in
    evalsets)
        synth data/synth9r 0
        photoreal photoreal9 0 4 & check=$!
        photoreal photoreal9_val16 1 16 & pool=$!
        wait $check; wait $pool ;;  # a failed lane fails the script
    hires)
        SIZE=480,640 synth data/synth9r_hr 0 ;;
    synth)
        synth data/synth9r 0
        synth data/synth9r_b 1 --split 1,0,0
        synth data/synth9r_c 2 --split 1,0,0
        synth data/synth9r_d 3 --split 1,0,0
        synth data/synth9r_e 4 --split 1,0,0
        synth data/synth9r_f 5 --split 1,0,0
        "$CATPOSE" synth --categories all --videos 16 --frames 12 \
            --size 144,192 --max-objects 2 --annotate-distractors --workers 1 --seed 7 \
            --split 1,0,0 --out data/synth9r_cal ;;
    synth13)
        for spec in a:11 b:12 c:13; do
            SIZE=192,256 synth "data/synth9p_${spec%%:*}" "${spec##*:}" --split 1,0,0 --plain-surfaces 0.5
        done ;;
    synth15)
        for spec in a:14 b:15; do
            SIZE=192,256 synth "data/synth9q_${spec%%:*}" "${spec##*:}" --split 1,0,0
        done ;;
    synth16)
        for spec in a:16 b:17; do
            SIZE=192,256 synth "data/synth9s_${spec%%:*}" "${spec##*:}" --split 1,0,0
        done ;;
    synth18)
        for spec in a:18 b:19 c:20 d:21; do
            SIZE=240,320 synth "data/synth9t_${spec%%:*}" "${spec##*:}" --split 1,0,0
        done ;;
    synth22)
        for spec in a:22 b:23 c:24 d:25; do
            SIZE=240,320 synth "data/synth9u_${spec%%:*}" "${spec##*:}" --split 1,0,0
        done ;;
    photoreal)
        # photoreal9_val8 (the val pool of stages 10-14) is photoreal9_val's seed with 8 videos per
        # category, photoreal9_val16 (from stage 15 on) the same seed with 16: their first videos
        # are the smaller pool's scenes, whose renders are copied, not redone.
        for spec in photoreal9_val:1:4 photoreal9:0:4 photoreal9_val8:1:8 photoreal9_val16:1:16; do
            IFS=: read -r name seed videos <<< "$spec"
            out=data/$name
            case $name in photoreal9_val8) prev=data/photoreal9_val ;; photoreal9_val16) prev=data/photoreal9_val8 ;; *) prev="" ;; esac
            if [[ -n $prev && -d $prev/render && ! -e $out/render ]]; then
                mkdir -p "$out" && cp -r "$prev/render" "$out/render"
            fi
            photoreal "$name" "$seed" "$videos"
        done ;;
    trk)
        "$CATPOSE" synth --categories all --videos 24 --frames 24 --size 144,192 \
            --sequences --max-objects 2 --annotate-distractors --out data/trk9 --workers 1 --seed 0 ;;
    esac
done
