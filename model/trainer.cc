#include "model/trainer.h"

#include <torch/torch.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <random>
#include <stdexcept>

#include "core/error.h"
#include "core/io.h"
#include "core/log.h"
#include "metrics/occupancy.h"
#include "model/data_parallel.h"
#include "model/losses.h"
#include "model/preworld_internal.h"
#include "model/torch_backend.h"

namespace occloop::model {

torch::Tensor LssDepthBins(const TrainingFrame& frame, const CameraRig& rig, int64_t feat_h, int64_t feat_w,
                           const ViewTransformerConfig& view) {
  const int64_t N = static_cast<int64_t>(frame.views.size());
  std::vector<float> nearest(static_cast<size_t>(N * feat_h * feat_w), std::numeric_limits<float>::infinity());
  for (int64_t c = 0; c < N; ++c) {
    const auto& K = rig.cameras[c].intrinsics;
    const auto& dep = frame.views[c].depth_m;
    for (int y = 0; y < K.height; ++y) {
      const int64_t v = y * feat_h / K.height;
      for (int x = 0; x < K.width; ++x) {
        const float d = dep[static_cast<size_t>(y) * K.width + x];
        if (!(d > 0)) continue;
        float& n = nearest[static_cast<size_t>((c * feat_h + v) * feat_w + x * feat_w / K.width)];
        n = std::min(n, d);
      }
    }
  }
  const int64_t D = view.num_bins();
  std::vector<int64_t> bins(nearest.size(), -1);
  for (size_t i = 0; i < nearest.size(); ++i) {
    if (!std::isfinite(nearest[i])) continue;
    const double k = std::floor((nearest[i] - view.depth_min_m) / view.depth_step_m);
    if (k >= 0 && k < D) bins[i] = static_cast<int64_t>(k);
  }
  return torch::tensor(bins).view({N, feat_h, feat_w});
}

namespace {

struct RayBatch {
  torch::Tensor origins, dirs, zscale, depth, semantic, rgb;
};

// A keyframe whose labelled pixels a step draws rays from: X_GF maps its ego
// coordinates into the ego frame of the step's volume.
struct RaySource {
  const TrainingFrame* frame = nullptr;
  Isometry3 X_GF = Isometry3::Identity();
  double weight = 1.0;           // sampling weight (the authors: 1 the step's own keyframe, 0.3 neighbours)
  bool exclude_dynamic = false;  // neighbours: dynamic classes moved
};

// The authors' ray sampling (generate_rays, WeightedRandomSampler without
// replacement): `count` rays in total over the sources' labelled pixels
// (depth > 0; on a regular subgrid of at most ~200k candidates), pixel i
// drawn with weight source_weight * balance[class] (RayClassBalance;
// unlabelled semantics 1). Without replacement by Efraimidis-Spirakis keys
// log(u) / w, the `count` largest. RGB targets are ImageNet-normalised.
RayBatch SampleRays(const std::vector<RaySource>& sources, const CameraRig& rig, int count,
                    const std::vector<double>& balance, std::mt19937_64& rng) {
  struct Cand {
    int src;
    int cam;
    int pix;
    double key;
  };
  std::vector<Cand> cands;
  size_t total = 0;
  for (const auto& so : sources)
    for (const auto& v : so.frame->views) total += v.depth_m.size();
  const int stride = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(total) / 200000.0))));
  std::uniform_int_distribution<int> off(0, stride - 1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int ox = off(rng), oy = off(rng);
  for (size_t si = 0; si < sources.size(); ++si) {
    const RaySource& so = sources[si];
    if (!(so.weight > 0)) continue;
    for (size_t c = 0; c < so.frame->views.size(); ++c) {
      const auto& v = so.frame->views[c];
      const int W = rig.cameras[c].intrinsics.width, H = rig.cameras[c].intrinsics.height;
      if (v.depth_m.size() != static_cast<size_t>(W) * H || v.semantic.size() != v.depth_m.size() ||
          !v.image.ShapeOk() || v.image.width != W || v.image.height != H) {
        throw std::invalid_argument("SampleRays: camera " + rig.cameras[c].name + " labels are not " +
                                    std::to_string(W) + "x" + std::to_string(H));
      }
      for (int y = oy; y < H; y += stride)
        for (int x = ox; x < W; x += stride) {
          const int p = y * W + x;
          if (!(v.depth_m[p] > 0)) continue;
          const int cls = v.semantic[p];
          const bool labelled = cls < kNumOccupiedClasses;
          if (so.exclude_dynamic && labelled && IsDynamicClass(static_cast<Occ3dClass>(cls))) continue;
          const double w = so.weight * (labelled ? balance[cls] : 1.0);
          const double u = std::max(unit(rng), 1e-300);
          cands.push_back({static_cast<int>(si), static_cast<int>(c), p, std::log(u) / w});
        }
    }
  }
  RayBatch b;
  if (cands.empty()) return b;
  if (static_cast<int>(cands.size()) > count) {
    std::nth_element(cands.begin(), cands.begin() + count, cands.end(),
                     [](const Cand& a, const Cand& c) { return a.key > c.key; });
    cands.resize(count);
  }
  std::vector<float> o, d, zs, dep, rgb;
  std::vector<int64_t> sem;
  for (const Cand& cd : cands) {
    const RaySource& so = sources[cd.src];
    const auto& cam = rig.cameras[cd.cam];
    const auto& K = cam.intrinsics;
    const int x = cd.pix % K.width, y = cd.pix / K.width;
    const Vec3 d_C((x - K.cx) / K.fx, (y - K.cy) / K.fy, 1.0);
    const Isometry3 X_GC = so.X_GF * cam.X_EC;
    const Vec3 dir = (X_GC.linear() * d_C).normalized();
    const Vec3 org = X_GC.translation();
    o.insert(o.end(), {float(org.x()), float(org.y()), float(org.z())});
    d.insert(d.end(), {float(dir.x()), float(dir.y()), float(dir.z())});
    zs.push_back(static_cast<float>(1.0 / d_C.norm()));
    const auto& v = so.frame->views[cd.cam];
    dep.push_back(v.depth_m[cd.pix]);
    sem.push_back(v.semantic[cd.pix] < kNumOccupiedClasses ? v.semantic[cd.pix] : kIgnoreLabel);
    for (int ch = 0; ch < 3; ++ch) {
      rgb.push_back((v.image.data[3 * cd.pix + ch] / 255.0f - kImageNetMean[ch]) / kImageNetStd[ch]);
    }
  }
  const int64_t R = static_cast<int64_t>(cands.size());
  b.origins = torch::tensor(o).view({R, 3});
  b.dirs = torch::tensor(d).view({R, 3});
  b.zscale = torch::tensor(zs);
  b.depth = torch::tensor(dep);
  b.semantic = torch::tensor(sem);
  b.rgb = torch::tensor(rgb).view({R, 3});
  return b;
}

