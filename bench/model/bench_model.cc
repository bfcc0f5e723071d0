// PreWorld CPU benchmarks (issue 5): the machine's matrix-product peak
// through libtorch, `small` inference latency and achieved GFLOP/s (6 cameras
// + 1 history frame, 2 threads), training samples/s per stage, and the
// `paper` config's parameter count and CPU forward time.
//
//   build-model/bench/model/bench_model [--benchmark_filter=...]
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>

#include "core/allocator.h"
#include "core/log.h"
#include "model/preworld_internal.h"
#include "model/threads.h"
#include "model/trainer.h"
#include "fixtures/synthetic_sample.h"

namespace occloop::model {
namespace {

}  // namespace
std::string ConfigPath(const std::string& name) { return std::string(OCCLOOP_ROOT_DIR) + "/model/configs/" + name + ".yaml"; }

namespace {
// Multiply-adds x 2 of the convolutions and linear layers of one Predict:
// `lifted` keyframes through the image encoder and lift (2 cold, 1 when the
// history volume comes from the cache); BEV volume encoder; occupancy head at
// t, t+1, t+2, t+3 s; six forecasting steps and trajectory heads.
double InferenceFlops(const PreWorldConfig& c, int lifted) {
  const auto& b = c.backbone;
  const double images = c.num_cameras * static_cast<double>(lifted);
  double h = c.image_height / 2.0, w = c.image_width / 2.0;
  double f = 2 * h * w * 27 * 3 * b.stem_channels;  // stem
  if (b.stem_pool) h /= 2, w /= 2;
  int in = b.stem_channels;
  std::vector<double> hs, ws;
  for (size_t s = 0; s < b.channels.size(); ++s) {
    for (int k = 0; k < b.blocks[s]; ++k) {
      const int st = k == 0 ? b.strides[s] : 1;
      const double ho = h / st, wo = w / st;
      const int out = b.channels[s];
      if (b.block == "basic") {
        f += 2 * ho * wo * 9 * (in * out + out * out);
      } else {
        const int wd = out / 4;
        f += 2 * (h * w * in * wd + ho * wo * 9 * wd * wd + ho * wo * wd * out);
      }
      if (in != out || st != 1) f += 2 * ho * wo * in * out;
      h = ho, w = wo, in = out;
    }
    hs.push_back(h), ws.push_back(w);
  }
  const size_t n = b.channels.size();
  const double fh = hs[n - 2], fw = ws[n - 2];
  f += 2 * fh * fw * 9 * ((b.channels[n - 2] + b.channels[n - 1]) * b.neck_channels + b.neck_channels * b.neck_channels);
  f += 2 * fh * fw * (9 * b.neck_channels * b.neck_channels + b.neck_channels * (c.view.num_bins() + c.volume.channels));
  f += 2 * fh * fw * c.view.num_bins() * c.volume.channels;  // lift outer product
  f *= images;
  const double V = double(c.volume.nx) * c.volume.ny * c.volume.nz;
  const double A = double(c.volume.nx) * c.volume.ny;  // BEV cells
  const int C = c.volume.channels, Z = c.volume.nz;
  const int fk = c.encoder3d.final_kernel;
  if (c.encoder3d.kind == "resnet3d") {
    // The authors' 3D ResNet stages (projection shortcut on each stage's first block), FPN fuse, final conv.
    double v = V;
    int cin = C * (1 + c.history_frames), sum = 0;
    for (size_t l = 0; l < c.encoder3d.channels.size(); ++l) {
      const int co = c.encoder3d.channels[l];
      if (c.encoder3d.strides[l] == 2) v /= 8;
      for (int k = 0; k < c.encoder3d.blocks[l]; ++k) {
        const int ci = k == 0 ? cin : co;
        f += 2 * v * 27 * (ci * co + co * co) + (k == 0 ? 2 * v * 27 * ci * co : 0.0);
      }
      cin = co;
      sum += co;
    }
    f += 2 * V * sum * C + 2 * V * fk * fk * fk * C * C;
  } else {
    // BEV volume encoder over height-stacked channels.
    double a = A;
    int cin = C * Z * (1 + c.history_frames);
    const int cout = C * Z;
    for (size_t l = 0; l < c.encoder3d.channels.size(); ++l) {
      const int co = c.encoder3d.channels[l];
      if (c.encoder3d.strides[l] == 2) a /= 4;
      f += 2 * a * 9 * (cin * co + co * co) + 2 * a * cin * co + 2 * a * co * cout;
      cin = co;
    }
    if (c.encoder3d.strides[0] != 1) f += 2 * A * C * Z * (1 + c.history_frames) * cout;  // input lateral
    f += 2 * A * fk * fk * cout * cout;  // final conv
  }
  const auto& oh = c.occ_head;
  double head = 0;
  if (c.ChannelToHeight()) {
    // Channel-to-height: 3x3 BEV conv at the volume's X x Y, 1x1 convs at the output's.
    const double out_cells = double(c.output.nx) * c.output.ny;
    head = 2 * A * 9 * C * Z * oh.hidden1 + 2 * out_cells * (oh.hidden1 * oh.hidden2 + oh.hidden2 * kNumOcc3dClasses * c.output.nz);
  } else {
    head = 2 * V * (oh.kernel * oh.kernel * oh.kernel * C * oh.hidden1 + oh.hidden1 * oh.hidden2 +
                    oh.hidden2 * kNumOcc3dClasses);
  }
  f += 4 * head;
  f += 6 * 2 * V * (C * 4 * C + 4 * C * C);  // forecasting MLP per voxel
  f += 6 * 2 * (V / 8) * 8 * C * c.trajectory.channels[0];  // first traj conv dominates
  return f;
}

}  // namespace
Observation MakeObservation(const PreWorldConfig& c) {
  CameraRig rig = NuScenesRig().Scaled(c.image_width, c.image_height);
  auto s = occloop::testing::MakeSyntheticSample(occloop::testing::TwoTestScenes()[0], rig, 0, c.history_frames, 0,
                                                 "bench", false);
  return ObservationFromSample(s);
}
namespace {

void BM_MatmulPeak(benchmark::State& state) {
  SetIntraOpThreads(static_cast<int>(state.range(0)));
  auto a = torch::rand({2048, 2048}), b = torch::rand({2048, 2048});
  torch::mm(a, b);
  for (auto _ : state) benchmark::DoNotOptimize(torch::mm(a, b));
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * 2048 * 2048 * 2048 * 1e-9 * state.iterations(),
                                                 benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MatmulPeak)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// A closed loop's keyframe sequence: observation k has image set k as its
// current frame and image set k - 1 as its history (cyclic over kSeq, each set
// the synthetic frame with its first byte changed), so that with the model's
// lift cache each Predict lifts one keyframe, as on consecutive keyframes.
constexpr int kSeq = 8;
std::vector<Observation> ObservationSequence(const PreWorldConfig& c) {
  Observation base = MakeObservation(c);
  std::vector<std::vector<RgbImage>> sets(kSeq, base.frames[0].images);
  for (int k = 0; k < kSeq; ++k)
    for (auto& im : sets[k]) im.data[0] = static_cast<uint8_t>(17 * k);
  std::vector<Observation> seq(kSeq, base);
  for (int k = 0; k < kSeq; ++k) {
    seq[k].frames[0].images = sets[k];
    for (size_t h = 1; h < seq[k].frames.size(); ++h) seq[k].frames[h].images = sets[(k + kSeq - h) % kSeq];
  }
  return seq;
}

// Arg 0: intra-op threads; arg 1: 1 = consecutive keyframes (history volume
// from the cache), 0 = cold (every keyframe lifted: the same observation is
// never repeated and a fresh model is used... here the cache is defeated by
// predicting on observations whose frames were never seen).
// "small_coarse_heads": `small` with the heads it had before the output grid
// (per-voxel 1x1x1 heads on the 50x50x4 volume, widths 16 and 8), to measure
// what the 100x100x16 channel-to-height output costs.
PreWorldConfig BenchConfig(const std::string& name) {
  if (name != "small_coarse_heads") return LoadPreWorldConfig(ConfigPath(name));
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath("small"));
  c.output = OutputConfig{};
  c.occ_head.kernel = 1;
  c.occ_head.hidden1 = 16;
  c.occ_head.hidden2 = 8;
  c.Validate();
  return c;
}

void BM_Inference(benchmark::State& state, const std::string& name) {
  PreWorldConfig c = BenchConfig(name);
  c.train.threads = static_cast<int>(state.range(0));
  const bool warm = state.range(1) != 0;
  SetIntraOpThreads(c.train.threads);
  PreWorldNet net(c);
  net->eval();
  std::vector<Observation> seq = ObservationSequence(c);
  LiftCache cache;
  Prediction p;
  if (!PredictWithNet(*net, OccupancySource::kHead, seq[0], &p, warm ? &cache : nullptr).ok()) {
    state.SkipWithError("predict failed");
  }
  size_t k = 1;
  std::vector<double> ms;
  for (auto _ : state) {
    PredictWithNet(*net, OccupancySource::kHead, seq[k++ % kSeq], &p, warm ? &cache : nullptr);
    ms.push_back(p.latency_ms);
  }
  std::sort(ms.begin(), ms.end());
  const double flops = InferenceFlops(c, warm ? 1 : 1 + c.history_frames);
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["GFLOP"] = flops * 1e-9;
  state.counters["GFLOP/s"] = flops * 1e-9 / (ms[ms.size() / 2] * 1e-3);
  state.counters["params_M"] = CountParameters(*net) * 1e-6;
  if (warm) state.counters["cache_hits"] = static_cast<double>(cache.hits);
}
BENCHMARK_CAPTURE(BM_Inference, tiny, std::string("tiny"))->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK_CAPTURE(BM_Inference, small, std::string("small"))->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Inference, small_coarse_heads, std::string("small_coarse_heads"))->Args({1, 1})->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Inference, paper, std::string("paper"))->Args({2, 0})->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

