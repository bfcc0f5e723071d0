#include "model/world_model.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "core/time_base.h"

namespace occloop::model {

RouteCommand CommandFromLateralOffset(double left_m) {
  if (left_m >= 2.0) return RouteCommand::kLeft;
  if (left_m <= -2.0) return RouteCommand::kRight;
  return RouteCommand::kStraight;
}

EgoStateVector MakeEgoState(const std::vector<EgoMotionSample>& history, RouteCommand command) {
  if (history.empty()) throw std::invalid_argument("MakeEgoState: empty ego-motion history");
  for (const auto& s : history) {
    if (!std::isfinite(s.vx_mps) || !std::isfinite(s.vy_mps) || !std::isfinite(s.yaw_rate_rps)) {
      throw std::invalid_argument("MakeEgoState: non-finite ego motion (" + std::to_string(s.vx_mps) + ", " +
                                  std::to_string(s.vy_mps) + ", " + std::to_string(s.yaw_rate_rps) + ")");
    }
  }
  EgoStateVector e{};
  const int n = static_cast<int>(history.size());
  for (int r = 0; r < 5; ++r) {
    const int idx = std::max(0, n - 5 + r);  // rows 0..4 = t-2 s .. t
    e[3 * r + 0] = static_cast<float>(history[idx].vx_mps);
    e[3 * r + 1] = static_cast<float>(history[idx].vy_mps);
    e[3 * r + 2] = static_cast<float>(history[idx].yaw_rate_rps);
  }
  const EgoMotionSample& cur = history[n - 1];
  const EgoMotionSample& prev = history[std::max(0, n - 2)];
  e[15] = static_cast<float>((cur.vx_mps - prev.vx_mps) / kKeyframeDt_s);
  e[16] = static_cast<float>((cur.vy_mps - prev.vy_mps) / kKeyframeDt_s);
  e[17] = static_cast<float>((cur.yaw_rate_rps - prev.yaw_rate_rps) / kKeyframeDt_s);
  e[18 + static_cast<int>(command)] = 1.0f;
  return e;
}

Status ValidateObservation(const Observation& obs, int min_history) {
  const size_t ncam = obs.rig.cameras.size();
  if (ncam == 0) return {StatusCode::kInvalidInput, "observation rig has no cameras"};
  if (obs.frames.empty()) return {StatusCode::kInvalidInput, "observation has no frames"};
  if (static_cast<int>(obs.frames.size()) < 1 + min_history) {
    return {StatusCode::kInvalidInput, "observation has " + std::to_string(obs.frames.size() - 1) +
                                           " history frames, the model needs " + std::to_string(min_history)};
  }
  for (size_t f = 0; f < obs.frames.size(); ++f) {
    const auto& fr = obs.frames[f];
    if (fr.images.size() != ncam) {
      return {StatusCode::kInvalidInput, "frame " + std::to_string(f) + " has " + std::to_string(fr.images.size()) +
                                             " images for " + std::to_string(ncam) + " cameras"};
    }
    for (size_t c = 0; c < ncam; ++c) {
      const auto& im = fr.images[c];
      const auto& K = obs.rig.cameras[c].intrinsics;
      if (!im.ShapeOk() || im.width != K.width || im.height != K.height) {
        return {StatusCode::kInvalidInput, "frame " + std::to_string(f) + " camera " + obs.rig.cameras[c].name +
                                               ": image " + std::to_string(im.width) + "x" +
                                               std::to_string(im.height) + " with " + std::to_string(im.data.size()) +
                                               " bytes, rig intrinsics are " + std::to_string(K.width) + "x" +
                                               std::to_string(K.height) + " (RGB, 3 bytes per pixel)"};
      }
    }
    if (!fr.X_WE.matrix().allFinite()) {
      return {StatusCode::kInvalidInput, "frame " + std::to_string(f) + " has a non-finite ego pose"};
    }
  }
  for (const auto& cam : obs.rig.cameras) {
    const auto& K = cam.intrinsics;
    if (!(K.fx > 0 && K.fy > 0) || !std::isfinite(K.cx) || !std::isfinite(K.cy) || !cam.X_EC.matrix().allFinite()) {
      return {StatusCode::kInvalidInput, "camera " + cam.name + " has invalid calibration"};
    }
  }
  for (float v : obs.ego_state) {
    if (!std::isfinite(v)) return {StatusCode::kInvalidInput, "ego state has a non-finite entry"};
  }
  return Status::Ok();
}

namespace {

class CopyPasteModel final : public WorldModel {
 public:
  explicit CopyPasteModel(std::unique_ptr<WorldModel> inner) : inner_(std::move(inner)) {}

  Status Predict(const Observation& obs, Prediction* out) override {
    const auto t0 = std::chrono::steady_clock::now();
    Status s = inner_->Predict(obs, out);
    if (!s.ok()) return s;
    if (out->occupancy.grids.empty()) return {StatusCode::kInternal, inner_->Name() + " returned no occupancy"};
    const OccupancyGrid current = out->occupancy.grids[0];
    std::vector<float> current_probs;
    if (!out->probabilities.empty()) current_probs = out->probabilities[0];
    out->occupancy.grids.assign(1, current);
    if (!current_probs.empty()) out->probabilities.assign(1, current_probs);
    for (int h = 1; h <= 3; ++h) {
      OccupancyGrid g = current;
      g.t_s = current.t_s + h;
      out->occupancy.grids.push_back(std::move(g));
      if (!current_probs.empty()) out->probabilities.push_back(current_probs);
    }
    out->latency_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return Status::Ok();
  }
  std::string Name() const override { return "copy-paste:" + inner_->Name(); }
  int HistoryFrames() const override { return inner_->HistoryFrames(); }

 private:
  std::unique_ptr<WorldModel> inner_;
};

}  // namespace

std::unique_ptr<WorldModel> MakeCopyPasteModel(std::unique_ptr<WorldModel> inner) {
  if (!inner) throw std::invalid_argument("MakeCopyPasteModel: null inner model");
  return std::make_unique<CopyPasteModel>(std::move(inner));
}

}  // namespace occloop::model
