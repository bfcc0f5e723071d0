#include "runner/gate_record.h"

#include "planner/gated_planner.h"

namespace occloop::runner_internal {

GateOutcome ReadGateOutcome(const Planner& planner) {
  GateOutcome out;
  const auto* gated = dynamic_cast<const GatedPlanner*>(&planner);
  if (gated == nullptr) return out;
  // Field by field into the runner's own value (the planner's GateDecision).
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
  out.gate_ms = 1e-3 * record.gate_time_us;
  out.fallback_ms = record.fallback_ran ? record.fallback_time_ms : 0.0;
  // FallbackStatusName is the vocabulary metrics counts (planner/fallback_planner.h).
  if (record.fallback_ran) out.fallback_status = record.fallback_status_name;
  return out;
}

}  // namespace occloop::runner_internal
