// PreWorld behind WorldModel, checkpoints, and the TorchScript model.
#include <torch/script.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>

#include "core/error.h"
#include "core/io.h"
#include "core/log.h"
#include "core/number_text.h"
#include "core/time_base.h"
#include "model/preworld_internal.h"
#include "model/registry.h"
#include "model/torch_backend.h"

namespace occloop::model {

torch::Tensor ImagesToTensor(const std::vector<const RgbImage*>& images, int width, int height) {
  std::vector<torch::Tensor> ts;
  bool same = true;
  for (const RgbImage* im : images) {
    auto t = torch::from_blob(const_cast<uint8_t*>(im->data.data()), {im->height, im->width, 3}, torch::kUInt8);
    ts.push_back(t.permute({2, 0, 1}).to(torch::kFloat32).div_(255.0f));
    same = same && im->width == width && im->height == height;
  }
  if (same) return torch::stack(ts);
  std::vector<torch::Tensor> out;
  for (auto& t : ts) {
    out.push_back(torch::nn::functional::interpolate(
                      t.unsqueeze(0), torch::nn::functional::InterpolateFuncOptions()
                                          .size(std::vector<int64_t>{height, width})
                                          .mode(torch::kBilinear)
                                          .align_corners(false))
                      .squeeze(0));
  }
  return torch::stack(out);
}

namespace {
torch::Tensor ToTensor4x4(const Isometry3& X) {
  auto t = torch::empty({4, 4}, torch::kFloat32);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) t[r][c] = static_cast<float>(X.matrix()(r, c));
  return t;
}
}  // namespace

NetInputs BuildNetInputs(PreWorldNetImpl& net, const Observation& obs) {
  const PreWorldConfig& c = net.config;
  CameraRig rig = obs.rig.Scaled(c.image_width, c.image_height);
  net.SetRig(rig.cameras);
  const int T = 1 + c.history_frames;
  std::vector<const RgbImage*> ims;
  std::vector<torch::Tensor> poses;
  const Isometry3& X_WE0 = obs.frames[0].X_WE;
  for (int t = 0; t < T; ++t) {
    const auto& fr = obs.frames[std::min<size_t>(t, obs.frames.size() - 1)];
    for (const auto& im : fr.images) ims.push_back(&im);
    if (t > 0) poses.push_back(ToTensor4x4(fr.X_WE.inverse() * X_WE0));
  }
  NetInputs in;
  in.images = ImagesToTensor(ims, c.image_width, c.image_height)
                  .view({1, T, c.num_cameras, 3, c.image_height, c.image_width});
  in.X_hist_cur = poses.empty() ? torch::zeros({1, 0, 4, 4}) : torch::stack(poses).unsqueeze(0);
  in.ego_state = torch::from_blob(const_cast<float*>(obs.ego_state.data()), {1, kEgoStateDim}, torch::kFloat32).clone();
  return in;
}

OccupancySource ResolveSource(OccupancySource source, const std::string& stage) {
  if (source != OccupancySource::kAuto) return source;
  return stage == "finetune" ? OccupancySource::kHead : OccupancySource::kSelfSupervised;
}

std::vector<uint8_t> UpsampleLabels(const torch::Tensor& labels, const OccGridSpec& mg) {
  auto l = labels.to(torch::kUInt8).contiguous();
  const uint8_t* src = l.data_ptr<uint8_t>();
  return UnpoolLabels(std::vector<uint8_t>(src, src + l.numel()), mg, Occ3dGrid());
}

