#!/usr/bin/env bash
# Run every benchmark in one go and keep their tables: scripts/run_benchmarks.sh [OUT_DIR] [--quick]
# Each benchmark prints its own table; this collects them in OUT_DIR/<name>.txt (default runs/bench).
set -uo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/bench}; shift || true
mkdir -p "$out"
py=${PYTHON:-.venv/bin/python}
status=0
for b in iou read hold synth train latency upright variants zoom; do
  echo "== bench_$b ($(date -u +%H:%M:%S))"
  if ! PYTHONUNBUFFERED=1 "$py" "benchmarks/bench_$b.py" "$@" 2>"$out/$b.err" | tee "$out/$b.txt"; then
    echo "bench_$b failed (see $out/$b.err)"; status=1
  fi
done
exit $status
