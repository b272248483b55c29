# Cue-conditioned tracker network for the nine-category default estimator (cpu_nine_lite0:
# EfficientNet-Lite0 cut at stride 16, 160x192, ten centre channels), CPU recipe of
# configs/track_cpu.yaml (seed cues, sum fusion at every level, one bottleneck transformer layer,
# the warm-started RGB backbone frozen) on nine-category training videos:
#   catpose synth --categories all --videos 24 --frames 24 --size 144,192 --sequences \
#       --max-objects 2 --annotate-distractors --out data/trk9 --workers 1 --seed 0
#   catpose train-track --config configs/track_cpu_nine.yaml train.max_steps=350
name: track_cpu_nine
data:
  train: [data/trk9/sequences/train]
  val: [data/trk9/sequences/val]
  max_objects: 10
  symmetry_variants: 12
  flip: 0.5
  scale_min: 0.8
  scale_max: 1.2
  shift: 0.08
  color_jitter: 0.5
  pca_lighting: 0.2
  blur: 0.3
  noise: 0.03
  workers: 1
model:
  freeze_at: 16
tracknet:
  init_from: src/catpose/assets/weights/cpu_nine_lite0/best.pt
  cues:
    cue_set: seed          # none | seed | centerposetrack
    prev_image: false
    heatmaps: true
    fields: true
    heatmap_sigma: relative
    r: 0.05
  fusion: sum              # sum | concat
  fusion_depth: -1         # levels fused, finest first; -1 = all, 0 = none
  cue_channels: [16, 32, 64]
  transformer_depth: 1     # 0 disables
  transformer_heads: 4
  transformer_mlp: 2.0
  freeze_bn: true         # estimator BatchNorms fixed (small batches)
priors:                    # CenterPoseTrack's rates
  jitter_center: 0.05
  drop_center: 0.2
  fp_center: 0.1
  jitter_corner: 0.03
  drop_corner: 0.1
  fp_corner: 0.05
track:
  gap_min: 1
  gap_max: 3
  rgb_lr_mult: 0.1
  tracking: 1.0
  tracking_hp: 0.1
  nll: 0.1
train:
  batch_size: 8
  epochs: 1000
  time_budget_min: 30.0
  optimizer: adamw
  lr: 0.001
  weight_decay: 0.0001
  schedule: cosine
  warmup_steps: 50
  grad_clip: 100.0
  num_threads: 1
  seed: 0
  run_root: runs
  checkpoint_every_min: 5.0
  log_every: 10