std::vector<float> UpsampleProbabilities(const torch::Tensor& probabilities, const OccGridSpec& mg) {
  const OccGridSpec& G = Occ3dGrid();
  const int fx = G.nx / mg.nx, fy = G.ny / mg.ny, fz = G.nz / mg.nz;
  std::vector<float> probs;
  probs.reserve(static_cast<size_t>(kNumOcc3dClasses) * G.num_voxels());
  const torch::Tensor p = probabilities.contiguous();
  for (int c = 0; c < kNumOcc3dClasses; ++c) {
    const torch::Tensor ch = p[c].contiguous();
    const float* src = ch.data_ptr<float>();
    for (int i = 0; i < G.nx; ++i)
      for (int j = 0; j < G.ny; ++j)
        for (int k = 0; k < G.nz; ++k)
          probs.push_back(src[(static_cast<size_t>(i / fx) * mg.ny + j / fy) * mg.nz + k / fz]);
  }
  return probs;
}

torch::Tensor DownsampleLabels(const OccupancyGrid& occ, const OccGridSpec& mg) {
  std::vector<uint8_t> pooled;
  try {
    pooled = PoolLabels(occ.labels, occ.spec, mg, 0.0);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("DownsampleLabels: ") + e.what());
  }
  return torch::from_blob(pooled.data(), {mg.nx, mg.ny, mg.nz}, torch::kUInt8).to(torch::kInt64);
}

namespace {

// Four interleaved 64-bit multiply-xorshift lanes: ~0.3 ms for the 3.2 MB of
// six 128x352 float images.
uint64_t HashBytes(const void* data, size_t n, uint64_t seed) {
  constexpr uint64_t kMul = 0x9E3779B97F4A7C15ULL;
  const auto* b = static_cast<const uint8_t*>(data);
  uint64_t h[4] = {seed ^ 0x243F6A8885A308D3ULL, seed ^ 0x13198A2E03707344ULL, seed ^ 0xA4093822299F31D0ULL,
                   seed ^ 0x082EFA98EC4E6C89ULL};
  size_t i = 0;
  for (; i + 32 <= n; i += 32) {
    for (int l = 0; l < 4; ++l) {
      uint64_t w;
      std::memcpy(&w, b + i + 8 * l, 8);
      h[l] = (h[l] ^ w) * kMul;
      h[l] ^= h[l] >> 29;
    }
  }
  uint64_t tail = n;
  for (; i < n; ++i) tail = (tail ^ b[i]) * kMul;
  uint64_t r = tail;
  for (int l = 0; l < 4; ++l) {
    r = (r ^ h[l]) * kMul;
    r ^= r >> 31;
  }
  return r;
}

}  // namespace

std::vector<double> RigNumbers(const CameraRig& rig) {
  std::vector<double> r;
  for (const auto& cam : rig.cameras) {
    const auto& K = cam.intrinsics;
    r.insert(r.end(), {K.fx, K.fy, K.cx, K.cy, double(K.width), double(K.height)});
    const auto& m = cam.X_EC.matrix();
    for (int i = 0; i < 12; ++i) r.push_back(m(i % 3, i / 3));
  }
  return r;
}

uint64_t LiftCacheKey(const torch::Tensor& images, const CameraRig& rig) {
  auto im = images.contiguous();
  const std::vector<double> r = RigNumbers(rig);
  const uint64_t h = HashBytes(r.data(), r.size() * sizeof(double), static_cast<uint64_t>(im.numel()));
  return HashBytes(im.data_ptr(), static_cast<size_t>(im.numel()) * im.element_size(), h);
}

