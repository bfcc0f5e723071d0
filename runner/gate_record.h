// Reads what a GatedPlanner decided (planner/gated_planner.h) into a
// runner-side value, so the episode loop can fill metrics' DecisionRecord.
//
// Private to runner/: keeps planner/gated_planner.h out of the episode loop.
#pragma once

#include <string>

#include "core/trajectory.h"
#include "planner/planner.h"

namespace occloop::runner_internal {

struct GateOutcome {
  bool gated = false;            ///< the planner is a GatedPlanner
  Trajectory candidate;          ///< the inner planner's proposal
  Trajectory chosen;             ///< what the ego follows
  bool accepted = true;
  std::string reason;            ///< "", "nan", "collision", "offroad", "infeasible"
  std::string fallback_status;   ///< "", "exact", "approximate", "timeout", "infeasible" (metrics' names)
  bool emergency_stop = false;
  std::string source;            ///< "candidate", "fallback", "emergency_stop"
  double first_failure_s = -1.0; ///< tau of the candidate's first gate failure; -1 when accepted
  std::string fallback_detail;
  double gate_ms = 0.0;          ///< wall time of the gate check (timing only)
  double fallback_ms = 0.0;      ///< wall time of the fallback search (timing only; 0 when it did not run)
};

/// The last decision of `planner` when it is a GatedPlanner; gated = false otherwise.
GateOutcome ReadGateOutcome(const Planner& planner);

}  // namespace occloop::runner_internal
