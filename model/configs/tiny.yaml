# PreWorld "tiny": unit tests; trains in seconds on 2 CPU cores (docs/model.md).
name: tiny
image_width: 176
image_height: 64
num_cameras: 6
history_frames: 1
backbone:
  stem_channels: 8
  stem_pool: false
  block: basic
  channels: [8, 16, 32]
  blocks: [1, 1, 1]
  strides: [2, 2, 2]      # feature stride 8: 22 x 8 per camera
  neck_channels: 16
view:
  depth_min_m: 1.0
  depth_max_m: 45.0
  depth_step_m: 0.5       # 88 bins, as the paper
volume:
  nx: 50
  ny: 50
  nz: 4                   # 1.6 m voxels, upsampled x4 to the Occ3D grid
  channels: 8
encoder3d:                # BEV convolutions over the 8 x 4 height-stacked channels
  channels: [16, 32]
  strides: [2, 2]
  final_kernel: 1
forecast:
  use_ego_state: true
  plan_hidden: 64
trajectory:
  channels: [16, 32, 32]
occ_head:
  kernel: 1
  hidden1: 16
  hidden2: 8
render:
  near_m: 0.5
  far_m: 57.0
  step_m: 0.8             # half a voxel
  rays_per_step: 256     # one budget over the step's keyframe and its neighbours (the authors: 19200)
  neighbor_frames: 0
  density_threshold: 8.5   # on the density field d (model/config.h RenderConfig::alpha_init), as the code
  sampling: nearest       # 1.6 m voxels: trilinear blending would lift the ground's density to camera height (model/config.h)
train:
  lr: 1.0e-4
  weight_decay: 1.0e-2
  grad_clip: 5.0
  pretrain_epochs: 9
  finetune_epochs: 18
  seed: 0
  threads: 1              # see model/README.md "Benchmarks": 2 libgomp threads on a shared 2-core machine are ~10x slower
