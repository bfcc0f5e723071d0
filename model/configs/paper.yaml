# PreWorld at the paper's sizes (docs/model.md): 6 x 512 x 1408 images, ResNet-50
# backbone to stride 16, 88 depth bins, a 200 x 200 x 16 x 32 volume. Built
# for GPU training; on CPU it constructs, counts parameters and runs one
# forward pass (bench_model).
name: paper
image_width: 1408
image_height: 512
num_cameras: 6
history_frames: 1
backbone:
  stem_channels: 64
  stem_pool: true
  block: bottleneck
  channels: [256, 512, 1024, 2048]
  blocks: [3, 4, 6, 3]
  strides: [1, 2, 2, 2]
  neck_channels: 512
view:
  depth_min_m: 1.0
  depth_max_m: 45.0
  depth_step_m: 0.5
volume:
  nx: 200
  ny: 200
  nz: 16
  channels: 32
encoder3d:                # the authors': CustomResNet3D + LSSFPN3D (model/config.h)
  kind: resnet3d
  channels: [32, 64, 128]
  blocks: [1, 2, 4]
  strides: [1, 2, 2]
  final_kernel: 3
forecast:
  use_ego_state: true
  plan_hidden: 256
trajectory:
  channels: [64, 128, 128]
occ_head:
  kernel: 3
  hidden1: 16
  hidden2: 8
render:
  near_m: 0.5
  far_m: 78.0
  step_m: 0.2
  rays_per_step: 19200
  neighbor_frames: 3
  density_threshold: 8.5
train:
  lr: 1.0e-4
  weight_decay: 1.0e-2
  grad_clip: 5.0
  pretrain_epochs: 9
  finetune_epochs: 18
  seed: 0
  threads: 2
