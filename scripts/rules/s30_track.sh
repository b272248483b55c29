#!/usr/bin/env bash
# Session 30, after rule 21 (docs/results.md): the tracking test rows (single-frame and + world average) with the
# bundle's new decode.yaml (box_fit axes and the refitted spread; the tracker decodes as the predictor does), on the
# synthetic and photoreal test videos: session 29's script with a frozen copy holding rule 21's bundle.
exec env SRC="${SRC:-/work/runsrc30b}" O="${O:-runs/s30_track}" "$(dirname "$0")/s29_track.sh"
