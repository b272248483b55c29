# Decoding options of the bundled cpu_nine_lite0 (stage 15, sessions 21-22, 2026-12-24), chosen after
# training on *validation* data only (data/synth9r/val, 1,728 frames, and the photoreal val pool
# data/photoreal9_val16/test, 1,152 frames; never a test split), 2-core CPU machine, by
#   PHOTO=data/photoreal9_val16/test scripts/apply_stage_rule.sh runs/nine_s20_q runs/s21 \
#       runs/s19_full/full_on/syn runs/s20_default16/photo
# (choose_stage.sh, then scripts/complete_candidate.py runs/s21_full runs/nine_s20_q/snap_045min.pt
# --off runs/s21_sel/s45 --photo data/photoreal9_val16/test --class-fp-limit 0.04), which applies
# the stage rules of docs/results.md in order, and then the session-21 rule "Boxes standing on the
# ground plane" (upright). They override the decode section of the checkpoint's config
# (catpose.inference.predictor.beside_decode). The previous default's options (stage 13) are in
# git, revision 63df99d. Kept for stage 17 (session 25, two class thresholds raised) and stage 18
# (session 27: rule 10's from-scratch table, +0.0027, and rule 11's other keypoint strategies did
# not clear the 0.005 bar on stage 17's val predictions).
#
# cross_category_nms (stage 1): one detection per object where two categories fire on it.
cross_category_nms: true
# hm_threshold: the lowest of 0.30/0.33/0.35/0.38/0.40/0.45 whose false positives per negative
# frame are <= 0.05 on both val sets (flip test off):
#   0.30: synthetic val AP 0.2329 at 0.0433 FP / negative frame; photoreal val 0.4146 at 0.0231
hm_threshold: 0.3
# flip_test: on if it raises the mean of the two val APs by >= 0.005 at the chosen threshold with
# false positives <= 0.05 on both; at 0.30:
#   off: synthetic val 0.2329 (FP 0.0433), photoreal val 0.4146 (FP 0.0231); mean 0.3238
#   on:  synthetic val 0.2461 (FP 0.0352), photoreal val 0.4218 (FP 0.0166); mean 0.3340
flip_test: true
# class_threshold (the stage-7 rule with stage 13's margin: every category above 0.04 false
# positives per negative frame on either val set at the global threshold with the flip test gets
# the lowest of 0.35/0.38/0.40/0.45/0.50 that brings it to <= 0.04 on both). Re-applied in session
# 25 (docs/results.md, rule 6) to stage 17's val predictions, raising only (scripts/class_margin.py
# runs/s24_scale2/D decode.yaml --limit 0.04): book 0.35 -> 0.38 (synthetic val 0.041 -> 0.026),
# cereal_box 0.38 -> 0.40 (0.043 -> 0.039); mean AP synthetic val 0.3183 -> 0.3180, photoreal val
# 0.5245 -> 0.5240.
class_threshold:
  book: 0.38
  bottle: 0.35
  cereal_box: 0.40
  cup: 0.35
  laptop: 0.38
# corner_spread (the stage-7 rule: factors fitted on training frames only, kept if they raise the
# mean of the two val APs by >= 0.005 without false positives above 0.05), fitted with this
# file's other options by catpose calibrate-spread on data/synth9r/train:
#   off: synthetic val 0.2417 (FP 0.0259), photoreal val 0.4164 (FP 0.0127); mean 0.3290
#   on:  synthetic val 0.2894 (FP 0.0259), photoreal val 0.4622 (FP 0.0127); mean 0.3758
corner_spread:  # refitted in session 30 under box_fit: axes (below); the stage-18 factors were
  # bike 1.1359, book 1.751, bottle 1.0095, camera 1.1059, cereal_box 1.0037, chair 1.098, cup 1.0325,
  # laptop 1.0277, mug 1.3152, shoe 1.0562 (fitted on the corners as decoded, without box_fit)
  bike: 1.053
  book: 1.0197
  bottle: 0.9533
  camera: 1.0351
  cereal_box: 0.9729
  chair: 1.0506
  cup: 0.9357
  laptop: 1.026
  mug: 0.9423
  shoe: 1.0363
