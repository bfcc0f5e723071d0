#include "metrics/closed_loop.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "core/error.h"
#include "core/time_base.h"
#include "metrics/json_number.h"
#include "metrics/metric_catalog.h"
#include "planner/collision.h"
#include "planner/fallback_planner.h"

namespace occloop {

using metrics_json::Num;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kProgressWindow_m = 10.0;
constexpr double kTtcSample_s = 0.05;
constexpr int kTtcBisections = 6;  // 0.05 s / 2^6 < 1 ms
constexpr int kAccelWindow = 7;
constexpr int kDerivWindow = 15;

nlohmann::json TrajectoryJson(const Trajectory& t) {
  nlohmann::json a = nlohmann::json::array();
  for (const Vec2& p : t.p_E) a.push_back({Num(p.x()), Num(p.y())});
  return a;
}

/// A footprint for the planar FCL test: same centre, yaw and size, a common z
/// slab (SUMO has one ground level, so heights never separate two boxes).
Box Footprint(const Box& b) {
  Box f = b;
  f.center.z() = 0.0;
  f.height = 1.0;
  return f;
}

double CircleRadius(const Box& b) { return 0.5 * std::hypot(b.length, b.width); }

bool FootprintsCollide(const Box& a, const Box& b) {
  const double dx = a.center.x() - b.center.x(), dy = a.center.y() - b.center.y();
  const double r = CircleRadius(a) + CircleRadius(b) + 1e-6;
  if (dx * dx + dy * dy > r * r) return false;
  return BoxesCollide(a, b);
}

Vec2 Heading(double yaw) { return {std::cos(yaw), std::sin(yaw)}; }

double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

bool SegmentsIntersect(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = Cross(b - a, c - a), d2 = Cross(b - a, d - a);
  const double d3 = Cross(d - c, a - c), d4 = Cross(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  auto on = [](const Vec2& p, const Vec2& q, const Vec2& r, double cr) {
    return cr == 0.0 && std::min(p.x(), q.x()) <= r.x() && r.x() <= std::max(p.x(), q.x()) &&
           std::min(p.y(), q.y()) <= r.y() && r.y() <= std::max(p.y(), q.y());
  };
  return on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4);
}

/// The segment a-b touches the (planar) box: an end inside it or a crossing of an edge.
bool SegmentTouchesBox(const Vec2& a, const Vec2& b, const Box& box) {
  const std::array<Vec2, 4> q = box.Corners2();
  const std::vector<Vec2> poly(q.begin(), q.end());
  if (PointInPolygon(poly, a) || PointInPolygon(poly, b)) return true;
  for (size_t i = 0; i < 4; ++i) {
    if (SegmentsIntersect(a, b, q[i], q[(i + 1) % 4])) return true;
  }
  return false;
}

Vec2 AgentVelocity(const AgentState& a) {
  if (a.v_W.squaredNorm() > 0.0 || a.speed_mps == 0.0) return a.v_W;
  return a.speed_mps * Heading(a.box_W.yaw);
}

Vec2 EgoVelocity(const EgoState& e) {
  if (e.v_WE.squaredNorm() > 0.0 || e.speed_mps == 0.0) return e.v_WE;
  return e.speed_mps * Heading(e.X_WE.yaw);
}

/// A party the ego can collide with at one step.
struct Party {
  std::string key;  // "agent:<id>" or "static:<id>"
  std::string id;
  Occ3dClass cls = Occ3dClass::kCar;
  bool is_static = false;
  Box box;          // footprint
  Vec2 v_W = Vec2::Zero();
};

std::vector<Party> PartiesAt(const WorldState& w, const StaticMap& map) {
  std::vector<Party> out;
  out.reserve(w.agents.size() + map.props().size());
  for (const AgentState& a : w.agents) {
    out.push_back({"agent:" + a.id, a.id, a.cls, false, Footprint(a.box_W), AgentVelocity(a)});
  }
  for (const StaticObstacle& s : map.props()) {
    out.push_back({"static:" + s.id, s.id, s.cls, true, Footprint(s.box_W), Vec2::Zero()});
  }
  return out;
}

/// Separating-axis test of two rectangles translated by d_a and d_b (exact for
/// rectangles; touching within kTouchTolerance_m counts, as BoxesCollide).
/// Used for the many TTC samples, where an FCL distance query per free sample
/// would dominate the run time.
bool RectanglesOverlap(const Box& a, const Vec2& d_a, const Box& b, const Vec2& d_b) {
  const Vec2 ca = Vec2(a.center.x(), a.center.y()) + d_a;
  const Vec2 cb = Vec2(b.center.x(), b.center.y()) + d_b;
  const Vec2 t = cb - ca;
  const Vec2 ax[4] = {Heading(a.yaw), Heading(a.yaw + 0.5 * kPi), Heading(b.yaw), Heading(b.yaw + 0.5 * kPi)};
  const Vec2 ua = ax[0], va = ax[1], ub = ax[2], vb = ax[3];
  for (const Vec2& n : ax) {
    const double ra = 0.5 * a.length * std::abs(ua.dot(n)) + 0.5 * a.width * std::abs(va.dot(n));
    const double rb = 0.5 * b.length * std::abs(ub.dot(n)) + 0.5 * b.width * std::abs(vb.dot(n));
    if (std::abs(t.dot(n)) > ra + rb + kTouchTolerance_m) return false;
  }
  return true;
}

/// First time in (0, kTtcHorizon_s] at which the two boxes, moving at constant
/// velocity, collide; +inf if never. `upper_s` prunes: times beyond it are not
/// searched. Assumes they do not collide at time 0.
double TimeToCollision(const Box& ego, const Vec2& v_ego, const Box& other, const Vec2& v_other, double upper_s) {
  const Vec2 d0(other.center.x() - ego.center.x(), other.center.y() - ego.center.y());
  const Vec2 dv = v_other - v_ego;
  const double r = CircleRadius(ego) + CircleRadius(other) + 1e-6;
  const double a = dv.squaredNorm(), b = 2.0 * d0.dot(dv), c = d0.squaredNorm() - r * r;
  double lo, hi;
  if (a < 1e-12) {
    if (c > 0) return kInf;  // bounding circles never meet
    lo = 0.0;
    hi = kTtcHorizon_s;
  } else {
    const double disc = b * b - 4 * a * c;
    if (disc < 0) return kInf;
    const double sq = std::sqrt(disc);
    lo = std::max(0.0, (-b - sq) / (2 * a));
    hi = std::min(kTtcHorizon_s, (-b + sq) / (2 * a));
  }
  hi = std::min(hi, upper_s);
  if (lo > hi) return kInf;
  auto collide_at = [&](double tau) { return RectanglesOverlap(ego, v_ego * tau, other, v_other * tau); };
  double prev = lo;
  const int n = static_cast<int>(std::ceil((hi - lo) / kTtcSample_s));
  for (int i = 0; i <= n; ++i) {
    const double tau = std::min(hi, lo + i * kTtcSample_s);
    if (tau <= 0.0) { prev = tau; continue; }
    if (collide_at(tau)) {
      double free_t = prev, hit_t = tau;
      for (int k = 0; k < kTtcBisections; ++k) {
        const double mid = 0.5 * (free_t + hit_t);
        if (mid > 0.0 && collide_at(mid)) hit_t = mid; else free_t = mid;
      }
      return hit_t;
    }
    prev = tau;
  }
  return kInf;
}

std::vector<double> Unwrap(const std::vector<double>& yaw) {
  std::vector<double> out(yaw.size());
  if (yaw.empty()) return out;
  out[0] = yaw[0];
  for (size_t i = 1; i < yaw.size(); ++i) out[i] = out[i - 1] + WrapAngle(yaw[i] - yaw[i - 1]);
  return out;
}

double MaxAbs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

// --- The pieces of ClosedLoopRecorder::Finish (definitions in closed_loop.h) ---

/// The ego at one step, as the collision, classification and TTC tests see it.
struct EgoAtStep {
  Box box;                    ///< footprint of EgoBox
  Vec2 heading;               ///< unit vector of the yaw, world frame
  Vec2 p_rear;                ///< rear axle, world frame
  Vec2 v_W;                   ///< velocity, world frame
  double abs_speed_mps = 0.0;
};

EgoAtStep EgoAt(const EgoState& ego) {
  EgoAtStep e;
  e.box = Footprint(EgoBox(ego.X_WE));
  e.heading = Heading(ego.X_WE.yaw);
  e.p_rear = ego.X_WE.translation();
  e.v_W = EgoVelocity(ego);
  e.abs_speed_mps = std::abs(ego.speed_mps);
  return e;
}

/// CollisionEvent::kind, in the order closed_loop.h lists the kinds.
std::string CollisionKind(const EgoAtStep& ego, const std::array<Vec2, 4>& ego_corners, const Party& p) {
  const Vec2 c(p.box.center.x(), p.box.center.y());
  if (ego.abs_speed_mps < kStoppedSpeed_mps) return "stopped_ego";
  if (p.is_static || p.v_W.norm() < kStoppedSpeed_mps) return "stopped_other";
  if ((c - ego.p_rear).dot(ego.heading) < 0.0) return "rear";
  if (SegmentTouchesBox(ego_corners[0], ego_corners[3], p.box)) return "front";
  return "lateral";
}

/// The event of a first contact with `p` at step `w`, classified and attributed.
CollisionEvent FirstContact(const WorldState& w, const EgoAtStep& ego, const Party& p, const StaticMap& map) {
  CollisionEvent e;
  e.t_s = w.t_s;
  e.other_id = p.id;
  e.other_class = std::string(Occ3dClassName(p.cls));
  e.is_static = p.is_static;
  e.ego_speed_mps = w.ego.speed_mps;
  const std::array<Vec2, 4> ego_corners = ego.box.Corners2();
  e.ego_within_lane = EgoWithinItsLane(ego_corners, w.ego_lane_id, map);
  e.kind = CollisionKind(ego, ego_corners, p);
  e.at_fault = e.kind == "stopped_other" || e.kind == "front" || (e.kind == "lateral" && !e.ego_within_lane);
  return e;
}

void CountAtFault(const Party& p, ClosedLoopMetrics* m) {
  ++m->at_fault_collisions;
  if (p.is_static) {
    ++m->at_fault_static_collisions;
  } else if (p.cls == Occ3dClass::kPedestrian) {
    ++m->at_fault_pedestrian_collisions;
  } else {
    ++m->at_fault_vehicle_collisions;
  }
}

/// Collisions (each contact episode once) and min TTC at step `w`.
/// `in_contact` holds the keys of the parties in contact at the previous step
/// on entry, and those of this step on return.
void ScanParties(const WorldState& w, const StaticMap& map, std::set<std::string>* in_contact, ClosedLoopMetrics* m) {
  const EgoAtStep ego = EgoAt(w.ego);
  const std::vector<Party> parties = PartiesAt(w, map);
  std::set<std::string> now;
  for (const Party& p : parties) {
    if (!FootprintsCollide(ego.box, p.box)) {
      // Not in contact: a TTC candidate when ahead of the rear axle and the ego moves.
      if (ego.abs_speed_mps >= kStoppedSpeed_mps) {
        const Vec2 c(p.box.center.x(), p.box.center.y());
        if ((c - ego.p_rear).dot(ego.heading) > 0.0) {
          m->min_ttc_s = std::min(m->min_ttc_s, TimeToCollision(ego.box, ego.v_W, p.box, p.v_W, m->min_ttc_s));
        }
      }
      continue;
    }
    now.insert(p.key);
    if (in_contact->count(p.key)) continue;  // same episode
    CollisionEvent e = FirstContact(w, ego, p, map);
    if (e.at_fault) CountAtFault(p, m);
    m->collisions.push_back(std::move(e));
  }
  *in_contact = std::move(now);
}

/// Off-road steps and episodes (runs of off-road steps longer than kOffroadMinDuration_s).
class OffroadCounter {
 public:
  void Add(bool off) {
    if (!off) {
      run_ = 0;
      run_counted_ = false;
      return;
    }
    ++run_;
    ++steps_;
    if (run_ > min_steps_ && !run_counted_) {
      ++episodes_;
      run_counted_ = true;
    }
  }
  int steps() const { return steps_; }
  int episodes() const { return episodes_; }

