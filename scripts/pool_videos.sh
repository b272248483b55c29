#!/usr/bin/env bash
# Pool several folders of Objectron sequence shards into one, by symlinks, for a single benchmark
# run over all of them: DEST/<category>/<k>_<file> -> SRC_k/<category>/<file> (k = 0, 1, ...).
# DEST is made anew.
#
#   scripts/pool_videos.sh runs/pool data/trk/sequences/test data/trk_test2/sequences/test
set -euo pipefail
if [ $# -lt 2 ]; then
    echo "usage: scripts/pool_videos.sh DEST SRC [SRC ...]" >&2
    exit 2
fi
dest=$1
shift
for src in "$@"; do
    [ -d "$src" ] || { echo "pool_videos: $src: no such folder (its command is in docs/tracking.md)" >&2; exit 2; }
done
rm -rf "$dest"
k=0
for src in "$@"; do
    for c in "$src"/*/; do
        c=$(basename "$c")
        mkdir -p "$dest/$c"
        for f in "$src/$c"/*; do ln -s "$(realpath "$f")" "$dest/$c/${k}_$(basename "$f")"; done
    done
    k=$((k + 1))
done
