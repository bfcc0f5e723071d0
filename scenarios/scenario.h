// Scenario and suite files (format: scenarios/README.md).
//
// A scenario YAML names a situation (network, demand, ego, events, props);
// LoadScenario validates it (unknown keys and wrong types are InputErrors
// naming file, key and expected type) and MaterialiseScenario turns it into a
// SimSetup, generating networks (netgenerate) and demand (route files)
// into a cache folder. Generation is deterministic and safe to run from
// several processes at once (write to a temporary name, then rename).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/sim_setup.h"

namespace occloop {

/// A parsed, validated scenario file (before generation).
struct ScenarioSpec {
  std::string file;            ///< path it was read from
  std::string name;
  std::string type;            ///< situation tag for breakdowns: "car_following", "cut_in", ...
  std::string description;
  uint64_t seed = 0;           ///< default seed (a suite may override)
  double duration_s = 30.0;
  // Opaque to other folders; scenarios/ owns the rest of the parsed content.
  std::string yaml_text;       ///< the file's text, for run.yaml and reproducibility
};

/// @throws InputError on a missing file, malformed YAML, unknown key, wrong type or bad value.
ScenarioSpec LoadScenario(const std::string& path);

/// Generates what the scenario needs under cache_dir and returns the SUMO
/// inputs for the given seed. @throws InputError for bad content, SimError
/// when netgenerate/netconvert/duarouter fail (their message included).
SimSetup MaterialiseScenario(const ScenarioSpec& spec, uint64_t seed, const std::string& cache_dir);

/// One entry of a suite: a scenario file run with one seed.
struct SuiteEntry {
  std::string scenario_file;   ///< resolved relative to the suite file
  std::string scenario_name;
  std::string scenario_type;
  uint64_t seed = 0;
  /// "<scenario name>-s<seed>", the run's folder name; unique in a suite.
  std::string run_id() const;
};

struct Suite {
  std::string file;
  std::string name;
  std::vector<SuiteEntry> entries;  ///< in file order, seeds ascending
};

/// @throws InputError on a bad suite file or any bad scenario it lists.
Suite LoadSuite(const std::string& path);

}  // namespace occloop
