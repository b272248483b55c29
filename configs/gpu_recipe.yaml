# One-GPU, ten-minute recipe (scripts/gpu_recipe.sh): DLA-34 truncated at stride 16 with the
# paper's DLA-up/IDA-up neck with modulated deformable conv, 3-step convGRU, GroupNorm heads
# (96 wide), 256x320 input (240x320 frames letterboxed), AdamW + cosine over a 6-minute training budget, bf16 AMP,
# channels-last. Weights-only checkpoints (best.pt, model.pt) in float16: about 15.6 MB.
name: gpu_recipe
data:
  train: [data/synth_gpu/train]
  val: [data/synth_gpu/val]
  symmetry_variants: 12
  scale_min: 0.7
  scale_max: 1.3
  shift: 0.1
  workers: 14
  val_max_frames: 300
model:
  categories: [cup, mug, shoe]  # mugs (cups with a handle) on their own channel, reported as cup
  backbone: dla34
  max_stride: 16
  neck: dla_up
  deform: true
  neck_channels: 64
  head_conv: 96
  gru: true
  input_size: [256, 320]
train:
  batch_size: 64
  epochs: 1000
  time_budget_min: 6
  optimizer: adamw
  lr: 2.0e-3
  weight_decay: 1.0e-4
  schedule: cosine
  warmup_steps: 300
  grad_clip: 100.0
  amp: true
  channels_last: true
  checkpoint_every_min: 2
  save_half: true
  log_every: 50
eval:
  every_min: 2
