// PreWorld as torch::nn modules (docs/model.md, paper Fig. 2). Internal to
// model/ and tests/model/: this header includes torch.
//
// Tensor layouts: images [B, T, N, 3, H, W] (T = 1 + history keyframes,
// index 0 the current one; ImageNet-normalised RGB); volumes [B, C, X, Y, Z]
// in the ego frame of their keyframe over the Occ3D range (x forward, y left,
// z up; voxel (i, j, k) centred like OccGridSpec::VoxelCenter at the model's
// resolution).
#pragma once

#include <torch/torch.h>

#include <vector>

#include "core/camera_rig.h"
#include "core/occ3d.h"
#include "model/config.h"

namespace occloop::model {

constexpr int kNumSemantic = kNumOccupiedClasses;  ///< 17 rendered classes
constexpr int kNumFields = 1 + kNumSemantic + 3;  ///< density, semantics, RGB
/// ImageNet normalisation of RGB in [0, 1]: the network's input images and
/// the pre-training's RGB targets (as the authors').
constexpr float kImageNetMean[3] = {0.485f, 0.456f, 0.406f};
constexpr float kImageNetStd[3] = {0.229f, 0.224f, 0.225f};

/// The model's voxel grid: the Occ3D range at VolumeConfig resolution.
OccGridSpec ModelGridSpec(const VolumeConfig& v);
/// The grid the heads predict on (OutputConfig): the volume's, or finer
/// (voxel_size_m in x, y and voxel_height_m in z may differ).
OccGridSpec OutputGridSpec(const PreWorldConfig& c);

// ---------------------------------------------------------------- LSS lift

/// Precomputed voxel pooling indices for one rig at network resolution: row r
/// of the flattened [N, D, h, w] frustum lands in voxel voxel_index[r]
/// (flattened [X, Y, Z]); frustum points outside the volume are dropped.
struct LiftGeometry {
  torch::Tensor rows;         ///< int64 [P] frustum rows inside the volume
  torch::Tensor context_rows; ///< int64 [P] their flattened [N, h, w] pixel
  torch::Tensor voxels;       ///< int64 [P] their flat voxel index
  torch::Tensor pool;         ///< sparse COO [V, P] float, coalesced: pool[voxels[p], p] = 1
  int num_cameras = 0, num_bins = 0, feat_h = 0, feat_w = 0;
};

/// Frustum point of feature pixel (v, u) and bin d: image pixel
/// ((u + 0.5) * s - 0.5, (v + 0.5) * s - 0.5) with s = image_w / feat_w, at
/// camera z-depth depth_min + d * step, mapped by X_EC into the ego frame.
/// @param cameras intrinsics at network resolution.
LiftGeometry ComputeLiftGeometry(const std::vector<CameraSpec>& cameras, int image_w, int image_h, int feat_w,
                                 int feat_h, const ViewTransformerConfig& view, const OccGridSpec& grid);

/// Sum-pools depth[b, n, d, v, u] * context[b, n, :, v, u] into the volume
/// [B, C, X, Y, Z]: gathers of the precomputed rows, then the sparse product
/// pool x features (differentiable in depth and context).
torch::Tensor LiftToVolume(const torch::Tensor& depth, const torch::Tensor& context, const LiftGeometry& geometry,
                           const OccGridSpec& grid);

/// Resamples a volume of keyframe P into keyframe Q's grid: out(p_Q) =
/// in(X_PQ p_Q), trilinear, zeros outside. X_PQ: [B, 4, 4].
torch::Tensor AlignVolume(const torch::Tensor& volume, const torch::Tensor& X_PQ, const OccGridSpec& grid);

// ------------------------------------------------------- volume rendering

struct RenderOutput {
  torch::Tensor weights;   ///< [R, M] w_m = T_m (1 - exp(-sigma_m delta))
  torch::Tensor t;         ///< [M] the sample distances (metres along the unit ray)
  double delta = 0.0;      ///< their spacing
  torch::Tensor range;     ///< [R] sum_m w_m t_m (metres along the unit ray)
  torch::Tensor semantic;  ///< [R, 17] sum_m w_m logits_m
  torch::Tensor rgb;       ///< [R, 3] sum_m w_m rgb_m
  torch::Tensor transmittance_last;  ///< [R] exp(-sum_m sigma_m delta): light left after the last sample
};

/// Compositing along rays from per-sample density sigma [R, M] (1/m), sample
/// distances t [M] (uniform, spacing delta) and values [R, M, K] (K = 17 + 3:
/// semantic logits then RGB; may be undefined for depth only).
RenderOutput Composite(const torch::Tensor& sigma, const torch::Tensor& t, double delta, const torch::Tensor& values);

/// Sampling of fields [K, X, Y, Z] at ego points [P, 3] (zeros outside the
/// grid) -> [P, K]: trilinear between voxel centres, or the value of the voxel
/// holding the point (RenderConfig::sampling).
torch::Tensor SampleFields(const torch::Tensor& fields, const torch::Tensor& points, const OccGridSpec& grid,
                           FieldSampling sampling = FieldSampling::kTrilinear);

/// Extinction sigma (1/m) of density-field values d (RenderConfig::alpha_init):
/// softplus(d + log(alpha_init / (1 - alpha_init))) / the voxel's smallest
/// edge (its height on the channel-to-height grids, 0.4 m as the authors').
torch::Tensor DensityToSigma(const torch::Tensor& density, const RenderConfig& config, const OccGridSpec& grid);

/// Renders fields [1 + 17 + 3, X, Y, Z] (density field d >= 0, semantic
/// logits, RGB) along rays (origins [R, 3], unit directions [R, 3], ego
/// frame): d is sampled, then turned into sigma by DensityToSigma.
RenderOutput RenderFields(const torch::Tensor& fields, const torch::Tensor& origins, const torch::Tensor& dirs,
                          const RenderConfig& config, const OccGridSpec& grid);

// ---------------------------------------------------------------- modules

struct ImageEncoderImpl : torch::nn::Module {
  explicit ImageEncoderImpl(const BackboneConfig& c);
  /// [M, 3, H, W] -> [M, neck_channels, H / stride, W / stride]
  torch::Tensor forward(const torch::Tensor& x);
  int stride = 1;
  torch::nn::Sequential stem{nullptr};
  std::vector<torch::nn::Sequential> stages;
  torch::nn::Sequential neck{nullptr};
};
TORCH_MODULE(ImageEncoder);

/// The volume encoder as BEV convolutions over height-stacked channels
/// (Encoder3dConfig): [B, in_channels, X, Y, Z] -> [B, out_channels, X, Y, Z].
struct Encoder3dImpl : torch::nn::Module {
  Encoder3dImpl(int in_channels, int out_channels, const Encoder3dConfig& c, const VolumeConfig& v);
  torch::Tensor forward(const torch::Tensor& x);
  int nz = 1, out_channels = 0;
  std::vector<torch::nn::Sequential> levels;
  std::vector<torch::nn::Conv2d> laterals;
  torch::nn::Conv2d input_lateral{nullptr};  ///< when the first level is strided
  torch::nn::Sequential final_conv{nullptr};
};
TORCH_MODULE(Encoder3d);

/// The authors' volume encoder (Encoder3dConfig kind resnet3d): CustomResNet3D
/// stages + LSSFPN3D + final conv, [B, in, X, Y, Z] -> [B, out, X, Y, Z].
struct ResNet3dEncoderImpl : torch::nn::Module {
  ResNet3dEncoderImpl(int in_channels, int out_channels, const Encoder3dConfig& c);
  torch::Tensor forward(const torch::Tensor& x);
  std::vector<torch::nn::Sequential> stages;
  torch::nn::Sequential fuse{nullptr}, final_conv{nullptr};
};
TORCH_MODULE(ResNet3dEncoder);

/// FlashOcc's channel-to-height head (OutputConfig): [B, C, X, Y, Z] viewed
/// as BEV [B, C * Z, X, Y] -> 3x3 conv + BN + ReLU -> bilinear upsampling to
/// out_nx x out_ny -> 1x1 conv + BN + ReLU -> 1x1 conv to outputs * out_nz
/// channels (channel k * out_nz + z) -> [B, outputs, out_nx, out_ny, out_nz].
struct BevHeightHeadImpl : torch::nn::Module {
  BevHeightHeadImpl(int in_bev, int hidden1, int hidden2, int outputs, const OccGridSpec& out_grid);
  torch::Tensor forward(const torch::Tensor& volume);  ///< [B, outputs, X', Y', nz]
  /// The same outputs height-major, [B, outputs, nz, X', Y'], as the last
  /// convolution writes them (forward() is this, permuted and copied).
  torch::Tensor HeightMajor(const torch::Tensor& volume);
  /// Everything but the last 1x1 convolution: [B, hidden2, X', Y'].
  torch::Tensor Hidden(const torch::Tensor& volume);
  /// The last 1x1 convolution (hidden2 -> outputs * out_nz).
  torch::nn::Conv2d Last() const;
  int outputs = 0, out_nx = 0, out_ny = 0, out_nz = 0;
  torch::nn::Sequential pre{nullptr}, post{nullptr};
};
TORCH_MODULE(BevHeightHead);

/// All of PreWorld's parameters; the forward pieces are separate so the
/// trainer can supervise each forecast step.
struct PreWorldNetImpl : torch::nn::Module {
  explicit PreWorldNetImpl(const PreWorldConfig& config);

