# The learning-speed comparison's from-scratch leg: configs/cpu_nine_lite0.yaml with the project's
# earlier CPU backbone instead — ResNet-18 truncated at stride 16 from random weights, nothing
# frozen, BatchNorm trained, ImageNet mean/std normalisation. Same data (data/synth9r), categories,
# input size, augmentation, optimiser, schedule and budget, so a table of the two runs' snapshots
# measures what the ImageNet initialisation buys. See docs/results.md.
name: cpu_nine_r18
data:
  train: [data/synth9r/train]
  val: [data/synth9r/val]
  symmetry_variants: 12
  flip: 0.5
  scale_min: 0.8
  scale_max: 1.2
  shift: 0.08
  color_jitter: 0.3
  pca_lighting: 0.1
  workers: 1
  val_max_frames: 270
model:
  categories: [bike, book, bottle, camera, cereal_box, chair, cup, mug, laptop, shoe]
  backbone: resnet18
  pretrained: false
  max_stride: 16
  freeze_at: 0
  frozen_bn: false
  neck: dla_up
  deform: false
  neck_channels: 64
  head_conv: 64
  gru: false
  input_size: [160, 192]
train:
  batch_size: 16
  epochs: 1000
  time_budget_min: 240
  optimizer: adamw
  lr: 1.5e-3
  weight_decay: 1.0e-4
  schedule: cosine
  warmup_steps: 200
  grad_clip: 100.0
  num_threads: 2
  checkpoint_every_min: 5
  snapshot_min: [15, 30, 60, 120, 180, 240]
  log_every: 20
eval:
  every_min: 20
