// Reads what a GatedPlanner decided (planner/gated_planner.h) into a
// runner-side value, so the episode loop can fill metrics' DecisionRecord.
//
// Private to runner/: planner/gated_planner.h and metrics/closed_loop.h both
// define occloop::DecisionRecord, so no translation unit may include both;
// this one includes only the planner's, and copies fields one by one.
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
};

/// The last decision of `planner` when it is a GatedPlanner; gated = false otherwise.
GateOutcome ReadGateOutcome(const Planner& planner);

}  // namespace occloop::runner_internal
