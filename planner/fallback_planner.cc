#include "planner/fallback_planner.h"

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/goals/GoalRegion.h>
#include <ompl/base/spaces/DubinsStateSpace.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/util/Console.h>
#include <ompl/util/Exception.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <cmath>
#include <iomanip>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "core/log.h"
#include "core/time_base.h"
#include "planner/route_util.h"

namespace occloop {
namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

void Require(bool ok, const char* field, double value, const char* expected) {
  if (!ok) {
    std::ostringstream os;
    os << "FallbackConfig." << field << " must be " << expected << ", got " << value;
    throw std::invalid_argument(os.str());
  }
}

class OmplToLog final : public ompl::msg::OutputHandler {
 public:
  void log(const std::string& text, ompl::msg::LogLevel /*level*/, const char* /*filename*/, int /*line*/) override {
    Log().debug("ompl: {}", text);
  }
};

void InitOmplOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    static OmplToLog handler;
    ompl::msg::useOutputHandler(&handler);
    ompl::msg::setLogLevel(ompl::msg::LOG_DEBUG);
    ompl::RNG::setSeed(kOmplProcessSeed);
  });
}

using SE2State = ob::SE2StateSpace::StateType;

/// The planning region along the route, in the ego frame at the decision.
struct Region {
  Polyline2 route_E;
  double s_ego = 0.0, s_lo = 0.0, s_hi = 0.0, s_goal = 0.0;
  double lateral_m = 0.0, heading_rad = 0.0;
};

/// Route-aligned sampler with its own per-call RNG.
class RouteSampler final : public ob::StateSampler {
 public:
  RouteSampler(const ob::StateSpace* space, const Region* region, uint32_t seed)
      : ob::StateSampler(space), region_(region), local_rng_(seed) {}

  void sampleUniform(ob::State* state) override {
    const double s = local_rng_.uniformReal(region_->s_lo, region_->s_hi);
    const double lat = local_rng_.uniformReal(-region_->lateral_m, region_->lateral_m);
    const double h = HeadingAt(s);
    const Vec2 p = route::PointAt(region_->route_E, s) + lat * Vec2(-std::sin(h), std::cos(h));
    Set(state, p, h + local_rng_.uniformReal(-region_->heading_rad, region_->heading_rad));
  }
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    const auto* n = near->as<SE2State>();
    Set(state, Vec2(n->getX() + local_rng_.uniformReal(-distance, distance), n->getY() + local_rng_.uniformReal(-distance, distance)),
        n->getYaw() + local_rng_.uniformReal(-region_->heading_rad, region_->heading_rad));
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double stddev) override {
    const auto* m = mean->as<SE2State>();
    Set(state, Vec2(m->getX() + local_rng_.gaussian(0.0, stddev), m->getY() + local_rng_.gaussian(0.0, stddev)),
        m->getYaw() + local_rng_.gaussian(0.0, region_->heading_rad));
  }

 private:
  double HeadingAt(double s) const {
    const double len = region_->route_E.length_m();
    return region_->route_E.HeadingAt(std::clamp(s, 0.0, len));
  }
  void Set(ob::State* state, const Vec2& p, double yaw) const {
    auto* st = state->as<SE2State>();
    st->setXY(p.x(), p.y());
    st->setYaw(WrapAngle(yaw));
    space_->enforceBounds(state);
  }
  const Region* region_;
  ompl::RNG local_rng_;
};

/// Goal: progress along the route, lateral and heading tolerances.
class RouteGoal final : public ob::GoalRegion {
 public:
  RouteGoal(const ob::SpaceInformationPtr& si, const Region* region, double lateral_m, double heading_rad)
      : ob::GoalRegion(si), region_(region), lateral_m_(lateral_m), heading_rad_(heading_rad) {
    setThreshold(1e-6);  // OMPL tests distanceGoal < threshold (strict)
  }
  double distanceGoal(const ob::State* state) const override {
    const auto* st = state->as<SE2State>();
    const auto pr = route::Project(region_->route_E, Vec2(st->getX(), st->getY()), region_->s_ego);
    const double h = region_->route_E.HeadingAt(std::clamp(pr.s_m, 0.0, region_->route_E.length_m()));
    const double dh = std::abs(WrapAngle(st->getYaw() - h));
    return std::max(0.0, region_->s_goal - pr.s_m) + std::max(0.0, std::abs(pr.lateral_m) - lateral_m_) +
           std::max(0.0, dh - heading_rad_);
  }

