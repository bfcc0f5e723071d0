// PreWorld building blocks against hand-computed values: volume rendering,
// losses, the LSS lift, configs, observations, checkpoints, TorchScript and
// copy-paste models.
#include <gtest/gtest.h>
#include <torch/script.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>

#include "core/camera_rig.h"
#include "core/error.h"
#include "core/io.h"
#include "model/losses.h"
#include "model/preworld_internal.h"
#include "model/preworld_net.h"
#include "model/registry.h"
#include "model/threads.h"
#include "model/trainer.h"
#include "fixtures/synthetic_sample.h"
#include "tests/test_util.h"

namespace occloop::model {
namespace {

std::string ConfigPath(const std::string& name) {
  return occloop::testing::SourceDir() + "/model/configs/" + name + ".yaml";
}
std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("occloop_model_" + name + "_" + std::to_string(::getpid()))).string();
}

// ------------------------------------------------------------- rendering

TEST(VolumeRenderingTest, ConstantDensityWeightsMatchClosedForm) {
  const double sigma = 0.7, delta = 0.25;
  const int M = 12;
  auto t = torch::arange(M, torch::kFloat64) * delta;
  auto s = torch::full({1, M}, sigma, torch::kFloat64);
  RenderOutput r = Composite(s, t, delta, torch::Tensor());
  for (int m = 0; m < M; ++m) {
    const double expect = std::exp(-sigma * delta * m) * (1 - std::exp(-sigma * delta));
    EXPECT_NEAR(r.weights[0][m].item<double>(), expect, 1e-12) << "sample " << m;
  }
  // The weights sum to 1 - T_M, the opacity of the whole ray.
  EXPECT_NEAR(r.weights.sum().item<double>(), 1 - std::exp(-sigma * delta * M), 1e-12);
}

TEST(VolumeRenderingTest, RenderedDepthOfASlabEqualsItsDistance) {
  // Samples every 0.01 m; an opaque slab from 2.0 m to 3.0 m.
  const double delta = 0.01;
  const int M = 500;
  auto t = torch::arange(M, torch::kFloat64) * delta;
  auto s = torch::where((t >= 2.0 - 1e-9) & (t < 3.0), torch::full_like(t, 1e4), torch::zeros_like(t)).unsqueeze(0);
  RenderOutput r = Composite(s, t, delta, torch::Tensor());
  EXPECT_NEAR(r.range.item<double>(), 2.0, 1e-6);

  // Through the voxel fields: a slab of voxels i >= 15 (x >= 2.0 m) on a
  // 0.4 m grid. Trilinear interpolation between voxel centres puts the
  // density rise at the centre of the last free voxel (1.8 m); with a very
  // dense slab the ray stops there.
  OccGridSpec g;
  g.x_min_m = -4, g.x_max_m = 4, g.y_min_m = -4, g.y_max_m = 4, g.z_min_m = -0.8, g.z_max_m = 0.8;
  g.voxel_size_m = 0.4, g.nx = 20, g.ny = 20, g.nz = 4;
  auto fields = torch::zeros({kNumFields, 20, 20, 4}, torch::kFloat64);
  fields.narrow(1, 15, 5).select(0, 0).fill_(1e7);
  RenderConfig rc;
  rc.near_m = 0.0, rc.far_m = 3.5, rc.step_m = 0.005;
  auto o = torch::tensor({0.0, 0.2, 0.2}, torch::kFloat64).view({1, 3});
  auto d = torch::tensor({1.0, 0.0, 0.0}, torch::kFloat64).view({1, 3});
  RenderOutput rf = RenderFields(fields, o, d, rc, g);
  EXPECT_NEAR(rf.range.item<double>(), 1.8, 0.01);
  EXPECT_NEAR(rf.weights.sum().item<double>(), 1.0, 1e-6);
}

TEST(VolumeRenderingTest, GradientsAgreeWithFiniteDifferences) {
  torch::manual_seed(3);
  OccGridSpec g;
  g.x_min_m = -2, g.x_max_m = 2, g.y_min_m = -2, g.y_max_m = 2, g.z_min_m = -1, g.z_max_m = 1;
  g.voxel_size_m = 1.0, g.nx = 4, g.ny = 4, g.nz = 2;
  auto fields = torch::rand({kNumFields, 4, 4, 2}, torch::kFloat64);
  // Density-field values around -log(alpha_init) = 13.8, where sigma
  // (softplus(d - 13.8) / voxel) is between e^-2 and e^2 per voxel.
  fields.select(0, 0).mul_(4.0).add_(11.8);
  RenderConfig rc;
  rc.near_m = 0.1, rc.far_m = 3.0, rc.step_m = 0.23;
  auto o = torch::tensor({{-1.7, -0.3, 0.1}, {0.2, 1.1, -0.4}, {1.3, -1.2, 0.3}}, torch::kFloat64);
  auto d = torch::tensor({{1.0, 0.3, 0.05}, {0.2, -1.0, 0.1}, {-1.0, 0.6, -0.1}}, torch::kFloat64);
  d = d / d.norm(2, 1, true);
  auto a = torch::rand({3, kNumSemantic}, torch::kFloat64);
  auto b = torch::rand({3, 3}, torch::kFloat64);
  auto loss_of = [&](const torch::Tensor& f) {
    RenderOutput r = RenderFields(f, o, d, rc, g);
    return (r.range * torch::tensor({0.3, -0.5, 0.8}, torch::kFloat64)).sum() + (r.semantic * a).sum() +
           (r.rgb * b).sum();
  };
  auto x = fields.clone().requires_grad_();
  loss_of(x).backward();
  auto grad = x.grad();
  const double eps = 1e-6;
  auto flat = fields.view({-1});
  double max_err = 0;
  for (int64_t i = 0; i < flat.numel(); ++i) {
    auto p = fields.clone(), m = fields.clone();
    p.view({-1})[i] += eps;
    m.view({-1})[i] -= eps;
    const double fd = (loss_of(p).item<double>() - loss_of(m).item<double>()) / (2 * eps);
    max_err = std::max(max_err, std::abs(fd - grad.view({-1})[i].item<double>()));
  }
  EXPECT_LT(max_err, 1e-7);
  EXPECT_GT(grad.abs().sum().item<double>(), 1.0);  // the rays do touch the fields
}

// ------------------------------------------------------------------ losses

TEST(LossTest, SilogMatchesHandValue) {
  // d = [ln(2 + 1e-7), ln(1 + 1e-7)] (the code adds 1e-7 to the rendered
  // depth; the third pixel has no label): sqrt(mean d^2 - 0.85 mean(d)^2).
  auto pred = torch::tensor({2.0, 1.0, 5.0}, torch::kFloat64);
  auto gt = torch::tensor({1.0, 1.0, 0.0}, torch::kFloat64);
  EXPECT_NEAR(SilogLoss(pred, gt, 0.85).item<double>(), 0.3716587574, 1e-9);
}

TEST(LossTest, SemanticCrossEntropyMatchesHandValue) {
  // Row 0: softmax [1/4, 3/4], label 1, weight 2 -> -ln 0.75; row 1: label 0,
  // weight 1 -> ln 2; row 2 ignored. (2 * 0.287682 + 0.693147) / 3.
  auto logits = torch::tensor({{0.0, std::log(3.0)}, {0.0, 0.0}, {5.0, 0.0}}, torch::kFloat64);
  auto labels = torch::tensor({1, 0, 255}, torch::kInt64);
  auto w = torch::tensor({1.0, 2.0}, torch::kFloat64);
  EXPECT_NEAR(SemanticCrossEntropy(logits, labels, w).item<double>(), 0.4228371085, 1e-9);
}

TEST(LossTest, RgbL1MatchesHandValue) {
  // Summed over the channels, mean over the two rays: (0.1 + 0.2 + 0) and (0.5 + 0 + 0.1) -> 0.45.
  auto p = torch::tensor({0.5, 0.2, 0.9, 1.0, 0.0, -0.3}, torch::kFloat64).view({2, 3});
  auto g = torch::tensor({0.4, 0.4, 0.9, 0.5, 0.0, -0.2}, torch::kFloat64).view({2, 3});
  EXPECT_NEAR(RgbL1Loss(p, g).item<double>(), 0.45, 1e-12);
}

