# PreWorld "small" whose trajectory is a residual over the constant-velocity
# extrapolation: small.yaml with trajectory.prior constant-velocity. Only the
# trajectory branch is trained (train.trainable trajectory), from small's
# first fine-tuning epoch (models/preworld-small/epoch1.ckpt: its encoder,
# forecast and occupancy head unchanged), the branch's output layer zeroed
# first so that training starts from the constant-velocity extrapolation
# (model/README.md "Differences"). The shipped preworld-small.ckpt is this
# training's one epoch with its occupancy decision margin calibrated
# (models/preworld-small/MODEL_CARD.md, scripts/train-default.sh).
name: small-cvprior
image_width: 352
image_height: 128
num_cameras: 6
history_frames: 1
backbone:
  stem_channels: 16
  stem_pool: true
  block: basic
  channels: [16, 32, 64]
  blocks: [1, 1, 1]
  strides: [2, 2, 2]      # feature stride 16: 22 x 8 per camera
  neck_channels: 48
view:
  depth_min_m: 1.0
  depth_max_m: 45.0
  depth_step_m: 0.5
volume:
  nx: 50
  ny: 50
  nz: 4                   # 1.6 m voxels: the LSS volume, its encoder and the forecasting run here
  channels: 16
encoder3d:                # BEV convolutions over the 16 x 4 height-stacked channels
  channels: [32, 64]
  strides: [2, 2]
  final_kernel: 1
forecast:
  use_ego_state: true
  plan_hidden: 128
trajectory:
  channels: [32, 64, 64]
  prior: constant-velocity  # each step: a residual over the velocity at t held (model/config.h TrajectoryConfig)
occ_head:                 # channel-to-height (output below): 3x3 BEV conv 64 -> 32, 1x1 32 -> 32, 1x1 -> 18 x 16
  hidden1: 32
  hidden2: 32
output:                   # the heads predict Occ3D's 16 height layers (0.4 m) at 0.8 m in x, y
  nx: 100                 # (FlashOcc's channel-to-height); ceiling of this grid: model/README.md
  ny: 100
  nz: 16
  fields_hidden: 64
render:
  near_m: 0.5
  far_m: 57.0
  step_m: 0.4
  rays_per_step: 2048     # one budget over the step's keyframe and its neighbours (the authors: 19200)
  neighbor_frames: 1
  density_threshold: 8.5   # on the density field d (model/config.h RenderConfig::alpha_init), as the code
  sampling: trilinear     # the paper's; the fields are on the 0.4 m height layers
train:
  lr: 3.0e-4
  weight_decay: 1.0e-2
  grad_clip: 5.0
  pretrain_epochs: 1       # the authors: 9 + 18 epochs (8 GPUs); on 2 CPU cores an epoch of the
  finetune_epochs: 1       # one pass over the train export (the branch alone: 12 min on one core)
  curriculum: stretched    # the authors' forecast-step curriculum laid over those epochs: 2, 2, 5, 6 steps
  seed: 0
  trainable: trajectory        # the trajectory branch alone; the rest frozen
  reset_trajectory_output: true  # start from the prior (the output layer zeroed after --init)
  threads: 1              # see model/README.md "Benchmarks": 2 libgomp threads on a shared 2-core machine are ~10x slower