namespace {

// F_t through the cache: keyframes it holds are not lifted; the others go
// through the image encoder in one batch; the cache then holds this call's
// keyframes.
torch::Tensor EncodeVolumeCached(PreWorldNetImpl& net, const NetInputs& in, const CameraRig& rig, LiftCache* cache) {
  const int64_t T = in.images.size(1);
  std::vector<uint64_t> keys(T);
  std::vector<torch::Tensor> vols(T);
  std::vector<int64_t> missing;            // the first keyframe of each key the cache lacks
  std::map<uint64_t, int64_t> lift_index;  // key -> its row in the lifted batch
  for (int64_t t = 0; t < T; ++t) {
    keys[t] = LiftCacheKey(in.images[0][t], rig);
    for (const auto& e : cache->entries)
      if (e.key == keys[t]) vols[t] = e.volume;
    if (vols[t].defined()) {
      ++cache->hits;
    } else if (lift_index.emplace(keys[t], static_cast<int64_t>(missing.size())).second) {
      missing.push_back(t);  // a repeated frame (missing history) is lifted once
    }
  }
  if (!missing.empty()) {
    std::vector<torch::Tensor> ims;
    for (int64_t t : missing) ims.push_back(in.images[0][t]);
    auto lifted = net.LiftFrame(torch::stack(ims));  // [M, C, X, Y, Z]
    for (int64_t t = 0; t < T; ++t)
      if (!vols[t].defined()) vols[t] = lifted.narrow(0, lift_index.at(keys[t]), 1);
    cache->misses += static_cast<int64_t>(missing.size());
  }
  cache->entries.clear();
  for (int64_t t = 0; t < T; ++t) {
    bool seen = false;
    for (const auto& e : cache->entries) seen = seen || e.key == keys[t];
    if (!seen) cache->entries.push_back({keys[t], vols[t]});
  }
  std::vector<torch::Tensor> history(vols.begin() + 1, vols.end());
  return net.FuseVolumes(vols[0], history, in.X_hist_cur);
}

Pose2 WaypointPose(const Trajectory& traj, int k) {
  const Vec2 p = traj.p_E[k];
  const Vec2 prev = k == 0 ? Vec2(0, 0) : traj.p_E[k - 1];
  const Vec2 d = p - prev;
  const double yaw = d.norm() > 1e-3 ? std::atan2(d.y(), d.x()) : 0.0;
  return Pose2(p.x(), p.y(), yaw);
}

}  // namespace

Status PredictWithNet(PreWorldNetImpl& net, OccupancySource source, const Observation& obs, Prediction* out,
                      LiftCache* cache) {
  const auto t0 = std::chrono::steady_clock::now();
  Status st = ValidateObservation(obs, 0);
  if (!st.ok()) return st;
  if (static_cast<int>(obs.rig.cameras.size()) != net.config.num_cameras) {
    return {StatusCode::kInvalidInput, "observation has " + std::to_string(obs.rig.cameras.size()) +
                                           " cameras, the model was built for " +
                                           std::to_string(net.config.num_cameras)};
  }
  c10::InferenceMode inference;  // no autograd bookkeeping (lighter than NoGradGuard); nothing here trains
  net.eval();
  NetInputs in = BuildNetInputs(net, obs);
  auto volume = cache ? EncodeVolumeCached(net, in, obs.rig, cache) : net.EncodeVolume(in.images, in.X_hist_cur);
  auto ego = net.EgoFeature(in.ego_state);
  std::vector<torch::Tensor> scores;  // per horizon [18, X, Y, Z] probabilities or labels
  std::vector<torch::Tensor> labels;
  auto emit = [&](const torch::Tensor& v) {
    if (source == OccupancySource::kHead) {
      if (obs.want_probabilities) {
        auto logits = net.OccupancyLogits(v)[0];
        labels.push_back(MarginArgmax(logits, net.config.occ_head.free_logit_margin));
        scores.push_back(torch::softmax(logits, 0));
      } else {
        labels.push_back(net.OccupancyLabels(v));
      }
    } else {
      auto fields = net.Fields(v);
      labels.push_back(SelfSupervisedOccupancy(fields, net.config.render.density_threshold)[0]);
      if (obs.want_probabilities) {
        auto p_occ = torch::sigmoid(fields[0][0] - net.config.render.density_threshold);
        auto sem = torch::softmax(fields[0].narrow(0, 1, kNumSemantic), 0) * p_occ.unsqueeze(0);
        scores.push_back(torch::cat({sem, (1 - p_occ).unsqueeze(0)}, 0));
      }
    }
  };
  emit(volume);
  std::vector<torch::Tensor> offsets;
  for (int s = 1; s <= kHorizonWaypoints; ++s) {
    volume = net.ForecastStep(volume, ego);
    offsets.push_back(net.TrajectoryOffset(volume, ego, in.ego_state)[0]);
    if (s % 2 == 0) emit(volume);
  }
  auto traj = torch::cumsum(torch::stack(offsets), 0).to(torch::kFloat64).contiguous();
  if (!torch::isfinite(traj).all().item<bool>() || !torch::isfinite(volume).all().item<bool>()) {
    return {StatusCode::kNumericalError, "PreWorld produced non-finite features or trajectory"};
  }
  const double* tp = traj.data_ptr<double>();
  for (int k = 0; k < kHorizonWaypoints; ++k) out->trajectory.p_E[k] = Vec2(tp[2 * k], tp[2 * k + 1]);
  const Pose2 X_WE0 = Pose2::FromIsometry3(obs.frames[0].X_WE);
  out->occupancy.grids.clear();
  out->probabilities.clear();
  for (size_t h = 0; h < labels.size(); ++h) {
    OccupancyGrid g;
    g.labels = UpsampleLabels(labels[h], net.out_grid);
    g.t_s = obs.frames[0].t_s + static_cast<double>(h);
    g.X_WE = h == 0 ? X_WE0 : X_WE0 * WaypointPose(out->trajectory, static_cast<int>(2 * h - 1));
    out->occupancy.grids.push_back(std::move(g));
    if (obs.want_probabilities) {
      out->probabilities.push_back(UpsampleProbabilities(scores[h], net.out_grid));
    }
  }
  out->latency_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return Status::Ok();
}

