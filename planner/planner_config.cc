#include "planner/planner_config.h"

#include <functional>
#include <stdexcept>

#include "core/error.h"
#include "core/io.h"

namespace occloop {

namespace {

/// Runs one section's Validate; its std::invalid_argument ("GateConfig.
/// max_speed_mps must be > 0, got -1") becomes an InputError naming the file
/// and the key below map's path ("gate.max_speed_mps": "must be > 0, got -1").
void ValidateSection(const YamlMap& map, const std::string& section, const std::string& struct_name,
                     const std::function<void()>& validate) {
  try {
    validate();
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    const std::string prefix = struct_name + ".";
    std::string key = section;
    std::string what = message;
    if (message.compare(0, prefix.size(), prefix) == 0) {
      const size_t space = message.find(' ', prefix.size());
      if (space != std::string::npos) {
        key += "." + message.substr(prefix.size(), space - prefix.size());
        what = message.substr(space + 1);
      }
    }
    throw InputError(map.file(), map.KeyPath(key), what);
  }
}

}  // namespace

void PlannerConfig::Validate() const {
  gate.Validate();
  fallback.Validate();
  tracker.Validate();
}

PlannerConfig ReadPlannerConfig(YamlMap* map) {
  PlannerConfig config;
  YamlReadArchive(map).Accept(&config);
  ValidateSection(*map, "gate", "GateConfig", [&] { config.gate.Validate(); });
  ValidateSection(*map, "fallback", "FallbackConfig", [&] { config.fallback.Validate(); });
  ValidateSection(*map, "tracker", "TrackerLimits", [&] { config.tracker.Validate(); });
  return config;
}

PlannerConfig LoadPlannerConfig(const std::string& path) {
  const std::string text = ReadFileToString(path);
  bool empty = false;
  try {
    empty = YAML::Load(text).IsNull();
  } catch (const YAML::Exception&) {
    // YamlMap::LoadString below reports it, with the line.
  }
  if (empty) {
    PlannerConfig defaults;  // an empty file (or only comments) changes nothing
    return defaults;
  }
  YamlMap map = YamlMap::LoadString(text, path);
  return ReadPlannerConfig(&map);
}

std::string PlannerConfigYaml(const PlannerConfig& config) {
  YamlWriteArchive writer;
  writer.Accept(config);
  return writer.ToString();
}

std::optional<SerializedDifference> FirstDifference(const PlannerConfig& a, const PlannerConfig& b) {
  return FirstSerializedDifference(a, b);
}

}  // namespace occloop