TEST(LossTest, ContractedDistanceAndRayBalanceMatchTheAuthorsFormulas) {
  auto s = ContractedDistance(torch::tensor({0.0, 39.0, 117.0}, torch::kFloat64), 39.0);
  EXPECT_NEAR(s[0].item<double>(), 0.0, 1e-15);
  EXPECT_NEAR(s[1].item<double>(), 0.5, 1e-15);
  EXPECT_NEAR(s[2].item<double>(), 0.75, 1e-15);
  // exp(0.005 (max / n - 1)): the most frequent class 1, an absent class floored at a count of 1.
  const auto b = RayClassBalance({100.0, 10.0, 0.0});
  EXPECT_NEAR(b[0], 1.0, 1e-15);
  EXPECT_NEAR(b[1], std::exp(0.045), 1e-12);
  EXPECT_NEAR(b[2], std::exp(0.495), 1e-12);
}

// Rays through every 7th pixel of every 5th row of the sample's current
// keyframe that has a depth label, in its ego frame, with the factor from
// range to camera z-depth and the label.
struct LabelledRays {
  std::vector<float> origins, dirs, zscale, depth;
  int64_t size() const { return static_cast<int64_t>(depth.size()); }
};
LabelledRays CurrentFrameRays(const TrainingSample& s) {
  LabelledRays r;
  for (size_t ci = 0; ci < s.rig.cameras.size(); ++ci) {
    const auto& cam = s.rig.cameras[ci];
    const auto& K = cam.intrinsics;
    for (int y = 0; y < K.height; y += 5)
      for (int x = 0; x < K.width; x += 7) {
        const float label = s.current.views[ci].depth_m[y * K.width + x];
        if (!(label > 0)) continue;
        const Vec3 d_C((x - K.cx) / K.fx, (y - K.cy) / K.fy, 1.0);
        const Vec3 dir = (cam.X_EC.linear() * d_C).normalized();
        const Vec3 org = cam.X_EC.translation();
        r.origins.insert(r.origins.end(), {float(org.x()), float(org.y()), float(org.z())});
        r.dirs.insert(r.dirs.end(), {float(dir.x()), float(dir.y()), float(dir.z())});
        r.zscale.push_back(float(1.0 / d_C.norm()));
        r.depth.push_back(label);
      }
  }
  return r;
}

// Median relative error of the camera z-depth that the sample's ground-truth
// occupancy renders on `grid` (density field 50 in occupied cells, 0
// elsewhere) against the depth labels of CurrentFrameRays.
double GroundTruthDepthError(const TrainingSample& s, const OccGridSpec& grid, const RenderConfig& rc) {
  const auto labels = DownsampleLabels(s.current.occupancy, grid);
  auto fields = torch::zeros({1 + kNumSemantic + 3, grid.nx, grid.ny, grid.nz});
  fields[0] = (labels != kFreeLabel).to(torch::kFloat) * 50.0;
  const LabelledRays rays = CurrentFrameRays(s);
  const int64_t n = rays.size();
  EXPECT_GT(n, 300);
  const RenderOutput r = RenderFields(fields, torch::tensor(rays.origins).view({n, 3}),
                                      torch::tensor(rays.dirs).view({n, 3}), rc, grid);
  const auto depth = torch::tensor(rays.depth);
  return ((r.range * torch::tensor(rays.zscale) - depth).abs() / depth).median().item<double>();
}

// Rendering the ground-truth occupancy of a synthetic sample (density field
// 50 in occupied voxels of the 1.6 m tiny grid, 0 elsewhere) along labelled
// pixels gives back their depth labels. With trilinear sampling it does not:
// the ground layer's density blends up to the layer-1 centre at 1.4 m, just
// under the cameras, and rays stop early (median relative error 0.26
// measured; 0.72 with sigma = d, before the code's activation).
TEST(RenderTest, GroundTruthOccupancyRendersTheDepthLabelsWithNearestSampling) {
  PreWorldConfig c = LoadPreWorldConfig(occloop::testing::SourceDir() + "/model/configs/tiny.yaml");
  ASSERT_EQ(c.render.sampling, FieldSampling::kNearest);
  const CameraRig rig = NuScenesRig().Scaled(c.image_width, c.image_height);
  const TrainingSample s = occloop::testing::MakeSyntheticSample(occloop::testing::TwoTestScenes()[0], rig, 0, 0, 0, "gt");
  const OccGridSpec grid = ModelGridSpec(c.volume);
  const double nearest_error = GroundTruthDepthError(s, grid, c.render);
  RenderConfig trilinear = c.render;
  trilinear.sampling = FieldSampling::kTrilinear;
  const double trilinear_error = GroundTruthDepthError(s, grid, trilinear);
  std::printf("median relative depth error: nearest %.3f, trilinear %.3f\n", nearest_error, trilinear_error);
  EXPECT_LT(nearest_error, 0.1);
  EXPECT_GT(trilinear_error, 0.2);
  // Nearest sampling returns the value of the voxel holding the point.
  auto f = torch::arange(static_cast<int64_t>(grid.num_voxels()), torch::kFloat).view({1, grid.nx, grid.ny, grid.nz});
  auto p = torch::tensor({grid.x_min_m + 3.3f * 1.6f, grid.y_min_m + 7.9f * 1.6f, grid.z_min_m + 2.05f * 1.6f}).view({1, 3});
  EXPECT_EQ(SampleFields(f, p, grid, FieldSampling::kNearest)[0][0].item<float>(), static_cast<float>(grid.Index(3, 7, 2)));
}

TEST(LossTest, TransmittanceEntropyMatchesHandValue) {
  // H(T) = -(T ln T + (1 - T) ln(1 - T)); T = 1 is clamped to 1 - 1e-6.
  // (ln 2 + H(1 - 1e-6) + H(0.1)) / 3.
  auto T = torch::tensor({0.5, 1.0, 0.1}, torch::kFloat64);
  EXPECT_NEAR(TransmittanceEntropyLoss(T).item<double>(), 0.339414989820, 1e-10);
}

TEST(LossTest, LssDepthLossMatchesHandValue) {
  // Three feature pixels of one camera, 3 bins. Pixel 0 (bin 0):
  // -ln 0.5 - 2 ln 0.75; pixel 1 (bin 1): -2 ln 0.9 - ln 0.8; pixel 2 has no
  // label. Mean over the two labelled pixels.
  auto probs = torch::tensor({0.5, 0.1, 0.3, 0.25, 0.8, 0.3, 0.25, 0.1, 0.4}, torch::kFloat64).view({1, 3, 1, 3});
  auto bins = torch::tensor({0, 1, -1}, torch::kInt64).view({1, 1, 3});
  EXPECT_NEAR(LssDepthLoss(probs, bins).item<double>(), 0.851187954047, 1e-10);
  auto none = torch::full({1, 1, 3}, -1, torch::kInt64);
  EXPECT_EQ(LssDepthLoss(probs, none).item<double>(), 0.0);
}

TEST(LssDepthBinsTest, NearestLabelledDepthOfEachFeaturePixel) {
  // 4 x 2 label images, a 2 x 1 feature map: feature pixel u covers label
  // columns 2u, 2u + 1. Bins of 0.5 m from 1 m (88 bins to 45 m).
  const CameraRig rig = NuScenesRig().Scaled(4, 2);
  TrainingFrame f;
  f.views.resize(rig.cameras.size());
  for (auto& v : f.views) v.depth_m.assign(8, 0.0f);
  f.views[0].depth_m = {3.0f, 0.0f, 10.0f, 12.0f, 2.6f, 5.0f, 0.0f, 11.0f};
  f.views[1].depth_m = {50.0f, 0.0f, 0.0f, 0.9f, 0.0f, 0.0f, 0.0f, 0.0f};
  const ViewTransformerConfig view;
  const auto bins = LssDepthBins(f, rig, 1, 2, view);
  ASSERT_EQ(bins.sizes(), (std::vector<int64_t>{static_cast<int64_t>(rig.cameras.size()), 1, 2}));
  EXPECT_EQ(bins[0][0][0].item<int64_t>(), 3);   // min(3.0, 2.6, 5.0) = 2.6 -> floor(1.6 / 0.5)
  EXPECT_EQ(bins[0][0][1].item<int64_t>(), 18);  // min(10, 12, 11) = 10 -> floor(9 / 0.5)
  EXPECT_EQ(bins[1][0][0].item<int64_t>(), -1);  // 50 m: beyond the last bin
  EXPECT_EQ(bins[1][0][1].item<int64_t>(), -1);  // 0.9 m: before the first
  EXPECT_EQ(bins[2][0][0].item<int64_t>(), -1);  // no label
}