// ------------------------------------------------------------ checkpoints

namespace {

// The AdamW state by parameter index ("p<i>.step", "p<i>.exp_avg",
// "p<i>.exp_avg_sq"), not through Optimizer::save, which keys its records by
// the parameters' addresses: the same training then writes the same bytes.
torch::optim::AdamW& AsAdamW(torch::optim::Optimizer& optimizer) {
  auto* adamw = dynamic_cast<torch::optim::AdamW*>(&optimizer);
  if (adamw == nullptr) throw std::invalid_argument("PreWorld checkpoints store AdamW state only");
  return *adamw;
}

std::vector<torch::Tensor> OptimizerParams(torch::optim::Optimizer& optimizer) {
  std::vector<torch::Tensor> params;
  for (auto& group : optimizer.param_groups())
    for (auto& p : group.params()) params.push_back(p);
  return params;
}

void SaveAdamWState(torch::optim::Optimizer& optimizer, torch::serialize::OutputArchive* out) {
  auto& adamw = AsAdamW(optimizer);
  const std::vector<torch::Tensor> params = OptimizerParams(adamw);
  out->write("num_params", c10::IValue(static_cast<int64_t>(params.size())));
  for (size_t i = 0; i < params.size(); ++i) {
    auto it = adamw.state().find(c10::guts::to_string(params[i].unsafeGetTensorImpl()));
    if (it == adamw.state().end()) continue;
    const auto& st = static_cast<const torch::optim::AdamWParamState&>(*it->second);
    const std::string k = "p" + std::to_string(i) + ".";
    out->write(k + "step", c10::IValue(st.step()));
    out->write(k + "exp_avg", st.exp_avg());
    out->write(k + "exp_avg_sq", st.exp_avg_sq());
    if (st.max_exp_avg_sq().defined()) out->write(k + "max_exp_avg_sq", st.max_exp_avg_sq());
  }
}

void LoadAdamWState(const std::string& path, torch::serialize::InputArchive& in, torch::optim::Optimizer* optimizer) {
  auto& adamw = AsAdamW(*optimizer);
  const std::vector<torch::Tensor> params = OptimizerParams(adamw);
  c10::IValue v;
  if (!in.try_read("num_params", v) || !v.isInt() || v.toInt() != static_cast<int64_t>(params.size())) {
    throw InputError(path, "optimizer.num_params", "expected " + std::to_string(params.size()) + " parameters");
  }
  adamw.state().clear();
  for (size_t i = 0; i < params.size(); ++i) {
    const std::string k = "p" + std::to_string(i) + ".";
    if (!in.try_read(k + "step", v)) continue;  // no step taken for this parameter yet
    auto st = std::make_unique<torch::optim::AdamWParamState>();
    torch::Tensor exp_avg, exp_avg_sq, max_sq;
    if (!v.isInt() || !in.try_read(k + "exp_avg", exp_avg) || !in.try_read(k + "exp_avg_sq", exp_avg_sq) ||
        !exp_avg.sizes().equals(params[i].sizes()) || !exp_avg_sq.sizes().equals(params[i].sizes())) {
      throw InputError(path, "optimizer." + k + "exp_avg", "expected AdamW moments shaped like parameter " + std::to_string(i));
    }
    st->step(v.toInt());
    st->exp_avg(exp_avg);
    st->exp_avg_sq(exp_avg_sq);
    if (in.try_read(k + "max_exp_avg_sq", max_sq)) st->max_exp_avg_sq(max_sq);
    adamw.state()[c10::guts::to_string(params[i].unsafeGetTensorImpl())] = std::move(st);
    // A parameter with AdamW state has had a gradient, which zero_grad keeps
    // as a zero tensor: AdamW then still steps it (weight decay, moments) in a
    // step whose loss does not reach it (the trajectory branch on a sample
    // without future waypoints). Restore that, or a resumed run departs from
    // an uninterrupted one.
    if (!params[i].grad().defined()) params[i].mutable_grad() = torch::zeros_like(params[i]);
  }
}

}  // namespace

