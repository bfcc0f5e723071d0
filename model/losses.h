// PreWorld's training losses (docs/model.md "Losses"). Internal to model/ and
// tests/model/: this header includes torch. Every loss returns a scalar.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace occloop::model {

constexpr int64_t kIgnoreLabel = 255;

/// Scale-invariant log depth loss over pixels with gt > 0:
/// d = log(pred + 1e-7) - log(gt) (the code's 1e-7 keeps a transparent ray's depth, 0, differentiable);
/// sqrt(mean(d^2) - lambda * mean(d)^2).
/// Zero (with gradient) when no pixel is valid.
torch::Tensor SilogLoss(const torch::Tensor& pred_depth, const torch::Tensor& gt_depth, double variance_focus = 0.85);

/// Weighted cross-entropy of rendered semantic logits [R, K] against labels
/// [R] (kIgnoreLabel skipped): sum_i w_{y_i} ce_i / sum_i w_{y_i} (torch's
/// weighted mean).
torch::Tensor SemanticCrossEntropy(const torch::Tensor& logits, const torch::Tensor& labels,
                                   const torch::Tensor& class_weights);

/// RGB L1 of rendered colours [R, 3] against targets [R, 3] (both in the
/// ImageNet-normalised space): |pred - gt| summed over the channels, mean
/// over rays (the authors' l1_loss: sum over channels of the mean over rays).
torch::Tensor RgbL1Loss(const torch::Tensor& pred, const torch::Tensor& gt);

/// Mip-NeRF 360's distortion regulariser of ray weights [R, M] at sample
/// positions s [M] (ascending) with interval lengths ds [M], each weight
/// spread over its interval, mean over rays:
///   sum_{i,j} w_i w_j |s_i - s_j| + (1/3) sum_i w_i^2 ds_i,
/// the double sum in DVGO-v2's O(M) form 2 sum_i w_i (s_i W_<i - S_<i) with
/// W_<i = sum_{j<i} w_j, S_<i = sum_{j<i} w_j s_j. Small when each ray's
/// weight sits in one short interval (a sharp surface), large when it is
/// spread along the ray. The trainer passes the contracted distance
/// (ContractedDistance), as the authors' NerfHead.
torch::Tensor DistortionLoss(const torch::Tensor& weights, const torch::Tensor& s, const torch::Tensor& ds);

/// NerfHead's contracted distance of ray distances t (metres):
/// s = u / (1 + u) with u = t / radius_m (the authors' scene radius, 39 m), in
/// [0, 1): near samples keep their spacing, far ones are squeezed.
torch::Tensor ContractedDistance(const torch::Tensor& t, double radius_m);

/// BEVDet's LSS depth loss (BEVStereo's get_depth_loss, used by the authors'
/// pre-training): binary cross-entropy between the depth distributions
/// [M, D, h, w] and one-hot bins [M, h, w] (int64, -1 = no label), summed
/// over the bins and averaged over labelled feature pixels. Zero (with
/// gradient) when no pixel is labelled.
torch::Tensor LssDepthLoss(const torch::Tensor& depth_probs, const torch::Tensor& bins);

/// The code's entropy regulariser on each ray's final transmittance T
/// (RenderOutput::transmittance_last), mean over rays of the binary entropy
/// -(T log T + (1 - T) log(1 - T)), T clamped to [1e-6, 1 - 1e-6]: small when
/// every ray is either stopped or passes clear through.
torch::Tensor TransmittanceEntropyLoss(const torch::Tensor& transmittance_last);

/// mmcv's sigmoid focal loss as the authors' CustomFocalLoss applies it, on
/// voxel logits [B, K, X, Y, Z] (K = 18, channel 17 free) with targets
/// [B, X, Y, Z]: per voxel n and channel c, with p = sigmoid(logit),
///   positive (target c):  -alpha (1 - p)^gamma log p
///   negative (otherwise): -(1 - alpha) p^gamma log(1 - p)
/// weighted by channel_weights[c] (indexed by the channel, not the voxel's
/// class; the free channel's is 0, so a free voxel is a negative on every
/// class output) times the voxel's distance weight 1 + r / r_max (r the
/// distance of its (x, y) cell from the grid centre in cells, r_max that of a
/// corner; the same for every height), summed over channels, averaged over
/// non-ignored voxels, times scale.
torch::Tensor FocalLoss(const torch::Tensor& logits, const torch::Tensor& target, const torch::Tensor& channel_weights,
                        double gamma, double alpha, double scale);

/// The focal loss's distance weights [X, Y]: 1 + r / r_max, r = the distance
/// of cell (i, j) from (X / 2, Y / 2) in cells (the authors' arange(200) - 100).
torch::Tensor FocalDistanceWeights(int64_t nx, int64_t ny);

/// Lovász-softmax (Berman et al. 2018) on probabilities [B, K, ...] with
/// labels [B, ...]: the mean over classes present in the labels of the Lovász
/// extension of the Jaccard loss; voxels labelled `ignore` (and
/// kIgnoreLabel) are left out.
torch::Tensor LovaszSoftmax(const torch::Tensor& probs, const torch::Tensor& labels, int64_t ignore);

/// MonoScene's semantic scene-class affinity loss on logits [B, K, ...]:
/// for each class present, -log precision - log recall - log specificity,
/// averaged over those classes.
torch::Tensor SemScalLoss(const torch::Tensor& logits, const torch::Tensor& target);

/// MonoScene's geometric scene-class affinity loss (occupied vs `empty_class`):
/// -log precision - log recall - log specificity.
torch::Tensor GeoScalLoss(const torch::Tensor& logits, const torch::Tensor& target, int64_t empty_class);

/// The authors' trajectory loss on waypoint offsets [B, S, 2]: the squared
/// error summed over x and y, averaged over the batch (and the steps given).
torch::Tensor TrajectoryL2Loss(const torch::Tensor& pred, const torch::Tensor& gt);

/// The ray-sampling class balance of the authors' dataset: exp(0.005 (max_n /
/// n_c - 1)) per class c of `counts` (n_c floored at 1, exponent capped at 30).
/// A sampling weight, not a loss weight.
std::vector<double> RayClassBalance(const std::vector<double>& counts);

/// Class weights 1 / log(count + 0.001) (PreWorld's balance_cls_weight);
/// a class with count <= 1 gets the weight of count 2 (finite).
std::vector<float> ClassWeightsFromCounts(const std::vector<double>& counts);

/// Occ3D-nuScenes label frequencies of the authors' code (18 classes).
const std::vector<double>& NuScenesClassFrequencies();

}  // namespace occloop::model
