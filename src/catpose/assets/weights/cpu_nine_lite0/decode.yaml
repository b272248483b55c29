# Decoding options of the bundled cpu_nine_lite0, chosen after training on *validation* data
# (never the test split), 2-core CPU machine, 2026-12-15 to 2026-12-18. They override the decode section of
# the checkpoint's config (catpose.inference.predictor.beside_decode).
#
# cross_category_nms (stage 1; data/synth9r/val, 1,728 frames; catpose val --weights default
# --data data/synth9r/val --decode cross_category_nms=true):
#   false: mean AP@0.5 0.0784, false positives per negative frame 0.103
#   true:  mean AP@0.5 0.0776, false positives per negative frame 0.070
# One detection per object where two categories fire on it: a third fewer false alarms for
# -0.001 AP.
cross_category_nms: true
# hm_threshold (stage 5, session 10): the lowest of 0.30/0.33/0.35/0.38/0.40/0.45 whose false
# positives per negative frame are <= 0.05 on both val sets, data/synth9r/val and
# data/photoreal9_val (catpose eval --rescore <val run>/disp_heatmap/per_frame.jsonl
# --min-score 0.3 --min-score 0.33 ...):
#   0.30: synthetic val AP 0.1674 at 0.0576 FP / negative frame; photoreal val 0.3047 at 0.0187
#   0.33: synthetic val AP 0.1651 at 0.0477;                       photoreal val 0.3011 at 0.0139
# (stage 4's weights had 0.35.) Stage 6 (session 11; the same rule, data/synth9r/val and
# data/photoreal9_val/test):
#   0.30: synthetic val AP 0.2060 at 0.0539 FP / negative frame; photoreal val 0.3253 at 0.0195
#   0.33: synthetic val AP 0.2042 at 0.0425;                       photoreal val 0.3230 at 0.0135
hm_threshold: 0.33
# flip_test (stage 5, session 10; rule fixed before measuring: on if it raises the mean of the two
# val APs by >= 0.005 at the chosen threshold, false positives <= 0.05 on both), at 0.33:
#   off: synthetic val 0.1651 (FP 0.0477), photoreal val 0.3011 (FP 0.0139); mean 0.2331
#   on:  synthetic val 0.1856 (FP 0.0351), photoreal val 0.2988 (FP 0.0069); mean 0.2422
# Stage 6 (session 11; the same rule), at 0.33:
#   off: synthetic val 0.2042 (FP 0.0425), photoreal val 0.3230 (FP 0.0135); mean 0.2636
#   on:  synthetic val 0.2244 (FP 0.0299), photoreal val 0.3547 (FP 0.0091); mean 0.2896
# Stage 8 (session 14; the same rule), at 0.33:
#   off: synthetic val 0.1973 (FP 0.0422), photoreal val 0.3411 (FP 0.0104); mean 0.2692
#   on:  synthetic val 0.2172 (FP 0.0302), photoreal val 0.3396 (FP 0.0109); mean 0.2784
# A second network pass on the mirrored input (docs/results.md has the time it costs).
flip_test: true
# class_threshold (stage 8, session 14; the stage-7 rule: every category above 0.05 false
# positives per negative frame on either val set at the global threshold with the flip test gets
# the lowest of 0.35/0.38/0.40/0.45/0.50 that brings it to <= 0.05 on both): laptop, photoreal val
# 0.051 at 0.33 -> 0.043 at 0.35 (synthetic 0.022; its AP 0.822 / 0.354 at 0.35); no other.
class_threshold:
  laptop: 0.35
# corner_spread (the stage-7 rule, docs/results.md: factors fitted on training frames only, kept
# if they raise the mean of the two val APs by >= 0.005 without false positives above 0.05),
# fitted for the stage-8 weights with this file's other options by
#   catpose calibrate-spread --weights runs/nine_s12_newdata/model.pt --data data/synth9r/train \
#       --every 10 --threshold 0.33 --decode cross_category_nms=true --decode flip_test=true \
#       --decode 'class_threshold={laptop: 0.35}'
# (1,383 training frames: the median ratio of the true to the decoded corner spread per class):
#   off: synthetic val 0.2168 (FP 0.0302), photoreal val 0.3396 (FP 0.0109); mean 0.2782
#   on:  synthetic val 0.2620 (FP 0.0300), photoreal val 0.4193 (FP 0.0100); mean 0.3407
# (stage 6 with its own factors, session 12: 0.2635 / 0.4101, mean 0.3368.)
# Each corner keypoint's offset from the detection's centre is multiplied by its class's factor
# before PnP (the decoded corners are pulled toward the centre; the ground-plane scale then put
# the boxes too far away).
corner_spread:
  bike: 1.0975
  book: 1.3957
  bottle: 1.0127
  camera: 1.075
  cereal_box: 1.005
  chair: 1.0519
  cup: 1.0343
  laptop: 1.0314
  mug: 1.2568
  shoe: 1.0531
