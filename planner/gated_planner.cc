#include "planner/gated_planner.h"

#include <chrono>
#include <stdexcept>

#include "planner/trajectory_projection.h"

namespace occloop {
namespace {
std::unique_ptr<Planner> NonNull(std::unique_ptr<Planner> p) {
  if (!p) throw std::invalid_argument("GatedPlanner: inner planner is null");
  return p;
}
}  // namespace

GatedPlanner::GatedPlanner(std::unique_ptr<Planner> inner, GateConfig gate_config, FallbackConfig fallback_config)
    : inner_(NonNull(std::move(inner))), gate_(gate_config), fallback_(fallback_config) {}

std::string GatedPlanner::name() const { return inner_->name() + "+gate"; }

void GatedPlanner::Reset() {
  inner_->Reset();
  last_gate_ = GateResult{};
  decisions_ = rejected_ = fallback_used_ = emergency_stops_ = 0;
}

PlanResult GatedPlanner::Plan(const PlannerInput& input) {
  const auto start = std::chrono::steady_clock::now();
  GateDecision rec;
  rec.t_s = input.t_s;
  rec.candidate = inner_->Plan(input).trajectory;
  if (gate_.config().project_candidate) {
    rec.candidate = ProjectToKinematicLimits(rec.candidate, input.ego.speed_mps, gate_.config()).trajectory;
  }
  gate_.Prepare(input);
  last_gate_ = gate_.Check(rec.candidate);
  rec.accepted = last_gate_.accepted;
  rec.reason = last_gate_.reason;
  rec.first_failure_s = last_gate_.first_failure_s;
  rec.gate_ms = 1e-3 * last_gate_.check_time_us;
  ++decisions_;
  if (rec.accepted) {
    rec.chosen = rec.candidate;
    rec.source = "candidate";
  } else {
    ++rejected_;
    rec.fallback_ran = true;
    const FallbackResult fb = fallback_.Plan(gate_, input);
    rec.fallback_status = FallbackStatusName(fb.status);
    rec.fallback_detail = fb.detail;
    rec.fallback_iterations = fb.iterations;
    rec.budget_exceeded = fb.budget_exceeded;
    rec.fallback_ms = fb.planning_time_ms;
    if (fb.has_trajectory) {
      rec.chosen = fb.trajectory;
      rec.source = "fallback";
      ++fallback_used_;
    } else {
      rec.chosen = EmergencyStopTrajectory(input.ego.speed_mps, gate_.config().max_decel_mps2);
      rec.source = "emergency_stop";
      ++emergency_stops_;
    }
  }
  rec.planning_time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  PlanResult result;
  result.trajectory = rec.chosen;
  result.gate = std::move(rec);
  return result;
}

}  // namespace occloop