// The keyframe at t + rel (0 current, < 0 history, > 0 future), or null.
const TrainingFrame* FrameAt(const TrainingSample& s, int rel) {
  if (rel == 0) return &s.current;
  if (rel < 0) return -rel - 1 < static_cast<int>(s.history.size()) ? &s.history[-rel - 1] : nullptr;
  return rel - 1 < static_cast<int>(s.future.size()) ? &s.future[rel - 1] : nullptr;
}

struct ClassWeights {
  torch::Tensor semantic;              // [17] 2D
  torch::Tensor voxel;                 // [18] 3D focal channel weights, free = focal_free_weight
  std::vector<double> ray_balance;     // [17] ray-sampling class balance (RayClassBalance)
};

// The authors' weights from class frequencies (theirs: nuScenes', hard-coded),
// here counted on the training set: the current keyframes of up to
// kClassCountSamples samples evenly spaced over it.
constexpr size_t kClassCountSamples = 400;

ClassWeights ComputeClassWeights(const PreWorldConfig& config, const SampleSource& src) {
  std::vector<double> pix(kNumOccupiedClasses, 0.0), vox(kNumOcc3dClasses, 0.0);
  const size_t n = std::min<size_t>(src.size(), kClassCountSamples);
  for (size_t k = 0; k < n; ++k) {
    TrainingSample s = src.Get(k * src.size() / n);
    for (const auto& v : s.current.views)
      for (uint8_t l : v.semantic)
        if (l < kNumOccupiedClasses) pix[l] += 1;
    if (s.current.has_occupancy)
      for (uint8_t l : s.current.occupancy.labels)
        if (l < kNumOcc3dClasses) vox[l] += 1;
  }
  ClassWeights w;
  w.semantic = torch::tensor(ClassWeightsFromCounts(pix));
  w.ray_balance = RayClassBalance(pix);
  auto vw = ClassWeightsFromCounts(vox);
  vw[kFreeLabel] = static_cast<float>(config.loss.focal_free_weight);
  w.voxel = torch::tensor(vw);
  return w;
}

std::string FormatDuration(double s) {
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%02ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  return buf;
}

// ---- Train's steps ----

using Clock = std::chrono::steady_clock;
using LossTerms = std::map<std::string, torch::Tensor>;

/// Adds v to term k (the first addition sets it).
void AddTerm(LossTerms* terms, const std::string& k, const torch::Tensor& v) {
  (*terms)[k] = terms->count(k) ? (*terms)[k] + v : v;
}

/// Where a call starts: after start_epoch whole epochs and, when samples > 0,
/// that many samples into the next one (sums: their loss sums).
struct StartPoint {
  bool resumed = false;  ///< from opt.out_path (else from opt.init_path or fresh)
  int start_epoch = 0;
  int64_t samples = 0;
  std::map<std::string, double> sums;
};

/// Loads what the run starts from: with opt.resume and an existing
/// opt.out_path, its weights and AdamW state; else opt.init_path's weights
/// when given. @throws InputError for a checkpoint of another stage.
StartPoint LoadStart(const TrainOptions& opt, const std::string& stage, PreWorldNetImpl& net,
                     torch::optim::AdamW* optimizer) {
  StartPoint start;
  if (opt.resume && FileExists(opt.out_path)) {
    CheckpointMeta meta = ReadCheckpointMeta(opt.out_path);
    if (meta.stage != stage) {
      throw InputError(opt.out_path, "stage", "resuming a " + stage + " run from a " + meta.stage + " checkpoint");
    }
    LoadCheckpointWeights(opt.out_path, net, optimizer);
    start.resumed = true;
    start.start_epoch = meta.epoch;
    start.samples = meta.epoch_samples;
    start.sums = meta.epoch_sums;
    if (start.samples > 0) {
      Log().info("[{}] resuming from {} in epoch {} after {} samples", stage, opt.out_path, start.start_epoch + 1,
                 start.samples);
    } else {
      Log().info("[{}] resuming from {} after epoch {}", stage, opt.out_path, start.start_epoch);
    }
  } else if (!opt.init_path.empty()) {
    LoadCheckpointWeights(opt.init_path, net, nullptr);
    Log().info("[{}] initialised from {}", stage, opt.init_path);
  }
  return start;
}

/// What every epoch and batch of one Train call uses.
struct RunContext {
  const PreWorldConfig& config;
  const TrainOptions& opt;
  const std::string& stage;  ///< TrainStageName(opt.stage)
  PreWorldNetImpl& net;
  torch::optim::AdamW& optimizer;
  std::vector<torch::Tensor>& params;
  const ClassWeights& cw;
  const SampleSource& train;
  int total_epochs;
  Clock::time_point call_start;
  DataParallel& dp;
  bool rank0;  ///< writes the checkpoints
  /// train.trainable other than "all": part of the net frozen (eval mode, no gradients)
  bool partial() const { return config.train.trainable != "all"; }
  /// train.trainable "forecast": the forecast step trains (with the trajectory branch)
  bool trains_forecast() const { return config.train.trainable == "forecast"; }
  /// Train mode, or when partial eval mode: the frozen batch norms keep
  /// their running statistics (the forecast step and the trajectory branch
  /// have none).
  void SetTrainMode() const {
    if (partial()) net.eval();
    else net.train();
  }
};

