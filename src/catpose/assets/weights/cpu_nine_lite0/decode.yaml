# Decoding options of the bundled cpu_nine_lite0, chosen after training on its *validation*
# split (data/synth9r/val, 1,728 frames; catpose val --weights default --data data/synth9r/val
# --decode cross_category_nms=true), 2-core CPU machine, 2026-12-15. They override the decode
# section of the checkpoint's config (catpose.inference.predictor.beside_decode):
#   cross_category_nms false: mean AP@0.5 0.0784, false positives per negative frame 0.103
#   cross_category_nms true:  mean AP@0.5 0.0776, false positives per negative frame 0.070
# One detection per object where two categories fire on it: a third fewer false alarms for
# -0.001 AP.
cross_category_nms: true