TEST(VolumeRenderingTest, AFreshDensityFieldHasTheOpacityAlphaInit) {
  // d = 0 -> sigma * voxel = softplus(log(a / (1 - a))) = -log(1 - a): one
  // voxel length of it lets 1 - a through (the code's alpha_init).
  RenderConfig rc;
  OccGridSpec g;
  g.voxel_size_m = 1.6;
  auto sigma = DensityToSigma(torch::tensor({0.0, 13.815509557963773, 8.5}, torch::kFloat64), rc, g);
  EXPECT_NEAR(1 - std::exp(-sigma[0].item<double>() * 1.6), rc.alpha_init, 1e-15);
  EXPECT_NEAR(sigma[1].item<double>() * 1.6, std::log(2.0), 1e-12);             // d = -shift: softplus(0)
  EXPECT_NEAR(sigma[2].item<double>() * 1.6, std::log1p(std::exp(8.5 - 13.815509557963773)), 1e-12);  // tau
}

TEST(LossTest, DistortionMatchesHandValue) {
  // Ray a: w = [0.5, 0, 0.5] at t = [1, 2, 3], delta 1:
  //   pairs 2 * 0.5 * 0.5 * |1 - 3| = 1, own intervals (0.25 + 0.25) / 3 -> 1 + 1/6.
  // Ray b: all weight in one interval: 1 / 3. Mean: (7/6 + 1/3) / 2 = 0.75.
  auto w = torch::tensor({0.5, 0.0, 0.5, 0.0, 1.0, 0.0}, torch::kFloat64).view({2, 3});
  auto t = torch::tensor({1.0, 2.0, 3.0}, torch::kFloat64);
  EXPECT_NEAR(DistortionLoss(w, t, torch::ones({3}, torch::kFloat64)).item<double>(), 0.75, 1e-12);
  // The O(M) form equals the double sum on random weights.
  auto r = torch::rand({4, 7}, torch::kFloat64);
  auto ts = torch::arange(7, torch::kFloat64) * 0.3 + 0.5;
  auto pair = (r.unsqueeze(2) * r.unsqueeze(1) * (ts.view({1, 7, 1}) - ts.view({1, 1, 7})).abs()).sum({1, 2});
  auto brute = (pair + 0.3 / 3.0 * r.pow(2).sum(1)).mean();
  EXPECT_NEAR(DistortionLoss(r, ts, torch::full({7}, 0.3, torch::kFloat64)).item<double>(), brute.item<double>(), 1e-12);
}

// Two voxels, two classes: voxel a p = [0.25, 0.75], label 1; voxel b p = [0.5, 0.5], label 0.
torch::Tensor TwoVoxelLogits() {
  auto l = torch::zeros({1, 2, 1, 1, 2}, torch::kFloat64);
  l[0][1][0][0][0] = std::log(3.0);
  return l;
}
torch::Tensor TwoVoxelTarget() { return torch::tensor({1, 0}, torch::kInt64).view({1, 1, 1, 2}); }

TEST(LossTest, FocalMatchesHandValue) {
  // mmcv's sigmoid focal loss, channel weights [1, 2] by channel, both voxels
  // at distance weight 2 (a 1 x 1 grid's cell is its own corner):
  //   a (label 1, logits [0, ln 3]): ch 0 negative 0.75 * 0.5^2 * ln 2, ch 1 positive 2 * 0.25 * 0.25^2 * -ln 0.75;
  //   b (label 0, logits [0, 0]):    ch 0 positive 0.25 * 0.5^2 * ln 2, ch 1 negative 2 * 0.75 * 0.5^2 * ln 2;
  //   100 * mean over voxels of 2 * (sum over channels) = 44.220705261.
  auto w = torch::tensor({1.0, 2.0}, torch::kFloat64);
  EXPECT_NEAR(FocalLoss(TwoVoxelLogits(), TwoVoxelTarget(), w, 2.0, 0.25, 100.0).item<double>(), 44.220705261, 1e-7);
  // The distance weights: 1 at the centre cell, 2 at a corner, 1 + r / r_max between (the authors' 200 x 200).
  auto d = FocalDistanceWeights(200, 200);
  EXPECT_NEAR(d[100][100].item<double>(), 1.0, 1e-12);
  EXPECT_NEAR(d[0][0].item<double>(), 2.0, 1e-12);
  EXPECT_NEAR(d[100][0].item<double>(), 1.0 + 100.0 / std::sqrt(20000.0), 1e-12);
  // A free voxel (label = the free channel, weight 0) is a negative on every other channel.
  auto free_logits = torch::zeros({1, 2, 1, 1, 1}, torch::kFloat64);
  auto free_target = torch::ones({1, 1, 1, 1}, torch::kInt64);
  auto wf = torch::tensor({1.0, 0.0}, torch::kFloat64);
  EXPECT_NEAR(FocalLoss(free_logits, free_target, wf, 2.0, 0.25, 100.0).item<double>(),
              100.0 * 2.0 * 0.75 * 0.25 * std::log(2.0), 1e-9);
}

TEST(LossTest, SemScalMatchesHandValue) {
  // class 0: precision 2/3, recall 1/2, specificity 3/4; class 1: 0.6, 0.75, 0.5.
  EXPECT_NEAR(SemScalLoss(TwoVoxelLogits(), TwoVoxelTarget()).item<double>(), 1.438974619, 1e-8);
}

TEST(LossTest, GeoScalMatchesHandValue) {
  // empty = class 0: precision 0.6, recall 0.75, specificity 0.5.
  EXPECT_NEAR(GeoScalLoss(TwoVoxelLogits(), TwoVoxelTarget(), 0).item<double>(), 1.491654877, 1e-8);
}

TEST(LossTest, TrajectoryL2MatchesHandValue) {
  auto p = torch::tensor({{3.0, 4.0}, {0.0, 0.0}}, torch::kFloat64).view({1, 2, 2});
  auto g = torch::tensor({{0.0, 0.0}, {0.0, 1.0}}, torch::kFloat64).view({1, 2, 2});
  // The authors': squared error summed over x, y, mean over the steps: (25 + 1) / 2.
  EXPECT_NEAR(TrajectoryL2Loss(p, g).item<double>(), 13.0, 1e-9);
}

TEST(LossTest, ClassWeightsAreInverseLogFrequency) {
  auto w = ClassWeightsFromCounts({std::exp(1.0), 100.0, 0.0});
  EXPECT_NEAR(w[0], 1.0 / std::log(std::exp(1.0) + 0.001), 1e-6);
  EXPECT_NEAR(w[1], 1.0 / std::log(100.001), 1e-6);
  EXPECT_NEAR(w[2], 1.0 / std::log(2.001), 1e-6);  // absent class: finite
  EXPECT_THROW(ClassWeightsFromCounts({-1.0}), std::invalid_argument);
}

// Lovász extension of the Jaccard set loss by brute force: for a submodular
// set function f (f(empty) = 0) the extension at m is the maximum over all
// orderings pi of sum_i m_pi(i) (f(S_i) - f(S_{i-1})).
double BruteForceLovasz(const std::vector<std::vector<double>>& probs, const std::vector<int>& labels, int ignore) {
  std::vector<int> keep;
  for (size_t i = 0; i < labels.size(); ++i)
    if (labels[i] != ignore) keep.push_back(static_cast<int>(i));
  const int K = static_cast<int>(probs[0].size());
  double total = 0;
  int classes = 0;
  for (int c = 0; c < K; ++c) {
    std::vector<int> fg;
    for (int i : keep) fg.push_back(labels[i] == c);
    if (std::accumulate(fg.begin(), fg.end(), 0) == 0) continue;
    ++classes;
    const int n = static_cast<int>(keep.size());
    std::vector<double> m(n);
    for (int q = 0; q < n; ++q) m[q] = std::abs(fg[q] - probs[keep[q]][c]);
    auto f = [&](const std::vector<int>& set) {  // |S| / |F u S|
      int s = 0, uni = 0;
      for (int q = 0; q < n; ++q) {
        s += set[q];
        uni += (set[q] || fg[q]);
      }
      return uni ? static_cast<double>(s) / uni : 0.0;
    };
    std::vector<int> perm(n);
    std::iota(perm.begin(), perm.end(), 0);
    double best = -1e9;
    do {
      std::vector<int> set(n, 0);
      double v = 0, prev = 0;
      for (int q = 0; q < n; ++q) {
        set[perm[q]] = 1;
        const double cur = f(set);
        v += m[perm[q]] * (cur - prev);
        prev = cur;
      }
      best = std::max(best, v);
    } while (std::next_permutation(perm.begin(), perm.end()));
    total += best;
  }
  return total / classes;
}