/// Whether a mid-epoch checkpoint is due, and whether the time limit stops the call.
struct CheckpointDue {
  bool save = false, stop = false;
};

CheckpointDue DueAt(const RunContext& ctx, Clock::time_point now, Clock::time_point last_save) {
  const TrainOptions& opt = ctx.opt;
  CheckpointDue due;
  due.stop = opt.time_limit_s > 0 && std::chrono::duration<double>(now - ctx.call_start).count() >= opt.time_limit_s;
  due.save = opt.checkpoint_every_s > 0 && std::chrono::duration<double>(now - last_save).count() >= opt.checkpoint_every_s;
  return due;
}

/// One epoch while it runs.
struct EpochRun {
  int epoch = 0;
  int steps_cfg = 0;          ///< forecast steps the curriculum supervises (capped by max_forecast_steps)
  std::vector<size_t> order;  ///< the epoch's shuffled sample order
  EpochStats stats;           ///< loss sums until the epoch ends
  size_t done = 0;            ///< samples of this epoch trained on
  size_t first = 0;           ///< where this call started the epoch
  Clock::time_point t0, last_log;
  CheckpointDue due;          ///< data-parallel: rank 0's decision after the last step
};

/// The epoch's curriculum and shuffled order, the net in train mode; when the
/// call resumes mid-way through this epoch, the samples and loss sums done.
/// @throws InputError for a mid-epoch checkpoint past the epoch's end.
EpochRun StartEpoch(const RunContext& ctx, int epoch, const StartPoint& start) {
  const PreWorldConfig& config = ctx.config;
  EpochRun e;
  e.epoch = epoch;
  const int curriculum = CurriculumSteps(config.train.curriculum, ctx.opt.stage, epoch, ctx.total_epochs);
  e.steps_cfg = ctx.opt.max_forecast_steps >= 0 ? std::min(curriculum, ctx.opt.max_forecast_steps) : curriculum;
  if (ctx.partial()) e.steps_cfg = kHorizonWaypoints;  // SupervisedSteps: every future waypoint
  e.order.resize(ctx.train.size());
  std::iota(e.order.begin(), e.order.end(), 0);
  std::mt19937_64 shuffle_rng(static_cast<uint64_t>(config.train.seed) * 1000003ULL + epoch);
  std::shuffle(e.order.begin(), e.order.end(), shuffle_rng);
  e.stats.epoch = epoch;
  e.stats.forecast_steps = e.steps_cfg;
  e.t0 = Clock::now();
  e.last_log = e.t0;
  ctx.SetTrainMode();
  if (epoch == start.start_epoch + 1 && start.samples > 0) {
    if (start.samples >= static_cast<int64_t>(e.order.size())) {
      throw InputError(ctx.opt.out_path, "epoch_samples", "a mid-epoch checkpoint after " + std::to_string(start.samples) +
                                                              " samples of an epoch of " + std::to_string(e.order.size()));
    }
    e.done = static_cast<size_t>(start.samples);
    e.stats.loss = start.sums.count("loss") ? start.sums.at("loss") : 0.0;
    for (const auto& [k, v] : start.sums)
      if (k != "loss") e.stats.terms[k] = v;
  }
  e.first = e.done;
  return e;
}

/// Up to batch_size consecutive samples of the shuffled order that share a
/// rig (one lift geometry per forward), their network inputs, and each one's
/// RNG (from the seed, the epoch and the sample's index).
struct Batch {
  std::vector<TrainingSample> samples;
  std::vector<NetInputs> inputs;
  std::vector<std::mt19937_64> rngs;
};

/// The batch of the shuffled order's positions [begin, end); a sample of
/// another rig than the first ends it early, or, with `strict` (the fixed
/// shards of accumulated and data-parallel steps), is an error.
/// @throws InputError for an invalid sample.
Batch LoadBatch(const RunContext& ctx, const EpochRun& e, size_t begin, size_t end, bool strict) {
  Batch batch;
  while (begin + batch.samples.size() < end) {
    const size_t index = e.order[begin + batch.samples.size()];
    TrainingSample s = ctx.train.Get(index);
    Observation obs = ObservationFromSample(s);
    if (DropsEgoMotion(ctx.config.train.ego_state_dropout, ctx.config.train.seed, e.epoch, index)) {
      ZeroEgoMotion(&obs.ego_state);
    }
    Status st = ValidateObservation(obs, 0);
    if (!st.ok()) throw InputError(s.token, "sample", st.message());
    if (!batch.samples.empty() && RigNumbers(s.rig) != RigNumbers(batch.samples.front().rig)) {
      if (!strict) break;
      throw InputError(s.token, "rig",
                       "a batch of an accumulated or data-parallel step mixes camera rigs (use train.batch_size 1)");
    }
    batch.inputs.push_back(BuildNetInputs(ctx.net, obs));
    batch.rngs.emplace_back(static_cast<uint64_t>(ctx.config.train.seed) * 0x9E3779B97F4A7C15ULL ^
                            (static_cast<uint64_t>(e.epoch) << 32) ^ index);
    batch.samples.push_back(std::move(s));
  }
  return batch;
}

/// The batch starting at e.done: up to batch_size samples.
Batch NextBatch(const RunContext& ctx, const EpochRun& e) {
  const size_t end = std::min(e.order.size(), e.done + static_cast<size_t>(ctx.config.train.batch_size));
  return LoadBatch(ctx, e, e.done, end, false);
}

