name: nine_s27_F
data:
  train:
  - data/synth9t_a/train
  - data/synth9t_b/train
  - data/synth9t_c/train
  - data/synth9t_d/train
  val:
  - data/synth9r/val
  max_objects: 10
  symmetry_variants: 12
  chair_symmetry: false
  box_symmetry: true
  independent_variants: true
  flip: 0.5
  scale_min: 0.8
  scale_max: 1.2
  shift: 0.08
  color_jitter: 0.3
  pca_lighting: 0.1
  blur: 0.0
  noise: 0.0
  workers: 1
  val_max_frames: 270
  frames: encoded
model:
  categories:
  - bike
  - book
  - bottle
  - camera
  - cereal_box
  - chair
  - cup
  - mug
  - laptop
  - shoe
  backbone: efficientnet_lite0
  pretrained: true
  max_stride: 16
  freeze_at: 4
  frozen_bn: true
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
  - 192
  - 256
  mean:
  - 0.5
  - 0.5
  - 0.5
  std:
  - 0.5
  - 0.5
  - 0.5
train:
  batch_size: 16
  epochs: 1000
  max_steps: 0
  time_budget_min: 45.0
  optimizer: adamw
  lr: 0.0001
  weight_decay: 0.0001
  schedule: cosine
  lr_steps:
  - 90
  - 120
  warmup_steps: 50
  grad_clip: 100.0
  amp: true
  channels_last: true
  num_threads: 2
  seed: 0
  run_root: runs
  checkpoint_every_min: 5.0
  save_half: false
  snapshot_min: []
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
  init_from: /work/runsrc27b/catpose/assets/weights/cpu_nine_lite0/best.pt
  ema_decay: 0.995
  trainable: []
  scale_loss: l1
eval:
  every_min: 0.0
  every_epochs: 0
  iou_threshold: 0.5
  metric: ap_iou50
decode:
  max_objects: 100
  hm_threshold: 0.3
  hp_threshold: 0.1
  hp_topk: 100
  nms_kernel: 3
  strategy: disp_heatmap
  box_margin: 0.1
  max_hp_distance: 0.5
  distance_sigma: 0.1
  num_samples: 32
  sample_window: 3
  seed: 0
  inlier_fraction: 0.05
  pnp_method: iterative
  dims_mode: predicted
  min_points: 4
  cross_category_nms: false
  flip_test: false
  corner_spread: {}
  class_threshold: {}
  upright: false
  upright_tolerance: 0.05
  upright_robust: 0.0
  upright_yaw_starts: 1