 private:
  const Region* region_;
  double lateral_m_, heading_rad_;
};

/// Exact nearest neighbour under the (Dubins) state-space distance, pruned by
/// its Euclidean lower bound: a Dubins path is never shorter than the segment
/// between its end positions. Same answer as NearestNeighborsLinear (the first
/// minimum in insertion order) with far fewer Dubins evaluations; RRT only
/// calls nearest().
template <typename T>
class DubinsPrunedNearest final : public ompl::NearestNeighborsLinear<T> {
 public:
  T nearest(const T& query) const override {
    const auto& data = this->data_;
    if (data.empty()) throw ompl::Exception("No elements found in nearest neighbors data structure");
    const auto* q = query->state->template as<SE2State>();
    euclid_.resize(data.size());
    size_t first = 0;
    for (size_t i = 0; i < data.size(); ++i) {
      const auto* st = data[i]->state->template as<SE2State>();
      euclid_[i] = std::hypot(st->getX() - q->getX(), st->getY() - q->getY());
      if (euclid_[i] < euclid_[first]) first = i;
    }
    size_t best_i = first;
    double best = this->distFun_(data[first], query);
    for (size_t i = 0; i < data.size(); ++i) {
      if (i == first || euclid_[i] > best + 1e-9) continue;
      const double d = this->distFun_(data[i], query);
      if (d < best || (d == best && i < best_i)) {
        best = d;
        best_i = i;
      }
    }
    return data[best_i];
  }

 private:
  mutable std::vector<double> euclid_;
};

/// Checks a motion at every validity_resolution_m along its one Dubins path
/// (computed once), each state at arc length (Dubins distance from the start
/// to the motion's start + arc length along the motion): two Dubins
/// computations per motion instead of two per checked state.
class TimedDubinsMotionValidator final : public ob::MotionValidator {
 public:
  using ValidAt = std::function<bool(const ob::State*, double arc_m)>;
  TimedDubinsMotionValidator(const ob::SpaceInformationPtr& si, const ob::DubinsStateSpace* space,
                             double radius_m, const ob::State* start, double resolution_m, ValidAt valid_at)
      : ob::MotionValidator(si),
        space_(space),
        radius_m_(radius_m),
        start_(start),
        resolution_m_(resolution_m),
        valid_at_(std::move(valid_at)) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    return Check(s1, s2, nullptr);
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last_valid) const override {
    return Check(s1, s2, &last_valid);
  }

 private:
  bool Check(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>* last_valid) const {
    // The public interpolate() overload takes a precomputed path when
    // first_time is false (the path-only overload is protected).
    ob::DubinsStateSpace::DubinsPath path = space_->dubins(s1, s2);
    bool first_time = false;
    const double len = path.length() * radius_m_;
    const double s0 = space_->distance(start_, s1);
    const int n = std::max(1, static_cast<int>(std::ceil(len / resolution_m_)));
    ob::State* test = si_->allocState();
    bool ok = true;
    int i = 1;
    for (; i <= n; ++i) {
      const double t = static_cast<double>(i) / n;
      if (i == n) {
        si_->copyState(test, s2);
      } else {
        space_->interpolate(s1, s2, t, first_time, path, test);
      }
      if (!valid_at_(test, s0 + t * len)) {
        ok = false;
        break;
      }
    }
    if (!ok && last_valid != nullptr) {
      last_valid->second = static_cast<double>(i - 1) / n;
      if (last_valid->first != nullptr) {
        space_->interpolate(s1, s2, last_valid->second, first_time, path, last_valid->first);
      }
    }
    si_->freeState(test);
    if (ok) {
      ++valid_;
    } else {
      ++invalid_;
    }
    return ok;
  }

  const ob::DubinsStateSpace* space_;
  double radius_m_;
  const ob::State* start_;
  double resolution_m_;
  ValidAt valid_at_;
};

}  // namespace

const char* FallbackStatusName(FallbackStatus status) {
  switch (status) {
    case FallbackStatus::kExactSolution: return "exact";
    case FallbackStatus::kApproximate: return "approximate";
    case FallbackStatus::kTimeout: return "timeout";
    case FallbackStatus::kInfeasible: return "infeasible";
  }
  return "unknown";
}

bool IsFallbackSuccessName(std::string_view name) {
  return name == FallbackStatusName(FallbackStatus::kExactSolution) ||
         name == FallbackStatusName(FallbackStatus::kApproximate);
}