/// Forecast steps supervised per sample (every_waypoint: its future
/// waypoints, up to 6): the curriculum's, capped by the
/// future keyframes; fine-tuning also by the future waypoints and the first
/// future keyframe without 3D labels.
/// @throws InputError when fine-tuning a sample without current 3D labels.
std::vector<int> SupervisedSteps(const std::vector<TrainingSample>& samples, int steps_cfg, TrainStage stage,
                                 bool every_waypoint) {
  std::vector<int> K(samples.size());
  for (size_t b = 0; b < samples.size(); ++b) {
    const TrainingSample& s = samples[b];
    if (every_waypoint) {  // the forecast needs no future images; labels are checked per step
      K[b] = std::min(kHorizonWaypoints, s.num_future_waypoints);
      continue;
    }
    K[b] = std::min<int>(steps_cfg, static_cast<int>(s.future.size()));
    if (stage == TrainStage::kFinetune) {
      K[b] = std::min(K[b], s.num_future_waypoints);
      for (int k = 0; k < K[b]; ++k)
        if (!s.future[k].has_occupancy) {
          K[b] = k;
          break;
        }
      if (!s.current.has_occupancy) throw InputError(s.token, "occupancy", "fine-tuning needs 3D labels");
    }
  }
  return K;
}

/// The batch's volumes: the current one and one per forecast step up to the
/// largest supervised step.
struct ForwardPass {
  std::vector<int> K;                  ///< supervised forecast steps per sample
  torch::Tensor depth_probs;           ///< [B, N, D, h, w] of the current keyframes, with the LSS depth loss
  torch::Tensor ego;                   ///< the ego feature
  torch::Tensor ego_state;             ///< [B, 21]
  std::vector<torch::Tensor> volumes;  ///< [B, C, X, Y, Z] per step
};

ForwardPass RunForward(const RunContext& ctx, const Batch& batch, int steps_cfg, bool lss_depth) {
  ForwardPass f;
  std::vector<torch::Tensor> ims, poses, states;
  for (const auto& in : batch.inputs) {
    ims.push_back(in.images);
    poses.push_back(in.X_hist_cur);
    states.push_back(in.ego_state);
  }
  // The frozen part of a partial run runs without gradients.
  std::optional<torch::NoGradGuard> frozen;
  if (ctx.partial()) frozen.emplace();
  auto volume = ctx.net.EncodeVolume(torch::cat(ims), torch::cat(poses), lss_depth ? &f.depth_probs : nullptr);
  f.ego_state = torch::cat(states);
  f.ego = ctx.net.EgoFeature(f.ego_state);
  f.K = SupervisedSteps(batch.samples, steps_cfg, ctx.opt.stage, ctx.partial());
  const int K_max = *std::max_element(f.K.begin(), f.K.end());
  if (ctx.trains_forecast()) frozen.reset();
  f.volumes = {volume};
  for (int step = 1; step <= K_max; ++step) f.volumes.push_back(ctx.net.ForecastStep(f.volumes.back(), f.ego));
  return f;
}

/// Fine-tuning's occupancy logits per [sample][step], [1, 18, X, Y, Z]. The
/// occupancy head runs once on the volumes of every supervised (sample, step)
/// stacked along the batch dimension, so its batch norm normalises with
/// statistics over all of them, the quantity its running averages (used by
/// Predict at every horizon) estimate. Per-step calls normalise each step by
/// its own statistics, which the recursion learns to exploit: the step
/// volumes drift in scale, and eval-mode predictions (running statistics)
/// part from train-mode ones. Steps before first_step are left undefined (a
/// partial run's frozen step 0 has no loss to give).
std::vector<std::vector<torch::Tensor>> FinetuneLogits(PreWorldNetImpl& net, const ForwardPass& f, int first_step) {
  const int64_t B = static_cast<int64_t>(f.K.size());
  std::vector<std::vector<torch::Tensor>> logits(B);
  std::vector<torch::Tensor> parts;
  for (int64_t b = 0; b < B; ++b)
    for (int step = first_step; step <= f.K[b]; ++step) parts.push_back(f.volumes[step].narrow(0, b, 1));
  if (parts.empty()) return logits;
  auto all = net.OccupancyLogits(torch::cat(parts)).split(1, 0);
  size_t i = 0;
  for (int64_t b = 0; b < B; ++b) {
    logits[b].resize(static_cast<size_t>(f.K[b] + 1));
    for (int step = first_step; step <= f.K[b]; ++step) logits[b][static_cast<size_t>(step)] = all[i++];
  }
  return logits;
}

/// Pre-training's rendering losses of sample b at `step`: rays from the
/// step's keyframe and its neighbours t + step +- n, in t + step's ego frame,
/// rendered through fields[b].
void AddRenderingLosses(const RunContext& ctx, const TrainingSample& s, int step, const torch::Tensor& fields, int64_t b,
                        std::mt19937_64& rng, LossTerms* mine) {
  const PreWorldConfig& config = ctx.config;
  const auto& L = config.loss;
  const TrainingFrame& frame = *FrameAt(s, step);
  std::vector<RaySource> sources = {{&frame, Isometry3::Identity(), 1.0, false}};
  const Isometry3 X_GW = frame.X_WE.inverse();
  for (int n = 1; n <= config.render.neighbor_frames; ++n)
    for (int rel : {step - n, step + n})
      if (const TrainingFrame* f = FrameAt(s, rel))
        sources.push_back({f, X_GW * f->X_WE, config.render.neighbor_weight, true});
  RayBatch rays = SampleRays(sources, s.rig, config.render.rays_per_step, ctx.cw.ray_balance, rng);
  if (!rays.origins.defined()) return;
  RenderOutput r = RenderFields(fields[b], rays.origins, rays.dirs, config.render, ctx.net.out_grid);
  AddTerm(mine, "silog", L.silog * SilogLoss(r.range * rays.zscale, rays.depth, L.silog_variance_focus));
  AddTerm(mine, "sem", L.semantic * SemanticCrossEntropy(r.semantic, rays.semantic, ctx.cw.semantic));
  AddTerm(mine, "rgb", L.rgb * RgbL1Loss(r.rgb, rays.rgb));
  if (L.distortion > 0) {
    // On the contracted distance, as NerfHead: s = u / (1 + u), ds = delta / (R (1 + u)^2).
    const double R = config.render.contraction_radius_m;
    const auto u = r.t / R;
    AddTerm(mine, "dist",
            L.distortion * DistortionLoss(r.weights, ContractedDistance(r.t, R), r.delta / (R * (1 + u).pow(2))));
  }
  if (L.entropy > 0) AddTerm(mine, "entropy", L.entropy * TransmittanceEntropyLoss(r.transmittance_last));
}