void SaveCheckpoint(const std::string& path, const CheckpointMeta& meta, PreWorldNetImpl& net,
                    torch::optim::Optimizer* optimizer) {
  torch::serialize::OutputArchive archive;
  archive.write("config", c10::IValue(PreWorldConfigToYaml(meta.config)));
  archive.write("stage", c10::IValue(meta.stage));
  archive.write("epoch", c10::IValue(static_cast<int64_t>(meta.epoch)));
  if (meta.epoch_samples > 0) {
    archive.write("epoch_samples", c10::IValue(meta.epoch_samples));
    std::vector<std::string> keys;
    std::vector<double> sums;
    for (const auto& [k, v] : meta.epoch_sums) {
      keys.push_back(k);
      sums.push_back(v);
    }
    archive.write("epoch_sum_keys", c10::IValue(c10::List<std::string>(keys)));
    archive.write("epoch_sums", torch::tensor(sums, torch::kFloat64));
  }
  torch::serialize::OutputArchive model_archive;
  net.save(model_archive);
  archive.write("model", model_archive);
  if (optimizer) {
    torch::serialize::OutputArchive opt_archive;
    SaveAdamWState(*optimizer, &opt_archive);
    archive.write("optimizer", opt_archive);
  }
  const std::string tmp = path + ".tmp";
  archive.save_to(tmp);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    throw std::runtime_error("SaveCheckpoint: cannot rename " + tmp + " to " + path);
  }
}

namespace {
void LoadArchive(const std::string& path, torch::serialize::InputArchive* archive) {
  if (!FileExists(path)) throw InputError(path, "", "checkpoint file not found");
  try {
    archive->load_from(path);
  } catch (const c10::Error& e) {
    throw InputError(path, "", "not a readable PreWorld checkpoint");
  }
}
}  // namespace

