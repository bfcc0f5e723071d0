// PreWorld configuration (model/configs/{tiny,small,paper}.yaml), as a
// validated struct. MODEL.md gives the paper's figures; the YAML keys mirror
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

/// The volume encoder (fusion of the current and aligned history volumes),
/// run as 2D BEV convolutions over height-stacked channels (the volume
/// [C, X, Y, Z] viewed as [C * Z, X, Y]; MODEL.md "What the CPU budget looks
/// like"): one ResNet basic block per level, an FPN back to the volume's X x Y
/// resolution, and a final conv of `final_kernel`, output C * Z channels
/// unstacked back to [C, X, Y, Z].
struct Encoder3dConfig {
  std::vector<int> channels;  ///< BEV channels per level
  std::vector<int> strides;   ///< per level (1 or 2, in x and y)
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
};

struct OccHeadConfig {
  int kernel = 3;        ///< first conv kernel (FB-OCC: 3)
  int hidden1 = 16, hidden2 = 8;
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
  int rays_per_frame = 512;     ///< rays sampled per supervised keyframe
  int neighbor_frames = 0;      ///< also supervise t with rays of up to this many neighbours each side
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
  double lss_depth = 0.05;                             ///< pre-training: BEVDet's LSS depth loss (loss_depth_weight)
  double entropy = 0.01;                               ///< pre-training: the code's entropy of each ray's final transmittance
  double silog_variance_focus = 0.85;
  double focal = 1.0, lovasz = 1.0, sem_scal = 1.0, geo_scal = 1.0, trajectory = 1.0;  ///< fine-tuning
  double focal_gamma = 2.0, focal_alpha = 0.25, focal_scale = 100.0;
  double focal_free_weight = 0.0;  ///< class weight of free in the focal loss (code: 0)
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
  RenderConfig render;
  LossConfig loss;
  TrainConfig train;

  /// @throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// @throws InputError naming the file and key for a missing, mistyped or
/// unknown key, or a value out of range.
PreWorldConfig LoadPreWorldConfig(const std::string& path);
PreWorldConfig ParsePreWorldConfig(const std::string& yaml_text, const std::string& file_label);
/// The YAML text ParsePreWorldConfig reads back to an equal config.
std::string PreWorldConfigToYaml(const PreWorldConfig& config);

}  // namespace occloop::model