 private:
  int min_steps_ = static_cast<int>(std::lround(kOffroadMinDuration_s / kSimStep_s));
  int run_ = 0, steps_ = 0, episodes_ = 0;
  bool run_counted_ = false;
};

/// Any ego box corner off the drivable area.
bool EgoOffroad(const EgoState& ego, const StaticMap& map) {
  bool off = false;
  for (const Vec2& corner : EgoBox(ego.X_WE).Corners2()) off = off || !map.IsDrivable(corner);
  return off;
}

bool HasDrivableArea(const StaticMap& map) {
  bool has_drivable = false;
  for (const auto& a : map.areas()) {
    if (a.kind == MapAreaKind::kLane || a.kind == MapAreaKind::kJunction) has_drivable = true;
  }
  return has_drivable;
}

/// A red-light violation at step k: a rising edge of ego_in_junction where the
/// latest step at most 1 s before it that lists a signal within
/// kRedLightDistance_m had its nearest such signal red.
bool RedLightViolationAt(const std::vector<WorldState>& steps, size_t k) {
  const WorldState& w = steps[k];
  if (k == 0 || !w.ego_in_junction || steps[k - 1].ego_in_junction) return false;
  for (size_t j = k; j-- > 0;) {
    if (w.t_s - steps[j].t_s > 1.0 + 1e-9) break;
    const SignalState* nearest = nullptr;
    for (const SignalState& sig : steps[j].signals) {
      if (sig.distance_m <= kRedLightDistance_m && (!nearest || sig.distance_m < nearest->distance_m)) {
        nearest = &sig;
      }
    }
    if (nearest) return nearest->IsRed();
  }
  return false;
}

/// Where the ego's rear axle was on the route (monotone tracking), first and last step.
struct RouteTrack {
  double s_first_m = 0.0;
  double s_last_m = 0.0;
  bool arrived = false;  ///< WorldState::ego_arrived at any step
};

/// The per-step scan: distance driven, collisions, min TTC, off-road and red
/// lights into `m`; the route arc lengths as the result.
RouteTrack ScanSteps(const std::vector<WorldState>& steps, const StaticMap& map, ClosedLoopMetrics* m) {
  const bool has_drivable = HasDrivableArea(map);
  const Polyline2& route = map.route_W();
  RouteTrack track;
  std::set<std::string> in_contact;
  OffroadCounter offroad;
  for (size_t k = 0; k < steps.size(); ++k) {
    const WorldState& w = steps[k];
    const Vec2 p_rear = w.ego.X_WE.translation();
    track.arrived = track.arrived || w.ego_arrived;
    if (k > 0) m->distance_driven_m += (p_rear - steps[k - 1].ego.X_WE.translation()).norm();
    if (!route.empty()) {
      track.s_last_m = RouteArcLength(route, p_rear, k == 0 ? -1.0 : track.s_last_m);
      if (k == 0) track.s_first_m = track.s_last_m;
    }
    ScanParties(w, map, &in_contact, m);
    if (has_drivable) offroad.Add(EgoOffroad(w.ego, map));
    if (RedLightViolationAt(steps, k)) ++m->red_light_violations;
  }
  m->offroad_events = offroad.episodes();
  m->offroad = m->offroad_events > 0;
  m->offroad_time_s = offroad.steps() * kSimStep_s;
  return track;
}

void SetRouteCompletion(const Polyline2& route, const RouteTrack& track, ClosedLoopMetrics* m) {
  if (!route.empty()) {
    m->progress_m = track.s_last_m - track.s_first_m;
    const double remaining = m->route_length_m - track.s_first_m;
    m->route_completion = remaining > 1e-9 ? std::clamp(m->progress_m / remaining, 0.0, 1.0) : 1.0;
  }
  if (track.arrived) m->route_completion = 1.0;
}

void SetCollisionRate(ClosedLoopMetrics* m) {
  if (m->distance_driven_m > 1e-9) {
    m->at_fault_collisions_per_100km = m->at_fault_collisions / (m->distance_driven_m / 1e5);
  } else {
    m->at_fault_collisions_per_100km = m->at_fault_collisions == 0 ? 0.0 : std::nan("");
  }
}

void SetComfort(const std::vector<WorldState>& steps, ClosedLoopMetrics* m) {
  std::vector<double> accel, yaw;
  accel.reserve(steps.size());
  yaw.reserve(steps.size());
  for (const auto& w : steps) {
    accel.push_back(w.ego.accel_mps2);
    yaw.push_back(w.ego.X_WE.yaw);
  }
  const std::vector<double> a_s = SavitzkyGolay(accel, kAccelWindow, 2, 0, kSimStep_s);
  const std::vector<double> jerk = SavitzkyGolay(a_s, kDerivWindow, 2, 1, kSimStep_s);
  const std::vector<double> yaw_rate = SavitzkyGolay(Unwrap(yaw), kDerivWindow, 2, 1, kSimStep_s);
  m->max_abs_accel_mps2 = MaxAbs(a_s);
  m->max_abs_jerk_mps3 = MaxAbs(jerk);
  m->max_abs_yaw_rate_rps = MaxAbs(yaw_rate);
  m->comfortable = m->max_abs_accel_mps2 <= kComfort.max_abs_accel_mps2 && m->max_abs_jerk_mps3 <= kComfort.max_abs_jerk_mps3 &&
                   m->max_abs_yaw_rate_rps <= kComfort.max_abs_yaw_rate_rps;
}

/// progress_ratio, ADE and FDE against the expert's log.
void SetExpertComparison(const std::vector<WorldState>& steps, const Polyline2& route, const ExpertLog& expert,
                         ClosedLoopMetrics* m) {
  double expert_progress = expert.route_progress_m;
  if (expert_progress <= 0.0 && !expert.X_WE.empty()) expert_progress = RouteProgress(route, expert.X_WE);
  if (expert_progress > 1e-9) m->progress_ratio = m->progress_m / expert_progress;
  double sum = 0.0, last = 0.0;
  int matched = 0;
  for (const auto& w : steps) {
    const long idx = TimeToStep(w.t_s);
    if (idx < 0 || idx >= static_cast<long>(expert.X_WE.size())) continue;
    last = (w.ego.X_WE.translation() - expert.X_WE[idx].translation()).norm();
    sum += last;
    ++matched;
  }
  if (matched > 0) {
    m->ade_m = sum / matched;
    m->fde_m = last;
  }
}

void SetGateStatistics(const std::vector<DecisionRecord>& decisions, ClosedLoopMetrics* m) {
  m->decisions = static_cast<int>(decisions.size());
  for (const auto& d : decisions) {
    if (!d.gate_accepted) {
      ++m->gate_rejections;
      ++m->gate_rejection_reasons[d.reject_reason];
      if (IsFallbackSuccessName(d.fallback_status)) ++m->fallback_successes;
    }
    if (d.emergency_stop) ++m->emergency_stops;
  }
}

/// The smallest TTC at step `w` over the parties ScanParties considers.
double StepTtc(const WorldState& w, const std::vector<Party>& parties, const EgoAtStep& ego) {
  double ttc = kInf;
  if (ego.abs_speed_mps < kStoppedSpeed_mps) return ttc;
  for (const Party& p : parties) {
    const Vec2 c(p.box.center.x(), p.box.center.y());
    if ((c - ego.p_rear).dot(ego.heading) <= 0.0 || FootprintsCollide(ego.box, p.box)) continue;
    ttc = std::min(ttc, TimeToCollision(ego.box, ego.v_W, p.box, p.v_W, ttc));
  }
  return ttc;
}

double PointSegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

/// The gap between two footprints: 0 when they touch, else the smallest
/// corner-to-edge distance (exact for disjoint convex polygons).
double FootprintGap(const Box& a, const Box& b) {
  if (FootprintsCollide(a, b)) return 0.0;
  const std::array<Vec2, 4> ca = a.Corners2(), cb = b.Corners2();
  double gap = kInf;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      gap = std::min(gap, PointSegmentDistance(ca[i], cb[j], cb[(j + 1) % 4]));
      gap = std::min(gap, PointSegmentDistance(cb[i], ca[j], ca[(j + 1) % 4]));
    }
  }
  return gap;
}

