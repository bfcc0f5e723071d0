#include "openloop/predictor.h"

#include <cmath>
#include <mutex>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "core/io.h"
#include "core/npz.h"
#include "model/config.h"
#include "model/registry.h"

namespace occloop::openloop {

namespace {

const std::array<const char*, 4> kOccKeys = {"semantics", "semantics_1s", "semantics_2s", "semantics_3s"};

// The ground truth, or (with a coarse grid) the ground truth pooled onto it
// and upsampled back.
class OraclePredictor final : public SamplePredictor {
 public:
  explicit OraclePredictor(std::optional<OccGridSpec> coarse = std::nullopt) : coarse_(coarse) {}
  void Predict(const OpenLoopDataset&, size_t, const SampleGroundTruth& gt, SamplePrediction* out,
               std::optional<SkipReason>*) override {
    for (int h = 0; h < 4; ++h) {
      if (!gt.labels[h]) {
        out->occupancy_missing[h] = gt.label_missing[h];
      } else if (coarse_) {
        out->occupancy[h] = UnpoolLabels(PoolLabels(gt.labels[h]->semantics, Occ3dGrid(), *coarse_, kOracleMinFraction),
                                         *coarse_, Occ3dGrid());
      } else {
        out->occupancy[h] = gt.labels[h]->semantics;
      }
    }
    if (gt.full_future) out->trajectory = gt.trajectory;
    else out->trajectory_missing = {"no 6 future keyframes", "sample " + gt.token + ": the oracle has no ground-truth trajectory"};
  }

 private:
  static constexpr double kOracleMinFraction = 0.25;
  std::optional<OccGridSpec> coarse_;
};

// "oracle:NXxNYxNZ" -> the grid. @throws InputError.
OccGridSpec ParseOracleGrid(const std::string& spec) {
  const std::string dims = spec.substr(std::string("oracle:").size());
  int nx = 0, ny = 0, nz = 0;
  char x1 = 0, x2 = 0;
  std::istringstream in(dims);
  in >> nx >> x1 >> ny >> x2 >> nz;
  if (!in || x1 != 'x' || x2 != 'x' || !in.eof()) {
    throw InputError("--model", spec, "expected oracle:NXxNYxNZ, e.g. oracle:100x100x16");
  }
  try {
    return CoarserGrid(Occ3dGrid(), nx, ny, nz);
  } catch (const std::invalid_argument& e) {
    throw InputError("--model", spec, std::string("expected a grid dividing 200x200x16: ") + e.what());
  }
}

class ModelPredictor final : public SamplePredictor {
 public:
  explicit ModelPredictor(std::unique_ptr<model::WorldModel> m) : model_(std::move(m)) {}
  void Predict(const OpenLoopDataset& data, size_t sample, const SampleGroundTruth&, SamplePrediction* out,
               std::optional<SkipReason>* failure) override {
    std::string category;
    const Status obs_status = data.BuildObservation(sample, model_->HistoryFrames(), &obs_, &category);
    if (!obs_status.ok()) {
      *failure = SkipReason{category, obs_status.message()};
      return;
    }
    model::Prediction p;
    const Status st = model_->Predict(obs_, &p);
    if (!st.ok()) {
      *failure = SkipReason{std::string("model ") + StatusCodeName(st.code()),
                            "sample " + data.token(sample) + ": " + model_->Name() + ": " + st.message()};
      return;
    }
    out->latency_ms = p.latency_ms;
    const size_t n = Occ3dGrid().num_voxels();
    for (int h = 0; h < 4; ++h) {
      if (h < static_cast<int>(p.occupancy.grids.size()) && p.occupancy.grids[h].labels.size() == n) {
        out->occupancy[h] = std::move(p.occupancy.grids[h].labels);
      } else {
        out->occupancy_missing[h] = {"model gave no grid", model_->Name() + " gave no " + kOccKeys[h] + " grid on the Occ3D grid"};
      }
    }
    if (p.trajectory.AllFinite()) out->trajectory = p.trajectory;
    else out->trajectory_missing = {"model trajectory not finite", model_->Name() + ": " + p.trajectory.DebugString()};
  }

 private:
  std::unique_ptr<model::WorldModel> model_;
  model::Observation obs_;  // reused: image buffers keep their capacity
};

class DumpPredictor final : public SamplePredictor {
 public:
  explicit DumpPredictor(std::string dir) : dir_(std::move(dir)) {}
  void Predict(const OpenLoopDataset& data, size_t sample, const SampleGroundTruth&, SamplePrediction* out,
               std::optional<SkipReason>*) override {
    *out = ReadDumpedPrediction(dir_, data.token(sample));
  }

 private:
  std::string dir_;
};

}  // namespace

PredictorFactory MakePredictorFactory(const std::string& spec) {
  if (spec == "oracle") return [] { return std::make_unique<OraclePredictor>(); };
  if (spec.rfind("oracle:", 0) == 0) {
    const OccGridSpec grid = ParseOracleGrid(spec);
    return [grid] { return std::make_unique<OraclePredictor>(grid); };
  }
  // Load once now (bad specs fail before any sample runs); the first worker takes it.
  struct Preloaded {
    std::mutex mu;
    std::unique_ptr<model::WorldModel> model;
  };
  auto pre = std::make_shared<Preloaded>();
  pre->model = model::LoadModel(spec);
  return [pre, spec]() -> std::unique_ptr<SamplePredictor> {
    std::unique_ptr<model::WorldModel> m;
    {
      std::lock_guard<std::mutex> lock(pre->mu);
      m = std::move(pre->model);
    }
    if (!m) m = model::LoadModel(spec);
    return std::make_unique<ModelPredictor>(std::move(m));
  };
}

PredictorFactory MakeDumpPredictorFactory(const std::string& dir) {
  return [dir] { return std::make_unique<DumpPredictor>(dir); };
}

}  // namespace occloop::openloop
