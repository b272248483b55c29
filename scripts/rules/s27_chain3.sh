#!/usr/bin/env bash
# Session 27: the test sets (reproduction + rule 10's table read), then rule 12 once its data are made.
set -euo pipefail
cd "$(dirname "$0")/../.."
mkdir -p runs/s27_test
STRATEGIES=disp_heatmap GIVEN=runs/s27_thr/decode_rule10.yaml bash scripts/rules/s27_test.sh > runs/s27_test/run.log 2>&1
echo "test done $(date)"
until grep -q "synth18 done" runs/s27/chain2.log; do sleep 20; done
bash scripts/rules/s27_fine.sh > runs/s27_fine/run.log 2>&1 || echo "rule 12 failed rc=$?"
echo "rule 12 done $(date)"
