#include "runner/gate_record.h"

#include "planner/gated_planner.h"

namespace occloop::runner_internal {

GateOutcome ReadGateOutcome(const Planner& planner) {
  GateOutcome out;
  const auto* gated = dynamic_cast<const GatedPlanner*>(&planner);
  if (gated == nullptr) return out;
  // Field by field: copying the planner's DecisionRecord whole would
  // instantiate its special members, which share names with metrics'.
  const auto& record = gated->last_record();
  out.gated = true;
  out.candidate = record.candidate;
  out.chosen = record.chosen;
  out.accepted = record.accepted;
  out.reason = record.reason;
  out.source = record.source;
  out.first_failure_s = record.first_failure_s;
  out.fallback_detail = record.fallback_detail;
  out.emergency_stop = record.source == "emergency_stop";
  if (record.fallback_ran) {
    // FallbackStatusName says "exact_solution"; metrics counts "exact".
    out.fallback_status = record.fallback_status == FallbackStatus::kExactSolution ? std::string("exact")
                                                                                    : record.fallback_status_name;
  }
  return out;
}

}  // namespace occloop::runner_internal