TEST(LossTest, LovaszSoftmaxMatchesBruteForce) {
  torch::manual_seed(11);
  const int P = 7, K = 3;
  auto probs = torch::softmax(torch::randn({P, K}, torch::kFloat64) * 2, 1);
  const std::vector<int> labels = {0, 2, 2, 1, 0, 2, 1};
  std::vector<std::vector<double>> pv(P, std::vector<double>(K));
  for (int i = 0; i < P; ++i)
    for (int c = 0; c < K; ++c) pv[i][c] = probs[i][c].item<double>();
  auto lab = torch::tensor(std::vector<int64_t>(labels.begin(), labels.end()));
  // [B, K, P] layout; no ignored label, then class 2 ignored (as free is).
  auto p3 = probs.t().unsqueeze(0);
  EXPECT_NEAR(LovaszSoftmax(p3, lab.unsqueeze(0), 99).item<double>(), BruteForceLovasz(pv, labels, 99), 1e-10);
  EXPECT_NEAR(LovaszSoftmax(p3, lab.unsqueeze(0), 2).item<double>(), BruteForceLovasz(pv, labels, 2), 1e-10);
}

// ---------------------------------------------------------------- LSS lift

TEST(LssLiftTest, FeatureFromAPixelWithKnownDepthLandsInTheRightVoxel) {
  // One camera looking along ego +x from (1.5, 0, 1.5); 32 x 16 image,
  // f = 16 px, principal point at the centre; feature stride 8 (4 x 2).
  CameraSpec cam;
  cam.name = "CAM_TEST";
  cam.intrinsics = {16.0, 16.0, 15.5, 7.5, 32, 16};
  cam.X_EC.linear() = CameraRotationInEgo(0.0);
  cam.X_EC.translation() = Vec3(1.5, 0.0, 1.5);
  ViewTransformerConfig view;  // bins 1 m + 0.5 m * d
  VolumeConfig vc;             // 50 x 50 x 4 at 1.6 m
  const OccGridSpec grid = ModelGridSpec(vc);
  LiftGeometry geo = ComputeLiftGeometry({cam}, 32, 16, 4, 2, view, grid);
  // Feature pixel (u = 2, v = 0) is image pixel (19.5, 3.5); bin 18 is z = 10 m:
  // p_C = (2.5, -2.5, 10) -> p_E = (11.5, -2.5, 4.0) -> voxel (32, 23, 3).
  const int D = view.num_bins();
  auto depth = torch::zeros({1, 1, D, 2, 4});
  depth[0][0][18][0][2] = 1.0;
  auto ctx = torch::zeros({1, 1, 2, 2, 4});
  ctx[0][0][0][0][2] = 7.0;
  ctx[0][0][1][0][2] = -3.0;
  ctx[0][0][0][1][1] = 100.0;  // another pixel, zero depth probability
  auto vol = LiftToVolume(depth, ctx, geo, grid);
  ASSERT_EQ(vol.sizes(), torch::IntArrayRef({1, 2, 50, 50, 4}));
  EXPECT_FLOAT_EQ(vol[0][0][32][23][3].item<float>(), 7.0f);
  EXPECT_FLOAT_EQ(vol[0][1][32][23][3].item<float>(), -3.0f);
  EXPECT_FLOAT_EQ(vol.abs().sum().item<float>(), 10.0f);
}

TEST(AlignVolumeTest, ShiftsByEgoMotion) {
  // The previous keyframe was 1.6 m behind: X_PQ translates by +1.6 m in x,
  // so voxel i of the current grid reads voxel i + 1 of the previous one.
  VolumeConfig vc;
  const OccGridSpec grid = ModelGridSpec(vc);
  auto prev = torch::zeros({1, 1, 50, 50, 4});
  prev[0][0][30][20][1] = 5.0;
  auto X = torch::eye(4).unsqueeze(0);
  X[0][0][3] = 1.6;
  auto cur = AlignVolume(prev, X, grid);
  EXPECT_NEAR(cur[0][0][29][20][1].item<float>(), 5.0f, 1e-5);
  EXPECT_NEAR(cur.sum().item<float>(), 5.0f, 1e-4);
}

// small's output grid (0.8 m in x, y, Occ3D's 0.4 m height layers; channel-
// to-height heads): rendering the ground-truth occupancy on it with the
// paper's trilinear sampling gives back the depth labels.
TEST(RenderTest, GroundTruthOccupancyRendersTheDepthLabelsOnTheChannelToHeightGrid) {
  const PreWorldConfig small = LoadPreWorldConfig(ConfigPath("small"));
  ASSERT_TRUE(small.ChannelToHeight());
  ASSERT_EQ(small.render.sampling, FieldSampling::kTrilinear);
  const OccGridSpec grid = OutputGridSpec(small);
  EXPECT_DOUBLE_EQ(grid.voxel_size_m, 0.8);
  EXPECT_DOUBLE_EQ(grid.dz_m(), 0.4);
  const PreWorldConfig tiny = LoadPreWorldConfig(ConfigPath("tiny"));
  const CameraRig rig = NuScenesRig().Scaled(tiny.image_width, tiny.image_height);
  const TrainingSample s = occloop::testing::MakeSyntheticSample(occloop::testing::TwoTestScenes()[0], rig, 0, 0, 0, "gt");
  const double error = GroundTruthDepthError(s, grid, small.render);
  std::printf("median relative depth error on %dx%dx%d, trilinear: %.3f\n", grid.nx, grid.ny, grid.nz, error);
  EXPECT_LT(error, 0.1);
  // Trilinear sampling at a voxel centre returns that voxel's value (x, y
  // and z edges differ).
  auto f = torch::arange(static_cast<int64_t>(grid.num_voxels()), torch::kFloat).view({1, grid.nx, grid.ny, grid.nz});
  double cx, cy, cz;
  grid.VoxelCenter(31, 62, 9, &cx, &cy, &cz);
  auto p = torch::tensor({float(cx), float(cy), float(cz)}).view({1, 3});
  EXPECT_FLOAT_EQ(SampleFields(f, p, grid, FieldSampling::kTrilinear)[0][0].item<float>(),
                  static_cast<float>(grid.Index(31, 62, 9)));
}

// FlashOcc's channel-to-height: output channel k * nz + z of the last BEV
// conv is head output k at height z, and every BEV cell of the upsampled grid
// carries it.
TEST(ChannelToHeightTest, LastConvChannelsUnfoldIntoHeightTimesOutputs) {
  torch::NoGradGuard no_grad;
  const OccGridSpec out = CoarserGrid(Occ3dGrid(), 20, 20, 8);
  BevHeightHead head(4 * 2, 6, 5, 3, out);
  head->eval();
  auto last = std::dynamic_pointer_cast<torch::nn::Conv2dImpl>(head->post->children().back());
  ASSERT_TRUE(last);
  last->weight.zero_();
  last->bias.copy_(torch::arange(3 * 8, torch::kFloat));
  auto y = head->forward(torch::randn({2, 4, 10, 10, 2}));
  ASSERT_EQ(y.sizes(), torch::IntArrayRef({2, 3, 20, 20, 8}));
  for (int k = 0; k < 3; ++k)
    for (int z = 0; z < 8; ++z) {
      EXPECT_EQ(y[1][k][7][13][z].item<float>(), static_cast<float>(k * 8 + z)) << k << " " << z;
      EXPECT_EQ(y[0][k][0][19][z].item<float>(), static_cast<float>(k * 8 + z)) << k << " " << z;
    }
}

