#include "model/trainer.h"

#include <torch/torch.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

#include "core/error.h"
#include "core/io.h"
#include "core/log.h"
#include "metrics/occupancy.h"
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

}  // namespace

TrainResult impl::Train(const PreWorldConfig& config, const TrainOptions& opt, const SampleSource& train,
                  const SampleSource* validation) {
  config.Validate();
  if (train.size() == 0) throw std::invalid_argument("Train: the training source has no samples");
  if (opt.out_path.empty()) throw std::invalid_argument("Train: out_path is empty");
  impl::SetIntraOpThreads(opt.threads > 0 ? opt.threads : config.train.threads);
  torch::manual_seed(config.train.seed);
  PreWorldNet net(config);
  torch::optim::AdamW optimizer(net->parameters(),
                                torch::optim::AdamWOptions(config.train.lr).weight_decay(config.train.weight_decay));
  const std::string stage = TrainStageName(opt.stage);
  int start_epoch = 0;
  int64_t resume_samples = 0;                // samples of epoch start_epoch + 1 already trained
  std::map<std::string, double> resume_sums;  // ... and their loss sums
  if (opt.resume && FileExists(opt.out_path)) {
    CheckpointMeta meta = ReadCheckpointMeta(opt.out_path);
    if (meta.stage != stage) {
      throw InputError(opt.out_path, "stage", "resuming a " + stage + " run from a " + meta.stage + " checkpoint");
    }
    LoadCheckpointWeights(opt.out_path, *net, &optimizer);
    start_epoch = meta.epoch;
    resume_samples = meta.epoch_samples;
    resume_sums = meta.epoch_sums;
    if (resume_samples > 0) {
      Log().info("[{}] resuming from {} in epoch {} after {} samples", stage, opt.out_path, start_epoch + 1,
                 resume_samples);
    } else {
      Log().info("[{}] resuming from {} after epoch {}", stage, opt.out_path, start_epoch);
    }
  } else if (!opt.init_path.empty()) {
    LoadCheckpointWeights(opt.init_path, *net, nullptr);
    Log().info("[{}] initialised from {}", stage, opt.init_path);
  }
  const int total_epochs =
      opt.epochs >= 0 ? opt.epochs
                      : (opt.stage == TrainStage::kPretrain ? config.train.pretrain_epochs : config.train.finetune_epochs);
  const ClassWeights cw = ComputeClassWeights(config, train);
  const auto& L = config.loss;
  TrainResult result;
  result.parameters = CountParameters(*net);
  auto params = net->parameters();
  const auto call_start = std::chrono::steady_clock::now();
  auto last_save = call_start;

  for (int epoch = start_epoch + 1; epoch <= total_epochs; ++epoch) {
    const int curriculum = CurriculumSteps(config.train.curriculum, opt.stage, epoch, total_epochs);
    const int steps_cfg = opt.max_forecast_steps >= 0 ? std::min(curriculum, opt.max_forecast_steps) : curriculum;
    std::vector<size_t> order(train.size());
    std::iota(order.begin(), order.end(), 0);
    std::mt19937_64 shuffle_rng(static_cast<uint64_t>(config.train.seed) * 1000003ULL + epoch);
    std::shuffle(order.begin(), order.end(), shuffle_rng);
    EpochStats stats;
    stats.epoch = epoch;
    stats.forecast_steps = steps_cfg;
    const auto t0 = std::chrono::steady_clock::now();
    auto last_log = t0;
    net->train();
    size_t done = 0;  // samples of this epoch trained on
    if (epoch == start_epoch + 1 && resume_samples > 0) {
      if (resume_samples >= static_cast<int64_t>(order.size())) {
        throw InputError(opt.out_path, "epoch_samples", "a mid-epoch checkpoint after " + std::to_string(resume_samples) +
                                                            " samples of an epoch of " + std::to_string(order.size()));
      }
      done = static_cast<size_t>(resume_samples);
      stats.loss = resume_sums.count("loss") ? resume_sums.at("loss") : 0.0;
      for (const auto& [k, v] : resume_sums)
        if (k != "loss") stats.terms[k] = v;
    }
    const size_t first = done;  // where this call started the epoch
    while (done < order.size()) {
      // One optimiser step on up to batch_size consecutive samples of the
      // shuffled order that share a rig (one lift geometry per forward).
      std::vector<TrainingSample> batch;
      std::vector<NetInputs> inputs;
      std::vector<std::mt19937_64> rngs;
      while (done + batch.size() < order.size() && static_cast<int>(batch.size()) < config.train.batch_size) {
        const size_t index = order[done + batch.size()];
        TrainingSample s = train.Get(index);
        Observation obs = ObservationFromSample(s);
        Status st = ValidateObservation(obs, 0);
        if (!st.ok()) throw InputError(s.token, "sample", st.message());
        if (!batch.empty() && RigNumbers(s.rig) != RigNumbers(batch.front().rig)) break;
        inputs.push_back(BuildNetInputs(*net, obs));
        rngs.emplace_back(static_cast<uint64_t>(config.train.seed) * 0x9E3779B97F4A7C15ULL ^
                          (static_cast<uint64_t>(epoch) << 32) ^ index);
        batch.push_back(std::move(s));
      }
      const int64_t B = static_cast<int64_t>(batch.size());
      std::vector<torch::Tensor> ims, poses, states;
      for (const auto& in : inputs) {
        ims.push_back(in.images);
        poses.push_back(in.X_hist_cur);
        states.push_back(in.ego_state);
      }
      const bool lss_depth = opt.stage == TrainStage::kPretrain && L.lss_depth > 0;
      torch::Tensor depth_probs;  // [B, N, D, h, w] of the current keyframes
      auto volume = net->EncodeVolume(torch::cat(ims), torch::cat(poses), lss_depth ? &depth_probs : nullptr);
      auto ego = net->EgoFeature(torch::cat(states));
      // Forecast steps supervised per sample.
      std::vector<int> K(B);
      for (int64_t b = 0; b < B; ++b) {
        const TrainingSample& s = batch[b];
        K[b] = std::min<int>(steps_cfg, static_cast<int>(s.future.size()));
        if (opt.stage == TrainStage::kFinetune) {
          K[b] = std::min(K[b], s.num_future_waypoints);
          for (int k = 0; k < K[b]; ++k)
            if (!s.future[k].has_occupancy) {
              K[b] = k;
              break;
            }
          if (!s.current.has_occupancy) throw InputError(s.token, "occupancy", "fine-tuning needs 3D labels");
        }
      }
      const int K_max = *std::max_element(K.begin(), K.end());
      std::vector<torch::Tensor> volumes = {volume};  // [B, C, X, Y, Z] per step
      for (int step = 1; step <= K_max; ++step) volumes.push_back(net->ForecastStep(volumes.back(), ego));
      // Fine-tuning: the occupancy head runs once on the volumes of every
      // supervised (sample, step) stacked along the batch dimension, so its
      // batch norm normalises with statistics over all of them, the quantity
      // its running averages (used by Predict at every horizon) estimate.
      // Per-step calls normalise each step by its own statistics, which the
      // recursion learns to exploit: the step volumes drift in scale, and
      // eval-mode predictions (running statistics) part from train-mode ones.
      std::vector<std::vector<torch::Tensor>> logits(B);  // [sample][step] [1, 18, X, Y, Z]
      if (opt.stage == TrainStage::kFinetune) {
        std::vector<torch::Tensor> parts;
        for (int64_t b = 0; b < B; ++b)
          for (int step = 0; step <= K[b]; ++step) parts.push_back(volumes[step].narrow(0, b, 1));
        auto all = net->OccupancyLogits(torch::cat(parts)).split(1, 0);
        size_t i = 0;
        for (int64_t b = 0; b < B; ++b)
          for (int step = 0; step <= K[b]; ++step) logits[b].push_back(all[i++]);
      }
      // Each sample's loss: the mean over its supervised steps of the
      // weighted terms (plus the LSS depth loss of its current keyframe); the
      // batch's: the mean over its samples. Step-major: each step's fields
      // are rendered before the next step's are computed (computing all
      // steps' fields first measured 14 ms per Fields call against 3.8 ms).
      std::vector<std::map<std::string, torch::Tensor>> per_sample(B);
      for (int step = 0; step <= K_max; ++step) {
        const torch::Tensor fields = opt.stage == TrainStage::kPretrain ? net->Fields(volumes[step]) : torch::Tensor();
        const torch::Tensor offsets =
            step > 0 && L.trajectory > 0 ? net->TrajectoryOffset(volumes[step], ego) : torch::Tensor();
        for (int64_t b = 0; b < B; ++b) {
          if (step > K[b]) continue;
          const TrainingSample& s = batch[b];
          std::mt19937_64& rng = rngs[b];
          auto& mine = per_sample[b];
          auto add = [&](const std::string& k, const torch::Tensor& v) { mine[k] = mine.count(k) ? mine[k] + v : v; };
          const TrainingFrame& frame = *FrameAt(s, step);
          if (opt.stage == TrainStage::kPretrain) {
            // The step's keyframe and its neighbours t + step +- n, in t + step's ego frame.
            std::vector<RaySource> sources = {{&frame, Isometry3::Identity(), 1.0, false}};
            const Isometry3 X_GW = frame.X_WE.inverse();
            for (int n = 1; n <= config.render.neighbor_frames; ++n)
              for (int rel : {step - n, step + n})
                if (const TrainingFrame* f = FrameAt(s, rel))
                  sources.push_back({f, X_GW * f->X_WE, config.render.neighbor_weight, true});
            RayBatch rays = SampleRays(sources, s.rig, config.render.rays_per_step, cw.ray_balance, rng);
            if (rays.origins.defined()) {
              RenderOutput r = RenderFields(fields[b], rays.origins, rays.dirs, config.render, net->out_grid);
              add("silog", L.silog * SilogLoss(r.range * rays.zscale, rays.depth, L.silog_variance_focus));
              add("sem", L.semantic * SemanticCrossEntropy(r.semantic, rays.semantic, cw.semantic));
              add("rgb", L.rgb * RgbL1Loss(r.rgb, rays.rgb));
              if (L.distortion > 0) {
                // On the contracted distance, as NerfHead: s = u / (1 + u), ds = delta / (R (1 + u)^2).
                const double R = config.render.contraction_radius_m;
                const auto u = r.t / R;
                add("dist", L.distortion * DistortionLoss(r.weights, ContractedDistance(r.t, R),
                                                          r.delta / (R * (1 + u).pow(2))));
              }
              if (L.entropy > 0) add("entropy", L.entropy * TransmittanceEntropyLoss(r.transmittance_last));
            }
          } else {
            const auto& lg = logits[b][step];
            auto target = DownsampleLabels(frame.occupancy, net->out_grid).unsqueeze(0);
            add("focal", L.focal * FocalLoss(lg, target, cw.voxel, L.focal_gamma, L.focal_alpha, L.focal_scale));
            add("lovasz", L.lovasz * LovaszSoftmax(torch::softmax(lg, 1), target, kFreeLabel));
            add("sem_scal", L.sem_scal * SemScalLoss(lg, target));
            add("geo_scal", L.geo_scal * GeoScalLoss(lg, target, kFreeLabel));
          }
          // The trajectory loss in both stages (the authors'), on each step's offset.
          if (step > 0 && step <= s.num_future_waypoints && L.trajectory > 0) {
            const Vec2 prev = step == 1 ? Vec2(0, 0) : s.future_trajectory.p_E[step - 2];
            const Vec2 gt = s.future_trajectory.p_E[step - 1] - prev;
            auto gt_t = torch::tensor({static_cast<float>(gt.x()), static_cast<float>(gt.y())}).view({1, 1, 2});
            add("traj", L.trajectory * TrajectoryL2Loss(offsets.narrow(0, b, 1).unsqueeze(1), gt_t));
          }
        }
      }
      std::map<std::string, torch::Tensor> terms;
      int64_t supervised = 0;
      for (int64_t b = 0; b < B; ++b) {
        const TrainingSample& s = batch[b];
        auto& mine = per_sample[b];
        if (mine.empty()) continue;
        for (auto& [k, v] : mine) v = v / (K[b] + 1);
        // The LSS depth loss is on the current keyframe's images only.
        if (lss_depth) {
          const auto probs = depth_probs[b];
          mine["lss_depth"] = L.lss_depth * LssDepthLoss(probs, LssDepthBins(s.current, s.rig, probs.size(2),
                                                                               probs.size(3), config.view));
        }
        for (auto& [k, v] : mine) {
          const double x = v.item<double>();
          stats.loss += x;
          stats.terms[k] += x;
          terms[k] = terms.count(k) ? terms[k] + v : v;
        }
        ++supervised;
      }
      done += batch.size();
      if (supervised > 0) {
        torch::Tensor total;
        for (auto& [k, v] : terms) total = total.defined() ? total + v : v;
        total = total / static_cast<double>(supervised);
        optimizer.zero_grad();
        total.backward();
        torch::nn::utils::clip_grad_norm_(params, config.train.grad_clip);
        optimizer.step();
      }
      const auto now = std::chrono::steady_clock::now();
      const double elapsed = std::chrono::duration<double>(now - t0).count();
      // Mid-epoch checkpoints (and the time limit's): the next call resumes at `done`.
      const bool out_of_time =
          opt.time_limit_s > 0 && std::chrono::duration<double>(now - call_start).count() >= opt.time_limit_s;
      const bool save_due = opt.checkpoint_every_s > 0 &&
                            std::chrono::duration<double>(now - last_save).count() >= opt.checkpoint_every_s;
      if (done < order.size() && (out_of_time || save_due)) {
        CheckpointMeta meta{config, stage, epoch - 1, 0, {}};
        meta.epoch_samples = static_cast<int64_t>(done);
        meta.epoch_sums = stats.terms;
        meta.epoch_sums["loss"] = stats.loss;
        SaveCheckpoint(opt.out_path, meta, *net, &optimizer);
        last_save = now;
        if (out_of_time) {
          Log().info("[{}] time limit: stopped in epoch {} after {} of {} samples; {} written, --resume continues",
                     stage, epoch, done, order.size(), opt.out_path);
          result.stopped_by_time_limit = true;
          result.stopped_epoch = epoch;
          result.stopped_samples = static_cast<int64_t>(done);
          result.stopped_epoch_size = static_cast<int64_t>(order.size());
          return result;
        }
      }
      if (opt.progress && (std::chrono::duration<double>(now - last_log).count() > 5.0 || done == order.size())) {
        last_log = now;
        const double sps = (done - first) / std::max(elapsed, 1e-9);
        const double remaining =
            ((total_epochs - epoch) * static_cast<double>(order.size()) + (order.size() - done)) / sps;
        std::string t;
        for (auto& [k, v] : stats.terms) t += fmt::format(" {} {:.4f}", k, v / done);
        Log().info("[{}] epoch {}/{} sample {}/{} steps {} loss {:.4f} ({} ) {:.2f} samples/s ETA {}", stage, epoch,
                   total_epochs, done, order.size(), steps_cfg, stats.loss / done, t, sps,
                   FormatDuration(remaining));
      }
    }
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    stats.loss /= order.size();
    for (auto& [k, v] : stats.terms) v /= order.size();
    stats.samples_per_s = (order.size() - first) / std::max(elapsed, 1e-9);
    SaveCheckpoint(opt.out_path, CheckpointMeta{config, stage, epoch, 0, {}}, *net, &optimizer);
    last_save = std::chrono::steady_clock::now();
    if (validation && validation->size() > 0) {
      OccupancyConfusion current;
      ForecastAccumulator forecast;
      const OccupancySource src =
          opt.stage == TrainStage::kFinetune ? OccupancySource::kHead : OccupancySource::kSelfSupervised;
      for (size_t i = 0; i < validation->size(); ++i) {
        TrainingSample s = validation->Get(i);
        if (!s.current.has_occupancy) continue;
        Prediction p;
        Status st = PredictWithNet(*net, src, ObservationFromSample(s), &p);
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
      if (current.samples() > 0) stats.val_miou = current.MeanIoU();
      if (forecast.horizon(0).samples() > 0) stats.val_forecast_miou = forecast.AvgMeanIoU();
      net->train();
    }
    auto score = [](const std::optional<double>& v) { return v ? fmt::format("{:.4f}", *v) : std::string("-"); };
    Log().info("[{}] epoch {}/{} done: loss {:.4f}, {:.2f} samples/s{}", stage, epoch, total_epochs, stats.loss,
               stats.samples_per_s,
               validation ? ", val mIoU " + score(stats.val_miou) + ", forecast mIoU " + score(stats.val_forecast_miou)
                          : std::string(" (no validation set)"));
    if (opt.on_epoch) opt.on_epoch(stats);
    result.epochs.push_back(stats);
  }
  if (total_epochs <= start_epoch && !FileExists(opt.out_path)) {
    SaveCheckpoint(opt.out_path, CheckpointMeta{config, stage, start_epoch, 0, {}}, *net, &optimizer);
  }
  return result;
}

}  // namespace occloop::model
