#!/usr/bin/env bash
# Session 28, rule 15 (docs/results.md): F3 = S (the bundled stage-18 weights) fine-tuned 40 training minutes on all
# eight 240x320 sets (synth18's and synth22's parts of scripts/make_nine_data.sh) at half F's learning rate (5e-5), the
# rest as rule 13 (scripts/rules/s28_fine.sh); S3 = the soup of S and F3; both val sets and the paired bootstrap
# against S. Resumable.
set -euo pipefail
t='[data/synth9t_a/train,data/synth9t_b/train,data/synth9t_c/train,data/synth9t_d/train'
u='data/synth9u_a/train,data/synth9u_b/train,data/synth9u_c/train,data/synth9u_d/train]'
FT=F3 SOUP=S3 O=${O:-runs/s28_slow} SETS="$t,$u" LR=5e-5 MIN=40 exec bash "$(dirname "$0")/s28_fine.sh"
