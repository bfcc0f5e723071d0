// PreWorld configuration (model/configs/{tiny,small,paper}.yaml), as a
// validated struct. docs/model.md gives the paper's figures; the YAML keys mirror
// the fields below one to one (nested maps per struct).
#pragma once

#include <string>
#include <vector>

namespace occloop::model {

/// 2D image encoder: a stem conv (stride 2, optional 3x3 max-pool stride 2)
/// then ResNet stages; the FPN-LSS neck fuses the last two stages at the
/// resolution of the second-last (the feature stride).
struct BackboneConfig {
  int stem_channels = 16;
  bool stem_pool = false;
  std::string block = "basic";   ///< "basic" (ResNet-18/34) or "bottleneck" (ResNet-50)
  std::vector<int> channels;     ///< output channels per stage (bottleneck: 4x width)
  std::vector<int> blocks;       ///< blocks per stage
  std::vector<int> strides;      ///< stride of each stage's first block
  int neck_channels = 64;
};

/// LSS view transformer: per feature pixel a softmax over depth bins
/// [depth_min_m, depth_max_m) every depth_step_m, times a context feature of
/// VolumeConfig::channels, pooled into the volume (z kept).
struct ViewTransformerConfig {
  double depth_min_m = 1.0;
  double depth_max_m = 45.0;
  double depth_step_m = 0.5;
  int num_bins() const;
};

/// The model's own volume over the Occ3D range; it must divide 200x200x16.
/// Outputs are upsampled (nearest) to the Occ3D grid.
struct VolumeConfig {
  int nx = 50, ny = 50, nz = 4;
  int channels = 8;  ///< LSS output and 3D-encoder output channels (PreWorld: 32)
};

/// The grid the occupancy head and the attribute projection head (the
/// rendering fields) predict on, over the Occ3D range; it must divide
/// 200x200x16 and be the volume's grid or finer (nx = ny, multiples of the
/// volume's). 0 (the default): the volume's grid, and both heads run per
/// voxel of F (the authors' heads). Finer: FlashOcc's channel-to-height heads
/// (Yu et al. 2023): F viewed as BEV features [C * Z, X, Y] goes through a
/// 3x3 conv (+ BN, ReLU), is upsampled bilinearly to nx x ny, and a 1x1 conv
/// (+ BN, ReLU) and a last 1x1 conv give nz x (the head's outputs) channels
/// per BEV cell, unfolded into nz height cells. docs/model.md "What the output grid
/// can represent": 1.6 m height cells cap mIoU at 26, 16 layers at 0.8 m x, y
/// at 65.
struct OutputConfig {
  int nx = 0, ny = 0, nz = 0;  ///< 0: the volume's grid
  int fields_hidden = 64;      ///< BEV width of the attribute projection head (channel-to-height only)
};

/// The volume encoder (fusion of the current and aligned history volumes),
/// run as 2D BEV convolutions over height-stacked channels (the volume
/// [C, X, Y, Z] viewed as [C * Z, X, Y]; docs/model.md "What the CPU budget looks
/// like"): one ResNet basic block per level, an FPN back to the volume's X x Y
/// resolution, and a final conv of `final_kernel`, output C * Z channels
/// unstacked back to [C, X, Y, Z].
///
/// kind "resnet3d" is the authors' encoder instead (CustomResNet3D +
/// LSSFPN3D): 3D ResNet stages of `blocks` BasicBlock3D each (3x3x3 convs,
/// BN, a conv + BN projection shortcut on every stage's first block) at
/// `channels` and `strides` (in x, y and z), the stage outputs upsampled
/// trilinearly (align_corners) to the first's size, concatenated, a 1x1x1
/// conv + BN + ReLU to C, and a final Conv3d of `final_kernel` + ReLU.
/// libtorch's CPU Conv3d makes it a GPU-only choice (the `paper` config).
struct Encoder3dConfig {
  std::string kind = "bev";   ///< "bev" or "resnet3d"
  std::vector<int> channels;  ///< BEV channels per level / 3D stage channels
  std::vector<int> strides;   ///< per level (1 or 2)
  std::vector<int> blocks;    ///< resnet3d: blocks per stage (bev: one per level)
  int final_kernel = 3;       ///< 1 or 3
};

/// The recursive forecasting module always runs kHorizonWaypoints (6) steps
/// of 0.5 s; training limits the steps by the curriculum.
struct ForecastConfig {
  bool use_ego_state = true;   ///< plan_head + broadcast; false: features alone
  int plan_hidden = 256;       ///< plan_head hidden width
};

struct TrajectoryConfig {
  std::vector<int> channels = {64, 128, 128};  ///< the three k2/s2 Conv3d
  /// What each step's offset is learned over: "none" (the authors: the
  /// branch outputs the offset) or "constant-velocity" (a departure: the
  /// branch outputs a residual added to the ego's velocity at t, row 4 of
  /// the ego state, times the 0.5 s step, so a branch that outputs 0 drives
  /// the constant-velocity extrapolation; model/README.md "Differences").
  std::string prior = "none";
};

/// Per voxel (output grid = volume grid): Conv3d kernel x kernel x kernel
/// C -> hidden1 + BN + ReLU, 1x1x1 -> hidden2 + BN + ReLU, 1x1x1 -> 18 (FB-OCC).
/// Channel-to-height (OutputConfig): the same widths as BEV convolutions, the
/// first a 3x3 at the volume's X x Y, the last giving 18 x nz channels.
struct OccHeadConfig {
  int kernel = 3;        ///< first conv kernel (FB-OCC: 3); per-voxel heads only
  int hidden1 = 16, hidden2 = 8;
  /// Inference only (no weight depends on it): a voxel takes its best
  /// non-free class only when that class's logit is at least this far above
  /// the free class's (17), else it is free. 0 is the plain argmax (ties go
  /// to the object class, as torch::argmax takes the first). A positive
  /// margin trades recall for precision: fewer false obstacles in front of
  /// the safety gate. Any finite value; a checkpoint embeds it, and a model
  /// spec can override it (model/registry.h).
  double free_logit_margin = 0.0;
};

/// How rendering samples the per-voxel fields along a ray.
/// kTrilinear (the paper, 0.4 m voxels) blends the two voxel centres around a
/// sample, so a voxel's density reaches half a voxel beyond its faces. With
/// 1.6 m voxels that is 0.8 m: the ground layer's (z -1..0.6 m) density
/// reaches up to the layer-1 centre at 1.4 m, just under the cameras (1.5 m),
/// and rays from a camera stop early (rendering the ground-truth occupancy
/// misses the labelled depths by 26 %, median; 6 % with kNearest).
/// kNearest samples the voxel holding the point: surfaces stay on voxel faces.
enum class FieldSampling { kTrilinear, kNearest };

struct RenderConfig {
  double near_m = 0.5;
  double far_m = 60.0;
  double step_m = 0.4;
  /// Rays drawn (without replacement) per supervised step of a sample, in
  /// total over the step's keyframe and its neighbours (the authors: 19200).
  int rays_per_step = 512;
  /// Step k also draws from the keyframes up to this many either side of
  /// t + k (the authors: 3), moved into t + k's ego frame, without dynamic
  /// classes, at a sampling weight of neighbor_weight (the authors: 0.3).
  int neighbor_frames = 0;
  double neighbor_weight = 0.3;
  /// The authors' scene radius (NerfHead: 39 m): the distortion regulariser
  /// works on the contracted distance u / (1 + u), u = t / radius.
  double contraction_radius_m = 39.0;
  /// The density field d (the attribute head's softplus output) becomes an
  /// extinction the way the authors' renderer (RenderOcc's NerfHead, DVGO's
  /// Raw2Alpha) makes it: optical depth per voxel length softplus(d + shift),
  /// shift = log(alpha_init / (1 - alpha_init)), so sigma (1/m) =
  /// softplus(d + shift) / voxel_size_m. With alpha_init 1e-6 (the code's) a
  /// fresh field is transparent, voxels no ray reaches stay so, and d is a
  /// log-extinction: d = 8.5 is an optical depth of 0.005 per voxel.
  double alpha_init = 1e-6;
  double density_threshold = 8.5;  ///< PreWorld-S: occupied when d >= this (the code's test_threshold)
  FieldSampling sampling = FieldSampling::kTrilinear;  ///< YAML `sampling: trilinear | nearest`
};

struct LossConfig {
  double silog = 1.0, semantic = 1.0, rgb = 1.0;       ///< pre-training
  double distortion = 0.01;                            ///< pre-training: the code's distortion regulariser
  /// BEVDet's LSS depth loss (loss_depth_weight 0.05 when on): off in the
  /// authors' 4D (forecasting) configs, on in their 3D pre-training config.
  double lss_depth = 0.0;
  double entropy = 0.01;                               ///< pre-training: the code's entropy of each ray's final transmittance
  double silog_variance_focus = 0.85;
  double focal = 1.0, lovasz = 1.0, sem_scal = 1.0, geo_scal = 1.0, trajectory = 1.0;  ///< fine-tuning
  double focal_gamma = 2.0, focal_alpha = 0.25, focal_scale = 100.0;
  double focal_free_weight = 0.0;  ///< weight of the free channel in the focal loss (code: 0)
};

struct TrainConfig {
  double lr = 1e-4;
  double weight_decay = 1e-2;
  double grad_clip = 5.0;
  int pretrain_epochs = 9;
  int finetune_epochs = 18;
  int seed = 0;
  int threads = 2;
  /// Samples per optimiser step (the authors: 2 per GPU on 8 GPUs). Batch
  /// norm normalises with the batch's statistics, so with one sample per step
  /// its running averages (eval mode) describe no batch it trained on.
  int batch_size = 1;
  /// The forecast-step curriculum over the stage's epochs: "authors" (their
  /// epoch-indexed schedule, written for 9 + 18 epochs) or "stretched" (that
  /// schedule laid over this config's epochs: epoch e of N runs the authors'
  /// epoch round(e (A - 1) / (N - 1)), A = 9 or 18, so a shorter schedule
  /// still ends at 6 supervised steps).
  std::string curriculum = "authors";
  /// The probability that a training sample's ego motion (rows 0-5 of the
  /// ego state: velocities and accelerations) is zeroed, the route command
  /// kept: a departure from the authors (0) against the ego-state shortcut
  /// (AD-MLP; Codevilla et al.'s inertia in closed loop), model/README.md
  /// "Differences". Drawn per (seed, epoch, sample), so a resumed run draws
  /// the same. Training only; inference always reads the ego state.
  double ego_state_dropout = 0.0;
  /// What trains (fine-tuning only): "all"; "trajectory", the trajectory
  /// branch alone (traj_convs, ego_fusion_head, traj_head); or "forecast",
  /// the forecast step (fusion_volume, fusion_ego, fusion_out) and the
  /// trajectory branch, which reads the forecast's volumes. The rest is
  /// frozen: eval mode (batch norms keep their statistics), no gradients.
  /// Every future waypoint of a sample is supervised (not the curriculum's
  /// steps): the trajectory loss at each, with "forecast" the occupancy
  /// losses at each forecast step with labels (not at t, which is frozen).
  std::string trainable = "all";
  /// Zero the trajectory head's output layer after --init (not on --resume):
  /// with trajectory.prior constant-velocity, training then starts from the
  /// constant-velocity extrapolation.
  bool reset_trajectory_output = false;
  /// Zero the forecast step's output layer (fusion_out) after --init (not on
  /// --resume): every forecast step is then the identity, training starts
  /// from Copy&Paste.
  bool reset_forecast_output = false;
};

struct PreWorldConfig {
  std::string name;
  int image_width = 176, image_height = 64;  ///< network input per camera
  int num_cameras = 6;
  int history_frames = 1;                    ///< previous keyframes fused
  BackboneConfig backbone;
  ViewTransformerConfig view;
  VolumeConfig volume;
  Encoder3dConfig encoder3d;
  ForecastConfig forecast;
  TrajectoryConfig trajectory;
  OccHeadConfig occ_head;
  OutputConfig output;
  RenderConfig render;
  LossConfig loss;
  TrainConfig train;

  /// @throws std::invalid_argument naming the field and value.
  void Validate() const;
  /// True when the heads predict on a grid finer than the volume's
  /// (OutputConfig: channel-to-height heads).
  bool ChannelToHeight() const;
};

/// @throws InputError naming the file and key for a missing, mistyped or
/// unknown key, or a value out of range.
PreWorldConfig LoadPreWorldConfig(const std::string& path);
PreWorldConfig ParsePreWorldConfig(const std::string& yaml_text, const std::string& file_label);
/// The YAML text ParsePreWorldConfig reads back to an equal config.
std::string PreWorldConfigToYaml(const PreWorldConfig& config);

/// The settings no weight depends on, which a trained checkpoint may change
/// (`occloop checkpoint --set`): occ_head.free_logit_margin,
/// render.density_threshold (finite numbers) and train.threads (>= 1).
/// @throws InputError (file "--set", the key) for another key or a bad value.
void SetInferenceSetting(PreWorldConfig* config, const std::string& key, const std::string& value);

/// Copies the settings SetInferenceSetting may change from `from` into `to`.
void CopyInferenceSettings(const PreWorldConfig& from, PreWorldConfig* to);

}  // namespace occloop::model
