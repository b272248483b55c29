#!/usr/bin/env bash
# Session 27 (a new machine): regenerate the val and test sets of the nine-category default exactly as
# scripts/make_nine_data.sh does (same commands and seeds): synth9r (its val and test splits), then the photoreal
# check photoreal9 and the val pool photoreal9_val16 in two lanes of one thread. Resumable (catpose keeps
# finished shards and rendered frames).
set -euo pipefail
cd "$(dirname "$0")/../.."
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=${SRC:-/work/runsrc27}
catpose synth --categories all --videos 160 --frames 12 --size 144,192 --max-objects 2 \
    --annotate-distractors --workers 2 --out data/synth9r --seed 0
ph() { catpose photoreal --out data/$1 --categories all --videos-per-category $3 --frames 8 \
    --size 240,320 --samples 4 --seed $2 --threads 1; }
ph photoreal9 0 4 > runs/s27/ph_check.log 2>&1 &
ph photoreal9_val16 1 16 > runs/s27/ph_val16.log 2>&1 &
wait
echo DATA DONE