double NearestAgentGap(const std::vector<Party>& parties, const EgoAtStep& ego) {
  double gap = kInf;
  for (const Party& p : parties) {
    if (p.is_static) continue;
    const double dx = p.box.center.x() - ego.box.center.x(), dy = p.box.center.y() - ego.box.center.y();
    const double bound = std::hypot(dx, dy) - CircleRadius(p.box) - CircleRadius(ego.box);
    if (bound >= gap) continue;  // cannot be nearer than the nearest so far
    gap = std::min(gap, FootprintGap(ego.box, p.box));
  }
  return gap;
}

double DrivingScore(const ClosedLoopMetrics& m) {
  return m.route_completion * std::pow(kPenalty.pedestrian, m.at_fault_pedestrian_collisions) *
         std::pow(kPenalty.vehicle, m.at_fault_vehicle_collisions) * std::pow(kPenalty.static_prop, m.at_fault_static_collisions) *
         std::pow(kPenalty.red_light, m.red_light_violations) * std::pow(kPenalty.offroad, m.offroad_events);
}

}  // namespace

// ---------------------------------------------------------------------------

nlohmann::json ExpertLog::ToJson() const {
  nlohmann::json poses = nlohmann::json::array();
  for (const Pose2& p : X_WE) poses.push_back({Num(p.x), Num(p.y), Num(p.yaw)});
  nlohmann::json j;
  j["X_WE"] = std::move(poses);
  j["route_progress_m"] = Num(route_progress_m);
  return j;
}