TEST(ChannelToHeightTest, SmallPredictsOnTheOutputGridAndTrainsThroughIt) {
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath("small"));
  torch::manual_seed(0);
  PreWorldNet net(c);
  EXPECT_EQ(net->out_grid.nx, 100);
  EXPECT_EQ(net->out_grid.nz, 16);
  auto vol = torch::randn({1, c.volume.channels, c.volume.nx, c.volume.ny, c.volume.nz});
  EXPECT_EQ(net->OccupancyLogits(vol).sizes(), torch::IntArrayRef({1, kNumOcc3dClasses, 100, 100, 16}));
  auto fields = net->Fields(vol);
  EXPECT_EQ(fields.sizes(), torch::IntArrayRef({1, kNumFields, 100, 100, 16}));
  EXPECT_GE(fields.select(1, 0).min().item<float>(), 0.0f);  // softplus density
  // Labels on the output grid come back to the Occ3D grid cell by cell.
  auto labels = torch::randint(0, kNumOcc3dClasses, {100, 100, 16}, torch::kInt64);
  const auto up = UpsampleLabels(labels, net->out_grid);
  ASSERT_EQ(up.size(), Occ3dGrid().num_voxels());
  EXPECT_EQ(up[Occ3dGrid().Index(61, 60, 5)], labels[30][30][5].item<int64_t>());
  EXPECT_EQ(up[Occ3dGrid().Index(199, 0, 15)], labels[99][0][15].item<int64_t>());
}

// Inference reads the labels off the head's height-major output: the same as
// the argmax of the logits, on the channel-to-height head (small) and on the
// per-voxel head (tiny), ties to the first class included.
TEST(OccupancyLabelsTest, EqualsTheArgmaxOfTheLogits) {
  for (const std::string name : {"small", "tiny"}) {
    PreWorldConfig c = LoadPreWorldConfig(ConfigPath(name));
    torch::manual_seed(3);
    PreWorldNet net(c);
    net->eval();
    torch::NoGradGuard no_grad;
    auto vol = torch::randn({1, c.volume.channels, c.volume.nx, c.volume.ny, c.volume.nz});
    const auto want = net->OccupancyLogits(vol)[0].argmax(0).to(torch::kUInt8);
    const auto got = net->OccupancyLabels(vol);
    ASSERT_EQ(got.sizes(), want.sizes()) << name;
    EXPECT_TRUE(torch::equal(got, want)) << name << ": " << got.ne(want).sum().item<int64_t>() << " labels differ";
    EXPECT_GT(std::get<0>(at::_unique(want)).numel(), 1) << name;  // not a constant answer
  }
  // Ties: a zero volume through zeroed weights gives equal logits everywhere: class 0, as torch::argmax.
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath("small"));
  PreWorldNet net(c);
  net->eval();
  torch::NoGradGuard no_grad;
  for (auto& p : net->occ_bev->parameters()) p.zero_();
  auto vol = torch::zeros({1, c.volume.channels, c.volume.nx, c.volume.ny, c.volume.nz});
  EXPECT_EQ(net->OccupancyLabels(vol).max().item<int>(), 0);
  EXPECT_THROW(net->OccupancyLabels(torch::cat({vol, vol})), std::invalid_argument);
}

// occ_head.free_logit_margin: an object class is kept only when its logit is
// at least the margin above free's; checked against the rule written directly.
TEST(OccupancyLabelsTest, FreeLogitMarginKeepsAnObjectOnlyWhenItBeatsFreeByTheMargin) {
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath("small"));
  torch::manual_seed(5);
  PreWorldNet net(c);
  net->eval();
  torch::NoGradGuard no_grad;
  auto vol = torch::randn({1, c.volume.channels, c.volume.nx, c.volume.ny, c.volume.nz});
  const auto logits = net->OccupancyLogits(vol)[0];
  const auto object = logits.narrow(0, 0, kFreeLabel).max(0);
  int64_t previous_free = -1;
  for (const double margin : {0.0, 0.25, 1.0, -0.5}) {
    net->config.occ_head.free_logit_margin = margin;
    const auto keep = std::get<0>(object) >= logits[kFreeLabel] + margin;
    const auto want = torch::where(keep, std::get<1>(object), torch::full_like(std::get<1>(object), kFreeLabel))
                          .to(torch::kUInt8);
    const auto got = net->OccupancyLabels(vol);
    EXPECT_EQ(got.ne(want).sum().item<int64_t>(), 0) << "margin " << margin;
    EXPECT_TRUE(torch::equal(MarginArgmax(logits, margin).to(torch::kUInt8), want)) << "margin " << margin;
    const int64_t free = got.eq(kFreeLabel).sum().item<int64_t>();
    if (margin > 0) {
      EXPECT_GT(free, previous_free) << "margin " << margin;  // fewer obstacles
    }
    if (margin >= 0) previous_free = free;
  }
}

// The authors' detector lifts the history keyframe without gradients: the
// training loss reaches the current keyframe's pixels only.
TEST(EncodeVolumeTest, HistoryKeyframeIsLiftedWithoutGradients) {
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath("tiny"));
  ASSERT_EQ(c.history_frames, 1);
  torch::manual_seed(0);
  PreWorldNet net(c);
  net->train();
  net->SetRig(NuScenesRig().Scaled(c.image_width, c.image_height).cameras);
  auto images = torch::rand({1, 2, c.num_cameras, 3, c.image_height, c.image_width}).requires_grad_(true);
  auto X = torch::eye(4).view({1, 1, 4, 4});
  net->EncodeVolume(images, X).pow(2).sum().backward();
  auto g = images.grad();
  EXPECT_GT(g.select(1, 0).abs().sum().item<double>(), 0.0);
  EXPECT_EQ(g.select(1, 1).abs().sum().item<double>(), 0.0);
}

// The authors' volume encoder (CustomResNet3D + LSSFPN3D): shapes and the
// parameter count of a small instance, counted by hand.
TEST(ResNet3dEncoderTest, StagesFpnAndFinalConvHaveTheAuthorsStructure) {
  Encoder3dConfig c;
  c.kind = "resnet3d";
  c.channels = {4, 8};
  c.blocks = {1, 2};
  c.strides = {1, 2};
  c.final_kernel = 3;
  ResNet3dEncoder enc(16, 8, c);
  // stage 0: block 16 -> 4 with projection: 1728 + 8 + 432 + 8 + 1728 + 8 = 3912;
  // stage 1: block 4 -> 8 (stride 2, projection) 864 + 16 + 1728 + 16 + 864 + 16 = 3504, block 8 -> 8 3488;
  // fuse 1x1x1 (4 + 8) -> 8 + BN: 112; final 3x3x3 8 -> 8 + bias: 1736.
  EXPECT_EQ(CountParameters(*enc), 3912 + 3504 + 3488 + 112 + 1736);
  auto y = enc->forward(torch::randn({1, 16, 8, 8, 4}));
  EXPECT_EQ(y.sizes(), torch::IntArrayRef({1, 8, 8, 8, 4}));
  EXPECT_GE(y.min().item<float>(), 0.0f);  // the final conv's ReLU
  PreWorldConfig paper = LoadPreWorldConfig(ConfigPath("paper"));
  EXPECT_EQ(paper.encoder3d.kind, "resnet3d");
  EXPECT_EQ(paper.encoder3d.blocks, (std::vector<int>{1, 2, 4}));
}

// ----------------------------------------------------------------- configs

TEST(ConfigTest, ShippedConfigsLoadAndRoundTrip) {
  for (const char* name : {"tiny", "small", "paper"}) {
    PreWorldConfig c = LoadPreWorldConfig(ConfigPath(name));
    EXPECT_EQ(c.name, name);
    const std::string yaml = PreWorldConfigToYaml(c);
    EXPECT_EQ(PreWorldConfigToYaml(ParsePreWorldConfig(yaml, "roundtrip")), yaml);
  }
}

TEST(ConfigTest, BadKeysAreInputErrorsNamingTheKey) {
  std::string text = ReadFileToString(ConfigPath("tiny"));
  try {
    ParsePreWorldConfig(text + "\nbogus_key: 1\n", "x.yaml");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bogus_key"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("x.yaml"), std::string::npos) << e.what();
  }
  std::string bad = text;
  bad.replace(bad.find("nx: 50"), 6, "nx: 33");
  EXPECT_THROW(ParsePreWorldConfig(bad, "x.yaml"), InputError);
  // An output grid must divide Occ3D's and refine the volume's.
  for (const char* output : {"output: {nx: 30, ny: 30, nz: 16}", "output: {nx: 100, ny: 100, nz: 6}",
                             "output: {nx: 100, ny: 50, nz: 16}"}) {
    try {
      ParsePreWorldConfig(text + "\n" + output + "\n", "x.yaml");
      ADD_FAILURE() << "expected an InputError for " << output;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("output"), std::string::npos) << e.what();
    }
  }
}