/// Fine-tuning's occupancy losses of one step's logits `lg` against the
/// frame's 3D labels.
void AddOccupancyLosses(const RunContext& ctx, const torch::Tensor& lg, const TrainingFrame& frame, LossTerms* mine) {
  const auto& L = ctx.config.loss;
  auto target = DownsampleLabels(frame.occupancy, ctx.net.out_grid).unsqueeze(0);
  AddTerm(mine, "focal", L.focal * FocalLoss(lg, target, ctx.cw.voxel, L.focal_gamma, L.focal_alpha, L.focal_scale));
  AddTerm(mine, "lovasz", L.lovasz * LovaszSoftmax(torch::softmax(lg, 1), target, kFreeLabel));
  AddTerm(mine, "sem_scal", L.sem_scal * SemScalLoss(lg, target));
  AddTerm(mine, "geo_scal", L.geo_scal * GeoScalLoss(lg, target, kFreeLabel));
}

/// The trajectory loss in both stages (the authors'), on each step's offset
/// (offsets: [B, 2] of the step; sample b's row).
void AddTrajectoryLoss(const LossConfig& L, const TrainingSample& s, int step, const torch::Tensor& offsets, int64_t b,
                       LossTerms* mine) {
  if (!(step > 0 && step <= s.num_future_waypoints && L.trajectory > 0)) return;
  const Vec2 prev = step == 1 ? Vec2(0, 0) : s.future_trajectory.p_E[step - 2];
  const Vec2 gt = s.future_trajectory.p_E[step - 1] - prev;
  auto gt_t = torch::tensor({static_cast<float>(gt.x()), static_cast<float>(gt.y())}).view({1, 1, 2});
  AddTerm(mine, "traj", L.trajectory * TrajectoryL2Loss(offsets.narrow(0, b, 1).unsqueeze(1), gt_t));
}

/// Each sample's loss terms summed over its supervised steps. Step-major:
/// each step's fields are rendered before the next step's are computed
/// (computing all steps' fields first measured 14 ms per Fields call against
/// 3.8 ms).
std::vector<LossTerms> StepLosses(const RunContext& ctx, Batch& batch, const ForwardPass& f) {
  const auto& L = ctx.config.loss;
  const bool pretrain = ctx.opt.stage == TrainStage::kPretrain;
  // Occupancy losses: every step of a full fine-tuning (SupervisedSteps
  // keeps only labelled ones); the labelled forecast steps of "forecast".
  const bool occupancy = !pretrain && (!ctx.partial() || ctx.trains_forecast());
  const int first_occupancy_step = ctx.partial() ? 1 : 0;
  const std::vector<std::vector<torch::Tensor>> logits =
      occupancy ? FinetuneLogits(ctx.net, f, first_occupancy_step) : std::vector<std::vector<torch::Tensor>>(f.K.size());
  const int64_t B = static_cast<int64_t>(batch.samples.size());
  const int K_max = *std::max_element(f.K.begin(), f.K.end());
  std::vector<LossTerms> per_sample(B);
  for (int step = 0; step <= K_max; ++step) {
    const torch::Tensor fields = pretrain ? ctx.net.Fields(f.volumes[step]) : torch::Tensor();
    const torch::Tensor offsets =
        step > 0 && L.trajectory > 0 ? ctx.net.TrajectoryOffset(f.volumes[step], f.ego, f.ego_state) : torch::Tensor();
    for (int64_t b = 0; b < B; ++b) {
      if (step > f.K[b]) continue;
      const TrainingSample& s = batch.samples[b];
      if (pretrain) {
        AddRenderingLosses(ctx, s, step, fields, b, batch.rngs[b], &per_sample[b]);
      } else if (occupancy && step >= first_occupancy_step) {
        const TrainingFrame* frame = FrameAt(s, step);
        if (frame && frame->has_occupancy) AddOccupancyLosses(ctx, logits[b][step], *frame, &per_sample[b]);
      }
      AddTrajectoryLoss(L, s, step, offsets, b, &per_sample[b]);
    }
  }
  return per_sample;
}

/// Each sample's loss: the mean over its supervised steps of its terms (plus,
/// with lss_depth, the LSS depth loss of its current keyframe's images),
/// added to `stats` and, as tensors, to `terms`. Returns how many samples had
/// a loss.
int64_t SumSampleLosses(const RunContext& ctx, const Batch& batch, const ForwardPass& f, bool lss_depth,
                        std::vector<LossTerms>* per_sample, EpochStats* stats, LossTerms* terms) {
  int64_t supervised = 0;
  for (size_t b = 0; b < batch.samples.size(); ++b) {
    const TrainingSample& s = batch.samples[b];
    auto& mine = (*per_sample)[b];
    if (mine.empty()) continue;
    for (auto& [k, v] : mine) v = v / (f.K[b] + 1);
    if (lss_depth) {
      const auto probs = f.depth_probs[b];
      mine["lss_depth"] = ctx.config.loss.lss_depth *
                          LssDepthLoss(probs, LssDepthBins(s.current, s.rig, probs.size(2), probs.size(3), ctx.config.view));
    }
    for (auto& [k, v] : mine) {
      const double x = v.item<double>();
      stats->loss += x;
      stats->terms[k] += x;
      AddTerm(terms, k, v);
    }
    ++supervised;
  }
  return supervised;
}

/// One AdamW step on the mean of the supervised samples' losses, the
/// gradients clipped to grad_clip.
void OptimiserStep(const RunContext& ctx, const LossTerms& terms, int64_t supervised) {
  torch::Tensor total;
  for (auto& [k, v] : terms) total = total.defined() ? total + v : v;
  total = total / static_cast<double>(supervised);
  ctx.optimizer.zero_grad();
  total.backward();
  torch::nn::utils::clip_grad_norm_(ctx.params, ctx.config.train.grad_clip);
  ctx.optimizer.step();
}