ExpertLog ExpertLog::FromJson(const nlohmann::json& j, const std::string& file) {
  if (!j.is_object()) throw InputError(file, "", "expected a JSON object with X_WE and route_progress_m");
  ExpertLog log;
  auto it = j.find("X_WE");
  if (it == j.end()) throw InputError(file, "X_WE", "missing key");
  if (!it->is_array()) throw InputError(file, "X_WE", "expected an array of [x, y, yaw] poses");
  for (size_t i = 0; i < it->size(); ++i) {
    const auto& p = (*it)[i];
    if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number()) {
      throw InputError(file, "X_WE[" + std::to_string(i) + "]", "expected [x, y, yaw] numbers");
    }
    log.X_WE.emplace_back(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
  }
  auto rp = j.find("route_progress_m");
  if (rp == j.end()) throw InputError(file, "route_progress_m", "missing key");
  if (!rp->is_number()) throw InputError(file, "route_progress_m", "expected a number");
  log.route_progress_m = rp->get<double>();
  return log;
}

nlohmann::json DecisionRecord::ToJson() const {
  nlohmann::json j;
  j["t_s"] = Num(t_s);
  j["candidate"] = TrajectoryJson(candidate);
  j["chosen"] = TrajectoryJson(chosen);
  j["gate_accepted"] = gate_accepted;
  j["reject_reason"] = reject_reason;
  j["fallback_status"] = fallback_status;
  j["emergency_stop"] = emergency_stop;
  j["planning_time_ms"] = Num(planning_time_ms);
  return j;
}

