// Training end to end on the tiny config: overfitting a 2-sample synthetic
// dataset in both stages, eval mode against train mode after fine-tuning.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "core/camera_rig.h"
#include "metrics/occupancy.h"
#include "model/config.h"
#include "model/preworld_internal.h"
#include "model/preworld_model.h"
#include "model/preworld_net.h"
#include "model/trainer.h"
#include "model/world_model.h"
#include "fixtures/synthetic_sample.h"
#include "tests/test_util.h"

namespace occloop::model {
namespace {

using occloop::testing::MakeSyntheticSample;
using occloop::testing::TwoTestScenes;

PreWorldConfig TinyConfig() {
  PreWorldConfig c = LoadPreWorldConfig(occloop::testing::SourceDir() + "/model/configs/tiny.yaml");
  // One intra-op thread: libgomp's spinning workers cost more than they give
  // on a shared 2-core machine for tensors this small.
  c.train.threads = 1;
  return c;
}

const std::vector<TrainingSample>& TwoSamples() {
  static const std::vector<TrainingSample> samples = [] {
    const PreWorldConfig c = TinyConfig();
    CameraRig rig = NuScenesRig().Scaled(c.image_width, c.image_height);
    std::vector<TrainingSample> s;
    auto scenes = TwoTestScenes();
    for (size_t i = 0; i < scenes.size(); ++i) s.push_back(MakeSyntheticSample(scenes[i], rig, 0, 1, 6, "s" + std::to_string(i)));
    return s;
  }();
  return samples;
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("occloop_model_" + name + "_" + std::to_string(::getpid()))).string();
}

// Occupancy mIoU of the model's current-frame prediction on the samples,
// over the camera-visible voxels.
double Miou(WorldModel& m, const std::vector<TrainingSample>& samples) {
  OccupancyConfusion acc;
  for (const auto& s : samples) {
    Prediction p;
    Status st = m.Predict(ObservationFromSample(s), &p);
    EXPECT_TRUE(st.ok()) << st.ToString();
    acc.Add(p.occupancy.grids[0].labels, s.current.occupancy.labels,
            s.current.camera_mask.empty() ? nullptr : &s.current.camera_mask);
  }
  const auto iou = acc.ClassIoU();
  std::printf("IoU car %.3f driveable %.3f manmade %.3f vegetation %.3f, mIoU %.3f\n", iou[4], iou[11], iou[15],
              iou[16], acc.MeanIoU());
  return acc.MeanIoU();
}

// What pre-training alone renders on the samples' current keyframes (eval
// mode, step 0), over every 3rd labelled pixel: the median relative error of
// the rendered z-depth and the rendered semantics' pixel accuracy.
struct RenderScore {
  double depth_rel_error = 1.0, semantic_accuracy = 0.0;
};
RenderScore ScoreRendering(const std::string& checkpoint, const std::vector<TrainingSample>& samples) {
  torch::NoGradGuard no_grad;
  const CheckpointMeta meta = ReadCheckpointMeta(checkpoint);
  PreWorldNet net(meta.config);
  LoadCheckpointWeights(checkpoint, *net, nullptr);
  net->eval();
  std::vector<float> errors;
  int64_t correct = 0, labelled = 0;
  for (const auto& s : samples) {
    NetInputs in = BuildNetInputs(*net, ObservationFromSample(s));
    auto fields = net->Fields(net->EncodeVolume(in.images, in.X_hist_cur))[0];
    std::vector<float> o, d, z, depth;
    std::vector<int64_t> sem;
    for (size_t ci = 0; ci < s.rig.cameras.size(); ++ci) {
      const auto& cam = s.rig.cameras[ci];
      const auto& K = cam.intrinsics;
      for (int p = 0; p < K.width * K.height; p += 3) {
        const float label = s.current.views[ci].depth_m[p];
        if (!(label > 0)) continue;
        const int x = p % K.width, y = p / K.width;
        const Vec3 d_C((x - K.cx) / K.fx, (y - K.cy) / K.fy, 1.0);
        const Vec3 dir = (cam.X_EC.linear() * d_C).normalized();
        const Vec3 org = cam.X_EC.translation();
        o.insert(o.end(), {float(org.x()), float(org.y()), float(org.z())});
        d.insert(d.end(), {float(dir.x()), float(dir.y()), float(dir.z())});
        z.push_back(float(1.0 / d_C.norm()));
        depth.push_back(label);
        sem.push_back(s.current.views[ci].semantic[p]);
      }
    }
    const int64_t n = static_cast<int64_t>(depth.size());
    const RenderOutput r = RenderFields(fields, torch::tensor(o).view({n, 3}), torch::tensor(d).view({n, 3}),
                                        net->config.render, net->out_grid);
    auto rel = ((r.range * torch::tensor(z) - torch::tensor(depth)).abs() / torch::tensor(depth)).contiguous();
    errors.insert(errors.end(), rel.data_ptr<float>(), rel.data_ptr<float>() + n);
    auto labels = torch::tensor(sem);
    auto has = labels < kNumSemantic;
    correct += (r.semantic.argmax(1).eq(labels) & has).sum().item<int64_t>();
    labelled += has.sum().item<int64_t>();
  }
  RenderScore score;
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  score.depth_rel_error = errors[errors.size() / 2];
  score.semantic_accuracy = labelled ? static_cast<double>(correct) / labelled : 0.0;
  std::printf("rendered depth median relative error %.3f, semantic pixel accuracy %.3f\n", score.depth_rel_error,
              score.semantic_accuracy);
  return score;
}

struct OverfitRun {
  double first_loss = 0, last_loss = 0, miou = 0;
};

// Trains `stage` for `epochs` on the two samples (from `init` when given) and
// scores the current-frame occupancy of the resulting checkpoint in eval mode.
// `trajectory_prior` is TrajectoryConfig::prior.
OverfitRun Overfit(TrainStage stage, int epochs, const std::string& out, const std::string& init = "",
                   const std::string& trajectory_prior = "none") {
  PreWorldConfig c = TinyConfig();
  c.train.lr = 3e-3;
  c.trajectory.prior = trajectory_prior;
  InMemorySampleSource src(TwoSamples());
  TrainOptions o;
  o.stage = stage;
  o.out_path = out;
  o.init_path = init;
  o.epochs = epochs;
  o.progress = false;
  o.on_epoch = [](const EpochStats& e) {
    if (e.epoch % 20 == 0 || e.epoch == 1) {
      std::printf("epoch %d steps %d loss %.4f samples/s %.2f\n", e.epoch, e.forecast_steps, e.loss, e.samples_per_s);
      std::fflush(stdout);
    }
  };
  const TrainResult r = Train(c, o, src, nullptr);
  EXPECT_EQ(r.epochs.size(), static_cast<size_t>(epochs));
  OverfitRun run;
  run.first_loss = r.epochs.front().loss;
  run.last_loss = r.epochs.back().loss;
  auto model = LoadPreWorldModel(out);
  run.miou = Miou(*model, TwoSamples());
  std::printf("%s: loss %.4f -> %.4f, mIoU %.4f\n", TrainStageName(stage), run.first_loss, run.last_loss,
              run.miou);
  return run;
}

// With batch_size 2 a batch of two copies of a sample scores what the sample
// alone scores (lr ~0, so nothing moves between steps): the batch loss is the
// mean of its samples' losses, and batch norm sees the same statistics (a copy
// adds no spread). And batches of two different samples train.
TEST(ModelTrainTest, ABatchOfTwoCopiesScoresAsTheSampleAlone) {
  PreWorldConfig c = TinyConfig();
  const std::vector<TrainingSample> copies(2, TwoSamples()[0]);
  for (TrainStage stage : {TrainStage::kPretrain, TrainStage::kFinetune}) {
    double loss[2];
    for (int batch = 1; batch <= 2; ++batch) {
      c.train.lr = 1e-30;
      c.train.batch_size = batch;
      InMemorySampleSource src(copies);
      TrainOptions o;
      o.stage = stage;
      o.out_path = TempPath("batch" + std::to_string(batch) + ".ckpt");
      o.epochs = 1;
      o.progress = false;
      loss[batch - 1] = Train(c, o, src, nullptr).epochs.at(0).loss;
      std::remove(o.out_path.c_str());
    }
    std::printf("%s epoch loss: batch 1 %.8f, batch 2 %.8f\n", TrainStageName(stage), loss[0], loss[1]);
    // Pre-training draws different rays for the two copies (the ray RNG is
    // per sample index), in both runs alike.
    EXPECT_NEAR(loss[1], loss[0], 1e-5 * loss[0]) << TrainStageName(stage);
  }
  c.train.lr = 3e-3;
  c.train.batch_size = 2;
  InMemorySampleSource src(TwoSamples());
  TrainOptions o;
  o.stage = TrainStage::kFinetune;
  o.out_path = TempPath("batch_train.ckpt");
  o.epochs = 8;
  o.progress = false;
  const TrainResult r = Train(c, o, src, nullptr);
  std::remove(o.out_path.c_str());
  std::printf("batches of 2, fine-tuning: loss %.4f -> %.4f\n", r.epochs.front().loss, r.epochs.back().loss);
  EXPECT_LT(r.epochs.back().loss, 0.9 * r.epochs.front().loss);  // measured: -18 % in 8 epochs
}

// Fine-tuning two samples from scratch for 60 epochs, the occupancy the
// network predicts in eval mode (batch-norm running statistics, as Predict
// runs it) agrees with the train-mode prediction (batch statistics) it was
// fitted with. It did not when the occupancy head's batch norm ran once per
// forecast step (voxel accuracy 0.75 eval vs 0.99 train); the trainer now runs
// it once on all the steps (model/README.md, Training). 120 epochs: with the
// authors' sigmoid focal loss the head first pushes every class output down
// (voxel accuracy 0.747 after 60 epochs: all free), then fits (0.996 after 120,
// measured 2026-12-16).
TEST(ModelTrainTest, FineTunedEvalModeMatchesTrainMode) {
  PreWorldConfig c = TinyConfig();
  c.train.lr = 3e-3;
  InMemorySampleSource src(TwoSamples());
  const std::string fine = TempPath("evalmode.ckpt");
  TrainOptions o;
  o.stage = TrainStage::kFinetune;
  o.out_path = fine;
  o.epochs = 120;
  o.progress = false;
  Train(c, o, src, nullptr);
  PreWorldNet net(c);
  LoadCheckpointWeights(fine, *net, nullptr);
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < TwoSamples().size(); ++i) {
    const TrainingSample& s = TwoSamples()[i];
    const auto target = DownsampleLabels(s.current.occupancy, net->out_grid);
    double accuracy[2];
    for (int mode = 0; mode < 2; ++mode) {
      net->train(mode == 0);
      const NetInputs in = BuildNetInputs(*net, ObservationFromSample(s));
      const auto labels = net->OccupancyLogits(net->EncodeVolume(in.images, in.X_hist_cur)).argmax(1)[0];
      accuracy[mode] = (labels == target).to(torch::kFloat64).mean().item<double>();
    }
    std::printf("sample %zu voxel accuracy: train mode %.3f, eval mode %.3f\n", i, accuracy[0], accuracy[1]);
    EXPECT_GE(accuracy[0], 0.95) << i;
    EXPECT_GE(accuracy[1], accuracy[0] - 0.02) << i;
  }
  std::remove(fine.c_str());
}

