# Decoding options of the bundled cpu_nine_lite0 (stage 13, session 19, 2026-12-24), chosen after
# training on *validation* data only (data/synth9r/val, 1,728 frames, and the photoreal val pool
# data/photoreal9_val8/test, 576 frames; never a test split), 2-core CPU machine, by
#   python scripts/complete_candidate.py runs/s19_full runs/nine_s19_data/model.pt \
#       --off runs/s19_sel/last --photo data/photoreal9_val8/test --class-fp-limit 0.04
# which applies the stage rules of docs/results.md in order (with stage 13's false-positive
# margin). They override the decode section of the checkpoint's config
# (catpose.inference.predictor.beside_decode). The previous default's options (stage 11) are in
# git, revision b26c252.
#
# cross_category_nms (stage 1): one detection per object where two categories fire on it (a
# third fewer false alarms for -0.001 AP on synthetic val, session 5).
cross_category_nms: true
# hm_threshold: the lowest of 0.30/0.33/0.35/0.38/0.40/0.45 whose false positives per negative
# frame are <= 0.05 on both val sets (flip test off):
#   0.30: synthetic val AP 0.2295 at 0.0454 FP / negative frame; photoreal val 0.4078 at 0.0271
#   0.33: synthetic val AP 0.2281 at 0.0363;                       photoreal val 0.4042 at 0.0215
hm_threshold: 0.3
# flip_test: on if it raises the mean of the two val APs by >= 0.005 at the chosen threshold with
# false positives <= 0.05 on both; at 0.30:
#   off: synthetic val 0.2295 (FP 0.0454), photoreal val 0.4078 (FP 0.0271); mean 0.3186
#   on:  synthetic val 0.2445 (FP 0.0350), photoreal val 0.4418 (FP 0.0182); mean 0.3431
# A second network pass on the mirrored input (docs/results.md has the time it costs).
flip_test: true
# class_threshold (the stage-7 rule with stage 13's margin: every category above 0.04 false
# positives per negative frame on either val set at the global threshold with the flip test gets
# the lowest of 0.35/0.38/0.40/0.45/0.50 that brings it to <= 0.04 on both).
class_threshold:
  book: 0.38
  bottle: 0.35
  cereal_box: 0.4
  laptop: 0.4
# corner_spread (the stage-7 rule: factors fitted on training frames only, kept if they raise the
# mean of the two val APs by >= 0.005 without false positives above 0.05), fitted with this
# file's other options by catpose calibrate-spread on data/synth9r/train (every 10th frame; the
# median ratio of the true to the decoded corner spread per class):
#   off: synthetic val 0.2397 (FP 0.0259), photoreal val 0.4324 (FP 0.0135); mean 0.3360
#   on:  synthetic val 0.2777 (FP 0.0259), photoreal val 0.4741 (FP 0.0135); mean 0.3759
# Each corner keypoint's offset from the detection's centre is multiplied by its class's factor
# before PnP (the decoded corners are pulled toward the centre; the ground-plane scale then put
# the boxes too far away).
corner_spread:
  bike: 1.1448
  book: 1.6577
  bottle: 1.0101
  camera: 1.094
  cereal_box: 0.9978
  chair: 1.0862
  cup: 1.037
  laptop: 1.0254
  mug: 1.2835
  shoe: 1.0641