bool EgoWithinItsLane(const std::array<Vec2, 4>& corners_W, const std::string& ego_lane_id, const StaticMap& map) {
  const MapArea* own = nullptr;
  bool has_lanes = false;
  for (const MapArea& a : map.areas()) {
    if (a.kind != MapAreaKind::kLane) continue;
    has_lanes = true;
    if (a.id == ego_lane_id) own = &a;
  }
  if (!has_lanes) return true;
  for (const Vec2& c : corners_W) {
    if (!map.IsDrivable(c)) return false;
  }
  if (ego_lane_id.empty() || ego_lane_id[0] == ':' || own == nullptr) return true;
  for (const Vec2& c : corners_W) {
    if (PointInPolygon(own->polygon_W, c)) continue;
    bool in_junction = false;
    for (const MapArea& a : map.areas()) {
      const bool junction_part = a.kind == MapAreaKind::kJunction || (a.kind == MapAreaKind::kLane && !a.id.empty() && a.id[0] == ':');
      if (junction_part && PointInPolygon(a.polygon_W, c)) { in_junction = true; break; }
    }
    if (!in_junction) return false;
  }
  return true;
}

nlohmann::json CollisionEvent::ToJson() const {
  nlohmann::json j;
  j["t_s"] = Num(t_s);
  j["other_id"] = other_id;
  j["other_class"] = other_class;
  j["is_static"] = is_static;
  j["kind"] = kind;
  j["ego_within_lane"] = ego_within_lane;
  j["at_fault"] = at_fault;
  j["ego_speed_mps"] = Num(ego_speed_mps);
  return j;
}

