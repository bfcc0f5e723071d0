#include "model/losses.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace occloop::model {
namespace {

// [B, K, ...] -> [P, K] and [B, ...] -> [P].
torch::Tensor FlattenScores(const torch::Tensor& x) {
  const int64_t K = x.size(1);
  return x.movedim(1, -1).reshape({-1, K});
}

torch::Tensor NegLog(const torch::Tensor& x) { return -torch::log(x.clamp_min(1e-12)); }

torch::Tensor LogSigmoid(const torch::Tensor& x) { return torch::log_sigmoid(x); }

}  // namespace

torch::Tensor SilogLoss(const torch::Tensor& pred_depth, const torch::Tensor& gt_depth, double variance_focus) {
  auto valid = gt_depth > 0;
  if (valid.sum().item<int64_t>() == 0) return pred_depth.sum() * 0;
  auto d = torch::log(pred_depth.masked_select(valid) + 1e-7) - torch::log(gt_depth.masked_select(valid));
  auto v = (d * d).mean() - variance_focus * d.mean().pow(2);
  return torch::sqrt(v.clamp_min(1e-12));
}

torch::Tensor SemanticCrossEntropy(const torch::Tensor& logits, const torch::Tensor& labels,
                                   const torch::Tensor& class_weights) {
  auto valid = labels != kIgnoreLabel;
  if (valid.sum().item<int64_t>() == 0) return logits.sum() * 0;
  auto idx = valid.nonzero().squeeze(1);
  auto l = logits.index_select(0, idx);
  auto y = labels.index_select(0, idx);
  auto logp = torch::log_softmax(l, 1).gather(1, y.unsqueeze(1)).squeeze(1);
  auto w = class_weights.index_select(0, y);
  return -(w * logp).sum() / w.sum();
}

torch::Tensor RgbL1Loss(const torch::Tensor& pred, const torch::Tensor& gt) { return (pred - gt).abs().sum(-1).mean(); }

torch::Tensor ContractedDistance(const torch::Tensor& t, double radius_m) {
  const auto u = t / radius_m;
  return u / (1 + u);
}

torch::Tensor DistortionLoss(const torch::Tensor& weights, const torch::Tensor& t, const torch::Tensor& ds) {
  const auto tw = t.view({1, -1}).to(weights.dtype());
  const auto wt = weights * tw;
  const auto W_before = weights.cumsum(1) - weights;  // sum_{j<i} w_j
  const auto S_before = wt.cumsum(1) - wt;            // sum_{j<i} w_j t_j
  const auto bi = 2.0 * (weights * (tw * W_before - S_before)).sum(1);
  const auto uni = (weights.pow(2) * ds.view({1, -1}).to(weights.dtype())).sum(1) / 3.0;
  return (bi + uni).mean();
}

torch::Tensor LssDepthLoss(const torch::Tensor& depth_probs, const torch::Tensor& bins) {
  const int64_t D = depth_probs.size(1);
  auto pred = depth_probs.permute({0, 2, 3, 1}).reshape({-1, D});
  auto b = bins.reshape({-1});
  auto valid = (b >= 0).nonzero().squeeze(1);
  if (valid.numel() == 0) return depth_probs.sum() * 0;
  pred = pred.index_select(0, valid);
  auto target = torch::one_hot(b.index_select(0, valid), D).to(pred.dtype());
  return torch::binary_cross_entropy(pred, target, {}, at::Reduction::Sum) / static_cast<double>(valid.numel());
}

torch::Tensor TransmittanceEntropyLoss(const torch::Tensor& transmittance_last) {
  const auto T = transmittance_last.clamp(1e-6, 1 - 1e-6);
  return (-(T * torch::log(T) + (1 - T) * torch::log(1 - T))).mean();
}

torch::Tensor FocalDistanceWeights(int64_t nx, int64_t ny) {
  auto i = torch::arange(nx, torch::kFloat64) - nx / 2.0;
  auto j = torch::arange(ny, torch::kFloat64) - ny / 2.0;
  auto r = torch::sqrt(i.view({-1, 1}).pow(2) + j.view({1, -1}).pow(2));
  return 1 + r / std::sqrt(nx * nx / 4.0 + ny * ny / 4.0);
}

torch::Tensor FocalLoss(const torch::Tensor& logits, const torch::Tensor& target, const torch::Tensor& channel_weights,
                        double gamma, double alpha, double scale) {
  const int64_t K = logits.size(1);
  auto dist = FocalDistanceWeights(logits.size(2), logits.size(3)).to(logits.scalar_type());
  // Voxel weights [B, X, Y, Z]: the distance weight broadcast over batch and height.
  auto vw = dist.view({1, dist.size(0), dist.size(1), 1}).expand({logits.size(0), -1, -1, logits.size(4)});
  auto s = FlattenScores(logits);
  auto y = target.reshape({-1});
  auto valid = (y != kIgnoreLabel).nonzero().squeeze(1);
  if (valid.numel() == 0) return logits.sum() * 0;
  s = s.index_select(0, valid);
  y = y.index_select(0, valid);
  auto w_voxel = vw.reshape({-1}).index_select(0, valid);
  auto pos = torch::one_hot(y, K).to(s.scalar_type());  // free (17) is positive on its own channel, weight 0
  auto p = torch::sigmoid(s);
  auto loss_pos = -alpha * torch::pow(1 - p, gamma) * LogSigmoid(s);
  auto loss_neg = -(1 - alpha) * torch::pow(p, gamma) * LogSigmoid(-s);
  auto per = (pos * loss_pos + (1 - pos) * loss_neg) * channel_weights.to(s.scalar_type()).view({1, K});
  return scale * (per.sum(1) * w_voxel).mean();
}

