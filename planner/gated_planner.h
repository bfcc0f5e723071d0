// GatedPlanner: any Planner behind the safety gate, with the OMPL fallback
// and an emergency stop (docs/architecture.md "The loop"):
//
//   candidate = inner.Plan(input)
//   gate.Prepare(input); r = gate.Check(candidate)
//   r.accepted                  -> chosen = candidate              (source "candidate")
//   else fallback.Plan(...)     -> chosen = fallback trajectory    (source "fallback")
//        when it has a trajectory (kExactSolution / kApproximate)
//   else                        -> chosen = EmergencyStopTrajectory(speed,
//                                  GateConfig.max_decel_mps2)      (source "emergency_stop")
//
// Every decision leaves a GateDecision (last_record()) the runner copies
// into its per-decision records. MakePlanner("idm+gate") and
// MakePlanner("constant-velocity+gate") build one with default configs.
#pragma once

#include <memory>
#include <string>

#include "planner/fallback_planner.h"
#include "planner/planner.h"
#include "planner/safety_gate.h"

namespace occloop {

struct GateDecision {
  double t_s = 0.0;
  Trajectory candidate;            ///< what the inner planner proposed (ego frame)
  Trajectory chosen;               ///< what the ego follows (ego frame)
  bool accepted = false;           ///< the gate accepted the candidate
  std::string reason;              ///< gate reason for the candidate ("" when accepted)
  double first_failure_s = -1.0;   ///< gate: tau of the candidate's first failure
  GateResult gate;                 ///< the candidate's full gate result
  std::string source;              ///< "candidate", "fallback", "emergency_stop"
  bool fallback_ran = false;
  FallbackStatus fallback_status = FallbackStatus::kInfeasible;  ///< meaningful when fallback_ran
  std::string fallback_status_name;  ///< FallbackStatusName, "" when the fallback did not run
  std::string fallback_detail;     ///< FallbackResult.detail (iterations; "budget_exceeded" when the clock fired)
  long fallback_iterations = 0;    ///< FallbackResult.iterations (deterministic)
  /// The fallback's wall-clock safety net fired before its iteration cap:
  /// this decision depends on machine speed (FallbackResult.budget_exceeded).
  bool budget_exceeded = false;
  double gate_time_us = 0.0;       ///< timings: wall clock, not deterministic
  double fallback_time_ms = 0.0;
  double planning_time_ms = 0.0;   ///< whole Plan() call, inner planner included
};

/// Owns the inner planner; not copyable, movable.
class GatedPlanner final : public Planner {
 public:
  /// @throws std::invalid_argument for a null inner planner or an invalid config.
  explicit GatedPlanner(std::unique_ptr<Planner> inner, GateConfig gate_config = {},
                        FallbackConfig fallback_config = {});

  /// inner name + "+gate", e.g. "idm+gate".
  std::string name() const override;
  void Reset() override;
  /// @throws std::invalid_argument for a null map (from the inner planner or the gate).
  Trajectory Plan(const PlannerInput& input) override;

  /// The record of the latest Plan() call (default-constructed before the first).
  const GateDecision& last_record() const { return last_; }
  /// Decisions since Reset(), and how they were resolved.
  long decisions() const { return decisions_; }
  long rejected() const { return rejected_; }
  long fallback_used() const { return fallback_used_; }
  long emergency_stops() const { return emergency_stops_; }

  const Planner& inner() const { return *inner_; }
  const SafetyGate& gate() const { return gate_; }

 private:
  std::unique_ptr<Planner> inner_;
  SafetyGate gate_;
  FallbackPlanner fallback_;
  GateDecision last_;
  long decisions_ = 0, rejected_ = 0, fallback_used_ = 0, emergency_stops_ = 0;
};

}  // namespace occloop