// The parameters of checkpoint `trained` against the net Train started from
// (checkpoint `init`, or without one the net built from `c`'s seed): those
// under `prefixes` changed, every other parameter and every batch-norm
// statistic is the same.
void ExpectOnlyTheseChanged(const PreWorldConfig& c, const std::string& trained_path,
                            const std::vector<std::string>& prefixes, const std::string& init = "") {
  torch::manual_seed(c.train.seed);  // what Train builds before loading
  PreWorldNet initial(c);
  if (!init.empty()) LoadCheckpointWeights(init, *initial, nullptr);
  PreWorldNet trained(c);
  LoadCheckpointWeights(trained_path, *trained, nullptr);
  const auto before = initial->named_parameters();
  int changed = 0, frozen = 0;
  for (const auto& item : trained->named_parameters()) {
    const bool trains = std::any_of(prefixes.begin(), prefixes.end(),
                                    [&](const std::string& p) { return item.key().rfind(p, 0) == 0; });
    const bool same = torch::equal(item.value(), before[item.key()]);
    if (trains) changed += !same;
    else {
      EXPECT_TRUE(same) << item.key();
      ++frozen;
    }
  }
  EXPECT_GT(changed, 0);
  EXPECT_GT(frozen, 0);
  const auto stats_before = initial->named_buffers();
  for (const auto& item : trained->named_buffers())
    EXPECT_TRUE(torch::equal(item.value(), stats_before[item.key()])) << item.key();
}