# box_fit (session 30, rule 21, docs/results.md "Session 30"): the 8 displacement corners are moved and
# scaled per image axis so their 2D box is the detection's (the reg centre and the wh head's size) before
# heatmap peaks are matched to them; the corner-spread factors above were refitted under it (catpose
# calibrate-spread --data data/synth9r/train --every 10, crops off). The wh head regresses the corners'
# 2D extent, which no corner order makes ambiguous; the corners of an object whose orientation the
# network is unsure of (a lying book's spine side) collapse toward the centre. Chosen on val
# (scripts/rules/s30_boxfit.sh, read at the thresholds above):
#   bundled options before (Z3):  synthetic val 0.3261, photoreal val16 0.5344, 480x640 val 0.3773; mean 0.4126
#   Wa  box_fit axes:             synthetic val 0.3611, photoreal val16 0.5597, 480x640 val 0.4127; mean 0.4445
#   Ws  box_fit scale:            synthetic val 0.3457, photoreal val16 0.5538, 480x640 val 0.3955; mean 0.4317
# Wa - Z3, paired bootstrap over videos: +0.0319 [+0.0166, +0.0446].
box_fit: axes
# upright (session 21): with a ground plane (Objectron input, --plane), each box is fitted
# standing on it — yaw, footprint and size — and keeps its free PnP pose when that explains the
# keypoints better by more than upright_tolerance x its 2D size. All the options above, plus:
#   U1 upright:                       synthetic val 0.3105, photoreal val 0.4765; mean 0.3935
#   U2 upright, corner spread off:    synthetic val 0.2649, photoreal val 0.4351; mean 0.3500
#   (without upright:                 synthetic val 0.2894, photoreal val 0.4622; mean 0.3758)
# Without a plane the boxes are decoded exactly as without this option.
upright: true
upright_tolerance: 0.05
# upright_robust (session 22, rule "A robust, multi-start upright fit"): the upright fit with the
# Cauchy loss of each keypoint's pixel error, scale upright_robust x the 2D size (0 = squares).
# All the options above, plus (runs/s22_fit):
#   U1 (squares, as session 21):      synthetic val 0.3105, photoreal val 0.4765; mean 0.3935
#   R  upright_robust 0.05:           synthetic val 0.3139, photoreal val 0.5022; mean 0.4081
#   Y  upright_yaw_starts 4:          synthetic val 0.3105, photoreal val 0.4765; mean 0.3935
#   RY both:                          synthetic val 0.3137, photoreal val 0.5019; mean 0.4078
# R - U1, paired bootstrap over videos: +0.0145 [+0.0057, +0.0222] (photoreal val +0.0256).
upright_robust: 0.05
# zoom (session 29, rules 16-18, docs/results.md "Session 29"): each detection whose corners span
# less than 0.4 / 1.25 of the network input is decoded again from a crop of the frame zoomed on it
# (to a span of 0.4, at most 2x the letterbox scale and at most one input pixel per frame pixel:
# 144x192 frames get no crop, 240x320 at most 1.25x, Objectron's 480x640 up to 2x); its corners,
# dims and centre from the crop, its score and class kept. No crop for chairs (they lost under it on
# both synthetic val pools). Chosen on val (the third pool: synth9r's val scenes rendered at 480x640,
# scripts/make_nine_data.sh hires), read exactly from the val runs of rule 17 (runs/s29_zoom2):
#   bundled options above:            synthetic val 0.3261, photoreal val16 0.5309, 480x640 val 0.3595; mean 0.4055
#   Z2 (zoom, every class):           synthetic val 0.3261, photoreal val16 0.5344, 480x640 val 0.3664; mean 0.4090
#   Z3 (zoom, no crop for chairs):    synthetic val 0.3261, photoreal val16 0.5344, 480x640 val 0.3773; mean 0.4126
# Z3 - bundled, paired bootstrap over videos: +0.0071 [+0.0023, +0.0124]. Then the test sets once
# (scripts/rules/s29_test.sh): in-domain 0.3551 -> 0.3551 (no crop), in-domain at 480x640 0.3765 ->
# 0.3942 (+0.0177 [+0.0020, +0.0327]), photoreal check 0.4998 -> 0.5195 (+0.0196 [-0.0249, +0.0593]).
zoom_fill: 0.4
zoom_max: 2.0
zoom_min: 1.25
zoom_max_scale: 1.0
zoom_class_fill:
  chair: 0.0
