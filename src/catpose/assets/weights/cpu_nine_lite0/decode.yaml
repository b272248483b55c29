# Decoding options of the bundled cpu_nine_lite0, chosen after training on *validation* data
# (never the test split), 2-core CPU machine, 2026-12-15. They override the decode section of
# the checkpoint's config (catpose.inference.predictor.beside_decode).
#
# cross_category_nms (stage 1; data/synth9r/val, 1,728 frames; catpose val --weights default
# --data data/synth9r/val --decode cross_category_nms=true):
#   false: mean AP@0.5 0.0784, false positives per negative frame 0.103
#   true:  mean AP@0.5 0.0776, false positives per negative frame 0.070
# One detection per object where two categories fire on it: a third fewer false alarms for
# -0.001 AP.
cross_category_nms: true
# hm_threshold (stage 4, session 9): the lowest of 0.30/0.33/0.35/0.38/0.40/0.45 whose false
# positives per negative frame on data/synth9r/val are <= 0.05 (catpose eval --rescore
# <val run>/disp_heatmap/per_frame.jsonl --min-score 0.3 --min-score 0.33 ...):
#   0.30: mean AP@0.5 0.1637, FP / negative frame 0.0640
#   0.33: mean AP@0.5 0.1630, FP / negative frame 0.0504
#   0.35: mean AP@0.5 0.1616, FP / negative frame 0.0434
hm_threshold: 0.35
