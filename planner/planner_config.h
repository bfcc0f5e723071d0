// The settings of what drives a planner run besides the planner's name: the
// safety gate (GateConfig), the OMPL fallback (FallbackConfig) and the
// tracker (TrackerLimits), as one file (`--planner-config FILE`,
// docs/planner-config.md) and as run.yaml's `planner_config` section.
//
// The file is a YAML mapping of three optional sections:
//   gate:     {max_speed_mps: 20, check_drivable: false}
//   fallback: {max_iterations: 1000}
//   tracker:  {max_accel_mps2: 2.5}
// Each key is a field of that struct, spelled as in its header (with its
// unit); what a file leaves out keeps the struct's default. Every struct
// lists its fields once, in its Serialize (core/name_value.h), which both
// the reader and the writer walk (core/yaml_archive.h).
#pragma once

#include <optional>
#include <string>

#include "core/name_value.h"
#include "core/yaml_archive.h"
#include "planner/fallback_planner.h"
#include "planner/safety_gate.h"
#include "planner/tracker.h"

namespace occloop {

struct PlannerConfig {
  GateConfig gate;
  FallbackConfig fallback;
  TrackerLimits tracker;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit(OCCLOOP_NVP(gate));
    a->Visit(OCCLOOP_NVP(fallback));
    a->Visit(OCCLOOP_NVP(tracker));
  }

  /// Each section's Validate.
  /// @throws std::invalid_argument naming the first bad field and its value.
  void Validate() const;
};

/// Reads a planner config from `map` (a whole file, or run.yaml's
/// `planner_config` section) over the defaults, then validates it.
/// @throws InputError naming map's file and the key ("gate.max_jerk_mps3",
///   below map's own key path): an unknown key, a wrong type, or a value
///   Validate rejects ("must be > 0, got -1").
PlannerConfig ReadPlannerConfig(YamlMap* map);

/// ReadPlannerConfig of a file. An empty file is the defaults.
/// @throws InputError for a missing or malformed file, and as ReadPlannerConfig.
PlannerConfig LoadPlannerConfig(const std::string& path);

/// The config as YAML, every field (what `occloop planner-config` prints).
std::string PlannerConfigYaml(const PlannerConfig& config);

/// The first field where a and b differ (key path below the config, e.g.
/// "gate.max_speed_mps", and both values as written); nullopt when equal.
std::optional<SerializedDifference> FirstDifference(const PlannerConfig& a, const PlannerConfig& b);

}  // namespace occloop