// train.trainable "trajectory" over trajectory.prior "constant-velocity":
// the two samples drive straight at constant speed but their future bends
// left (y = 0.2 (k + 1)^2 m at waypoint k), what the prior cannot know. With
// the output layer zeroed the start is the prior alone: per sample the step
// errors are (0.2 (2k + 1))^2, summed over the 6 steps and divided by the
// 7 volumes of the sample (t and its 6 steps): 0.04 * 286 / 7 = 1.634286.
// Training then fits the bend, and only the trajectory branch changes: every
// other parameter and every batch-norm statistic is the initial net's.
TEST(ModelTrainTest, TrajectoryOnlyTrainsTheBranchAloneOverTheConstantVelocityPrior) {
  PreWorldConfig c = TinyConfig();
  c.trajectory.prior = "constant-velocity";
  c.train.trainable = "trajectory";
  c.train.reset_trajectory_output = true;
  std::vector<TrainingSample> samples = TwoSamples();
  for (auto& s : samples)
    for (int k = 0; k < kHorizonWaypoints; ++k) s.future_trajectory.p_E[k].y() = 0.2 * (k + 1) * (k + 1);
  InMemorySampleSource src(samples);
  auto train = [&](double lr, int epochs, const std::string& out) {
    PreWorldConfig cc = c;
    cc.train.lr = lr;
    TrainOptions o;
    o.stage = TrainStage::kFinetune;
    o.out_path = out;
    o.epochs = epochs;
    o.progress = false;
    return Train(cc, o, src, nullptr);
  };
  const std::string still = TempPath("traj-still.ckpt"), fit = TempPath("traj-fit.ckpt");
  const TrainResult r0 = train(1e-12, 1, still);
  EXPECT_NEAR(r0.epochs[0].loss, 0.04 * 286 / 7, 1e-4);
  EXPECT_EQ(r0.epochs[0].forecast_steps, kHorizonWaypoints);
  const TrainResult r = train(3e-3, 40, fit);
  std::printf("trajectory-only loss %.4f -> %.4f\n", r.epochs.front().loss, r.epochs.back().loss);
  EXPECT_LT(r.epochs.back().loss, 0.1 * r.epochs.front().loss);

  ExpectOnlyTheseChanged(c, fit, {"traj_", "ego_fusion_head"});

  auto model = LoadPreWorldModel(fit);
  Prediction p;
  ASSERT_TRUE(model->Predict(ObservationFromSample(samples[0]), &p).ok());
  const Vec2 gt = samples[0].future_trajectory.p_E[5];
  std::printf("waypoint at 3 s: (%.2f, %.2f) against (%.2f, %.2f)\n", p.trajectory.p_E[5].x(), p.trajectory.p_E[5].y(),
              gt.x(), gt.y());
  EXPECT_LT((p.trajectory.p_E[5] - gt).norm(), 0.5);
  std::remove(still.c_str());
  std::remove(fit.c_str());
}

