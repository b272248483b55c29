#!/usr/bin/env bash
# Session 31, after rule 23 (docs/results.md): the tracking test rows (single-frame and + world average) with rule
# 23's weights G bundled (the decode.yaml unchanged), on the synthetic and photoreal test videos: session 29's script
# with a frozen copy holding G as cpu_nine_lite0/best.pt.
exec env SRC="${SRC:-/work/runsrc31}" O="${O:-runs/s31_track}" "$(dirname "$0")/s29_track.sh"