CheckpointMeta ReadCheckpointMeta(const std::string& path) {
  torch::serialize::InputArchive archive;
  LoadArchive(path, &archive);
  CheckpointMeta meta;
  c10::IValue v;
  if (!archive.try_read("config", v) || !v.isString()) throw InputError(path, "config", "missing config in checkpoint");
  meta.config = ParsePreWorldConfig(v.toStringRef(), path + " (embedded config)");
  if (!archive.try_read("stage", v) || !v.isString()) throw InputError(path, "stage", "missing stage in checkpoint");
  meta.stage = v.toStringRef();
  if (!archive.try_read("epoch", v) || !v.isInt()) throw InputError(path, "epoch", "missing epoch in checkpoint");
  meta.epoch = static_cast<int>(v.toInt());
  if (archive.try_read("epoch_samples", v)) {
    c10::IValue keys;
    torch::Tensor sums;
    if (!v.isInt() || v.toInt() <= 0 || !archive.try_read("epoch_sum_keys", keys) || !keys.isList() ||
        !archive.try_read("epoch_sums", sums) || sums.numel() != static_cast<int64_t>(keys.toList().size())) {
      throw InputError(path, "epoch_samples", "a mid-epoch checkpoint needs its sample count and loss sums");
    }
    meta.epoch_samples = v.toInt();
    auto list = keys.toList();
    auto sd = sums.to(torch::kFloat64).contiguous();
    for (size_t i = 0; i < list.size(); ++i) meta.epoch_sums[list.get(i).toStringRef()] = sd.data_ptr<double>()[i];
  }
  return meta;
}

bool CheckpointHasOptimizer(const std::string& path) {
  torch::serialize::InputArchive archive;
  LoadArchive(path, &archive);
  torch::serialize::InputArchive opt_archive;
  return archive.try_read("optimizer", opt_archive);
}

void LoadCheckpointWeights(const std::string& path, PreWorldNetImpl& net, torch::optim::Optimizer* optimizer) {
  torch::serialize::InputArchive archive;
  LoadArchive(path, &archive);
  torch::serialize::InputArchive model_archive;
  if (!archive.try_read("model", model_archive)) throw InputError(path, "model", "missing weights in checkpoint");
  try {
    net.load(model_archive);
  } catch (const c10::Error& e) {
    throw InputError(path, "model", "weights do not match the architecture of its config");
  }
  if (optimizer) {
    torch::serialize::InputArchive opt_archive;
    if (archive.try_read("optimizer", opt_archive)) LoadAdamWState(path, opt_archive, optimizer);
  }
}

// ------------------------------------------------------------ WorldModels

namespace {

class PreWorldModel final : public WorldModel {
 public:
  PreWorldModel(PreWorldNet net, OccupancySource source, std::string name, int threads)
      : net_(std::move(net)), source_(source), name_(std::move(name)), threads_(threads) {}

  Status Predict(const Observation& obs, Prediction* out) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (threads_ > 0) impl::SetIntraOpThreads(threads_);
    try {
      return PredictWithNet(*net_, source_, obs, out, &cache_);
    } catch (const c10::Error& e) {
      return {StatusCode::kInternal, std::string("PreWorld forward failed: ") + e.what_without_backtrace()};
    }
  }
  std::string Name() const override { return name_; }
  int HistoryFrames() const override { return net_->config.history_frames; }

 private:
  PreWorldNet net_;
  OccupancySource source_;
  std::string name_;
  int threads_;
  LiftCache cache_;  // consecutive keyframes reuse the history volume
  std::mutex mutex_;
};

}  // namespace

std::unique_ptr<WorldModel> impl::LoadPreWorldModel(const std::string& ckpt_path, int threads, OccupancySource source,
                                                    std::optional<double> free_logit_margin) {
  CheckpointMeta meta = ReadCheckpointMeta(ckpt_path);
  std::string name = "preworld:" + ckpt_path;
  if (free_logit_margin) {
    meta.config.occ_head.free_logit_margin = *free_logit_margin;
    name += "," + std::string(kFreeLogitMarginOption) + "=" + ShortestDecimal(*free_logit_margin);
  }
  PreWorldNet net(meta.config);
  LoadCheckpointWeights(ckpt_path, *net, nullptr);
  net->eval();
  return std::make_unique<PreWorldModel>(net, ResolveSource(source, meta.stage), name,
                                         threads > 0 ? threads : meta.config.train.threads);
}

