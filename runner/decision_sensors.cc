#include "runner/decision_sensors.h"

#include "runner/loop_options.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "metrics/metric_catalog.h"

namespace occloop {

namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

nlohmann::json NumOrNull(double x) { return std::isfinite(x) ? nlohmann::json(std::round(x * 1e6) / 1e6) : nlohmann::json(nullptr); }

}  // namespace

OccupancyGrid ResampleGridToPose(const OccupancyGrid& src, const Pose2& X_WE_target) {
  const OccGridSpec& spec = src.spec;
  if (src.labels.size() != spec.num_voxels()) {
    throw std::invalid_argument("ResampleGridToPose: grid has " + std::to_string(src.labels.size()) + " labels, expected " +
                                std::to_string(spec.num_voxels()));
  }
  OccupancyGrid out;
  out.spec = spec;
  out.X_WE = X_WE_target;
  out.t_s = src.t_s;
  out.labels.assign(spec.num_voxels(), kFreeLabel);
  const Pose2 X_ST = src.X_WE.Inverse() * X_WE_target;  // target grid frame in the source grid frame
  const double vs = spec.voxel_size_m;
  for (int i = 0; i < spec.nx; ++i) {
    for (int j = 0; j < spec.ny; ++j) {
      const Vec2 p_T(spec.x_min_m + (i + 0.5) * vs, spec.y_min_m + (j + 0.5) * vs);
      const Vec2 p_S = X_ST * p_T;
      const int si = static_cast<int>(std::floor((p_S.x() - spec.x_min_m) / vs));
      const int sj = static_cast<int>(std::floor((p_S.y() - spec.y_min_m) / vs));
      if (si < 0 || si >= spec.nx || sj < 0 || sj >= spec.ny) continue;
      std::copy_n(src.labels.begin() + static_cast<long>(spec.Index(si, sj, 0)), spec.nz,
                  out.labels.begin() + static_cast<long>(spec.Index(i, j, 0)));
    }
  }
  return out;
}

WorldState ExtrapolateAgents(const WorldState& state, double h_s) {
  WorldState out = state;
  out.t_s = state.t_s + h_s;
  for (AgentState& a : out.agents) {
    a.box_W.center.x() += a.v_W.x() * h_s;
    a.box_W.center.y() += a.v_W.y() * h_s;
  }
  return out;
}

model::RouteCommand RouteCommandAt(const StaticMap& map, const EgoState& ego, double route_s_m) {
  const Polyline2& route = map.route_W();
  if (route.empty()) return model::RouteCommand::kStraight;
  const double s = route_s_m >= 0 ? route_s_m : route.Project(ego.X_WE.translation()).s_m;
  const double lookahead = std::max(10.0, 3.0 * std::abs(ego.speed_mps));
  const Vec2 p_E = ego.X_WE.Inverse() * route.PointAt(s + lookahead);
  return model::CommandFromLateralOffset(p_E.y());
}

// ---- DecisionSensors ----

DecisionSensors::DecisionSensors(const StaticMap& map, const CameraRig& rig, int voxeliser_threads)
    : rig_(rig),
      scene_(map),
      rasteriser_(std::make_unique<Rasteriser>([] {
        RasteriserConfig c;
        c.rgb_only = true;  // the model and the video read RGB only
        return c;
      }())),
      voxeliser_([&] {
        VoxeliserConfig c;
        c.threads = voxeliser_threads;
        return c;
      }()) {}

void DecisionSensors::Update(const WorldState& state) {
  state_ = state;
  scene_.Update(state);
}

void DecisionSensors::Render() {
  const Clock::time_point t0 = Clock::now();
  rasteriser_->Render(scene_, rig_, &views_);
  render_ms_ = MsSince(t0);
}

void DecisionSensors::ComputeGroundTruth() {
  const Clock::time_point t0 = Clock::now();
  voxeliser_.ComputeWithCameraMask(scene_, rig_, &labels_);
  labels_.semantics.t_s = state_.t_s;
  labels_.semantics.X_WE = state_.ego.X_WE;
  voxelise_ms_ = MsSince(t0);
}

OccupancyForecast DecisionSensors::OracleForecast() {
  if (labels_.semantics.labels.empty()) throw std::logic_error("DecisionSensors::OracleForecast before ComputeGroundTruth");
  const Clock::time_point t0 = Clock::now();
  const WorldState now = state_;
  OccupancyForecast f;
  f.grids.push_back(labels_.semantics);
  for (int h = 1; h <= 3; ++h) {
    scene_.Update(ExtrapolateAgents(now, h));
    OccupancyGrid g = voxeliser_.Voxelise(scene_);
    g.X_WE = now.ego.X_WE;
    g.t_s = now.t_s + h;
    f.grids.push_back(std::move(g));
  }
  voxelise_ms_ += MsSince(t0);
  return f;
}

// ---- Perceptions ----

Perceived OracleOccupancyPerception::Perceive(const WorldState& world, const StaticMap& map) {
  Perceived p;
  p.t_s = world.t_s;
  p.occupancy = sensors_->OracleForecast();
  return p;
}

Perceived ModelOccupancyPerception::Perceive(const WorldState& world, const StaticMap& map) {
  Perceived p;
  p.t_s = world.t_s;
  if (*latest_) p.occupancy = **latest_;
  return p;
}