/// One optimiser step on the next batch (each sample's loss the mean over
/// its supervised steps, the step's the mean over its samples); adds the
/// losses to e->stats and the batch's samples to e->done.
void TrainBatch(const RunContext& ctx, EpochRun* e) {
  Batch batch = NextBatch(ctx, *e);
  const bool lss_depth = ctx.opt.stage == TrainStage::kPretrain && ctx.config.loss.lss_depth > 0;
  const ForwardPass f = RunForward(ctx, batch, e->steps_cfg, lss_depth);
  std::vector<LossTerms> per_sample = StepLosses(ctx, batch, f);
  LossTerms terms;
  const int64_t supervised = SumSampleLosses(ctx, batch, f, lss_depth, &per_sample, &e->stats, &terms);
  e->done += batch.samples.size();
  if (supervised > 0) OptimiserStep(ctx, terms, supervised);
}

// ---- Accumulated and data-parallel steps ----

/// The loss terms a step's sums carry between ranks, in a fixed order.
const std::vector<std::string>& TermNames() {
  static const std::vector<std::string> names = {"dist",      "entropy", "focal", "geo_scal", "lovasz", "lss_depth",
                                                 "rgb",       "sem",     "sem_scal", "silog", "traj"};
  return names;
}

/// What one rank's part of a step adds.
struct StepSums {
  EpochStats stats;     ///< loss sums of its samples
  int64_t batches = 0;  ///< its batches with a loss
};

/// This rank's batches of the step over positions [e.done, step_end): batch
/// a of rank r starts at e.done + (r * accumulate + a) * batch_size. Each
/// batch's mean loss is back-propagated; the gradients accumulate.
StepSums RunShard(const RunContext& ctx, const EpochRun& e, size_t step_end) {
  const size_t B = static_cast<size_t>(ctx.config.train.batch_size);
  const size_t A = static_cast<size_t>(ctx.opt.accumulate);
  const bool lss_depth = ctx.opt.stage == TrainStage::kPretrain && ctx.config.loss.lss_depth > 0;
  StepSums sums;
  for (size_t a = 0; a < A; ++a) {
    const size_t begin = e.done + (static_cast<size_t>(ctx.dp.rank()) * A + a) * B;
    if (begin >= step_end) break;
    Batch batch = LoadBatch(ctx, e, begin, std::min(begin + B, step_end), true);
    const ForwardPass f = RunForward(ctx, batch, e.steps_cfg, lss_depth);
    std::vector<LossTerms> per_sample = StepLosses(ctx, batch, f);
    LossTerms terms;
    const int64_t supervised = SumSampleLosses(ctx, batch, f, lss_depth, &per_sample, &sums.stats, &terms);
    if (supervised == 0) continue;
    torch::Tensor total;
    for (auto& [k, v] : terms) total = total.defined() ? total + v : v;
    (total / static_cast<double>(supervised)).backward();
    ++sums.batches;
  }
  return sums;
}

/// Sums over the ranks, in one all-reduce (float64): the gradients (a
/// parameter's gradient defined where any rank's is), the step's loss sums
/// and batch count, and rank 0's checkpoint decision, which it returns.
CheckpointDue ReduceStep(const RunContext& ctx, StepSums* sums, CheckpointDue rank0_due) {
  if (!ctx.dp.enabled()) return rank0_due;
  const auto& names = TermNames();
  std::vector<torch::Tensor> parts;
  std::vector<double> tail;
  for (const auto& p : ctx.params) {
    const bool has = p.grad().defined();
    parts.push_back(has ? p.grad().detach().reshape(-1).to(torch::kFloat64) : torch::zeros({p.numel()}, torch::kFloat64));
    tail.push_back(has ? 1.0 : 0.0);
  }
  size_t known = 0;
  tail.push_back(static_cast<double>(sums->batches));
  tail.push_back(sums->stats.loss);
  for (const auto& n : names) {
    const auto it = sums->stats.terms.find(n);
    known += it != sums->stats.terms.end();
    tail.push_back(it != sums->stats.terms.end() ? it->second : 0.0);
  }
  if (known != sums->stats.terms.size()) throw std::logic_error("ReduceStep: a loss term missing from TermNames()");
  for (const auto& n : names) tail.push_back(static_cast<double>(sums->stats.terms.count(n)));
  tail.push_back(ctx.rank0 && rank0_due.save ? 1.0 : 0.0);
  tail.push_back(ctx.rank0 && rank0_due.stop ? 1.0 : 0.0);
  parts.push_back(torch::tensor(tail, torch::kFloat64));
  torch::Tensor flat = torch::cat(parts);
  ctx.dp.AllReduceSum(flat, "the gradient all-reduce");
  int64_t off = 0;
  const int64_t P = static_cast<int64_t>(ctx.params.size());
  const int64_t t0 = flat.numel() - static_cast<int64_t>(tail.size());
  const auto acc = flat.accessor<double, 1>();
  for (int64_t i = 0; i < P; ++i) {
    auto& p = ctx.params[static_cast<size_t>(i)];
    if (acc[t0 + i] > 0) p.mutable_grad() = flat.narrow(0, off, p.numel()).to(p.scalar_type()).view_as(p).clone();
    off += p.numel();
  }
  int64_t k = t0 + P;
  sums->batches = static_cast<int64_t>(acc[k++]);
  sums->stats.loss = acc[k++];
  sums->stats.terms.clear();
  const int64_t T = static_cast<int64_t>(names.size());
  for (int64_t j = 0; j < T; ++j)
    if (acc[k + T + j] > 0) sums->stats.terms[names[static_cast<size_t>(j)]] = acc[k + j];
  k += 2 * T;
  return CheckpointDue{acc[k] > 0, acc[k + 1] > 0};
}

