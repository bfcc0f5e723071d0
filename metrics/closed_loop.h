// Closed-loop driving metrics of one scenario run (METRICS.md, "Closed loop").
// Pure: fed core types (world states, the static map, decisions), it never
// touches the simulator. Collisions are exact FCL OBB tests every 0.1 s.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

#include "core/static_map.h"
#include "core/trajectory.h"
#include "core/world_state.h"

namespace occloop {

/// The expert's log: ego pose every 0.1 s (episode time t = 0.1 * index).
struct ExpertLog {
  std::vector<Pose2> X_WE;
  double route_progress_m = 0.0;  ///< how far along the route the expert got
  nlohmann::json ToJson() const;
  /// @throws InputError naming `file` on a malformed log.
  static ExpertLog FromJson(const nlohmann::json& j, const std::string& file);
};

/// One planner decision (2 Hz), as the safety gate saw it.
struct DecisionRecord {
  double t_s = 0.0;
  Trajectory candidate;          ///< what the planner/model proposed
  Trajectory chosen;             ///< what was driven
  bool gate_accepted = true;
  std::string reject_reason;     ///< "", "collision", "offroad", "infeasible", "nan"
  std::string fallback_status;   ///< "", "exact", "approximate", "timeout", "infeasible"
  bool emergency_stop = false;
  double planning_time_ms = 0.0;
  nlohmann::json ToJson() const;
};

struct CollisionEvent {
  double t_s = 0.0;              ///< first contact
  std::string other_id;
  std::string other_class;       ///< Occ3D class name, or "static" kinds
  bool is_static = false;
  bool at_fault = true;
  double ego_speed_mps = 0.0;
  nlohmann::json ToJson() const;
};

struct ClosedLoopMetrics {
  std::vector<CollisionEvent> collisions;   ///< each contact episode once
  int at_fault_collisions = 0;
  double distance_driven_m = 0.0;
  double at_fault_collisions_per_100km = 0.0;
  bool offroad = false;                     ///< any corner off the drivable area > 0.5 s
  double offroad_time_s = 0.0;
  double progress_m = 0.0;                  ///< along the route
  double progress_ratio = 0.0;              ///< progress over the expert's (1 for the expert)
  double route_completion = 0.0;            ///< share of the route driven
  int red_light_violations = 0;
  double min_ttc_s = 0.0;                   ///< +inf (written as null) when never on a collision course
  // Comfort (nuPlan bounds).
  bool comfortable = true;
  double max_abs_accel_mps2 = 0.0, max_abs_jerk_mps3 = 0.0, max_abs_yaw_rate_rps = 0.0;
  // Log divergence against the expert.
  std::optional<double> ade_m, fde_m;
  // Safety gate.
  int decisions = 0, gate_rejections = 0, fallback_successes = 0, emergency_stops = 0;
  double driving_score = 0.0;
  double duration_s = 0.0;

  nlohmann::json ToJson() const;
};

/// Accumulates an episode step by step, then computes the metrics.
class ClosedLoopRecorder {
 public:
  /// `map` is borrowed and must outlive the recorder.
  explicit ClosedLoopRecorder(const StaticMap& map);

  /// Every 0.1 s step, including t = 0.
  void AddStep(const WorldState& world);
  void AddDecision(const DecisionRecord& decision);

  /// The ego's path so far, one pose per step (the expert log in expert runs).
  ExpertLog EgoLog() const;
  const std::vector<DecisionRecord>& decisions() const { return decisions_; }

  /// @param expert the expert's log for this scenario and seed, when known.
  ClosedLoopMetrics Finish(const ExpertLog* expert) const;

 private:
  const StaticMap& map_;
  std::vector<WorldState> steps_;
  std::vector<DecisionRecord> decisions_;
};

}  // namespace occloop