std::unique_ptr<Perception> MakeLoopPerception(const std::string& name, DecisionSensors* sensors,
                                               const std::optional<OccupancyForecast>* model_occupancy) {
  if (name == kOraclePerception) return std::make_unique<OraclePerception>();
  if (name == kOracleOccupancyPerception) {
    if (sensors == nullptr) throw std::invalid_argument("MakeLoopPerception: oracle-occupancy needs the sensors");
    return std::make_unique<OracleOccupancyPerception>(sensors);
  }
  if (name == kModelPerception) {
    if (model_occupancy == nullptr) throw std::invalid_argument("MakeLoopPerception: model perception needs a model");
    return std::make_unique<ModelOccupancyPerception>(model_occupancy);
  }
  throw std::invalid_argument("MakeLoopPerception: unknown perception \"" + name + "\"");
}

// ---- ObservationHistory ----

ObservationHistory::ObservationHistory(CameraRig rig, int history_frames)
    : rig_(std::move(rig)), history_frames_(std::max(0, history_frames)) {}

void ObservationHistory::Push(const WorldState& state, const std::vector<CameraImages>& views) {
  model::ObservationFrame frame;
  frame.X_WE = state.ego.X_WE.ToIsometry3();
  frame.t_s = state.t_s;
  frame.images.reserve(views.size());
  for (const CameraImages& v : views) {
    model::RgbImage img;
    img.width = v.width;
    img.height = v.height;
    img.data = v.rgb;
    frame.images.push_back(std::move(img));
  }
  frames_.push_front(std::move(frame));
  while (static_cast<int>(frames_.size()) > history_frames_ + 1) frames_.pop_back();
  model::EgoMotionSample m;
  const Vec2 v_E = state.ego.X_WE.rotation().transpose() * state.ego.v_WE;
  m.vx_mps = v_E.x();
  m.vy_mps = v_E.y();
  m.yaw_rate_rps = state.ego.yaw_rate_rps;
  motion_.push_back(m);
  while (motion_.size() > 5) motion_.pop_front();
}

model::Observation ObservationHistory::Build(model::RouteCommand command) const {
  if (frames_.empty()) throw std::logic_error("ObservationHistory::Build before Push");
  model::Observation obs;
  obs.rig = rig_;
  obs.frames.assign(frames_.begin(), frames_.end());
  obs.command = command;
  obs.ego_state = model::MakeEgoState(std::vector<model::EgoMotionSample>(motion_.begin(), motion_.end()), command);
  return obs;
}

// ---- OccupancyScorer ----

void OccupancyScorer::Add(const Occ3dLabels& gt, const model::Prediction* prediction) {
  Keyframe k;
  k.gt = gt.semantics;
  if (prediction != nullptr && prediction->occupancy.grids.size() >= 4) {
    k.has_prediction = true;
    current_.Add(prediction->occupancy.grids[0].labels, gt.semantics.labels, &gt.mask_camera);
    for (int h = 0; h < 3; ++h) k.forecast[h] = prediction->occupancy.grids[h + 1];
  }
  ring_.push_back(std::move(k));
  while (ring_.size() > 7) ring_.pop_front();
  if (ring_.size() == 7 && ring_.front().has_prediction) {
    // The prediction of keyframe n-6 against the GT at n-4, n-2, n.
    Keyframe& old = ring_.front();
    std::array<OccupancyGrid, 3> resampled;
    std::array<const std::vector<uint8_t>*, 3> pred{}, truth{};
    for (int h = 0; h < 3; ++h) {
      const OccupancyGrid& target = ring_[static_cast<size_t>(2 * (h + 1))].gt;
      resampled[h] = ResampleGridToPose(old.forecast[h], target.X_WE);
      pred[h] = &resampled[h].labels;
      truth[h] = &target.labels;
    }
    forecast_.Add(pred, truth);
    old.has_prediction = false;  // scored once
  }
}

void OccupancyScorer::AddToMetrics(nlohmann::json* metrics) const {
  nlohmann::json& m = *metrics;
  const bool cur = current_.samples() > 0;
  const bool fc = forecast_.horizon(0).samples() > 0;
  m[metric::kOccupancySamples.name] = current_.samples();
  m[metric::kOccupancyMiou.name] = cur ? NumOrNull(current_.MeanIoU()) : nlohmann::json(nullptr);
  m[metric::kOccupancyIou.name] = cur ? NumOrNull(current_.GeometricIoU()) : nlohmann::json(nullptr);
  m[metric::kForecastSamples.name] = forecast_.horizon(0).samples();
  const MetricDecl* names[3] = {&metric::kForecastMiou1s, &metric::kForecastMiou2s, &metric::kForecastMiou3s};
  for (int h = 0; h < 3; ++h) m[names[h]->name] = fc ? NumOrNull(forecast_.MeanIoUAt(h)) : nlohmann::json(nullptr);
  m[metric::kForecastMiouAvg.name] = fc ? NumOrNull(forecast_.AvgMeanIoU()) : nlohmann::json(nullptr);
  m[metric::kForecastIouAvg.name] = fc ? NumOrNull(forecast_.AvgIoU()) : nlohmann::json(nullptr);
  m[metric::kOccupancy.name] = current_.ToJson();
  m[metric::kForecast.name] = forecast_.ToJson();
}

}  // namespace occloop