nlohmann::json ClosedLoopMetrics::ToJson() const {
  nlohmann::json j;
  nlohmann::json events = nlohmann::json::array();
  for (const auto& e : collisions) events.push_back(e.ToJson());
  j[metric::kCollisions.name] = std::move(events);
  j[metric::kCollisionCount.name] = static_cast<int>(collisions.size());
  j[metric::kAtFaultCollisions.name] = at_fault_collisions;
  j[metric::kAtFaultPedestrianCollisions.name] = at_fault_pedestrian_collisions;
  j[metric::kAtFaultVehicleCollisions.name] = at_fault_vehicle_collisions;
  j[metric::kAtFaultStaticCollisions.name] = at_fault_static_collisions;
  j[metric::kDistanceDriven.name] = Num(distance_driven_m);
  j[metric::kAtFaultCollisionsPer100km.name] = Num(at_fault_collisions_per_100km);
  j[metric::kOffroad.name] = offroad;
  j[metric::kOffroadEvents.name] = offroad_events;
  j[metric::kOffroadTime.name] = Num(offroad_time_s);
  j[metric::kRouteLength.name] = Num(route_length_m);
  j[metric::kProgress.name] = Num(progress_m);
  j[metric::kProgressRatio.name] = Num(progress_ratio);
  j[metric::kRouteCompletion.name] = Num(route_completion);
  j[metric::kRedLightViolations.name] = red_light_violations;
  j[metric::kMinTtc.name] = Num(min_ttc_s);
  j[metric::kComfortable.name] = comfortable;
  j[metric::kMaxAbsAccel.name] = Num(max_abs_accel_mps2);
  j[metric::kMaxAbsJerk.name] = Num(max_abs_jerk_mps3);
  j[metric::kMaxAbsYawRate.name] = Num(max_abs_yaw_rate_rps);
  j[metric::kAde.name] = ade_m ? Num(*ade_m) : nlohmann::json(nullptr);
  j[metric::kFde.name] = fde_m ? Num(*fde_m) : nlohmann::json(nullptr);
  j[metric::kDecisions.name] = decisions;
  j[metric::kGateRejections.name] = gate_rejections;
  j[metric::kGateRejectionRate.name] = decisions > 0 ? Num(static_cast<double>(gate_rejections) / decisions) : nlohmann::json(nullptr);
  nlohmann::json reasons = nlohmann::json::object();
  for (const auto& [reason, n] : gate_rejection_reasons) reasons[reason.empty() ? "unspecified" : reason] = n;
  j[metric::kGateRejectionReasons.name] = std::move(reasons);
  j[metric::kFallbackSuccesses.name] = fallback_successes;
  j[metric::kFallbackSuccessRate.name] =
      gate_rejections > 0 ? Num(static_cast<double>(fallback_successes) / gate_rejections) : nlohmann::json(nullptr);
  j[metric::kEmergencyStops.name] = emergency_stops;
  j[metric::kDrivingScore.name] = Num(driving_score);
  j[metric::kDuration.name] = Num(duration_s);
  return j;
}