TEST(ConfigTest, CurriculumFollowsTheAuthors) {
  // The authors' rule on mmcv's 0-based runner.epoch e: pre-train e <= 2 ? 2 : min(e - 1, 6),
  // fine-tune e <= 4 ? 2 : min((e - 3) / 2 + 1, 6); ForecastStepsForEpoch takes e + 1.
  const std::vector<int> pre = {2, 2, 2, 2, 3, 4, 5, 6, 6};
  for (int e = 1; e <= 9; ++e) EXPECT_EQ(ForecastStepsForEpoch(TrainStage::kPretrain, e), pre[e - 1]) << e;
  const std::vector<int> fine = {2, 2, 2, 2, 2, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 6, 6, 6};
  for (int e = 1; e <= 18; ++e) EXPECT_EQ(ForecastStepsForEpoch(TrainStage::kFinetune, e), fine[e - 1]) << e;
}

// An ablation config differs from small in the one setting its header names.
TEST(ConfigTest, SmallNoEgoIsSmallWithoutTheEgoState) {
  PreWorldConfig noego = LoadPreWorldConfig(ConfigPath("small-noego"));
  const PreWorldConfig small = LoadPreWorldConfig(ConfigPath("small"));
  EXPECT_FALSE(noego.forecast.use_ego_state);
  EXPECT_TRUE(small.forecast.use_ego_state);
  noego.forecast.use_ego_state = true;
  noego.name = small.name;
  EXPECT_EQ(PreWorldConfigToYaml(noego), PreWorldConfigToYaml(small));
}

TEST(ConfigTest, SmallEgoDropIsSmallWithEgoMotionDropout) {
  PreWorldConfig drop = LoadPreWorldConfig(ConfigPath("small-egodrop"));
  const PreWorldConfig small = LoadPreWorldConfig(ConfigPath("small"));
  EXPECT_EQ(drop.train.ego_state_dropout, 0.5);
  EXPECT_EQ(small.train.ego_state_dropout, 0.0);
  drop.train.ego_state_dropout = 0.0;
  drop.name = small.name;
  EXPECT_EQ(PreWorldConfigToYaml(drop), PreWorldConfigToYaml(small));
}

TEST(ConfigTest, SmallCvPriorIsSmallWithTheConstantVelocityPriorTrainingItsTrajectoryAlone) {
  PreWorldConfig cv = LoadPreWorldConfig(ConfigPath("small-cvprior"));
  const PreWorldConfig small = LoadPreWorldConfig(ConfigPath("small"));
  EXPECT_EQ(cv.trajectory.prior, "constant-velocity");
  EXPECT_EQ(small.trajectory.prior, "none");
  EXPECT_EQ(cv.train.trainable, "trajectory");
  EXPECT_TRUE(cv.train.reset_trajectory_output);
  cv.trajectory.prior = small.trajectory.prior;
  cv.train.trainable = small.train.trainable;
  cv.train.reset_trajectory_output = small.train.reset_trajectory_output;
  cv.train.lr = small.train.lr;
  cv.train.finetune_epochs = small.train.finetune_epochs;
  cv.name = small.name;
  EXPECT_EQ(PreWorldConfigToYaml(cv), PreWorldConfigToYaml(small));
}

TEST(ConfigTest, TrajectoryPriorAndTrainableAreValidated) {
  const std::string text = ReadFileToString(ConfigPath("tiny"));
  auto expect_error = [&](const std::string& edited, const std::string& key) {
    try {
      ParsePreWorldConfig(edited, "x.yaml");
      ADD_FAILURE() << "expected an InputError naming " << key;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  std::string prior = text;
  prior.replace(prior.find("trajectory:\n"), 12, "trajectory:\n  prior: ctrv\n");
  expect_error(prior, "trajectory.prior");
  auto in_train = [&](const std::string& keys) {
    std::string t = text;
    return t.replace(t.find("\ntrain:\n"), 8, "\ntrain:\n" + keys);
  };
  expect_error(in_train("  trainable: heads\n"), "train.trainable");
  expect_error(in_train("  trainable: trajectory\n") + "\nloss:\n  trajectory: 0\n", "loss.trajectory > 0");
}

// train.ego_state_dropout: a fixed draw per (seed, epoch, sample) at the
// configured rate; zeroing keeps the route command.
TEST(ConfigTest, EgoStateDropoutDrawsPerSampleAtItsRateAndKeepsTheCommand) {
  int dropped = 0;
  for (size_t i = 0; i < 20000; ++i) dropped += DropsEgoMotion(0.3, 0, 1, i);
  EXPECT_NEAR(dropped / 20000.0, 0.3, 0.015);  // binomial sd 0.0032
  int same = 0, other_epoch = 0;
  for (size_t i = 0; i < 2000; ++i) {
    same += DropsEgoMotion(0.5, 7, 2, i) == DropsEgoMotion(0.5, 7, 2, i);
    other_epoch += DropsEgoMotion(0.5, 7, 2, i) != DropsEgoMotion(0.5, 7, 3, i);
  }
  EXPECT_EQ(same, 2000);
  EXPECT_GT(other_epoch, 800);  // a new draw each epoch (about half differ)
  for (size_t i = 0; i < 100; ++i) {
    EXPECT_FALSE(DropsEgoMotion(0.0, 0, 1, i));
    EXPECT_TRUE(DropsEgoMotion(1.0, 0, 1, i));
  }
  EgoStateVector ego = MakeEgoState({{5.0, 0.1, 0.02}, {6.0, 0.2, 0.03}}, RouteCommand::kLeft);
  const EgoStateVector before = ego;
  ZeroEgoMotion(&ego);
  for (int k = 0; k < 18; ++k) EXPECT_EQ(ego[k], 0.0f) << k;
  for (int k = 18; k < kEgoStateDim; ++k) EXPECT_EQ(ego[k], before[k]) << k;
  EXPECT_EQ(ego[18] + ego[19] + ego[20], 1.0f);  // the one-hot command
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath("tiny"));
  c.train.ego_state_dropout = 1.5;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
}

TEST(ConfigTest, StretchedCurriculumLaysTheAuthorsScheduleOverFewerEpochs) {
  // Fine-tuning in 4 epochs runs the authors' epochs 1, 7, 12, 18 (0-based 0, 6, 11, 17): 2, 2, 5, 6 steps.
  const std::vector<int> fine4 = {2, 2, 5, 6};
  for (int e = 1; e <= 4; ++e) EXPECT_EQ(CurriculumSteps("stretched", TrainStage::kFinetune, e, 4), fine4[e - 1]) << e;
  // Pre-training in 3 epochs: the authors' 1, 5, 9: 2, 3, 6 steps; one epoch: the first.
  const std::vector<int> pre3 = {2, 3, 6};
  for (int e = 1; e <= 3; ++e) EXPECT_EQ(CurriculumSteps("stretched", TrainStage::kPretrain, e, 3), pre3[e - 1]) << e;
  EXPECT_EQ(CurriculumSteps("stretched", TrainStage::kPretrain, 1, 1), 2);
  // Over the authors' own epoch counts it is their schedule; "authors" ignores the total.
  for (int e = 1; e <= 18; ++e) {
    EXPECT_EQ(CurriculumSteps("stretched", TrainStage::kFinetune, e, 18), ForecastStepsForEpoch(TrainStage::kFinetune, e));
    EXPECT_EQ(CurriculumSteps("authors", TrainStage::kFinetune, e, 4), ForecastStepsForEpoch(TrainStage::kFinetune, e));
  }
  EXPECT_THROW(CurriculumSteps("stretched", TrainStage::kFinetune, 5, 4), std::invalid_argument);
  EXPECT_THROW(CurriculumSteps("linear", TrainStage::kFinetune, 1, 4), std::invalid_argument);
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath("tiny"));
  c.train.curriculum = "linear";
  EXPECT_THROW(c.Validate(), std::invalid_argument);
}

TEST(ThreadsTest, SetIntraOpThreadsReachesTheBlas) {
  const int before = torch::get_num_threads();
  SetIntraOpThreads(1);
  EXPECT_EQ(torch::get_num_threads(), 1);
  if (BlasThreads() < 0) GTEST_SKIP() << "the loaded BLAS is not OpenBLAS (scripts/install-deps.sh installs it)";
  EXPECT_EQ(BlasThreads(), 1);
  SetIntraOpThreads(2);
  EXPECT_EQ(BlasThreads(), 2);
  EXPECT_EQ(torch::get_num_threads(), 2);
  SetIntraOpThreads(before);
  EXPECT_THROW(SetIntraOpThreads(0), std::invalid_argument);
}

// ------------------------------------------------------- observations etc.