void FallbackConfig::Validate() const {
  Require(std::isfinite(budget_ms) && budget_ms > 0, "budget_ms", budget_ms, "> 0");
  Require(max_iterations >= 0, "max_iterations", static_cast<double>(max_iterations), ">= 0");
  Require(std::isfinite(min_speed_mps) && min_speed_mps > 0, "min_speed_mps", min_speed_mps, "> 0");
  Require(std::isfinite(max_speed_mps) && max_speed_mps >= min_speed_mps, "max_speed_mps", max_speed_mps,
          ">= min_speed_mps");
  Require(std::isfinite(max_curvature_per_m) && max_curvature_per_m > 0, "max_curvature_per_m", max_curvature_per_m, "> 0");
  Require(std::isfinite(max_lateral_accel_mps2) && max_lateral_accel_mps2 > 0, "max_lateral_accel_mps2",
          max_lateral_accel_mps2, "> 0");
  Require(std::isfinite(accel_mps2) && accel_mps2 > 0, "accel_mps2", accel_mps2, "> 0");
  Require(std::isfinite(decel_mps2) && decel_mps2 > 0, "decel_mps2", decel_mps2, "> 0");
  Require(std::isfinite(goal_min_progress_m) && goal_min_progress_m > 0, "goal_min_progress_m", goal_min_progress_m, "> 0");
  Require(std::isfinite(goal_lateral_m) && goal_lateral_m >= 0, "goal_lateral_m", goal_lateral_m, ">= 0");
  Require(std::isfinite(goal_heading_rad) && goal_heading_rad > 0, "goal_heading_rad", goal_heading_rad, "> 0");
  Require(std::isfinite(min_approx_progress_m) && min_approx_progress_m >= 0, "min_approx_progress_m",
          min_approx_progress_m, ">= 0");
  Require(std::isfinite(behind_m) && behind_m >= 0, "behind_m", behind_m, ">= 0");
  Require(std::isfinite(ahead_m) && ahead_m >= 0, "ahead_m", ahead_m, ">= 0");
  Require(std::isfinite(sample_lateral_m) && sample_lateral_m > 0, "sample_lateral_m", sample_lateral_m, "> 0");
  Require(std::isfinite(sample_heading_rad) && sample_heading_rad >= 0, "sample_heading_rad", sample_heading_rad, ">= 0");
  Require(std::isfinite(range_m) && range_m > 0, "range_m", range_m, "> 0");
  Require(std::isfinite(validity_resolution_m) && validity_resolution_m > 0, "validity_resolution_m",
          validity_resolution_m, "> 0");
  Require(std::isfinite(clearance_m) && clearance_m >= 0, "clearance_m", clearance_m, ">= 0");
}

FallbackPlanner::FallbackPlanner(FallbackConfig config) : config_(config) { config_.Validate(); }

Trajectory EmergencyStopTrajectory(double speed_mps, double decel_mps2) {
  if (!(decel_mps2 > 0.0)) {
    throw std::invalid_argument("EmergencyStopTrajectory: decel_mps2 must be > 0, got " + std::to_string(decel_mps2));
  }
  const double v0 = std::max(0.0, std::isfinite(speed_mps) ? speed_mps : 0.0);
  const double t_stop = v0 / decel_mps2;
  Trajectory t;
  for (int k = 0; k < kHorizonWaypoints; ++k) {
    const double tau = std::min((k + 1) * kKeyframeDt_s, t_stop);
    t.p_E[k] = Vec2(v0 * tau - 0.5 * decel_mps2 * tau * tau, 0.0);
  }
  return t;
}

