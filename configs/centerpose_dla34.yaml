# The paper's configuration (CenterPose, ICRA 2022): DLA-34 + DLA-up/IDA-up with modulated
# deformable conv, 256-wide heads with GroupNorm, 3-step convGRU, 512x512 input, Adam 1.25e-4 for
# batch 32, 140 epochs with x0.1 at 90 and 120. GPU only (about 1 img/s on 2 CPU cores).
name: centerpose_dla34
data:
  train: [data/objectron/train]
  val: [data/objectron/val]
  max_objects: 10
  symmetry_variants: 12
  chair_symmetry: false
  flip: 0.5
  scale_min: 0.6
  scale_max: 1.3
  shift: 0.1
  color_jitter: 0.4
  pca_lighting: 0.1
  workers: 8
model:
  categories: [cup]
  backbone: dla34
  pretrained: false       # true needs a download of ImageNet weights
  neck: dla_up
  deform: true
  neck_channels: 64
  head_conv: 256
  gru: true
  input_size: [512, 512]
train:
  batch_size: 32
  epochs: 140
  optimizer: adam
  lr: 1.25e-4
  schedule: step
  lr_steps: [90, 120]
  grad_clip: 100.0
  amp: true
  channels_last: true
  checkpoint_every_min: 10
eval:
  every_epochs: 5
  every_min: 0