void BM_Train(benchmark::State& state, const std::string& name, TrainStage stage) {
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath(name));
  c.train.threads = static_cast<int>(state.range(0));
  CameraRig rig = NuScenesRig().Scaled(c.image_width, c.image_height);
  std::vector<TrainingSample> samples = {
      occloop::testing::MakeSyntheticSample(occloop::testing::TwoTestScenes()[0], rig, 0, 1, 6, "a", false)};
  InMemorySampleSource src(samples);
  const std::string out = "/tmp/occloop_bench_model_" + std::to_string(::getpid()) + ".ckpt";
  double sps = 0;
  for (auto _ : state) {
    TrainOptions o;
    o.stage = stage;
    o.out_path = out;
    o.epochs = 3;  // the curriculum's 2 forecast steps
    o.progress = false;
    TrainResult r = Train(c, o, src, nullptr);
    sps = r.epochs.back().samples_per_s;
  }
  state.counters["samples/s"] = sps;
  std::remove(out.c_str());
}
BENCHMARK_CAPTURE(BM_Train, tiny_pretrain, std::string("tiny"), TrainStage::kPretrain)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Train, tiny_finetune, std::string("tiny"), TrainStage::kFinetune)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Train, small_pretrain, std::string("small"), TrainStage::kPretrain)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Train, small_finetune, std::string("small"), TrainStage::kFinetune)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace occloop::model