Observation TinyObservation() {
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath("tiny"));
  CameraRig rig = NuScenesRig().Scaled(c.image_width, c.image_height);
  auto s = occloop::testing::MakeSyntheticSample(occloop::testing::TwoTestScenes()[0], rig, 0, 1, 0, "obs", false);
  return ObservationFromSample(s);
}

TEST(ObservationTest, BadShapesAndNaNAreStatuses) {
  Observation obs = TinyObservation();
  EXPECT_TRUE(ValidateObservation(obs, 1).ok());
  EXPECT_EQ(ValidateObservation(obs, 2).code(), StatusCode::kInvalidInput);
  Observation a = obs;
  a.frames[0].images.pop_back();
  EXPECT_EQ(ValidateObservation(a, 0).code(), StatusCode::kInvalidInput);
  Observation b = obs;
  b.frames[1].images[2].data.resize(10);
  EXPECT_EQ(ValidateObservation(b, 0).code(), StatusCode::kInvalidInput);
  Observation c = obs;
  c.frames[0].X_WE.translation().x() = std::nan("");
  EXPECT_EQ(ValidateObservation(c, 0).code(), StatusCode::kInvalidInput);
  Observation d = obs;
  d.ego_state[3] = std::nanf("");
  auto m = MakeUntrainedPreWorldModel(LoadPreWorldConfig(ConfigPath("tiny")));
  Prediction p;
  EXPECT_EQ(m->Predict(d, &p).code(), StatusCode::kInvalidInput);
}

TEST(ObservationTest, EgoStateLayout) {
  std::vector<EgoMotionSample> h = {{1, 0, 0}, {2, 0.5, 0.1}, {3, 0.0, 0.2}};
  EgoStateVector e = MakeEgoState(h, RouteCommand::kRight);
  EXPECT_FLOAT_EQ(e[0], 1.0f);   // missing history repeats the oldest
  EXPECT_FLOAT_EQ(e[6], 1.0f);
  EXPECT_FLOAT_EQ(e[9], 2.0f);
  EXPECT_FLOAT_EQ(e[12], 3.0f);
  EXPECT_FLOAT_EQ(e[14], 0.2f);
  EXPECT_FLOAT_EQ(e[15], 2.0f);   // (3 - 2) / 0.5
  EXPECT_FLOAT_EQ(e[16], -1.0f);  // (0 - 0.5) / 0.5
  EXPECT_FLOAT_EQ(e[20], 1.0f);   // right
  EXPECT_FLOAT_EQ(e[18] + e[19], 0.0f);
}

// The prior's step is the velocity at t times 0.5 s; with the output layer
// zeroed the trajectory is the constant-velocity extrapolation exactly.
TEST(PreWorldModelTest, ConstantVelocityPriorWithAZeroedOutputDrivesTheVelocityAtT) {
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath("tiny"));
  c.trajectory.prior = "constant-velocity";
  SetIntraOpThreads(1);
  PreWorldNet net(c);
  net->ZeroTrajectoryOutput();
  Observation obs = TinyObservation();
  obs.ego_state[12] = 4.0f;   // vx at t
  obs.ego_state[13] = -1.0f;  // vy at t
  obs.ego_state[9] = 9.0f;    // vx at t - 0.5 s: not the prior's
  Prediction p;
  ASSERT_TRUE(PredictWithNet(*net, OccupancySource::kHead, obs, &p).ok());
  for (int k = 0; k < kHorizonWaypoints; ++k) {
    EXPECT_NEAR(p.trajectory.p_E[k].x(), 2.0 * (k + 1), 1e-6) << k;
    EXPECT_NEAR(p.trajectory.p_E[k].y(), -0.5 * (k + 1), 1e-6) << k;
  }
  const auto step = net->TrajectoryPriorStep(torch::tensor({0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 6, 2, 0, 0, 0, 0, 0, 1, 0},
                                                           torch::kFloat32).view({1, 21}));
  EXPECT_FLOAT_EQ(step[0][0].item<float>(), 3.0f);
  EXPECT_FLOAT_EQ(step[0][1].item<float>(), 1.0f);
  c.trajectory.prior = "none";
  PreWorldNet plain(c);
  EXPECT_EQ(plain->TrajectoryPriorStep(step).abs().sum().item<float>(), 0.0f);
}

// With fusion_out zeroed every forecast step is the identity: each horizon's
// labels are the current grid's (Copy&Paste), on the pose the trajectory reaches.
TEST(PreWorldModelTest, ZeroedForecastOutputForecastsTheCurrentGrid) {
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath("tiny"));
  SetIntraOpThreads(1);
  torch::manual_seed(5);
  PreWorldNet net(c);
  const Observation obs = TinyObservation();
  Prediction before, after;
  ASSERT_TRUE(PredictWithNet(*net, OccupancySource::kHead, obs, &before).ok());
  net->ZeroForecastOutput();
  ASSERT_TRUE(PredictWithNet(*net, OccupancySource::kHead, obs, &after).ok());
  EXPECT_EQ(after.occupancy.grids[0].labels, before.occupancy.grids[0].labels);
  EXPECT_NE(before.occupancy.grids[3].labels, before.occupancy.grids[0].labels);  // an untrained step changes it
  for (int h = 1; h <= 3; ++h) EXPECT_EQ(after.occupancy.grids[h].labels, after.occupancy.grids[0].labels) << h;
}

TEST(PreWorldModelTest, UntrainedModelPredictsFourHorizonsOnTheOcc3dGrid) {
  Observation obs = TinyObservation();
  obs.want_probabilities = true;
  auto m = MakeUntrainedPreWorldModel(LoadPreWorldConfig(ConfigPath("tiny")));
  Prediction p;
  Status st = m->Predict(obs, &p);
  ASSERT_TRUE(st.ok()) << st.ToString();
  ASSERT_EQ(p.occupancy.grids.size(), 4u);
  for (const auto& g : p.occupancy.grids) EXPECT_EQ(g.labels.size(), Occ3dGrid().num_voxels());
  ASSERT_EQ(p.probabilities.size(), 4u);
  const size_t V = Occ3dGrid().num_voxels();
  double sum = 0;
  for (int c = 0; c < kNumOcc3dClasses; ++c) sum += p.probabilities[0][c * V + 1234];
  EXPECT_NEAR(sum, 1.0, 1e-4);
  EXPECT_TRUE(p.trajectory.AllFinite());
  EXPECT_GT(p.latency_ms, 0.0);
}

// In the loop, keyframe k's history is keyframe k - 1: with the lift cache the
// second prediction lifts only its current keyframe and predicts what a
// prediction without the cache predicts.
TEST(LiftCacheTest, ConsecutiveKeyframesReuseTheHistoryVolumeAndPredictTheSame) {
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath("tiny"));
  SetIntraOpThreads(1);
  torch::manual_seed(3);
  PreWorldNet net(c);
  const CameraRig rig = NuScenesRig().Scaled(c.image_width, c.image_height);
  const occloop::testing::SyntheticScene scene = occloop::testing::TwoTestScenes()[0];
  const Observation first = ObservationFromSample(occloop::testing::MakeSyntheticSample(scene, rig, 1, 1, 0, "k1", false));
  const Observation second = ObservationFromSample(occloop::testing::MakeSyntheticSample(scene, rig, 2, 1, 0, "k2", false));
  LiftCache cache;
  Prediction a, b, plain;
  ASSERT_TRUE(PredictWithNet(*net, OccupancySource::kHead, first, &a, &cache).ok());
  EXPECT_EQ(cache.misses, 2);
  EXPECT_EQ(cache.hits, 0);
  ASSERT_TRUE(PredictWithNet(*net, OccupancySource::kHead, second, &b, &cache).ok());
  EXPECT_EQ(cache.misses, 3);  // only keyframe 2 was lifted
  EXPECT_EQ(cache.hits, 1);    // keyframe 1 came from the cache
  ASSERT_TRUE(PredictWithNet(*net, OccupancySource::kHead, second, &plain).ok());
  ASSERT_EQ(b.occupancy.grids.size(), plain.occupancy.grids.size());
  for (size_t h = 0; h < b.occupancy.grids.size(); ++h) {
    const auto& x = b.occupancy.grids[h].labels;
    const auto& y = plain.occupancy.grids[h].labels;
    ASSERT_EQ(x.size(), y.size());
    size_t differ = 0;
    for (size_t v = 0; v < x.size(); ++v) differ += x[v] != y[v];
    EXPECT_EQ(differ, 0u) << "horizon " << h;
  }
  for (int k = 0; k < kHorizonWaypoints; ++k) {
    EXPECT_NEAR(b.trajectory.p_E[k].x(), plain.trajectory.p_E[k].x(), 1e-5) << k;
    EXPECT_NEAR(b.trajectory.p_E[k].y(), plain.trajectory.p_E[k].y(), 1e-5) << k;
  }
}