// ---------------------------------------------------------------------------

double RouteArcLength(const Polyline2& route, const Vec2& p_W, double hint_s_m) {
  if (route.empty()) return 0.0;
  return route.Project(p_W, hint_s_m, kProgressWindow_m).s_m;
}

double RouteProgress(const Polyline2& route, const std::vector<Pose2>& X_WE) {
  if (route.empty() || X_WE.empty()) return 0.0;
  double s = RouteArcLength(route, X_WE.front().translation(), -1.0);
  const double s0 = s;
  for (size_t i = 1; i < X_WE.size(); ++i) s = RouteArcLength(route, X_WE[i].translation(), s);
  return s - s0;
}

std::vector<double> SavitzkyGolay(const std::vector<double>& y, int window, int poly_order, int deriv, double dt_s) {
  if (window % 2 == 0 || window < 1) {
    throw std::invalid_argument("SavitzkyGolay: window must be odd and positive, got " + std::to_string(window));
  }
  if (poly_order >= window || poly_order < 0) {
    throw std::invalid_argument("SavitzkyGolay: poly_order must be in [0, window), got " + std::to_string(poly_order) +
                                " for window " + std::to_string(window));
  }
  if (deriv < 0 || deriv > poly_order) {
    throw std::invalid_argument("SavitzkyGolay: deriv must be in [0, poly_order], got " + std::to_string(deriv));
  }
  if (!(dt_s > 0)) throw std::invalid_argument("SavitzkyGolay: dt_s must be > 0, got " + std::to_string(dt_s));
  const int n = static_cast<int>(y.size());
  std::vector<double> out(y.size(), 0.0);
  if (n == 0) return out;
  int w = std::min(window, n % 2 == 1 ? n : n - 1);
  int order = std::min(poly_order, w - 1);
  if (deriv > order) return out;  // too short to estimate this derivative: 0
  const int half = w / 2;
  double factorial = 1.0;
  for (int k = 2; k <= deriv; ++k) factorial *= k;
  for (int i = 0; i < n; ++i) {
    const int lo = std::clamp(i - half, 0, n - w);
    Eigen::MatrixXd A(w, order + 1);
    Eigen::VectorXd b(w);
    for (int r = 0; r < w; ++r) {
      const double u = static_cast<double>(lo + r - i);
      double pw = 1.0;
      for (int c = 0; c <= order; ++c) { A(r, c) = pw; pw *= u; }
      b(r) = y[lo + r];
    }
    const Eigen::VectorXd coef = A.colPivHouseholderQr().solve(b);
    out[i] = coef(deriv) * factorial / std::pow(dt_s, deriv);
  }
  return out;
}

// ---------------------------------------------------------------------------

ClosedLoopRecorder::ClosedLoopRecorder(const StaticMap& map) : map_(map) {}

