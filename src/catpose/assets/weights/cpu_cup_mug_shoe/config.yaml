name: cpu_cup_mug_shoe
data:
  train:
  - data/synth_cs/train
  val:
  - data/synth_cs/val
  max_objects: 10
  symmetry_variants: 12
  chair_symmetry: false
  flip: 0.5
  scale_min: 0.8
  scale_max: 1.2
  shift: 0.08
  color_jitter: 0.3
  pca_lighting: 0.1
  workers: 1
  val_max_frames: 150
model:
  categories:
  - cup
  - mug
  - shoe
  backbone: resnet18
  pretrained: false
  max_stride: 16
  neck: dla_up
  deform: false
  neck_channels: 64
  head_conv: 64
  heads:
  - hm
  - wh
  - reg
  - hm_hp
  - hp_offset
  - hps
  - scale
  gru: false
  input_size:
  - 128
  - 160
  mean:
  - 0.485
  - 0.456
  - 0.406
  std:
  - 0.229
  - 0.224
  - 0.225
train:
  batch_size: 16
  epochs: 1000
  max_steps: 0
  time_budget_min: 150.0
  optimizer: adamw
  lr: 0.0015
  weight_decay: 0.0001
  schedule: cosine
  lr_steps:
  - 90
  - 120
  warmup_steps: 200
  grad_clip: 100.0
  amp: true
  channels_last: true
  num_threads: 2
  seed: 0
  run_root: runs
  checkpoint_every_min: 5.0
  save_half: false
  snapshot_min:
  - 15.0
  - 30.0
  - 60.0
  - 90.0
  - 120.0
  - 150.0
  log_every: 20
  tensorboard: true
  loss_weights:
    hm: 1.0
    wh: 0.1
    reg: 1.0
    hm_hp: 1.0
    hp_offset: 1.0
    hps: 1.0
    scale: 1.0
eval:
  every_min: 15.0
  every_epochs: 0
  iou_threshold: 0.5
  metric: ap_iou50