TEST(CheckpointTest, SavedAndLoadedModelGivesIdenticalPredictions) {
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath("tiny"));
  c.train.threads = 1;
  Observation obs = TinyObservation();
  torch::manual_seed(5);
  PreWorldNet net(c);
  // Perturb weights and batch-norm statistics with one training-mode pass.
  {
    net->train();
    NetInputs in = BuildNetInputs(*net, obs);
    auto v = net->EncodeVolume(in.images, in.X_hist_cur);
    torch::optim::AdamW opt(net->parameters(), torch::optim::AdamWOptions(1e-2));
    auto loss = net->OccupancyLogits(v).pow(2).mean() + net->Fields(v).mean();
    loss.backward();
    opt.step();
    const std::string path = TempPath("ckpt");
    SaveCheckpoint(path, CheckpointMeta{c, "finetune", 1, 0, {}}, *net, &opt);
    Prediction a;
    SetIntraOpThreads(1);  // as the loaded model runs: torch and OpenBLAS (float sums depend on the split)
    ASSERT_TRUE(PredictWithNet(*net, OccupancySource::kHead, obs, &a).ok());
    auto loaded = LoadPreWorldModel(path, 1);
    Prediction b;
    ASSERT_TRUE(loaded->Predict(obs, &b).ok());
    ASSERT_EQ(a.occupancy.grids.size(), b.occupancy.grids.size());
    for (size_t h = 0; h < a.occupancy.grids.size(); ++h) EXPECT_EQ(a.occupancy.grids[h].labels, b.occupancy.grids[h].labels);
    for (int k = 0; k < kHorizonWaypoints; ++k) EXPECT_EQ(a.trajectory.p_E[k], b.trajectory.p_E[k]);
    CheckpointMeta meta = ReadCheckpointMeta(path);
    EXPECT_EQ(meta.stage, "finetune");
    EXPECT_EQ(meta.epoch, 1);
    EXPECT_EQ(PreWorldConfigToYaml(meta.config), PreWorldConfigToYaml(c));

    // `occloop checkpoint --set`: a rewritten margin predicts as the spec override does, weights untouched.
    PreWorldConfig changed = meta.config;
    SetInferenceSetting(&changed, "occ_head.free_logit_margin", "1.5");
    const std::string rewritten = TempPath("rewritten.ckpt");
    RewriteCheckpointConfig(path, changed, rewritten);
    EXPECT_TRUE(ReadCheckpointInfo(path).has_optimizer);
    const CheckpointInfo info = ReadCheckpointInfo(rewritten);
    EXPECT_FALSE(info.has_optimizer);
    EXPECT_EQ(info.stage, "finetune");
    EXPECT_EQ(info.epoch, 1);
    EXPECT_EQ(info.config.occ_head.free_logit_margin, 1.5);
    Prediction by_file, by_spec;
    ASSERT_TRUE(LoadPreWorldModel(rewritten, 1)->Predict(obs, &by_file).ok());
    ASSERT_TRUE(LoadPreWorldModel(path, 1, OccupancySource::kAuto, 1.5)->Predict(obs, &by_spec).ok());
    for (size_t h = 0; h < by_file.occupancy.grids.size(); ++h) {
      EXPECT_EQ(by_file.occupancy.grids[h].labels, by_spec.occupancy.grids[h].labels);
    }
    for (int k = 0; k < kHorizonWaypoints; ++k) EXPECT_EQ(by_file.trajectory.p_E[k], b.trajectory.p_E[k]);
    PreWorldConfig reshaped = meta.config;
    reshaped.occ_head.hidden1 += 1;  // shapes the weights: refused
    EXPECT_THROW(RewriteCheckpointConfig(path, reshaped, rewritten), InputError);
    EXPECT_THROW(SetInferenceSetting(&changed, "occ_head.hidden1", "4"), InputError);
    EXPECT_THROW(SetInferenceSetting(&changed, "occ_head.free_logit_margin", "inf"), InputError);
    std::remove(rewritten.c_str());
    std::remove(path.c_str());
  }
  EXPECT_THROW(LoadPreWorldModel(TempPath("missing")), InputError);
}

// A TorchScript module honouring model/README.md's contract: class 4 at the
// first model voxel, free elsewhere; trajectory x = 0.5 s * k * vx(t).
std::string WriteScriptModule() {
  torch::jit::Module m("TestWorldModel");
  m.register_attribute("history_frames", c10::IntType::get(), c10::IValue(int64_t{1}));
  m.define(R"JIT(
def forward(self, images: Tensor, intrinsics: Tensor, cam_to_ego: Tensor, ego_to_world: Tensor, ego_state: Tensor, command: Tensor):
    occ = torch.zeros([1, 4, 18, 50, 50, 4])
    occ[:, :, 17] = 1.0
    occ[0, 0, 4, 0, 0, 0] = 5.0
    traj = torch.zeros([1, 6, 2])
    traj[0, :, 0] = ego_state[0, 12] * 0.5 * torch.arange(1, 7)
    return occ, traj
)JIT");
  const std::string path = TempPath("script.pt");
  m.save(path);
  return path;
}

TEST(TorchScriptTest, LoadsAnExternalModuleWithTheDocumentedContract) {
  const std::string path = WriteScriptModule();
  auto m = LoadModel("torchscript:" + path);
  EXPECT_EQ(m->HistoryFrames(), 1);
  Observation obs = TinyObservation();
  obs.ego_state[12] = 4.0f;
  Prediction p;
  Status st = m->Predict(obs, &p);
  ASSERT_TRUE(st.ok()) << st.ToString();
  ASSERT_EQ(p.occupancy.grids.size(), 4u);
  const auto& g = p.occupancy.grids[0];
  EXPECT_EQ(g.at(0, 0, 0), 4);
  EXPECT_EQ(g.at(3, 3, 3), 4);  // one 4x4x4 block upsampled
  EXPECT_EQ(g.at(4, 0, 0), kFreeLabel);
  EXPECT_EQ(p.occupancy.grids[1].at(0, 0, 0), kFreeLabel);
  EXPECT_DOUBLE_EQ(p.trajectory.p_E[5].x(), 12.0);

  // copy-paste: the current grid at every horizon, the inner trajectory.
  auto cp = LoadModel("copy-paste:torchscript:" + path);
  Prediction q;
  ASSERT_TRUE(cp->Predict(obs, &q).ok());
  ASSERT_EQ(q.occupancy.grids.size(), 4u);
  for (int h = 1; h < 4; ++h) {
    EXPECT_EQ(q.occupancy.grids[h].labels, q.occupancy.grids[0].labels);
    EXPECT_DOUBLE_EQ(q.occupancy.grids[h].X_WE.x, q.occupancy.grids[0].X_WE.x);
    EXPECT_DOUBLE_EQ(q.occupancy.grids[h].t_s, q.occupancy.grids[0].t_s + h);
  }
  EXPECT_DOUBLE_EQ(q.trajectory.p_E[5].x(), 12.0);
  EXPECT_THROW(LoadModel("torchscript:" + TempPath("nope")), InputError);
  EXPECT_THROW(LoadModel("bogus:x"), InputError);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace occloop::model

namespace occloop::model {
namespace {
// ST-P3's command rule at and around its 2 m thresholds (ego frame, y left).
TEST(RouteCommandRule, TwoMetresLeftOrRight) {
  EXPECT_EQ(CommandFromLateralOffset(2.0), RouteCommand::kLeft);
  EXPECT_EQ(CommandFromLateralOffset(1.999), RouteCommand::kStraight);
  EXPECT_EQ(CommandFromLateralOffset(0.0), RouteCommand::kStraight);
  EXPECT_EQ(CommandFromLateralOffset(-1.999), RouteCommand::kStraight);
  EXPECT_EQ(CommandFromLateralOffset(-2.0), RouteCommand::kRight);
  EXPECT_EQ(CommandFromLateralOffset(-35.0), RouteCommand::kRight);
}
}  // namespace
}  // namespace occloop::model
