# Decoding options of the bundled cpu_nine_lite0 (stage 11, session 17, 2026-12-24), chosen after
# training on *validation* data only (data/synth9r/val, 1,728 frames, and the photoreal val pool
# data/photoreal9_val8/test, 576 frames; never a test split), 2-core CPU machine, by
#   python scripts/complete_candidate.py runs/s17_full runs/nine_s17_256/snap_060min.pt \
#       --off runs/s17_sel/s60 --photo data/photoreal9_val8/test
# which applies the stage rules of docs/results.md in order. They override the decode section of
# the checkpoint's config (catpose.inference.predictor.beside_decode). The previous default's
# options (stage 8, with their history since stage 1) are in git, revision 1e2fccd.
#
# cross_category_nms (stage 1): one detection per object where two categories fire on it (a
# third fewer false alarms for -0.001 AP on synthetic val, session 5).
cross_category_nms: true
# hm_threshold: the lowest of 0.30/0.33/0.35/0.38/0.40/0.45 whose false positives per negative
# frame are <= 0.05 on both val sets (flip test off):
#   0.30: synthetic val AP 0.2187 at 0.0477 FP / negative frame; photoreal val 0.3890 at 0.0278
#   0.33: synthetic val AP 0.2165 at 0.0371;                       photoreal val 0.3847 at 0.0230
hm_threshold: 0.3
# flip_test: on if it raises the mean of the two val APs by >= 0.005 at the chosen threshold with
# false positives <= 0.05 on both; at 0.30:
#   off: synthetic val 0.2187 (FP 0.0477), photoreal val 0.3890 (FP 0.0278); mean 0.3038
#   on:  synthetic val 0.2251 (FP 0.0382), photoreal val 0.3956 (FP 0.0219); mean 0.3103
# A second network pass on the mirrored input (docs/results.md has the time it costs).
flip_test: true
# class_threshold (the stage-7 rule: every category above 0.05 false positives per negative frame
# on either val set at the global threshold with the flip test gets the lowest of
# 0.35/0.38/0.40/0.45/0.50 that brings it to <= 0.05 on both).
class_threshold:
  book: 0.35
  camera: 0.35
  laptop: 0.45
# corner_spread (the stage-7 rule: factors fitted on training frames only, kept if they raise the
# mean of the two val APs by >= 0.005 without false positives above 0.05), fitted with this
# file's other options by catpose calibrate-spread on data/synth9r/train (every 10th frame; the
# median ratio of the true to the decoded corner spread per class):
#   off: synthetic val 0.2153 (FP 0.0297), photoreal val 0.3849 (FP 0.0169); mean 0.3001
#   on:  synthetic val 0.2748 (FP 0.0297), photoreal val 0.4360 (FP 0.0169); mean 0.3554
# Each corner keypoint's offset from the detection's centre is multiplied by its class's factor
# before PnP (the decoded corners are pulled toward the centre; the ground-plane scale then put
# the boxes too far away).
corner_spread:
  bike: 1.0853
  book: 1.3753
  bottle: 1.0216
  camera: 1.1023
  cereal_box: 0.997
  chair: 1.0845
  cup: 1.0359
  laptop: 1.0317
  mug: 1.335
  shoe: 1.0551