torch::Tensor LovaszSoftmax(const torch::Tensor& probs, const torch::Tensor& labels, int64_t ignore) {
  auto p = FlattenScores(probs);
  auto y = labels.reshape({-1});
  auto valid = ((y != ignore) & (y != kIgnoreLabel)).nonzero().squeeze(1);
  if (valid.numel() == 0) return probs.sum() * 0;
  p = p.index_select(0, valid);
  y = y.index_select(0, valid);
  std::vector<torch::Tensor> losses;
  for (int64_t c = 0; c < p.size(1); ++c) {
    auto fg = (y == c).to(p.scalar_type());
    if (fg.sum().item<double>() == 0) continue;
    auto errors = (fg - p.select(1, c)).abs();
    auto sorted = torch::sort(errors, 0, /*descending=*/true);
    auto e = std::get<0>(sorted);
    auto fg_sorted = fg.index_select(0, std::get<1>(sorted));
    auto gts = fg_sorted.sum();
    auto intersection = gts - fg_sorted.cumsum(0);
    auto uni = gts + (1 - fg_sorted).cumsum(0);
    auto jaccard = 1 - intersection / uni;
    auto grad = torch::cat({jaccard.narrow(0, 0, 1), jaccard.narrow(0, 1, jaccard.size(0) - 1) -
                                                         jaccard.narrow(0, 0, jaccard.size(0) - 1)});
    losses.push_back((e * grad).sum());
  }
  if (losses.empty()) return probs.sum() * 0;
  return torch::stack(losses).mean();
}

torch::Tensor SemScalLoss(const torch::Tensor& logits, const torch::Tensor& target) {
  auto prob = FlattenScores(torch::softmax(logits, 1));
  auto y = target.reshape({-1});
  auto valid = (y != kIgnoreLabel).nonzero().squeeze(1);
  prob = prob.index_select(0, valid);
  y = y.index_select(0, valid);
  torch::Tensor loss = logits.sum() * 0;
  int count = 0;
  for (int64_t c = 0; c < prob.size(1); ++c) {
    auto p = prob.select(1, c);
    auto t = (y == c).to(p.scalar_type());
    if (t.sum().item<double>() == 0) continue;
    ++count;
    auto nominator = (p * t).sum();
    torch::Tensor lc = p.sum() * 0;
    if (p.sum().item<double>() > 0) lc = lc + NegLog(nominator / p.sum());
    lc = lc + NegLog(nominator / t.sum());
    if ((1 - t).sum().item<double>() > 0) lc = lc + NegLog(((1 - p) * (1 - t)).sum() / (1 - t).sum());
    loss = loss + lc;
  }
  return count > 0 ? loss / count : loss;
}

torch::Tensor GeoScalLoss(const torch::Tensor& logits, const torch::Tensor& target, int64_t empty_class) {
  auto prob = FlattenScores(torch::softmax(logits, 1));
  auto y = target.reshape({-1});
  auto valid = (y != kIgnoreLabel).nonzero().squeeze(1);
  prob = prob.index_select(0, valid);
  y = y.index_select(0, valid);
  auto empty = prob.select(1, empty_class);
  auto nonempty = 1 - empty;
  auto t = (y != empty_class).to(prob.scalar_type());
  auto intersection = (t * nonempty).sum();
  auto precision = intersection / nonempty.sum();
  auto recall = intersection / t.sum();
  auto spec = ((1 - t) * empty).sum() / (1 - t).sum();
  return NegLog(precision) + NegLog(recall) + NegLog(spec);
}

torch::Tensor TrajectoryL2Loss(const torch::Tensor& pred, const torch::Tensor& gt) {
  return ((pred - gt) * (pred - gt)).sum(-1).mean();
}

std::vector<double> RayClassBalance(const std::vector<double>& counts) {
  double max_n = 1.0;
  for (double c : counts) max_n = std::max(max_n, c);
  std::vector<double> b;
  for (double c : counts) b.push_back(std::exp(std::min(0.005 * (max_n / std::max(c, 1.0) - 1.0), 30.0)));
  return b;
}

std::vector<float> ClassWeightsFromCounts(const std::vector<double>& counts) {
  std::vector<float> w;
  for (double c : counts) {
    if (!(c >= 0)) throw std::invalid_argument("ClassWeightsFromCounts: negative or NaN count " + std::to_string(c));
    w.push_back(static_cast<float>(1.0 / std::log(std::max(c, 2.0) + 0.001)));
  }
  return w;
}

const std::vector<double>& NuScenesClassFrequencies() {
  static const std::vector<double> f = {1163161,   2309034,  188743,    2997643,   20317180,  852476,
                                        243808,    2457947,  497017,    2731022,   7224789,   214411435,
                                        5565043,   63191967, 76098082,  128860031, 141625221, 2307405309};
  return f;
}

}  // namespace occloop::model
