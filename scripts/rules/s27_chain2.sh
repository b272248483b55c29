#!/usr/bin/env bash
# Session 27: rule 12's data (scripts/make_nine_data.sh synth18) on the core chain.sh leaves free after trk9.
set -euo pipefail
cd "$(dirname "$0")/../.."
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=/work/runsrc27b
until grep -q "trk9 done" runs/s27/chain.log; do sleep 20; done
WORKERS=1 CATPOSE=catpose bash scripts/make_nine_data.sh synth18 > runs/s27/synth18.log 2>&1
echo "synth18 done $(date)"