// train.trainable "forecast" from Copy&Paste (reset_forecast_output), after
// a full fine-tuning has fitted the head: the forecast step and the
// trajectory branch train, on the occupancy of every labelled forecast step
// and every waypoint; the rest stays as the fine-tuning left it. The samples'
// ego drives on, so each future keyframe's labels (in its own ego frame)
// differ from the current one's: the identity forecast has a loss to lose
// (measured 2026-12-22: 15.50 -> 10.16, focal 6.01 -> 0.93 in 30 epochs).
TEST(ModelTrainTest, ForecastTrainsTheForecastStepAndTheBranchFromCopyAndPaste) {
  PreWorldConfig c = TinyConfig();
  c.train.lr = 3e-3;
  InMemorySampleSource src(TwoSamples());
  TrainOptions o;
  o.stage = TrainStage::kFinetune;
  o.progress = false;
  // A fitted head first (all of the net, 60 epochs; the eval-mode test's recipe).
  const std::string base = TempPath("forecast-base.ckpt"), fit = TempPath("forecast-fit.ckpt");
  o.out_path = base;
  o.epochs = 60;
  Train(c, o, src, nullptr);
  c.trajectory.prior = "constant-velocity";
  c.train.trainable = "forecast";
  c.train.reset_trajectory_output = true;
  c.train.reset_forecast_output = true;
  o.out_path = fit;
  o.init_path = base;
  o.epochs = 30;
  const TrainResult r = Train(c, o, src, nullptr);
  const auto& first = r.epochs.front().terms;
  const auto& last = r.epochs.back().terms;
  std::printf("forecast loss %.4f -> %.4f (focal %.4f -> %.4f, lovasz %.4f -> %.4f)\n", r.epochs.front().loss,
              r.epochs.back().loss, first.at("focal"), last.at("focal"), first.at("lovasz"), last.at("lovasz"));
  EXPECT_EQ(r.epochs.front().forecast_steps, kHorizonWaypoints);
  EXPECT_TRUE(first.count("traj"));
  EXPECT_LT(r.epochs.back().loss, 0.8 * r.epochs.front().loss);
  ExpectOnlyTheseChanged(c, fit, {"traj_", "ego_fusion_head", "fusion_"}, base);
  std::remove(base.c_str());
  std::remove(fit.c_str());
}