  /// Sets the rig (intrinsics at network resolution) whose lift geometry is
  /// used; recomputed only when it changes.
  void SetRig(const std::vector<CameraSpec>& cameras_at_network_res);

  /// The current keyframe's volume F_t [B, C, X, Y, Z] from images
  /// [B, T, N, 3, H, W] and X_{E_h E_0} [B, T - 1, 4, 4] (history h from current).
  /// The history keyframes are lifted without gradients (the authors' detector,
  /// BEVDet4D's adjacent frames), in a pass of their own.
  /// When `depth` is given it receives the current keyframe's depth
  /// distributions [B, N, D, h, w] (softmax over the bins), for the LSS depth loss.
  torch::Tensor EncodeVolume(const torch::Tensor& images, const torch::Tensor& X_hist_cur,
                             torch::Tensor* depth = nullptr);
  /// The LSS volume of one keyframe's images [B, N, 3, H, W] (before fusion);
  /// `depth`, when given, receives the depth distributions [B, N, D, h, w].
  torch::Tensor LiftFrame(const torch::Tensor& images, torch::Tensor* depth = nullptr);
  /// F_t from the current keyframe's LSS volume [B, C, X, Y, Z] and the
  /// history keyframes' LSS volumes (newest first, each in its own ego frame),
  /// aligned by X_{E_h E_0} [B, T - 1, 4, 4] and fused by the encoder.
  torch::Tensor FuseVolumes(const torch::Tensor& current, const std::vector<torch::Tensor>& history,
                            const torch::Tensor& X_hist_cur);
  /// plan_head: ego state [B, 21] -> [B, C]; zeros when use_ego_state is off.
  torch::Tensor EgoFeature(const torch::Tensor& ego_state);
  /// One forecasting step: F + fusion_head([F, broadcast(ego)]).
  torch::Tensor ForecastStep(const torch::Tensor& volume, const torch::Tensor& ego_feature);
  /// Trajectory branch: this step's (x, y) offset [B, 2] in metres, in the
  /// ego frame at t. With trajectory.prior constant-velocity the branch's
  /// output is added to TrajectoryPriorStep(ego_state).
  torch::Tensor TrajectoryOffset(const torch::Tensor& volume, const torch::Tensor& ego_feature,
                                 const torch::Tensor& ego_state);
  /// The prior's offset per 0.5 s step [B, 2]: the ego's velocity at t (ego
  /// state entries 12, 13: vx, vy in m/s) times 0.5 s for constant-velocity;
  /// zeros for none.
  torch::Tensor TrajectoryPriorStep(const torch::Tensor& ego_state) const;
  /// The trajectory branch's parameters (traj_convs, ego_fusion_head,
  /// traj_head): what train.trainable "trajectory" trains.
  std::vector<torch::Tensor> TrajectoryParameters() const;
  /// The forecast step's (fusion_volume, fusion_ego, fusion_out).
  std::vector<torch::Tensor> ForecastParameters() const;
  /// Zeroes traj_head's output layer (weights and bias).
  void ZeroTrajectoryOutput();
  /// Zeroes fusion_out (weights and bias): ForecastStep becomes the identity.
  void ZeroForecastOutput();
  /// Occupancy head: [B, 18, X', Y', Z'] logits (17 = free) on out_grid.
  torch::Tensor OccupancyLogits(const torch::Tensor& volume);
  /// The labels of one volume [1, C, X, Y, Z]: uint8 [X', Y', Z'] on out_grid,
  /// the argmax of OccupancyLogits over the classes (the first on ties, as
  /// torch::argmax) with config.occ_head.free_logit_margin added to the free
  /// class's logit (MarginArgmax). For inference: it reads the head's height-major output
  /// in place instead of permuting 18 x 160,000 logits and reducing over a
  /// strided dimension (those two were 75 % of a `small` Predict). On the
  /// channel-to-height head the last convolution runs a tile of BEV cells at
  /// a time into a buffer that stays in cache, and the tile's labels are read
  /// off it at once (the 11.5 MB of logits per volume are never written out);
  /// the products are the convolution's own (the same BLAS call per column).
  torch::Tensor OccupancyLabels(const torch::Tensor& volume);
  /// Attribute projection head on out_grid: [B, 21, X', Y', Z'] = density
  /// field d (softplus), 17 semantic logits, RGB (no activation: it is
  /// compared with ImageNet-normalised pixels, as the authors' RGB head).
  torch::Tensor Fields(const torch::Tensor& volume);