FallbackResult FallbackPlanner::Plan(const SafetyGate& gate, const PlannerInput& input) const {
  const auto t_start = std::chrono::steady_clock::now();
  const auto elapsed_ms = [&] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  };
  if (input.map == nullptr) throw std::invalid_argument("FallbackPlanner::Plan: PlannerInput.map is null");
  if (input.map->route_W().empty()) throw std::invalid_argument("FallbackPlanner::Plan: the map has no route");
  InitOmplOnce();
  const FallbackConfig& c = config_;
  FallbackResult result;

  // The planning region in the ego frame at the decision.
  const Pose2 X_WE = gate.X_WE_decision();
  const Pose2 X_EW = X_WE.Inverse();
  std::vector<Vec2> route_pts;
  route_pts.reserve(input.map->route_W().points().size());
  for (const Vec2& p : input.map->route_W().points()) route_pts.push_back(X_EW * p);
  Region region{Polyline2(std::move(route_pts))};
  const double v0 = std::max(0.0, input.ego.speed_mps);
  const double v_plan = std::clamp(v0, c.min_speed_mps, c.max_speed_mps);
  const double radius = std::max(1.0 / c.max_curvature_per_m, v_plan * v_plan / c.max_lateral_accel_mps2);
  region.s_ego = route::Project(region.route_E, Vec2::Zero(), input.route_progress_m).s_m;
  region.s_goal = region.s_ego + std::max(c.goal_min_progress_m, v_plan * kHorizon_s);
  region.s_lo = region.s_ego - c.behind_m;
  region.s_hi = region.s_goal + c.ahead_m;
  region.lateral_m = c.sample_lateral_m;
  region.heading_rad = c.sample_heading_rad;

  // Bounds: the sampled band plus the start, with a margin.
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  for (double s = region.s_lo; s <= region.s_hi + 1e-9; s += 1.0) {
    const double h = region.route_E.HeadingAt(std::clamp(s, 0.0, region.route_E.length_m()));
    const Vec2 n(-std::sin(h), std::cos(h));
    for (double side : {-1.0, 1.0}) {
      const Vec2 p = route::PointAt(region.route_E, s) + side * c.sample_lateral_m * n;
      x0 = std::min(x0, p.x()); x1 = std::max(x1, p.x());
      y0 = std::min(y0, p.y()); y1 = std::max(y1, p.y());
    }
  }
  const double margin = 2.0;
  auto space = std::make_shared<ob::DubinsStateSpace>(radius);
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, x0 - margin); bounds.setHigh(0, x1 + margin);
  bounds.setLow(1, y0 - margin); bounds.setHigh(1, y1 + margin);
  space->setBounds(bounds);
  const uint32_t seed = c.seed;
  space->setStateSamplerAllocator([&region, seed](const ob::StateSpace* s) -> ob::StateSamplerPtr {
    return std::make_shared<RouteSampler>(s, &region, seed);
  });
  auto si = std::make_shared<ob::SpaceInformation>(space);

  ob::ScopedState<ob::SE2StateSpace> start(space);
  start->setXY(0.0, 0.0);
  start->setYaw(0.0);
  const ob::State* start_state = start.get();
  // Valid at arc length arc_m from the start, reached at arc_m / v_plan.
  const auto valid_at = [&](const ob::State* state, double arc_m) {
    if (!si->satisfiesBounds(state)) return false;
    const auto* st = state->as<SE2State>();
    return gate.CheckPose(X_WE * Pose2(st->getX(), st->getY(), st->getYaw()), arc_m / v_plan, nullptr, c.clearance_m) ==
           PoseVerdict::kFree;
  };
  si->setStateValidityChecker(
      [&, start_state](const ob::State* state) { return valid_at(state, space->distance(start_state, state)); });
  si->setStateValidityCheckingResolution(c.validity_resolution_m / space->getMaximumExtent());
  si->setMotionValidator(std::make_shared<TimedDubinsMotionValidator>(si, space.get(), radius, start_state,
                                                                      c.validity_resolution_m, valid_at));
  si->setup();

  long iterations = 0;
  bool clock_expired = false;
  // Every return goes through here: the detail names the iteration count (and
  // the clock, when the safety net fired), and the planning time is taken.
  const auto finish = [&](FallbackStatus status, std::string detail) -> FallbackResult& {
    result.status = status;
    result.iterations = iterations;
    result.budget_exceeded = clock_expired;
    std::ostringstream os;
    os << detail << " (" << iterations << " iterations";
    if (clock_expired) os << "; budget_exceeded: wall-clock budget " << c.budget_ms << " ms ran out first";
    os << ")";
    result.detail = os.str();
    result.planning_time_ms = elapsed_ms();
    return result;
  };

  std::string start_detail;
  const PoseVerdict start_verdict = gate.CheckPose(X_WE, 0.0, &start_detail);
  if (start_verdict != PoseVerdict::kFree) return finish(FallbackStatus::kInfeasible, "start pose is invalid: " + start_detail);

  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->addStartState(start);
  pdef->setGoal(std::make_shared<RouteGoal>(si, &region, c.goal_lateral_m, c.goal_heading_rad));
  auto rrt = std::make_shared<og::RRT>(si);
  rrt->setRange(c.range_m);
  rrt->setGoalBias(0.0);
  rrt->setNearestNeighbors<DubinsPrunedNearest>();
  rrt->setProblemDefinition(pdef);
  rrt->setup();

  // The iteration cap ends the search deterministically; the clock (counted
  // from the start of Plan) is only a safety net.
  const long cap = c.max_iterations;
  bool cap_reached = false;
  const ob::PlannerTerminationCondition ptc([&] {
    if (cap > 0 && iterations >= cap) {
      cap_reached = true;
      return true;
    }
    if (elapsed_ms() >= c.budget_ms) {
      clock_expired = true;
      return true;
    }
    ++iterations;
    return false;
  });
  const ob::PlannerStatus status = rrt->solve(ptc);
  const bool exact = status == ob::PlannerStatus::EXACT_SOLUTION;
  const bool approx = status == ob::PlannerStatus::APPROXIMATE_SOLUTION;
  const FallbackStatus no_path_status =
      clock_expired || cap_reached ? FallbackStatus::kTimeout : FallbackStatus::kInfeasible;

  if (!exact && !(approx && c.use_approximate)) {
    return finish(no_path_status, std::string("no path: OMPL status ") + status.asString());
  }

  // Greedy deterministic shortcut: from each kept state jump to the furthest
  // state reachable by one valid Dubins motion.
  auto* path = pdef->getSolutionPath()->as<og::PathGeometric>();
  const std::vector<ob::State*>& states = path->getStates();
  std::vector<const ob::State*> kept{states.front()};
  for (size_t i = 0; i + 1 < states.size();) {
    size_t j = states.size() - 1;
    while (j > i + 1 && !si->checkMotion(states[i], states[j])) --j;
    kept.push_back(states[j]);
    i = j;
  }
  // Dense polyline (ego frame) along the Dubins segments.
  std::vector<Vec2> dense{Vec2::Zero()};
  ob::State* tmp = space->allocState();
  for (size_t i = 0; i + 1 < kept.size(); ++i) {
    const double len = space->distance(kept[i], kept[i + 1]);
    const int n = std::max(1, static_cast<int>(std::ceil(len / 0.2)));
    for (int q = 1; q <= n; ++q) {
      space->interpolate(kept[i], kept[i + 1], static_cast<double>(q) / n, tmp);
      const auto* st = tmp->as<SE2State>();
      const Vec2 p(st->getX(), st->getY());
      if ((p - dense.back()).norm() > 1e-6) dense.push_back(p);
    }
  }
  space->freeState(tmp);
  if (dense.size() < 2) dense.push_back(Vec2(1e-3, 0.0));
  const Polyline2 path_E(dense);
  result.path_length_m = path_E.length_m();
  const double end_progress = route::Project(region.route_E, dense.back(), region.s_ego).s_m - region.s_ego;
  if (!exact && end_progress < c.min_approx_progress_m) {
    return finish(no_path_status, "approximate path progresses only " + std::to_string(end_progress) + " m");
  }

  // Time parameterisation at 0.01 s.
  const double L = path_E.length_m();
  double v = v0, s = 0.0;
  const double dt = 0.01;
  const int steps = static_cast<int>(std::lround(kKeyframeDt_s / dt));
  Trajectory traj;
  for (int k = 0; k < kHorizonWaypoints; ++k) {
    for (int i = 0; i < steps; ++i) {
      double v_target = v_plan;
      if (!exact) v_target = std::min(v_target, std::sqrt(std::max(0.0, 2.0 * c.decel_mps2 * (L - s))));
      const double a = std::clamp((v_target - v) / dt, -c.decel_mps2, c.accel_mps2);
      const double v1 = std::max(0.0, v + a * dt);
      s += 0.5 * (v + v1) * dt;
      v = v1;
      if (!exact) s = std::min(s, L);
    }
    traj.p_E[k] = route::PointAt(path_E, s);
  }
  result.trajectory = traj;
  result.gate = gate.Check(traj);
  if (!result.gate.accepted) {
    return finish(FallbackStatus::kInfeasible, "path found but its trajectory fails the gate: " + result.gate.reason +
                                                    " at " + std::to_string(result.gate.first_failure_s) + " s");
  }
  result.has_trajectory = true;
  std::ostringstream os;
  os << (exact ? "exact" : "approximate") << " path of " << std::fixed << std::setprecision(1) << result.path_length_m << " m";
  return finish(exact ? FallbackStatus::kExactSolution : FallbackStatus::kApproximate, os.str());
}

}  // namespace occloop