/// One optimiser step over world_size * accumulate batches: the gradients
/// summed over them (and the ranks), divided by the batches with a loss,
/// clipped, one AdamW step; adds the step's losses (over all ranks) to
/// e->stats and its samples to e->done.
void TrainGlobalStep(const RunContext& ctx, EpochRun* e, Clock::time_point last_save) {
  const size_t span = static_cast<size_t>(ctx.dp.world_size()) * static_cast<size_t>(ctx.opt.accumulate) *
                      static_cast<size_t>(ctx.config.train.batch_size);
  const size_t step_end = std::min(e->order.size(), e->done + span);
  ctx.optimizer.zero_grad();
  StepSums sums = RunShard(ctx, *e, step_end);
  e->due = ReduceStep(ctx, &sums, DueAt(ctx, Clock::now(), last_save));
  e->stats.loss += sums.stats.loss;
  for (const auto& [k, v] : sums.stats.terms) e->stats.terms[k] += v;
  e->done = step_end;
  if (sums.batches == 0) return;
  torch::NoGradGuard no_grad;
  for (auto& p : ctx.params)
    if (p.grad().defined()) p.mutable_grad().div_(static_cast<double>(sums.batches));
  torch::nn::utils::clip_grad_norm_(ctx.params, ctx.config.train.grad_clip);
  ctx.optimizer.step();
}

/// Data-parallel: each rank's batch norms normalise with their own batch's
/// statistics (local, as the authors' without SyncBN) and keep their own
/// running averages; before a checkpoint every rank's become their mean over
/// the ranks (an average of EMAs is the EMA of the averages, so a resumed run
/// ends with the statistics of an uninterrupted one), which the checkpoint
/// and each rank's validation use.
void AverageRunningStats(const RunContext& ctx) {
  if (!ctx.dp.enabled()) return;
  torch::NoGradGuard no_grad;
  for (auto& item : ctx.net.named_buffers()) {
    if (item.key().find("running_") == std::string::npos) continue;
    torch::Tensor t = item.value().detach();
    ctx.dp.AllReduceSum(t, "averaging the batch-norm statistics");
    t.div_(static_cast<double>(ctx.dp.world_size()));
  }
}

/// Mid-epoch checkpoints (and the time limit's): the next call resumes at
/// e.done. Returns true when the time limit stops the call (result says where).
bool MidEpochCheckpoint(const RunContext& ctx, const EpochRun& e, CheckpointDue due, Clock::time_point now,
                        Clock::time_point* last_save, TrainResult* result) {
  const TrainOptions& opt = ctx.opt;
  if (!(e.done < e.order.size() && (due.stop || due.save))) return false;
  CheckpointMeta meta{ctx.config, ctx.stage, e.epoch - 1, 0, {}};
  meta.epoch_samples = static_cast<int64_t>(e.done);
  meta.epoch_sums = e.stats.terms;
  meta.epoch_sums["loss"] = e.stats.loss;
  AverageRunningStats(ctx);
  if (ctx.rank0) SaveCheckpoint(opt.out_path, meta, ctx.net, &ctx.optimizer);
  *last_save = now;
  if (!due.stop) return false;
  Log().info("[{}] time limit: stopped in epoch {} after {} of {} samples; {} written, --resume continues", ctx.stage,
             e.epoch, e.done, e.order.size(), opt.out_path);
  result->stopped_by_time_limit = true;
  result->stopped_epoch = e.epoch;
  result->stopped_samples = static_cast<int64_t>(e.done);
  result->stopped_epoch_size = static_cast<int64_t>(e.order.size());
  return true;
}

/// The progress line: loss terms so far, samples/s and the stage's ETA.
void LogProgress(const RunContext& ctx, const EpochRun& e, double elapsed_s) {
  const double sps = (e.done - e.first) / std::max(elapsed_s, 1e-9);
  const double remaining =
      ((ctx.total_epochs - e.epoch) * static_cast<double>(e.order.size()) + (e.order.size() - e.done)) / sps;
  std::string t;
  for (auto& [k, v] : e.stats.terms) t += fmt::format(" {} {:.4f}", k, v / e.done);
  Log().info("[{}] epoch {}/{} sample {}/{} steps {} loss {:.4f} ({} ) {:.2f} samples/s ETA {}", ctx.stage, e.epoch,
             ctx.total_epochs, e.done, e.order.size(), e.steps_cfg, e.stats.loss / e.done, t, sps,
             FormatDuration(remaining));
}

/// The validation scores of EpochStats on `validation`; leaves the net in
/// train mode.
void ValidateEpoch(const RunContext& ctx, const SampleSource& validation, EpochStats* stats) {
  OccupancyConfusion current;
  ForecastAccumulator forecast;
  const OccupancySource src =
      ctx.opt.stage == TrainStage::kFinetune ? OccupancySource::kHead : OccupancySource::kSelfSupervised;
  for (size_t i = 0; i < validation.size(); ++i) {
    TrainingSample s = validation.Get(i);
    if (!s.current.has_occupancy) continue;
    Prediction p;
    Status st = PredictWithNet(ctx.net, src, ObservationFromSample(s), &p);
    if (!st.ok()) throw InputError(s.token, "sample", st.message());
    const std::vector<uint8_t>& mask = s.current.camera_mask;
    current.Add(p.occupancy.grids[0].labels, s.current.occupancy.labels, mask.empty() ? nullptr : &mask);
    std::array<const std::vector<uint8_t>*, ForecastAccumulator::kHorizons> pred{}, gt{};
    bool all_future = true;
    for (int h = 1; h <= ForecastAccumulator::kHorizons; ++h) {
      const size_t fi = static_cast<size_t>(2 * h - 1);  // keyframes at 0.5 s: t + h s
      all_future = all_future && fi < s.future.size() && s.future[fi].has_occupancy;
      if (!all_future) break;
      pred[h - 1] = &p.occupancy.grids[h].labels;
      gt[h - 1] = &s.future[fi].occupancy.labels;
    }
    if (all_future) forecast.Add(pred, gt);
  }
  if (current.samples() > 0) stats->val_miou = current.MeanIoU();
  if (forecast.horizon(0).samples() > 0) stats->val_forecast_miou = forecast.AvgMeanIoU();
  ctx.SetTrainMode();
}

