// PreWorld's training losses (MODEL.md "Losses"). Internal to model/ and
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

/// mean |pred - gt| over all entries.
torch::Tensor RgbL1Loss(const torch::Tensor& pred, const torch::Tensor& gt);

/// Mip-NeRF 360's distortion regulariser of ray weights [R, M] at uniform
/// sample distances t [M] (ascending, spacing delta, metres), each weight
/// spread over its interval [t - delta/2, t + delta/2], mean over rays:
///   sum_{i,j} w_i w_j |t_i - t_j| + (1/3) sum_i w_i^2 delta,
/// the double sum in DVGO-v2's O(M) form 2 sum_i w_i (t_i W_<i - S_<i) with
/// W_<i = sum_{j<i} w_j, S_<i = sum_{j<i} w_j t_j. Small when each ray's
/// weight sits in one short interval (a sharp surface), large when it is
/// spread along the ray.
torch::Tensor DistortionLoss(const torch::Tensor& weights, const torch::Tensor& t, double delta);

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

/// Focal loss on voxel logits [B, K, X, Y, Z] with targets [B, X, Y, Z]:
/// scale * mean over non-ignored voxels of w_y * alpha * (1 - p_y)^gamma * (-log p_y).
torch::Tensor FocalLoss(const torch::Tensor& logits, const torch::Tensor& target, const torch::Tensor& class_weights,
                        double gamma, double alpha, double scale);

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

/// Mean Euclidean distance between predicted and ground-truth waypoint
/// offsets [B, S, 2].
torch::Tensor TrajectoryL2Loss(const torch::Tensor& pred, const torch::Tensor& gt);

/// Class weights 1 / log(count + 0.001) (PreWorld's balance_cls_weight);
/// a class with count <= 1 gets the weight of count 2 (finite).
std::vector<float> ClassWeightsFromCounts(const std::vector<double>& counts);

/// Occ3D-nuScenes label frequencies of the authors' code (18 classes).
const std::vector<double>& NuScenesClassFrequencies();

}  // namespace occloop::model