std::unique_ptr<WorldModel> impl::MakeUntrainedPreWorldModel(const PreWorldConfig& config, OccupancySource source) {
  torch::manual_seed(config.train.seed);
  PreWorldNet net(config);
  net->eval();
  return std::make_unique<PreWorldModel>(net, ResolveSource(source, "init"), "preworld:untrained-" + config.name,
                                         config.train.threads);
}

int64_t impl::PreWorldParameterCount(const PreWorldConfig& config) {
  PreWorldNet net(config);
  return CountParameters(*net);
}

CheckpointInfo impl::ReadCheckpointInfo(const std::string& ckpt_path) {
  const CheckpointMeta meta = ReadCheckpointMeta(ckpt_path);
  CheckpointInfo info;
  info.config = meta.config;
  info.stage = meta.stage;
  info.epoch = meta.epoch;
  info.epoch_samples = meta.epoch_samples;
  info.has_optimizer = CheckpointHasOptimizer(ckpt_path);
  info.parameters = impl::PreWorldParameterCount(meta.config);
  return info;
}

void impl::RewriteCheckpointConfig(const std::string& in_path, const PreWorldConfig& config,
                                   const std::string& out_path) {
  CheckpointMeta meta = ReadCheckpointMeta(in_path);
  // Everything but the inference settings must be what the weights were trained with.
  PreWorldConfig same = config;
  CopyInferenceSettings(meta.config, &same);
  if (PreWorldConfigToYaml(same) != PreWorldConfigToYaml(meta.config)) {
    throw InputError(in_path, "config", "only inference settings may change (occ_head.free_logit_margin, "
                                        "render.density_threshold, train.threads)");
  }
  config.Validate();
  meta.config = config;
  PreWorldNet net(meta.config);
  LoadCheckpointWeights(in_path, *net, nullptr);
  SaveCheckpoint(out_path, meta, *net, nullptr);
}

// TorchScript contract (model/README.md).
namespace {

class TorchScriptModel final : public WorldModel {
 public:
  TorchScriptModel(torch::jit::Module module, std::string path, int history)
      : module_(std::move(module)), path_(std::move(path)), history_(history) {}