namespace occloop::model {
namespace {
double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}
// Median wall time (ms) of fn over reps calls; prints the median CPU time of
// this thread too (on a loaded machine the wall time includes waiting for a
// core; with one intra-op thread the CPU time is the compute).
template <typename Fn>
std::string MedianMs(int reps, Fn fn) {
  std::vector<double> ms, cpu;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = ThreadCpuMs();
    fn();
    cpu.push_back(ThreadCpuMs() - c0);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  std::sort(cpu.begin(), cpu.end());
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%8.2f ms wall %8.2f ms cpu", ms[ms.size() / 2], cpu[cpu.size() / 2]);
  return buf;
}

// Time per stage of one Predict (medians of 15), then a Chrome trace.
void Profile(const std::string& cfg) {
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath(cfg));
  SetIntraOpThreads(c.train.threads);
  PreWorldNet net(c);
  net->eval();
  torch::NoGradGuard no_grad;
  std::vector<Observation> seq = ObservationSequence(c);
  NetInputs in = BuildNetInputs(*net, seq[0]);
  auto cur = in.images[0][0].unsqueeze(0);
  torch::Tensor lss, vol, ego, v2;
  const int reps = 15;
  std::printf("%-28s %s\n", "build inputs", MedianMs(reps, [&] { in = BuildNetInputs(*net, seq[0]); }).c_str());
  std::printf("%-28s %s\n", "cache key (1 keyframe)", MedianMs(reps, [&] { LiftCacheKey(in.images[0][0], seq[0].rig); }).c_str());
  auto x = (cur.reshape({c.num_cameras, 3, c.image_height, c.image_width}) - net->image_mean) / net->image_std;
  torch::Tensor feat;
  std::printf("%-28s %s\n", "image encoder (6 images)", MedianMs(reps, [&] { feat = net->image_encoder->forward(x); }).c_str());
  std::printf("%-28s %s\n", "depth net (6 images)", MedianMs(reps, [&] { net->depth_net->forward(feat); }).c_str());
  std::printf("%-28s %s\n", "LiftFrame (6 images)", MedianMs(reps, [&] { lss = net->LiftFrame(cur); }).c_str());
  std::vector<torch::Tensor> hist(c.history_frames, lss);
  std::printf("%-28s %s\n", "AlignVolume", MedianMs(reps, [&] { AlignVolume(lss, in.X_hist_cur.select(1, 0), net->grid); }).c_str());
  std::printf("%-28s %s\n", "FuseVolumes (align+encoder)", MedianMs(reps, [&] { vol = net->FuseVolumes(lss, hist, in.X_hist_cur); }).c_str());
  ego = net->EgoFeature(in.ego_state);
  std::printf("%-28s %s\n", "ForecastStep x6", MedianMs(reps, [&] { v2 = vol; for (int s = 0; s < 6; ++s) v2 = net->ForecastStep(v2, ego); }).c_str());
  {  // ForecastStep's parts (x6): libtorch 1.13's softplus (a scalar log1p) is ~45 % of it
    const auto x = vol.flatten(2);
    torch::Tensor h, sp;
    std::printf("%-28s %s\n", "  fusion matmul x6", MedianMs(reps, [&] { for (int s = 0; s < 6; ++s) h = torch::matmul(net->fusion_volume->weight, x); }).c_str());
    std::printf("%-28s %s\n", "  bias + ego adds x6", MedianMs(reps, [&] { for (int s = 0; s < 6; ++s) h = h + net->fusion_volume->bias.view({1, -1, 1}) + net->fusion_ego(ego).view({1, -1, 1}); }).c_str());
    std::printf("%-28s %s\n", "  softplus x6", MedianMs(reps, [&] { for (int s = 0; s < 6; ++s) sp = torch::nn::functional::softplus(h); }).c_str());
    std::printf("%-28s %s\n", "  out matmul x6", MedianMs(reps, [&] { for (int s = 0; s < 6; ++s) torch::matmul(net->fusion_out->weight, sp); }).c_str());
  }
  std::printf("%-28s %s\n", "TrajectoryOffset x6", MedianMs(reps, [&] { for (int s = 0; s < 6; ++s) net->TrajectoryOffset(vol, ego, in.ego_state); }).c_str());
  std::printf("%-28s %s\n", "OccupancyLogits+argmax x4", MedianMs(reps, [&] { for (int s = 0; s < 4; ++s) net->OccupancyLogits(vol)[0].argmax(0); }).c_str());
  if (net->occ_bev) {  // the channel-to-height head's parts (x4)
    auto& hh = net->occ_bev;
    const int64_t C = vol.size(1), X = vol.size(2), Y = vol.size(3), Z = vol.size(4);
    torch::Tensor bev, pre, up, p1, p2;
    std::printf("%-28s %s\n", "  to BEV (permute) x4", MedianMs(reps, [&] { for (int s = 0; s < 4; ++s) bev = vol.permute({0, 1, 4, 2, 3}).reshape({1, C * Z, X, Y}); }).c_str());
    std::printf("%-28s %s\n", "  3x3 conv+BN+ReLU x4", MedianMs(reps, [&] { for (int s = 0; s < 4; ++s) pre = hh->pre->forward(bev); }).c_str());
    std::printf("%-28s %s\n", "  bilinear x2 x4", MedianMs(reps, [&] { for (int s = 0; s < 4; ++s) up = torch::nn::functional::interpolate(pre, torch::nn::functional::InterpolateFuncOptions().size(std::vector<int64_t>{hh->out_nx, hh->out_ny}).mode(torch::kBilinear).align_corners(false)); }).c_str());
    auto mods = hh->post->children();
    std::printf("%-28s %s\n", "  1x1 conv 32 x4", MedianMs(reps, [&] { for (int s = 0; s < 4; ++s) p1 = mods[0]->as<torch::nn::Conv2d>()->forward(up); }).c_str());
    std::printf("%-28s %s\n", "  BN+ReLU x4", MedianMs(reps, [&] { for (int s = 0; s < 4; ++s) p1 = torch::relu(mods[1]->as<torch::nn::BatchNorm2d>()->forward(p1)); }).c_str());
    std::printf("%-28s %s\n", "  1x1 conv to 18x16 x4", MedianMs(reps, [&] { for (int s = 0; s < 4; ++s) p2 = mods.back()->as<torch::nn::Conv2d>()->forward(p1); }).c_str());
  }
  std::printf("%-28s %s\n", "OccupancyLabels x4", MedianMs(reps, [&] { for (int s = 0; s < 4; ++s) net->OccupancyLabels(vol); }).c_str());
  std::printf("%-28s %s\n", "Fields+PreWorld-S x4", MedianMs(reps, [&] { for (int s = 0; s < 4; ++s) SelfSupervisedOccupancy(net->Fields(vol), 1.0); }).c_str());
  auto labels = net->OccupancyLogits(vol)[0].argmax(0);
  std::printf("%-28s %s\n", "UpsampleLabels x4", MedianMs(reps, [&] { for (int s = 0; s < 4; ++s) UpsampleLabels(labels, net->out_grid); }).c_str());
  Prediction p;
  std::printf("%-28s %s\n", "Predict cold (2 keyframes)", MedianMs(reps, [&] { PredictWithNet(*net, OccupancySource::kHead, seq[1], &p); }).c_str());
  LiftCache cache;
  size_t k = 0;
  std::printf("%-28s %s\n", "Predict consecutive (cache)", MedianMs(reps, [&] { PredictWithNet(*net, OccupancySource::kHead, seq[k++ % kSeq], &p, &cache); }).c_str());
  std::printf("GFLOP cold %.3f, consecutive %.3f; parameters %lld\n", InferenceFlops(c, 1 + c.history_frames) * 1e-9,
              InferenceFlops(c, 1) * 1e-9, static_cast<long long>(CountParameters(*net)));
  {
    torch::autograd::profiler::RecordProfile guard(std::string("/tmp/occloop_") + cfg + "_predict.json");
    PredictWithNet(*net, OccupancySource::kHead, seq[k++ % kSeq], &p, &cache);
  }
}
}  // namespace
}  // namespace occloop::model

// OCCLOOP_PROFILE=<config> prints the time per stage of Predict and writes a
// Chrome trace of one to /tmp/occloop_<config>_predict.json instead of
// benchmarking.
int main(int argc, char** argv) {
  occloop::ConfigureAllocator();  // as occloop itself (core/allocator.h)
  if (const char* cfg = std::getenv("OCCLOOP_PROFILE")) {
    occloop::model::Profile(cfg);
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
