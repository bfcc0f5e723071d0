#include "runner/results.h"

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <filesystem>

#include "core/error.h"
#include "core/io.h"
#include "core/yaml_archive.h"
#include "core/yaml_util.h"

namespace occloop {

namespace fs = std::filesystem;

RunIdentity RunIdentity::FromEntry(const SuiteEntry& entry, int index, const std::string& planner) {
  RunIdentity id;
  id.index = index;
  id.run_id = entry.run_id();
  id.scenario = entry.scenario_name;
  id.scenario_type = entry.scenario_type;
  id.scenario_file = entry.scenario_file;
  id.seed = entry.seed;
  id.planner = planner;
  return id;
}

std::string ModelSpecLabel(const std::string& spec) {
  std::string out;
  size_t start = 0;
  while (true) {
    const size_t colon = spec.find(':', start);
    const std::string part = spec.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
    out += part.find('/') != std::string::npos ? fs::path(part).filename().string() : part;
    if (colon == std::string::npos) break;
    out += ':';
    start = colon + 1;
  }
  return out;
}

nlohmann::json EpisodeResult::ToJson() const {
  nlohmann::json j;
  j["index"] = id.index;
  j["run_id"] = id.run_id;
  j["scenario"] = id.scenario;
  j["scenario_type"] = id.scenario_type;
  // Only the file name: absolute paths differ between machines and checkouts.
  j["scenario_file"] = fs::path(id.scenario_file).filename().string();
  j["seed"] = id.seed;
  j["planner"] = id.planner;
  j["perception"] = id.perception;
  if (!id.model.empty()) j["model"] = ModelSpecLabel(id.model);
  j["status"] = ok ? "ok" : "failed";
  j["error"] = error;
  j["metrics"] = metrics;
  j["sim_warnings"] = sim_warnings;
  return j;
}

EpisodeResult EpisodeResult::FromJson(const nlohmann::json& j, const std::string& file) {
  EpisodeResult r;
  r.id.index = JsonGet<int>(j, "index", file);
  r.id.run_id = JsonGet<std::string>(j, "run_id", file);
  r.id.scenario = JsonGet<std::string>(j, "scenario", file);
  r.id.scenario_type = JsonGet<std::string>(j, "scenario_type", file);
  r.id.scenario_file = JsonGet<std::string>(j, "scenario_file", file);
  r.id.seed = JsonGet<uint64_t>(j, "seed", file);
  r.id.planner = JsonGet<std::string>(j, "planner", file);
  r.id.perception = j.contains("perception") ? JsonGet<std::string>(j, "perception", file) : std::string("oracle");
  if (j.contains("model")) r.id.model = JsonGet<std::string>(j, "model", file);
  const std::string status = JsonGet<std::string>(j, "status", file);
  if (status != "ok" && status != "failed") throw InputError(file, "status", "expected \"ok\" or \"failed\", got \"" + status + "\"");
  r.ok = status == "ok";
  r.error = JsonGet<std::string>(j, "error", file);
  if (!j.contains("metrics")) throw InputError(file, "metrics", "missing key");
  r.metrics = j.at("metrics");
  if (r.ok && !r.metrics.is_object()) throw InputError(file, "metrics", "expected an object for a run with status ok");
  r.sim_warnings = JsonGet<std::vector<std::string>>(j, "sim_warnings", file);
  return r;
}

std::string OneLine(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  bool space = false;
  for (const char c : text) {
    if (std::isspace(static_cast<unsigned char>(c))) {
      space = true;
      continue;
    }
    if (space && !out.empty()) out += ' ';
    space = false;
    out += c;
  }
  return out;
}

EpisodeResult FailedResult(const RunIdentity& id, const std::string& error) {
  EpisodeResult r;
  r.id = id;
  r.ok = false;
  r.error = OneLine(error);
  if (r.error.empty()) r.error = "unknown error";
  return r;
}

std::string RunDir(const std::string& out_dir, const std::string& run_id) {
  return (fs::path(out_dir) / "scenarios" / run_id).string();
}

std::string ResultPath(const std::string& run_dir) { return (fs::path(run_dir) / "result.json").string(); }

void WriteResult(const std::string& run_dir, const EpisodeResult& result) {
  WriteJsonFileAtomic(ResultPath(run_dir), result.ToJson());
}

std::optional<EpisodeResult> ReadResult(const std::string& run_dir) {
  const std::string path = ResultPath(run_dir);
  if (!FileExists(path)) return std::nullopt;
  return EpisodeResult::FromJson(ReadJsonFile(path), path);
}

void WriteRunConfig(const std::string& out_dir, const RunConfig& c) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "occloop_version" << YAML::Value << c.occloop_version;
  e << YAML::Key << "suite" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "file" << YAML::Value << c.suite_file;
  e << YAML::Key << "name" << YAML::Value << c.suite_name;
  e << YAML::Key << "entries" << YAML::Value << c.suite_entries;
  e << YAML::EndMap;
  e << YAML::Key << "planner" << YAML::Value << c.planner;
  e << YAML::Key << "perception" << YAML::Value << c.perception;
  e << YAML::Key << "model" << YAML::Value << c.model;
  e << YAML::Key << "render_size" << YAML::Value
    << (c.render_width > 0 ? std::to_string(c.render_width) + "x" + std::to_string(c.render_height) : std::string("none"));
  e << YAML::Key << "model_threads" << YAML::Value << c.model_threads;
  e << YAML::Key << "video" << YAML::Value << c.video;
  e << YAML::Key << "jobs" << YAML::Value << c.jobs;
  e << YAML::Key << "shard" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "index" << YAML::Value << c.shard_index;
  e << YAML::Key << "count" << YAML::Value << c.shard_count;
  e << YAML::EndMap;
  e << YAML::Key << "resume" << YAML::Value << c.resume;
  e << YAML::Key << "cache_dir" << YAML::Value << c.cache_dir;
  YamlWriteArchive planner_config;
  planner_config.Accept(c.planner_config);
  e << YAML::Key << "planner_config" << YAML::Value << planner_config.node();
  e << YAML::Key << "runs" << YAML::Value << YAML::BeginSeq;
  for (const RunConfig::Run& r : c.runs) {
    e << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "index" << YAML::Value << r.index;
    e << YAML::Key << "run_id" << YAML::Value << r.run_id;
    e << YAML::Key << "scenario_file" << YAML::Value << r.scenario_file;
    e << YAML::Key << "seed" << YAML::Value << r.seed;
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
  if (!c.merged_from.empty()) {
    e << YAML::Key << "merged_from" << YAML::Value << YAML::BeginSeq;
    for (const std::string& d : c.merged_from) e << d;
    e << YAML::EndSeq;
  }
  e << YAML::EndMap;
  WriteFileAtomic((fs::path(out_dir) / "run.yaml").string(), std::string(e.c_str()) + "\n");
}

std::optional<RunConfig> ReadRunConfig(const std::string& out_dir) {
  const std::string path = (fs::path(out_dir) / "run.yaml").string();
  if (!FileExists(path)) return std::nullopt;
  YamlMap m = YamlMap::LoadFile(path);
  RunConfig c;
  c.occloop_version = m.Required<std::string>("occloop_version");
  YamlMap suite = m.Map("suite");
  c.suite_file = suite.Required<std::string>("file");
  c.suite_name = suite.Required<std::string>("name");
  c.suite_entries = suite.Required<int>("entries");
  suite.Finish();
  c.planner = m.Required<std::string>("planner");
  c.perception = m.Required<std::string>("perception");
  c.model = m.Optional<std::string>("model", "");
  const std::string render_size = m.Optional<std::string>("render_size", "none");
  if (render_size != "none") {
    const size_t x = render_size.find('x');
    try {
      if (x == std::string::npos) throw std::invalid_argument("no x");
      c.render_width = std::stoi(render_size.substr(0, x));
      c.render_height = std::stoi(render_size.substr(x + 1));
    } catch (const std::exception&) {
      throw InputError(path, "render_size", "expected WxH or none, got \"" + render_size + "\"");
    }
  }
  c.model_threads = m.Optional<int>("model_threads", 1);
  c.video = m.Optional<bool>("video", false);
  c.jobs = m.Required<int>("jobs");
  YamlMap shard = m.Map("shard");
  c.shard_index = shard.Required<int>("index");
  c.shard_count = shard.Required<int>("count");
  shard.Finish();
  c.resume = m.Required<bool>("resume");
  c.cache_dir = m.Required<std::string>("cache_dir");
  if (std::optional<YamlMap> planner_config = m.MaybeMap("planner_config")) {
    c.planner_config = ReadPlannerConfig(&*planner_config);
  }
  for (YamlMap& r : m.MapList("runs")) {
    RunConfig::Run run;
    run.index = r.Required<int>("index");
    run.run_id = r.Required<std::string>("run_id");
    run.scenario_file = r.Required<std::string>("scenario_file");
    run.seed = r.Required<unsigned long long>("seed");
    r.Finish();
    c.runs.push_back(run);
  }
  c.merged_from = m.List<std::string>("merged_from");
  m.Finish();
  return c;
}

}  // namespace occloop
