#include "openloop/tables.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "metrics/json_number.h"
#include "metrics/occupancy.h"

namespace occloop::openloop {

using metrics_json::Num;
using nlohmann::json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kCells = kNumOcc3dClasses * kNumOcc3dClasses;

json Pct(double fraction) { return Num(100.0 * fraction); }

json ConfusionJson(const OccupancyConfusion& c) {
  json cells = json::array();
  for (int g = 0; g < kNumOcc3dClasses; ++g) {
    for (int p = 0; p < kNumOcc3dClasses; ++p) {
      if (c.count(g, p)) cells.push_back({g, p, c.count(g, p)});
    }
  }
  return cells;
}

OccupancyConfusion ConfusionFromJson(const json& j, const std::string& file, const std::string& key) {
  if (!j.is_array()) throw InputError(file, key, "expected [[gt, pred, count], ...]");
  std::array<uint64_t, kCells> counts{};
  for (const json& cell : j) {
    if (!cell.is_array() || cell.size() != 3) throw InputError(file, key, "expected [gt, pred, count], got " + cell.dump());
    const int g = cell[0].get<int>(), p = cell[1].get<int>();
    if (g < 0 || g >= kNumOcc3dClasses || p < 0 || p >= kNumOcc3dClasses) {
      throw InputError(file, key, "class out of range in " + cell.dump());
    }
    counts[g * kNumOcc3dClasses + p] = cell[2].get<uint64_t>();
  }
  return ConfusionFromCounts(counts);
}

json TrajectoryJson(const Trajectory& t) {
  json a = json::array();
  for (const Vec2& p : t.p_E) a.push_back({p.x(), p.y()});
  return a;
}

Trajectory TrajectoryFromJson(const json& j) {
  Trajectory t;
  for (int k = 0; k < kHorizonWaypoints; ++k) t.p_E[k] = Vec2(j.at(k).at(0).get<double>(), j.at(k).at(1).get<double>());
  return t;
}

std::string Fmt(double v, int decimals = 2) {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

}  // namespace

// ---- RayCounts ----

RayCounts RayCounts::Of(const RayIoUAccumulator& acc) {
  RayCounts r;
  r.samples = acc.samples();
  for (int c = 0; c < kNumOccupiedClasses; ++c) {
    r.gt[c] = acc.gt_count(c);
    r.pred[c] = acc.pred_count(c);
    for (int t = 0; t < RayIoUAccumulator::kThresholds; ++t) r.tp[t][c] = acc.tp_count(t, c);
  }
  return r;
}

void RayCounts::Merge(const RayCounts& o) {
  samples += o.samples;
  for (int c = 0; c < kNumOccupiedClasses; ++c) {
    gt[c] += o.gt[c];
    pred[c] += o.pred[c];
    for (int t = 0; t < RayIoUAccumulator::kThresholds; ++t) tp[t][c] += o.tp[t][c];
  }
}

double RayCounts::ClassIoU(int t, int c) const {
  const uint64_t denom = gt[c] + pred[c] - tp.at(t)[c];
  return denom == 0 ? kNaN : static_cast<double>(tp[t][c]) / static_cast<double>(denom);
}

double RayCounts::RayIoUAt(int t) const {
  std::array<double, kNumOccupiedClasses> v{};
  for (int c = 0; c < kNumOccupiedClasses; ++c) v[c] = ClassIoU(t, c);
  return NanMean(v.data(), kNumOccupiedClasses);
}

double RayCounts::RayIoU() const {
  std::array<double, RayIoUAccumulator::kThresholds * kNumOccupiedClasses> v{};
  for (int t = 0; t < RayIoUAccumulator::kThresholds; ++t) {
    for (int c = 0; c < kNumOccupiedClasses; ++c) v[t * kNumOccupiedClasses + c] = ClassIoU(t, c);
  }
  return NanMean(v.data(), static_cast<int>(v.size()));
}

// ---- confusion from counts ----

OccupancyConfusion ConfusionFromCounts(const std::array<uint64_t, kCells>& counts) {
  uint64_t total = 0;
  for (uint64_t c : counts) total += c;
  std::vector<uint8_t> gt, pred;
  gt.reserve(total);
  pred.reserve(total);
  for (int g = 0; g < kNumOcc3dClasses; ++g) {
    for (int p = 0; p < kNumOcc3dClasses; ++p) {
      gt.insert(gt.end(), counts[g * kNumOcc3dClasses + p], static_cast<uint8_t>(g));
      pred.insert(pred.end(), counts[g * kNumOcc3dClasses + p], static_cast<uint8_t>(p));
    }
  }
  OccupancyConfusion c;
  c.Add(pred, gt, nullptr);
  return c;
}

// ---- scoring ----

namespace {
// A baseline's metric that this evaluation does not compute.
bool MetricOff(const std::string& m, const Baselines& b) {
  return (m == "forecast_copy_paste" && !b.copy_paste) || (m == "planning_constant_velocity" && !b.constant_velocity);
}
}  // namespace

Trajectory ConstantVelocityTrajectory(const Vec2& v_E_mps) {
  Trajectory t;
  for (int k = 0; k < kHorizonWaypoints; ++k) t.p_E[k] = v_E_mps * (kKeyframeDt_s * (k + 1));
  return t;
}

SampleScore ScoreSample(const SampleGroundTruth& gt, const SamplePrediction& pred, const std::optional<SkipReason>& failure,
                        const Baselines& baselines) {
  const bool copy_paste = baselines.copy_paste;
  SampleScore s;
  s.token = gt.token;
  if (failure) {
    for (const char* m : kMetricNames) {
      if (MetricOff(m, baselines)) continue;
      s.skipped[m] = *failure;
    }
    return s;
  }
  // Why a part is absent: the prediction's reason first, then the label's.
  auto missing = [&](int pred_h, int label_h) -> std::optional<SkipReason> {
    if (pred_h >= 0 && !pred.occupancy[pred_h]) {
      const SkipReason& r = pred.occupancy_missing[pred_h];
      return r.category.empty() ? SkipReason{"no prediction", "sample " + gt.token + ": no occupancy"} : r;
    }
    if (label_h >= 0 && !gt.labels[label_h]) return gt.label_missing[label_h];
    return std::nullopt;
  };
  // Table 1 and RayIoU: prediction and labels at t.
  if (auto r = missing(0, 0)) {
    s.skipped["occupancy"] = *r;
    s.skipped["rayiou"] = *r;
  } else {
    const Occ3dLabelArrays& l = *gt.labels[0];
    try {
      OccupancyConfusion c;
      c.Add(*pred.occupancy[0], l.semantics, &l.mask_camera);
      s.occupancy = c;
      if (gt.ray_origins_E.empty()) {
        s.skipped["rayiou"] = {"no ray origin", "sample " + gt.token + ": no lidar origin within 39 m"};
      } else {
        RayIoUAccumulator acc;
        acc.AddSample(*pred.occupancy[0], l.semantics, gt.ray_origins_E);
        s.ray = RayCounts::Of(acc);
      }
    } catch (const std::invalid_argument& e) {
      s.occupancy.reset();
      s.skipped["occupancy"] = s.skipped["rayiou"] = {"prediction malformed", "sample " + gt.token + ": " + e.what()};
    }
  }
  // Table 2: six future keyframes, labels at t+1/2/3 s, forecasts (or the grid at t).
  auto forecast = [&](bool cp, const char* metric) {
    std::optional<SkipReason> r;
    if (!gt.full_future) r = SkipReason{"no 6 future keyframes", "sample " + gt.token + " has fewer than 6 future keyframes"};
    for (int h = 1; h <= 3 && !r; ++h) r = missing(cp ? 0 : h, h);
    if (r) {
      s.skipped[metric] = *r;
      return;
    }
    std::array<OccupancyConfusion, 3> conf;
    try {
      for (int h = 1; h <= 3; ++h) conf[h - 1].Add(*pred.occupancy[cp ? 0 : h], gt.labels[h]->semantics, nullptr);
    } catch (const std::invalid_argument& e) {
      s.skipped[metric] = {"prediction malformed", "sample " + gt.token + ": " + e.what()};
      return;
    }
    (cp ? s.forecast_copy_paste : s.forecast) = conf;
  };
  forecast(false, "forecast");
  if (copy_paste) forecast(true, "forecast_copy_paste");
  // Table 3.
  // The constant-velocity baseline: on the samples the model's planning is scored on.
  auto skip_planning = [&](const SkipReason& r) {
    s.skipped["planning"] = r;
    if (baselines.constant_velocity) s.skipped["planning_constant_velocity"] = r;
  };
  if (!gt.full_future) {
    skip_planning({"no 6 future keyframes", "sample " + gt.token + " has fewer than 6 future keyframes"});
  } else if (!pred.trajectory) {
    skip_planning(pred.trajectory_missing.category.empty()
                      ? SkipReason{"no prediction", "sample " + gt.token + ": no trajectory"}
                      : pred.trajectory_missing);
  } else {
    OpenLoopSample p;
    p.pred = *pred.trajectory;
    p.gt = gt.trajectory;
    // Only dynamic agents enter either collision protocol; the rest are dropped.
    for (const AgentTrack& a : gt.agents) {
      if (IsDynamicClass(a.cls)) p.agents.push_back(a);
    }
    s.planning = std::move(p);
    if (baselines.constant_velocity) {
      if (gt.v_E_mps) {
        s.planning_constant_velocity = ConstantVelocityTrajectory(*gt.v_E_mps);
      } else {
        s.skipped["planning_constant_velocity"] = {"no previous keyframe",
                                                   "sample " + gt.token + ": no velocity at t (first keyframe of its scene)"};
      }
    }
  }
  return s;
}

// ---- journal records ----

json SampleScore::ToJson() const {
  json j;
  j["token"] = token;
  if (occupancy) j["occupancy"] = ConfusionJson(*occupancy);
  if (ray) {
    json tp = json::array();
    for (const auto& row : ray->tp) tp.push_back(row);
    j["ray"] = {{"gt", ray->gt}, {"pred", ray->pred}, {"tp", tp}};
  }
  auto fc = [&](const char* key, const std::optional<std::array<OccupancyConfusion, 3>>& f) {
    if (!f) return;
    json a = json::array();
    for (const auto& c : *f) a.push_back(ConfusionJson(c));
    j[key] = a;
  };
  fc("forecast", forecast);
  fc("forecast_copy_paste", forecast_copy_paste);
  if (planning) {
    json agents = json::array();
    for (const AgentTrack& a : planning->agents) {
      json boxes = json::array();
      for (const auto& b : a.box_E) {
        if (b) boxes.push_back({b->center.x(), b->center.y(), b->center.z(), b->yaw, b->length, b->width, b->height});
        else boxes.push_back(nullptr);
      }
      agents.push_back({{"id", a.id}, {"cls", static_cast<int>(a.cls)}, {"boxes", boxes}});
    }
    j["planning"] = {{"pred", TrajectoryJson(planning->pred)}, {"gt", TrajectoryJson(planning->gt)}, {"agents", agents}};
  }
  if (planning_constant_velocity) j["planning_constant_velocity"] = TrajectoryJson(*planning_constant_velocity);
  json sk = json::object();
  for (const auto& [metric, r] : skipped) sk[metric] = {{"category", r.category}, {"message", r.message}};
  j["skipped"] = sk;
  return j;
}

SampleScore SampleScore::FromJson(const json& j, const std::string& file) {
  SampleScore s;
  try {
    s.token = j.at("token").get<std::string>();
    if (j.contains("occupancy")) s.occupancy = ConfusionFromJson(j["occupancy"], file, s.token + ".occupancy");
    if (j.contains("ray")) {
      RayCounts r;
      r.samples = 1;
      r.gt = j["ray"].at("gt").get<std::array<uint64_t, kNumOccupiedClasses>>();
      r.pred = j["ray"].at("pred").get<std::array<uint64_t, kNumOccupiedClasses>>();
      for (int t = 0; t < RayIoUAccumulator::kThresholds; ++t) {
        r.tp[t] = j["ray"].at("tp").at(t).get<std::array<uint64_t, kNumOccupiedClasses>>();
      }
      s.ray = r;
    }
    for (const char* key : {"forecast", "forecast_copy_paste"}) {
      if (!j.contains(key)) continue;
      std::array<OccupancyConfusion, 3> f;
      for (int h = 0; h < 3; ++h) f[h] = ConfusionFromJson(j[key].at(h), file, s.token + "." + key);
      (std::string(key) == "forecast" ? s.forecast : s.forecast_copy_paste) = f;
    }
    if (j.contains("planning")) {
      const json& p = j["planning"];
      OpenLoopSample o;
      o.pred = TrajectoryFromJson(p.at("pred"));
      o.gt = TrajectoryFromJson(p.at("gt"));
      for (const json& a : p.at("agents")) {
        AgentTrack t;
        t.id = a.at("id").get<std::string>();
        t.cls = static_cast<Occ3dClass>(a.at("cls").get<int>());
        for (int k = 0; k <= kHorizonWaypoints; ++k) {
          const json& b = a.at("boxes").at(k);
          if (b.is_null()) continue;
          Box box;
          box.center = Vec3(b.at(0).get<double>(), b.at(1).get<double>(), b.at(2).get<double>());
          box.yaw = b.at(3).get<double>();
          box.length = b.at(4).get<double>();
          box.width = b.at(5).get<double>();
          box.height = b.at(6).get<double>();
          t.box_E[k] = box;
        }
        o.agents.push_back(std::move(t));
      }
      s.planning = std::move(o);
    }
    if (j.contains("planning_constant_velocity")) {
      s.planning_constant_velocity = TrajectoryFromJson(j["planning_constant_velocity"]);
    }
    for (const auto& [metric, r] : j.at("skipped").items()) {
      s.skipped[metric] = {r.at("category").get<std::string>(), r.at("message").get<std::string>()};
    }
  } catch (const json::exception& e) {
    throw InputError(file, s.token.empty() ? "token" : s.token, std::string("malformed sample record: ") + e.what());
  }
  return s;
}

// ---- tables ----

OpenLoopTables::OpenLoopTables(std::string model_name, const Baselines& baselines)
    : model_name_(std::move(model_name)), baselines_(baselines) {}

void OpenLoopTables::Add(const SampleScore& s) {
  ++samples_;
  if (s.occupancy) occ_.Merge(*s.occupancy);
  if (s.ray) ray_.Merge(*s.ray);
  if (s.forecast) for (int h = 0; h < 3; ++h) fc_[h].Merge((*s.forecast)[h]);
  if (s.forecast_copy_paste) for (int h = 0; h < 3; ++h) fc_cp_[h].Merge((*s.forecast_copy_paste)[h]);
  if (s.planning) plan_.Add(*s.planning);
  if (s.planning && s.planning_constant_velocity) {
    OpenLoopSample cv = *s.planning;
    cv.pred = *s.planning_constant_velocity;
    plan_cv_.Add(cv);
  }
  for (const auto& [metric, r] : s.skipped) ++skipped_[metric][r.category];
}

namespace {

json ForecastRow(const std::string& name, const std::array<OccupancyConfusion, 3>& fc) {
  json row;
  row["model"] = name;
  row["samples"] = fc[0].samples();
  double miou = 0, iou = 0;
  for (int h = 0; h < 3; ++h) {
    row["miou_" + std::to_string(h + 1) + "s_pct"] = Pct(fc[h].MeanIoU());
    miou += fc[h].MeanIoU() / 3.0;
  }
  row["miou_avg_pct"] = Pct(miou);
  for (int h = 0; h < 3; ++h) {
    row["iou_" + std::to_string(h + 1) + "s_pct"] = Pct(fc[h].GeometricIoU());
    iou += fc[h].GeometricIoU() / 3.0;
  }
  row["iou_avg_pct"] = Pct(iou);
  return row;
}

}  // namespace

json OpenLoopTables::ToJson() const {
  json j;
  j["format"] = "occloop.openloop_tables/1";
  j["model"] = model_name_;
  j["samples"] = samples_;
  json t1;
  t1["samples"] = occ_.samples();
  t1["miou_pct"] = Pct(occ_.MeanIoU());
  t1["iou_pct"] = Pct(occ_.GeometricIoU());
  json per = json::object();
  const auto iou = occ_.ClassIoU();
  for (int c = 0; c < kNumOccupiedClasses; ++c) per[std::string(Occ3dClassName(static_cast<Occ3dClass>(c)))] = Pct(iou[c]);
  t1["class_iou_pct"] = per;
  j["table1_occupancy"] = t1;
  json ray;
  ray["samples"] = ray_.samples;
  ray["rayiou_pct"] = Pct(ray_.RayIoU());
  ray["rayiou_1m_pct"] = Pct(ray_.RayIoUAt(0));
  ray["rayiou_2m_pct"] = Pct(ray_.RayIoUAt(1));
  ray["rayiou_4m_pct"] = Pct(ray_.RayIoUAt(2));
  json rper = json::object();
  for (int c = 0; c < kNumOccupiedClasses; ++c) {
    rper[std::string(Occ3dClassName(static_cast<Occ3dClass>(c)))] = {Pct(ray_.ClassIoU(0, c)), Pct(ray_.ClassIoU(1, c)),
                                                                      Pct(ray_.ClassIoU(2, c))};
  }
  ray["class_rayiou_pct"] = rper;
  j["rayiou"] = ray;
  json t2 = json::array();
  t2.push_back(ForecastRow(model_name_, fc_));
  if (baselines_.copy_paste) t2.push_back(ForecastRow("copy-paste:" + model_name_, fc_cp_));
  j["table2_forecast"] = t2;
  j["table3_planning"] = plan_.Finish().ToJson();
  if (baselines_.constant_velocity) j["table3_planning_constant_velocity"] = plan_cv_.Finish().ToJson();
  json scored = json::object(), skipped = json::object();
  const std::map<std::string, int> counts = {{"occupancy", occ_.samples()},
                                             {"rayiou", ray_.samples},
                                             {"forecast", fc_[0].samples()},
                                             {"forecast_copy_paste", fc_cp_[0].samples()},
                                             {"planning", plan_.Finish().samples},
                                             {"planning_constant_velocity", plan_cv_.Finish().samples}};
  for (const char* m : kMetricNames) {
    if (MetricOff(m, baselines_)) continue;
    scored[m] = counts.at(m);
    json reasons = json::object();
    auto it = skipped_.find(m);
    if (it != skipped_.end()) for (const auto& [cat, n] : it->second) reasons[cat] = n;
    skipped[m] = reasons;
  }
  j["scored"] = scored;
  j["skipped"] = skipped;
  return j;
}

std::string OpenLoopTables::ToMarkdown() const {
  std::ostringstream o;
  const double P = 100.0;
  o << "# Open-loop evaluation: " << model_name_ << "\n\n" << samples_ << " samples.\n\n";
  // Table 1.
  o << "## Table 1: 3D occupancy prediction (mask_camera), %\n\n| model | mIoU | IoU |";
  for (int c = 0; c < kNumOccupiedClasses; ++c) o << " " << Occ3dClassName(static_cast<Occ3dClass>(c)) << " |";
  o << "\n|---|---:|---:|";
  for (int c = 0; c < kNumOccupiedClasses; ++c) o << "---:|";
  o << "\n| " << model_name_ << " | " << Fmt(P * occ_.MeanIoU()) << " | " << Fmt(P * occ_.GeometricIoU()) << " |";
  const auto iou = occ_.ClassIoU();
  for (int c = 0; c < kNumOccupiedClasses; ++c) o << " " << Fmt(P * iou[c]) << " |";
  o << "\n\n" << occ_.samples() << " samples.\n\n";
  // RayIoU.
  o << "## RayIoU (SparseOcc rays, no mask), %\n\n| model | RayIoU | RayIoU@1m | RayIoU@2m | RayIoU@4m |\n"
    << "|---|---:|---:|---:|---:|\n| " << model_name_ << " | " << Fmt(P * ray_.RayIoU()) << " | "
    << Fmt(P * ray_.RayIoUAt(0)) << " | " << Fmt(P * ray_.RayIoUAt(1)) << " | " << Fmt(P * ray_.RayIoUAt(2)) << " |\n\n"
    << ray_.samples << " samples.\n\n";
  // Table 2.
  o << "## Table 2: 4D occupancy forecasting (full grid), %\n\n"
    << "| model | mIoU 1s | mIoU 2s | mIoU 3s | mIoU Avg | IoU 1s | IoU 2s | IoU 3s | IoU Avg |\n"
    << "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  auto row2 = [&](const std::string& name, const std::array<OccupancyConfusion, 3>& fc) {
    o << "| " << name << " |";
    double a = 0;
    for (int h = 0; h < 3; ++h) { o << " " << Fmt(P * fc[h].MeanIoU()) << " |"; a += fc[h].MeanIoU() / 3; }
    o << " " << Fmt(P * a) << " |";
    a = 0;
    for (int h = 0; h < 3; ++h) { o << " " << Fmt(P * fc[h].GeometricIoU()) << " |"; a += fc[h].GeometricIoU() / 3; }
    o << " " << Fmt(P * a) << " |\n";
  };
  row2(model_name_, fc_);
  if (baselines_.copy_paste) row2("copy-paste:" + model_name_, fc_cp_);
  o << "\n" << fc_[0].samples() << " samples.\n\n";
  // Table 3.
  o << "## Table 3: open-loop planning\n\n| metric | 1s | 2s | 3s | Avg |\n|---|---:|---:|---:|---:|\n";
  auto rows3 = [&](const OpenLoopMetrics& m, const std::string& prefix) {
    auto row3 = [&](const std::string& name, const std::array<double, 3>& v) {
      o << "| " << prefix << name << " | " << Fmt(v[0]) << " | " << Fmt(v[1]) << " | " << Fmt(v[2]) << " | "
        << Fmt(m.Avg(v)) << " |\n";
    };
    row3("L2 stp3 (m; ST-P3/VAD/paper: mean over the horizon)", m.l2_stp3_m);
    row3("L2 at (m; UniAD: at the horizon)", m.l2_at_m);
    row3("Collision stp3 (%; ST-P3 grid, unrotated ego box)", m.collision_stp3_pct);
    row3("Collision exact (%; FCL, rotated ego box, 0.1 s)", m.collision_exact_pct);
  };
  const OpenLoopMetrics m = plan_.Finish();
  rows3(m, "");
  if (baselines_.constant_velocity) rows3(plan_cv_.Finish(), "constant velocity: ");
  o << "\n" << m.samples << " samples";
  if (baselines_.constant_velocity) o << " (constant velocity: " << plan_cv_.Finish().samples << ")";
  o << ".\n\n";
  // Left out.
  o << "## Samples left out of a metric\n\n| metric | scored | left out | why |\n|---|---:|---:|---|\n";
  const json j = ToJson();
  for (const auto& [metric, n] : j["scored"].items()) {
    int out = 0;
    std::string why;
    for (const auto& [cat, k] : j["skipped"][metric].items()) {
      out += k.get<int>();
      why += (why.empty() ? "" : "; ") + cat + ": " + std::to_string(k.get<int>());
    }
    o << "| " << metric << " | " << n.get<int>() << " | " << out << " | " << (why.empty() ? "–" : why) << " |\n";
  }
  return o.str();
}

}  // namespace occloop::openloop
