// PreWorld CPU benchmarks (issue 5): the machine's matrix-product peak
// through libtorch, `small` inference latency and achieved GFLOP/s (6 cameras
// + 1 history frame, 2 threads), training samples/s per stage, and the
// `paper` config's parameter count and CPU forward time.
//
//   build-model/bench/model/bench_model [--benchmark_filter=...]
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <chrono>
#include <cstdio>

#include "core/log.h"
#include "model/preworld_internal.h"
#include "model/trainer.h"
#include "tests/model/synthetic_scene.h"

namespace occloop::model {
namespace {

}  // namespace
std::string ConfigPath(const std::string& name) { return std::string(OCCLOOP_ROOT_DIR) + "/model/configs/" + name + ".yaml"; }

namespace {
// Multiply-adds x 2 of the convolutions and linear layers of one Predict
// (two keyframes through the image encoder and lift; 3D encoder; occupancy
// head at t, t+1, t+2, t+3 s; six forecasting steps and trajectory heads).
double InferenceFlops(const PreWorldConfig& c) {
  const auto& b = c.backbone;
  const double images = c.num_cameras * (1.0 + c.history_frames);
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
  const int C = c.volume.channels;
  double v = V;
  int cin = C * (1 + c.history_frames);
  for (size_t l = 0; l < c.encoder3d.channels.size(); ++l) {
    const int co = c.encoder3d.channels[l];
    if (c.encoder3d.strides[l] == 2) v /= (c.volume.nz % 2 == 0 ? 8 : 4);
    f += 2 * v * 27 * (cin * co + co * co) + 2 * v * cin * co + 2 * v * co * C;
    cin = co;
  }
  f += 2 * V * 27 * C * C;  // final conv
  const auto& oh = c.occ_head;
  const double head = 2 * V * (oh.kernel * oh.kernel * oh.kernel * C * oh.hidden1 + oh.hidden1 * oh.hidden2 +
                               oh.hidden2 * kNumOcc3dClasses);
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
  torch::set_num_threads(static_cast<int>(state.range(0)));
  auto a = torch::rand({2048, 2048}), b = torch::rand({2048, 2048});
  torch::mm(a, b);
  for (auto _ : state) benchmark::DoNotOptimize(torch::mm(a, b));
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * 2048 * 2048 * 2048 * 1e-9 * state.iterations(),
                                                 benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MatmulPeak)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Inference(benchmark::State& state, const std::string& name) {
  PreWorldConfig c = LoadPreWorldConfig(ConfigPath(name));
  c.train.threads = static_cast<int>(state.range(0));
  auto m = MakeUntrainedPreWorldModel(c);
  Observation obs = MakeObservation(c);
  Prediction p;
  if (!m->Predict(obs, &p).ok()) state.SkipWithError("predict failed");
  for (auto _ : state) m->Predict(obs, &p);
  const double flops = InferenceFlops(c);
  state.counters["GFLOP"] = flops * 1e-9;
  state.counters["GFLOP/s"] = benchmark::Counter(flops * 1e-9 * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["params_M"] = PreWorldParameterCount(c) * 1e-6;
}
BENCHMARK_CAPTURE(BM_Inference, tiny, std::string("tiny"))->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Inference, small, std::string("small"))->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK_CAPTURE(BM_Inference, paper, std::string("paper"))->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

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

// OCCLOOP_PROFILE=<config> writes a Chrome trace of one Predict to
// /tmp/occloop_<config>_predict.json instead of benchmarking.
int main(int argc, char** argv) {
  if (const char* cfg = std::getenv("OCCLOOP_PROFILE")) {
    using namespace occloop::model;
    PreWorldConfig c = LoadPreWorldConfig(ConfigPath(cfg));
    auto m = MakeUntrainedPreWorldModel(c);
    Observation obs = MakeObservation(c);
    Prediction p;
    m->Predict(obs, &p);
    {
      torch::autograd::profiler::RecordProfile guard(std::string("/tmp/occloop_") + cfg + "_predict.json");
      m->Predict(obs, &p);
    }
    std::printf("latency %.1f ms\n", p.latency_ms);
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