  Status Predict(const Observation& obs, Prediction* out) override {
    const auto t0 = std::chrono::steady_clock::now();
    Status st = ValidateObservation(obs, 0);
    if (!st.ok()) return st;
    std::lock_guard<std::mutex> lock(mutex_);
    torch::NoGradGuard no_grad;
    const int T = 1 + history_;
    const int N = static_cast<int>(obs.rig.cameras.size());
    const int W = obs.rig.cameras[0].intrinsics.width, H = obs.rig.cameras[0].intrinsics.height;
    for (const auto& cam : obs.rig.cameras) {
      if (cam.intrinsics.width != W || cam.intrinsics.height != H) {
        return {StatusCode::kInvalidInput, "torchscript models need all cameras at one resolution"};
      }
    }
    std::vector<const RgbImage*> ims;
    std::vector<torch::Tensor> poses;
    for (int t = 0; t < T; ++t) {
      const auto& fr = obs.frames[std::min<size_t>(t, obs.frames.size() - 1)];
      for (const auto& im : fr.images) ims.push_back(&im);
      poses.push_back(ToTensor4x4(fr.X_WE));
    }
    auto images = ImagesToTensor(ims, W, H).view({1, T, N, 3, H, W});
    auto K = torch::zeros({1, N, 3, 3});
    auto X_EC = torch::zeros({1, N, 4, 4});
    for (int n = 0; n < N; ++n) {
      const auto& in = obs.rig.cameras[n].intrinsics;
      K[0][n][0][0] = in.fx;
      K[0][n][1][1] = in.fy;
      K[0][n][0][2] = in.cx;
      K[0][n][1][2] = in.cy;
      K[0][n][2][2] = 1.0;
      X_EC[0][n] = ToTensor4x4(obs.rig.cameras[n].X_EC);
    }
    auto X_WE = torch::stack(poses).unsqueeze(0);
    auto ego = torch::from_blob(const_cast<float*>(obs.ego_state.data()), {1, kEgoStateDim}, torch::kFloat32).clone();
    auto cmd = torch::full({1}, static_cast<int64_t>(obs.command), torch::kInt64);
    torch::Tensor occ, traj;
    try {
      auto result = module_.forward({images, K, X_EC, X_WE, ego, cmd});
      auto tup = result.toTuple();
      if (tup->elements().size() != 2) throw std::runtime_error("expected a tuple of 2 tensors");
      occ = tup->elements()[0].toTensor().to(torch::kFloat32);
      traj = tup->elements()[1].toTensor().to(torch::kFloat64).contiguous();
    } catch (const std::exception& e) {
      return {StatusCode::kInternal, "torchscript " + path_ + ": " + e.what()};
    }
    const OccGridSpec& G = Occ3dGrid();
    if (occ.dim() != 6 || occ.size(0) != 1 || occ.size(1) != 4 || occ.size(2) != kNumOcc3dClasses ||
        G.nx % occ.size(3) || G.ny % occ.size(4) || G.nz % occ.size(5) || traj.sizes() != torch::IntArrayRef({1, 6, 2})) {
      return {StatusCode::kInternal, "torchscript " + path_ + ": outputs " + std::to_string(occ.dim()) +
                                         "-d occupancy / trajectory of the wrong shape (see model/README.md)"};
    }
    if (!torch::isfinite(occ).all().item<bool>() || !torch::isfinite(traj).all().item<bool>()) {
      return {StatusCode::kNumericalError, "torchscript " + path_ + " produced non-finite outputs"};
    }
    OccGridSpec mg = G;
    mg.nx = static_cast<int>(occ.size(3));
    mg.ny = static_cast<int>(occ.size(4));
    mg.nz = static_cast<int>(occ.size(5));
    const double* tp = traj.data_ptr<double>();
    for (int k = 0; k < kHorizonWaypoints; ++k) out->trajectory.p_E[k] = Vec2(tp[2 * k], tp[2 * k + 1]);
    const Pose2 X_WE0 = Pose2::FromIsometry3(obs.frames[0].X_WE);
    out->occupancy.grids.clear();
    out->probabilities.clear();
    for (int h = 0; h < 4; ++h) {
      auto logits = occ[0][h];
      OccupancyGrid g;
      g.labels = UpsampleLabels(logits.argmax(0), mg);
      g.t_s = obs.frames[0].t_s + h;
      g.X_WE = h == 0 ? X_WE0 : X_WE0 * WaypointPose(out->trajectory, 2 * h - 1);
      out->occupancy.grids.push_back(std::move(g));
      if (obs.want_probabilities) {
        out->probabilities.push_back(UpsampleProbabilities(torch::softmax(logits, 0), mg));
      }
    }
    out->latency_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return Status::Ok();
  }
  std::string Name() const override { return "torchscript:" + path_; }
  int HistoryFrames() const override { return history_; }

 private:
  torch::jit::Module module_;
  std::string path_;
  int history_;
  std::mutex mutex_;
};

}  // namespace

std::unique_ptr<WorldModel> impl::LoadTorchScriptModel(const std::string& path) {
  if (!FileExists(path)) throw InputError(path, "", "TorchScript file not found");
  torch::jit::Module m;
  try {
    m = torch::jit::load(path);
  } catch (const c10::Error& e) {
    throw InputError(path, "", "not a loadable TorchScript module");
  }
  int history = 1;
  if (m.hasattr("history_frames")) {
    auto v = m.attr("history_frames");
    if (!v.isInt() || v.toInt() < 0) throw InputError(path, "history_frames", "expected a non-negative int attribute");
    history = static_cast<int>(v.toInt());
  }
  m.eval();
  return std::make_unique<TorchScriptModel>(std::move(m), path, history);
}

}  // namespace occloop::model
