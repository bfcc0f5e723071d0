// GatedPlanner: any Planner behind the safety gate, with the OMPL fallback
// and an emergency stop (docs/architecture.md "The loop"):
//
//   candidate = inner.Plan(input)
//   GateConfig.project_candidate -> candidate = ProjectToKinematicLimits(candidate)
//                                   (planner/trajectory_projection.h)
//   gate.Prepare(input); r = gate.Check(candidate)
//   r.accepted                  -> chosen = candidate              (source "candidate")
//   else fallback.Plan(...)     -> chosen = fallback trajectory    (source "fallback")
//        when it has a trajectory (kExactSolution / kApproximate)
//   else                        -> chosen = EmergencyStopTrajectory(speed,
//                                  GateConfig.max_decel_mps2)      (source "emergency_stop")
//
// Every decision's PlanResult carries its GateDecision (planner/planner.h),
// which the runner records. MakePlanner("idm+gate") and
// MakePlanner("constant-velocity+gate") build one with default configs, or
// with a PlannerConfig's (planner/planner_config.h, --planner-config).
#pragma once

#include <memory>
#include <string>

#include "planner/fallback_planner.h"
#include "planner/planner.h"
#include "planner/safety_gate.h"

namespace occloop {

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
  PlanResult Plan(const PlannerInput& input) override;

  /// The gate's full verdict on the latest candidate (all four checks).
  const GateResult& last_gate_result() const { return last_gate_; }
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
  GateResult last_gate_;
  long decisions_ = 0, rejected_ = 0, fallback_used_ = 0, emergency_stops_ = 0;
};

}  // namespace occloop
