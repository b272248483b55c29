# Cue-conditioned tracker network (issue 10), CPU recipe: warm start from the bundled
# single-frame model (ResNet-18/16, DLA-up, 128x160, cup/mug/shoe), seed cues (9 keypoint
# heatmaps + 16 affinity fields), sum fusion at every level, one bottleneck transformer layer.
# The `model` section defaults to the checkpoint's in tracknet.init_from; its keys here override.
# The warm-started RGB backbone is frozen (model.freeze_at: 16) to save CPU time: the cue branch,
# fusion, transformer, neck (decoder) and heads train.
#   catpose synth --categories cup,shoe --videos 60 --frames 24 --size 120,160 --sequences \
#       --out data/trk --workers 1
#   catpose train-track --config configs/track_cpu.yaml
name: track_cpu
data:
  train: [data/trk/sequences/train]
  val: [data/trk/sequences/val]
  max_objects: 10
  symmetry_variants: 12
  flip: 0.5
  scale_min: 0.8
  scale_max: 1.2
  shift: 0.08
  color_jitter: 0.3
  pca_lighting: 0.1
  workers: 1
model:
  freeze_at: 16
tracknet:
  init_from: src/catpose/assets/weights/cpu_cup_mug_shoe/best.pt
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