// Issue 10, section 5: on the two samples, pre-training alone renders the
// labelled depths within 10 % (median) and their semantics at >= 90 % pixel
// accuracy, with PreWorld-S not empty of every class; and fine-tuning from
// that pre-training beats fine-tuning from scratch for the same epochs, same
// seed (the criterion as the issue states it).
//
// The trajectory is learned over the constant-velocity prior
// (trajectory.prior, model/README.md "Differences"): with the authors' raw
// offsets the trajectory loss they add to pre-training (about 21 squared
// metres at the start, the rendering losses about 3 each) holds the shared
// features back. Measured 2026-12-22, 600 pre-training epochs: raw offsets
// depth error 0.126, semantic accuracy 0.940, PreWorld-S mIoU 0.100; over the
// prior 0.082, 0.968, 0.091; then 100 fine-tuning epochs from it mIoU 0.347,
// from scratch 0.154 (model/README.md "Overfitting two samples").
TEST(ModelTrainTest, TinyPretrainingRendersTheLabelsAndHelpsFinetuning) {
  const std::string pre = TempPath("pre.ckpt"), fine = TempPath("fine.ckpt"), scratch = TempPath("scratch.ckpt");
  const std::string prior = "constant-velocity";
  const OverfitRun p = Overfit(TrainStage::kPretrain, 600, pre, "", prior);
  const RenderScore rs = ScoreRendering(pre, TwoSamples());
  EXPECT_LE(rs.depth_rel_error, 0.10);
  EXPECT_GE(rs.semantic_accuracy, 0.90);
  EXPECT_GT(p.miou, 0.0);  // PreWorld-S
  const OverfitRun f = Overfit(TrainStage::kFinetune, 100, fine, pre, prior);
  const OverfitRun z = Overfit(TrainStage::kFinetune, 100, scratch, "", prior);
  EXPECT_GT(f.miou, z.miou);
  std::remove(pre.c_str());
  std::remove(fine.c_str());
  std::remove(scratch.c_str());
}

}  // namespace
}  // namespace occloop::model