void ClosedLoopRecorder::AddStep(const WorldState& world) {
  if (!steps_.empty() && !(world.t_s > steps_.back().t_s)) {
    std::ostringstream os;
    os << "ClosedLoopRecorder::AddStep: t_s must increase, got " << world.t_s << " after " << steps_.back().t_s;
    throw std::invalid_argument(os.str());
  }
  steps_.push_back(world);
}

void ClosedLoopRecorder::AddDecision(const DecisionRecord& decision) { decisions_.push_back(decision); }

ExpertLog ClosedLoopRecorder::EgoLog() const {
  ExpertLog log;
  log.X_WE.reserve(steps_.size());
  for (const auto& s : steps_) log.X_WE.push_back(s.ego.X_WE);
  log.route_progress_m = RouteProgress(map_.route_W(), log.X_WE);
  return log;
}

ClosedLoopMetrics ClosedLoopRecorder::Finish(const ExpertLog* expert) const {
  ClosedLoopMetrics m;
  m.min_ttc_s = kInf;
  m.route_length_m = map_.route_W().length_m();
  m.progress_ratio = std::nan("");
  if (steps_.empty()) {
    m.driving_score = 0.0;
    return m;
  }
  m.duration_s = steps_.back().t_s - steps_.front().t_s;
  const RouteTrack track = ScanSteps(steps_, map_, &m);
  SetRouteCompletion(map_.route_W(), track, &m);
  SetCollisionRate(&m);
  SetComfort(steps_, &m);
  if (expert) SetExpertComparison(steps_, map_.route_W(), *expert, &m);
  SetGateStatistics(decisions_, &m);
  m.driving_score = DrivingScore(m);
  return m;
}

EpisodeTimeline ClosedLoopRecorder::Timeline(const ExpertLog* expert) const {
  EpisodeTimeline tl;
  const bool has_drivable = HasDrivableArea(map_);
  std::vector<double> accel;
  for (size_t k = 0; k < steps_.size(); ++k) {
    const WorldState& w = steps_[k];
    const EgoAtStep ego = EgoAt(w.ego);
    const std::vector<Party> parties = PartiesAt(w, map_);
    tl.t_s.push_back(w.t_s);
    tl.x_m.push_back(w.ego.X_WE.x);
    tl.y_m.push_back(w.ego.X_WE.y);
    tl.yaw_rad.push_back(w.ego.X_WE.yaw);
    tl.speed_mps.push_back(w.ego.speed_mps);
    accel.push_back(w.ego.accel_mps2);
    tl.ttc_s.push_back(StepTtc(w, parties, ego));
    tl.nearest_agent_m.push_back(NearestAgentGap(parties, ego));
    tl.offroad.push_back(has_drivable && EgoOffroad(w.ego, map_));
    if (RedLightViolationAt(steps_, k)) tl.red_light_t_s.push_back(w.t_s);
  }
  if (!accel.empty()) tl.accel_mps2 = SavitzkyGolay(accel, kAccelWindow, 2, 0, kSimStep_s);
  tl.route_W = map_.route_W().points();
  if (expert) {
    for (const Pose2& X : expert->X_WE) tl.expert_W.push_back(X.translation());
  }
  return tl;
}

nlohmann::json EpisodeTimeline::ToJson() const {
  auto num = [](double v) -> nlohmann::json {
    if (!std::isfinite(v)) return nullptr;
    return std::round(v * 1e3) / 1e3;
  };
  auto column = [&](const std::vector<double>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (double x : v) a.push_back(num(x));
    return a;
  };
  auto points = [&](const std::vector<Vec2>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (const Vec2& p : v) a.push_back({num(p.x()), num(p.y())});
    return a;
  };
  nlohmann::json off = nlohmann::json::array();
  for (bool b : offroad) off.push_back(b ? 1 : 0);
  return {{"schema", "occloop.timeline/1"},
          {"t_s", column(t_s)},
          {"x_m", column(x_m)},
          {"y_m", column(y_m)},
          {"yaw_rad", column(yaw_rad)},
          {"speed_mps", column(speed_mps)},
          {"accel_mps2", column(accel_mps2)},
          {"ttc_s", column(ttc_s)},
          {"nearest_agent_m", column(nearest_agent_m)},
          {"offroad", off},
          {"red_light_t_s", column(red_light_t_s)},
          {"route_W", points(route_W)},
          {"expert_W", points(expert_W)}};
}

}  // namespace occloop