/// The epoch's means, its checkpoint, validation and summary line.
void FinishEpoch(const RunContext& ctx, EpochRun* e, const SampleSource* validation, Clock::time_point* last_save,
                 TrainResult* result) {
  EpochStats& stats = e->stats;
  const double elapsed = std::chrono::duration<double>(Clock::now() - e->t0).count();
  stats.loss /= e->order.size();
  for (auto& [k, v] : stats.terms) v /= e->order.size();
  stats.samples_per_s = (e->order.size() - e->first) / std::max(elapsed, 1e-9);
  AverageRunningStats(ctx);
  if (ctx.rank0) {
    SaveCheckpoint(ctx.opt.out_path, CheckpointMeta{ctx.config, ctx.stage, e->epoch, 0, {}}, ctx.net, &ctx.optimizer);
  }
  *last_save = Clock::now();
  if (validation && validation->size() > 0) ValidateEpoch(ctx, *validation, &stats);
  auto score = [](const std::optional<double>& v) { return v ? fmt::format("{:.4f}", *v) : std::string("-"); };
  Log().info("[{}] epoch {}/{} done: loss {:.4f}, {:.2f} samples/s{}", ctx.stage, e->epoch, ctx.total_epochs, stats.loss,
             stats.samples_per_s,
             validation ? ", val mIoU " + score(stats.val_miou) + ", forecast mIoU " + score(stats.val_forecast_miou)
                        : std::string(" (no validation set)"));
  if (ctx.opt.on_epoch) ctx.opt.on_epoch(stats);
  result->epochs.push_back(stats);
}

/// Trains one epoch. Returns false when the time limit stopped the call.
bool RunEpoch(const RunContext& ctx, int epoch, const StartPoint& start, const SampleSource* validation,
              Clock::time_point* last_save, TrainResult* result) {
  EpochRun e = StartEpoch(ctx, epoch, start);
  while (e.done < e.order.size()) {
    const bool global_step = ctx.dp.enabled() || ctx.opt.accumulate > 1;
    if (global_step) {
      TrainGlobalStep(ctx, &e, *last_save);
    } else {
      TrainBatch(ctx, &e);
    }
    const auto now = Clock::now();
    const double elapsed = std::chrono::duration<double>(now - e.t0).count();
    const CheckpointDue due = ctx.dp.enabled() ? e.due : DueAt(ctx, now, *last_save);
    if (MidEpochCheckpoint(ctx, e, due, now, last_save, result)) return false;
    if (ctx.opt.progress && ctx.rank0 && (std::chrono::duration<double>(now - e.last_log).count() > 5.0 || e.done == e.order.size())) {
      e.last_log = now;
      LogProgress(ctx, e, elapsed);
    }
  }
  FinishEpoch(ctx, &e, validation, last_save, result);
  return true;
}

/// Every rank starts from rank 0's parameters and buffers (the same seed and
/// checkpoint give the same ones; this makes sure).
void BroadcastWeights(DataParallel& dp, PreWorldNetImpl& net) {
  torch::NoGradGuard no_grad;
  for (auto& t : net.parameters()) {
    torch::Tensor d = t.detach();
    dp.Broadcast(d, "broadcasting rank 0's weights");
  }
  for (auto& t : net.buffers()) {
    torch::Tensor d = t.detach();
    dp.Broadcast(d, "broadcasting rank 0's weights");
  }
}

}  // namespace

TrainResult impl::Train(const PreWorldConfig& config, const TrainOptions& opt, const SampleSource& train,
                  const SampleSource* validation) {
  config.Validate();
  if (train.size() == 0) throw std::invalid_argument("Train: the training source has no samples");
  if (opt.out_path.empty()) throw std::invalid_argument("Train: out_path is empty");
  if (opt.accumulate < 1) throw std::invalid_argument("Train: accumulate must be >= 1");
  impl::SetIntraOpThreads(opt.threads > 0 ? opt.threads : config.train.threads);
  DataParallel dp(opt.distributed);
  torch::manual_seed(config.train.seed);
  if (config.train.trainable != "all" && opt.stage != TrainStage::kFinetune) {
    throw std::invalid_argument("Train: train.trainable " + config.train.trainable +
                                " is a fine-tuning setting (--stage finetune)");
  }
  PreWorldNet net(config);
  // What trains (and what AdamW, the gradient clipping and the all-reduce
  // see); the rest of a partial run takes no gradients.
  auto params = net->parameters();
  if (config.train.trainable != "all") {
    params = net->TrajectoryParameters();
    if (config.train.trainable == "forecast") {
      for (const auto& p : net->ForecastParameters()) params.push_back(p);
    }
    for (auto& p : net->parameters()) p.requires_grad_(false);
    for (auto& p : params) p.requires_grad_(true);
  }
  torch::optim::AdamW optimizer(params, torch::optim::AdamWOptions(config.train.lr).weight_decay(config.train.weight_decay));
  const std::string stage = TrainStageName(opt.stage);
  const StartPoint start = LoadStart(opt, stage, *net, &optimizer);
  if (config.train.reset_trajectory_output && !start.resumed) net->ZeroTrajectoryOutput();
  if (config.train.reset_forecast_output && !start.resumed) net->ZeroForecastOutput();
  if (dp.enabled()) BroadcastWeights(dp, *net);
  const int total_epochs =
      opt.epochs >= 0 ? opt.epochs
                      : (opt.stage == TrainStage::kPretrain ? config.train.pretrain_epochs : config.train.finetune_epochs);
  const ClassWeights cw = ComputeClassWeights(config, train);
  TrainResult result;
  result.parameters = CountParameters(*net);
  const RunContext ctx{config, opt, stage, *net, optimizer, params, cw, train, total_epochs, Clock::now(), dp,
                       dp.rank() == 0};
  auto last_save = ctx.call_start;
  for (int epoch = start.start_epoch + 1; epoch <= total_epochs; ++epoch) {
    if (!RunEpoch(ctx, epoch, start, validation, &last_save, &result)) return result;
  }
  if (total_epochs <= start.start_epoch && !FileExists(opt.out_path) && ctx.rank0) {
    SaveCheckpoint(opt.out_path, CheckpointMeta{config, stage, start.start_epoch, 0, {}}, *net, &optimizer);
  }
  return result;
}

}  // namespace occloop::model
