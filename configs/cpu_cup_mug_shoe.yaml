# cpu_fast.yaml with CenterPose's cup/mug split: mugs (cups with a handle, not symmetric; 60% of
# the synthetic cups) get their own centre-heatmap channel and plain targets, symmetric cups keep
# the 12-variant min-loss; both are reported as "cup". Diagnosis that motivated it (docs/results.md):
# with one cup channel the model got the mugs' y axis right but their yaw (handle side) wrong and
# their boxes 10-40% too small. 150-minute budget (the issue's limit) with weights-only snapshots for the
# learning-speed table (scored afterwards on the test split).
# Fast-learning CPU config (2 cores): learning speed, not epochs, is the budget.
# ResNet-18 truncated at stride 16 (layers 1-3, 3M params), DLA-up/IDA-up neck with plain conv,
# 64-wide heads, no convGRU, 128x160 (W x H) portrait input (the synthetic frames' own 120x160,
# letterboxed without resampling) -> 32x40 output maps, AdamW with warm-up and a cosine schedule
# over the time budget. About 25 img/s on 2 cores (96x128: about 36 img/s).
name: cpu_cup_mug_shoe
data:
  train: [data/synth_cs/train]
  val: [data/synth_cs/val]
  symmetry_variants: 12
  flip: 0.5
  scale_min: 0.8
  scale_max: 1.2
  shift: 0.08
  color_jitter: 0.3
  pca_lighting: 0.1
  workers: 1
  val_max_frames: 150
model:
  categories: [cup, mug, shoe]
  backbone: resnet18
  max_stride: 16
  neck: dla_up
  deform: false
  neck_channels: 64
  head_conv: 64
  gru: false
  input_size: [128, 160]
train:
  batch_size: 16
  epochs: 1000
  time_budget_min: 150
  optimizer: adamw
  lr: 1.5e-3
  weight_decay: 1.0e-4
  schedule: cosine
  warmup_steps: 200
  grad_clip: 100.0
  num_threads: 2
  checkpoint_every_min: 5
  snapshot_min: [15, 30, 60, 90, 120, 150]
  log_every: 20
eval:
  every_min: 15