  PreWorldConfig config;
  OccGridSpec grid;      ///< the volume's
  OccGridSpec out_grid;  ///< the heads' (OutputGridSpec)
  ImageEncoder image_encoder{nullptr};
  torch::nn::Sequential depth_net{nullptr};
  Encoder3d encoder3d{nullptr};              ///< kind bev
  ResNet3dEncoder encoder_resnet3d{nullptr};  ///< kind resnet3d
  torch::nn::Sequential plan_head{nullptr};
  torch::nn::Linear fusion_volume{nullptr}, fusion_ego{nullptr}, fusion_out{nullptr};
  torch::nn::Sequential traj_convs{nullptr}, ego_fusion_head{nullptr}, traj_head{nullptr};
  torch::nn::Sequential occ_head{nullptr};           ///< per-voxel heads
  BevHeightHead occ_bev{nullptr}, fields_bev{nullptr};  ///< channel-to-height heads
  torch::nn::Linear density1{nullptr}, density2{nullptr}, semantic1{nullptr}, semantic2{nullptr}, rgb1{nullptr},
      rgb2{nullptr};
  torch::Tensor image_mean, image_std;  // buffers [1, 3, 1, 1]

 private:
  std::vector<double> rig_key_;
  LiftGeometry geometry_;
};
TORCH_MODULE(PreWorldNet);

/// Applies linear layer to the channel dimension of [B, C, X, Y, Z].
torch::Tensor ChannelLinear(const torch::nn::Linear& layer, const torch::Tensor& volume);

/// PreWorld-S: label volume [B, X, Y, Z] (int64): argmax semantics where
/// density >= threshold, else 17 (free).
torch::Tensor SelfSupervisedOccupancy(const torch::Tensor& fields, double density_threshold);

/// Labels of logits [18, ...] (class-major): argmax after adding
/// free_logit_margin to the free class (17); ties go to the first class.
torch::Tensor MarginArgmax(const torch::Tensor& logits, double free_logit_margin);

/// Number of scalar parameters.
int64_t CountParameters(const torch::nn::Module& module);

}  // namespace occloop::model
