#include "scenarios/scenario.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <sstream>

#include "core/cache_entry.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/io.h"
#include "core/log.h"
#include "core/xml_text.h"
#include "core/yaml_util.h"

namespace occloop {
namespace fs = std::filesystem;

// ---------------------------------------------------------------------------
// Parsed content (private to scenarios/).

namespace {

struct NetworkSpec {
  std::string file;                  // resolved .net.xml (or from .sumocfg)
  std::vector<std::string> cfg_routes, cfg_additionals;  // from a .sumocfg
  // generate:
  std::string kind;                  // grid | spider | random | plain ("" = file)
  int lanes = 1;
  double length_m = 100.0;
  int x_number = 3, y_number = 3;
  double attach_length_m = 0.0;
  int arms = 4, circles = 2;
  int iterations = 50;
  bool traffic_lights = false;
  double speed_mps = 13.89;
  bool sidewalks = false;
  bool crossings = false;
  bool turnarounds = false;
  uint64_t net_seed = 0;
  // plain (netconvert):
  std::string nodes, edges, connections;
  bool roundabouts_guess = false;
  std::string key_text;              // what the cache key hashes
};

struct VehicleSpec {
  std::string id, type = "passenger";
  std::vector<std::string> route;
  std::string from, to;
  double depart_s = 0.0, depart_pos_m = 0.0, depart_speed_mps = 0.0;
  std::string depart_lane = "best";
};

struct PersonSpec {
  std::string id;
  std::vector<std::string> edges;
  std::string from, to;
  double depart_s = 0.0, depart_pos_m = 0.0, arrival_pos_m = -1.0;
};

struct DemandSpec {
  std::vector<std::string> route_files;
  double vehicles_per_hour = 0.0;
  std::map<std::string, double> class_mix;  // ordered: deterministic
  double near_ego = 0.5;
  double pedestrians_per_hour = 0.0;
  std::vector<std::string> pedestrian_edges;
  std::vector<std::string> exclude_origins;  // random trips never start on these
  double begin_s = 0.0, end_s = -1.0;
  std::vector<VehicleSpec> vehicles;
  std::vector<PersonSpec> persons;
};

struct EgoSpec {
  std::vector<std::string> route;
  std::string from, to;
  double depart_s = 0.0, depart_speed_mps = 0.0, depart_pos_m = 0.0;
  std::string lane = "best";
};

struct Parsed {
  ScenarioSpec spec;
  NetworkSpec net;
  DemandSpec demand;
  EgoSpec ego;
  std::vector<SimEvent> events;
  std::vector<PropSetup> props;
  std::vector<std::string> additional_files;
  double agent_radius_m = 100.0;
};

const std::set<std::string> kVehicleTypes = {"passenger", "truck", "trailer", "bus", "motorcycle", "moped",
                                             "bicycle", "construction", "delivery"};

std::string Resolve(const std::string& base_file, const std::string& rel) {
  if (rel.empty()) return rel;
  fs::path p(rel);
  if (p.is_absolute()) return p.lexically_normal().string();
  return (fs::path(base_file).parent_path() / p).lexically_normal().string();
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string RequireFile(YamlMap& m, const std::string& key, const std::string& rel) {
  const std::string p = Resolve(m.file(), rel);
  if (!IsRegularFile(p)) m.Fail(key, "file '" + rel + "' not found (resolved to '" + p + "')");
  return p;
}

void NeedPositive(YamlMap& m, const std::string& key, double v, bool allow_zero = false) {
  if (!std::isfinite(v) || v < 0 || (!allow_zero && v == 0)) {
    m.Fail(key, std::string("expected a ") + (allow_zero ? "non-negative" : "positive") + " number, got " + std::to_string(v));
  }
}

/// Upper bounds that keep a scenario finite and its generation quick; a value
/// beyond one is a typo far more often than a wish (documented in README.md).
constexpr double kMaxDuration_s = 3600.0;        // one simulated hour per episode
constexpr double kMaxDepart_s = 3600.0;
constexpr double kMaxLength_m = 5000.0;          // generated edge / arm length
constexpr int kMaxGridNodes = 50;                // grid x_number, y_number
constexpr int kMaxSpiderArms = 32, kMaxSpiderCircles = 50, kMaxRandomIterations = 10000;
constexpr double kMaxFlowPerHour = 20000.0;      // vehicles or pedestrians per hour
constexpr double kMaxAgentRadius_m = 1000.0;

template <typename T>
void NeedAtMost(YamlMap& m, const std::string& key, T v, T max) {
  if (v > max) {
    std::ostringstream o;
    o << "expected at most " << max << ", got " << v;
    m.Fail(key, o.str());
  }
}

/// Fails at `key` unless `v` is a positive number (non-negative with
/// allow_zero) no larger than `max`.
void NeedPositiveAtMost(YamlMap& m, const std::string& key, double v, double max, bool allow_zero = false) {
  NeedPositive(m, key, v, allow_zero);
  NeedAtMost(m, key, v, max);
}

/// One count of a generated network: its key, the value when absent, the
/// smallest value the generator accepts and the upper bound.
struct CountKey {
  const char* key;
  int fallback, min, max;
};

/// Reads the two counts a `generator` network is shaped by (a grid's
/// x_number and y_number, a spider's arms and circles) into *first_value and
/// *second_value. Fails at first.key unless both reach their minimum
/// ("grid needs x_number >= 2 and y_number >= 1"), then at a count beyond its
/// upper bound.
void ReadCountPair(YamlMap& g, const std::string& generator, const CountKey& first, const CountKey& second,
                   int* first_value, int* second_value) {
  *first_value = g.Optional<int>(first.key, first.fallback);
  *second_value = g.Optional<int>(second.key, second.fallback);
  if (*first_value < first.min || *second_value < second.min) {
    g.Fail(first.key, generator + " needs " + first.key + " >= " + std::to_string(first.min) + " and " + second.key +
                          " >= " + std::to_string(second.min));
  }
  NeedAtMost(g, first.key, *first_value, first.max);
  NeedAtMost(g, second.key, *second_value, second.max);
}

std::string AttrValue(const std::string& text, const std::string& tag) {
  const std::regex re("<" + tag + "\\s+value=\"([^\"]*)\"");
  std::smatch m;
  return std::regex_search(text, m, re) ? m[1].str() : "";
}

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',' || c == ' ') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

NetworkSpec ParseNetwork(YamlMap m) {
  NetworkSpec n;
  const bool has_file = m.Has("file"), has_gen = m.Has("generate"), has_plain = m.Has("plain");
  if (int(has_file) + int(has_gen) + int(has_plain) != 1) {
    m.Fail("file", "network needs exactly one of 'file', 'generate' or 'plain'");
  }
  if (has_file) {
    const std::string rel = m.Required<std::string>("file");
    const std::string p = RequireFile(m, "file", rel);
    if (p.size() > 8 && p.substr(p.size() - 8) == ".sumocfg") {
      const std::string cfg = ReadText(p);
      const std::string net = AttrValue(cfg, "net-file");
      if (net.empty()) m.Fail("file", "'" + rel + "' has no <net-file value=...>");
      n.file = Resolve(p, net);
      for (const auto& r : SplitList(AttrValue(cfg, "route-files"))) n.cfg_routes.push_back(Resolve(p, r));
      for (const auto& a : SplitList(AttrValue(cfg, "additional-files"))) n.cfg_additionals.push_back(Resolve(p, a));
      for (const auto& f : n.cfg_routes) if (!IsRegularFile(f)) m.Fail("file", "'" + rel + "' names a missing route file '" + f + "'");
      for (const auto& f : n.cfg_additionals) if (!IsRegularFile(f)) m.Fail("file", "'" + rel + "' names a missing additional file '" + f + "'");
    } else if (p.size() > 8 && p.substr(p.size() - 8) == ".net.xml") {
      n.file = p;
    } else {
      m.Fail("file", "expected a .net.xml or .sumocfg file, got '" + rel + "'");
    }
    if (!IsRegularFile(n.file)) m.Fail("file", "network file '" + n.file + "' not found");
  } else if (has_gen) {
    YamlMap g = m.Map("generate");
    n.kind = g.Required<std::string>("kind");
    if (n.kind != "grid" && n.kind != "spider" && n.kind != "random") g.Fail("kind", "expected one of grid, spider, random, got '" + n.kind + "'");
    n.lanes = g.Optional<int>("lanes", 1);
    if (n.lanes < 1 || n.lanes > 6) g.Fail("lanes", "expected 1..6, got " + std::to_string(n.lanes));
    n.length_m = g.Optional<double>("length_m", 100.0);
    NeedPositiveAtMost(g, "length_m", n.length_m, kMaxLength_m);
    ReadCountPair(g, "grid", {"x_number", 3, 2, kMaxGridNodes}, {"y_number", 3, 1, kMaxGridNodes}, &n.x_number,
                  &n.y_number);
    n.attach_length_m = g.Optional<double>("attach_length_m", 0.0);
    NeedPositiveAtMost(g, "attach_length_m", n.attach_length_m, kMaxLength_m, /*allow_zero=*/true);
    ReadCountPair(g, "spider", {"arms", 4, 3, kMaxSpiderArms}, {"circles", 2, 1, kMaxSpiderCircles}, &n.arms,
                  &n.circles);
    n.iterations = g.Optional<int>("iterations", 50);
    if (n.iterations < 1) g.Fail("iterations", "expected >= 1");
    NeedAtMost(g, "iterations", n.iterations, kMaxRandomIterations);
    n.traffic_lights = g.Optional<bool>("traffic_lights", false);
    n.speed_mps = g.Optional<double>("speed_mps", 13.89);
    NeedPositive(g, "speed_mps", n.speed_mps);
    n.sidewalks = g.Optional<bool>("sidewalks", false);
    n.crossings = g.Optional<bool>("crossings", false);
    n.turnarounds = g.Optional<bool>("turnarounds", false);
    n.net_seed = g.Optional<uint64_t>("seed", 0);
    if (g.Has("connections")) n.connections = RequireFile(g, "connections", g.Required<std::string>("connections"));
    g.Finish();
  } else {
    YamlMap p = m.Map("plain");
    n.kind = "plain";
    n.nodes = RequireFile(p, "nodes", p.Required<std::string>("nodes"));
    n.edges = RequireFile(p, "edges", p.Required<std::string>("edges"));
    if (p.Has("connections")) n.connections = RequireFile(p, "connections", p.Required<std::string>("connections"));
    n.traffic_lights = p.Optional<bool>("traffic_lights", false);
    n.sidewalks = p.Optional<bool>("sidewalks", false);
    n.crossings = p.Optional<bool>("crossings", false);
    n.roundabouts_guess = p.Optional<bool>("roundabouts_guess", false);
    n.turnarounds = p.Optional<bool>("turnarounds", false);
    p.Finish();
  }
  m.Finish();
  std::ostringstream key;
  key << "v2|" << n.kind << "|" << n.lanes << "|" << n.length_m << "|" << n.x_number << "|" << n.y_number << "|"
      << n.attach_length_m << "|" << n.arms << "|" << n.circles << "|" << n.iterations << "|" << n.traffic_lights << "|"
      << n.speed_mps << "|" << n.sidewalks << "|" << n.crossings << "|" << n.turnarounds << "|" << n.net_seed << "|"
      << n.roundabouts_guess;
  if (n.kind == "plain") key << "|" << ReadText(n.nodes) << "|" << ReadText(n.edges);
  if (!n.connections.empty()) key << "|" << ReadText(n.connections);
  n.key_text = key.str();
  return n;
}

Occ3dClass PropClass(YamlMap& m, const std::string& name) {
  auto c = Occ3dClassFromName(name);
  if (!c || !(*c == Occ3dClass::kBarrier || *c == Occ3dClass::kTrafficCone || *c == Occ3dClass::kCar ||
              *c == Occ3dClass::kConstructionVehicle || *c == Occ3dClass::kTruck || *c == Occ3dClass::kTrailer ||
              *c == Occ3dClass::kBus || *c == Occ3dClass::kOthers)) {
    m.Fail("class", "expected barrier, traffic_cone, car, truck, trailer, bus, construction_vehicle or others, got '" + name + "'");
  }
  return *c;
}

void DefaultPropSize(Occ3dClass c, double* l, double* w, double* h) {
  switch (c) {
    case Occ3dClass::kTrafficCone: *l = 0.4; *w = 0.4; *h = 0.7; break;
    case Occ3dClass::kBarrier: *l = 0.5; *w = 2.0; *h = 1.0; break;
    case Occ3dClass::kConstructionVehicle: *l = 7.0; *w = 2.5; *h = 3.0; break;
    case Occ3dClass::kTruck: *l = 7.5; *w = 2.5; *h = 3.2; break;
    case Occ3dClass::kTrailer: *l = 10.0; *w = 2.5; *h = 3.5; break;
    case Occ3dClass::kBus: *l = 12.0; *w = 2.5; *h = 3.2; break;
    default: *l = 4.5; *w = 1.9; *h = 1.5; break;
  }
}

void ParseScenarioHeader(YamlMap& m, Parsed* p) {
  p->spec.name = m.Required<std::string>("name");
  if (p->spec.name.empty() || p->spec.name.find_first_of("/\\ \t") != std::string::npos) {
    m.Fail("name", "expected a non-empty name without spaces or slashes, got '" + p->spec.name + "'");
  }
  p->spec.type = m.Required<std::string>("type");
  p->spec.description = m.Optional<std::string>("description", "");
  p->spec.seed = m.Optional<uint64_t>("seed", 0);
  p->spec.duration_s = m.Optional<double>("duration_s", 30.0);
  NeedPositiveAtMost(m, "duration_s", p->spec.duration_s, kMaxDuration_s);
  p->agent_radius_m = m.Optional<double>("agent_radius_m", 100.0);
  NeedPositiveAtMost(m, "agent_radius_m", p->agent_radius_m, kMaxAgentRadius_m);
}

EgoSpec ParseEgo(YamlMap e) {
  EgoSpec ego;
  ego.route = e.List<std::string>("route");
  ego.from = e.Optional<std::string>("from", "");
  ego.to = e.Optional<std::string>("to", "");
  if (ego.route.empty() == (ego.from.empty() || ego.to.empty())) {
    e.Fail("route", "expected either 'route' (a list of edge ids) or both 'from' and 'to'");
  }
  ego.depart_s = e.Optional<double>("depart_s", 0.0);
  NeedPositiveAtMost(e, "depart_s", ego.depart_s, kMaxDepart_s, /*allow_zero=*/true);
  ego.depart_speed_mps = e.Optional<double>("depart_speed_mps", 0.0);
  NeedPositive(e, "depart_speed_mps", ego.depart_speed_mps, true);
  ego.depart_pos_m = e.Optional<double>("depart_pos_m", 0.0);
  NeedPositive(e, "depart_pos_m", ego.depart_pos_m, true);
  YAML::Node lane = e.Raw("lane");
  if (lane.IsDefined() && !lane.IsNull()) {
    if (!lane.IsScalar()) e.Fail("lane", "expected a lane index or 'best'/'free'/'random'");
    ego.lane = lane.Scalar();
    const bool digits = !ego.lane.empty() && std::all_of(ego.lane.begin(), ego.lane.end(), ::isdigit);
    if (!digits && ego.lane != "best" && ego.lane != "free" && ego.lane != "random" && ego.lane != "first") {
      e.Fail("lane", "expected a lane index or best/free/random/first, got '" + ego.lane + "'");
    }
  }
  e.Finish();
  return ego;
}

/// demand.class_mix as shares summing to 1 (passenger only when absent).
std::map<std::string, double> ParseClassMix(YamlMap& d) {
  std::map<std::string, double> mix;
  auto cm = d.MaybeMap("class_mix");
  if (!cm) {
    mix["passenger"] = 1.0;
    return mix;
  }
  double total = 0.0;
  for (const auto& k : cm->Keys()) {
    if (!kVehicleTypes.count(k)) cm->Fail(k, "unknown vehicle class (expected passenger, truck, trailer, bus, motorcycle, moped, bicycle, construction, delivery)");
    const double s = cm->Required<double>(k);
    NeedPositive(*cm, k, s, true);
    mix[k] = s;
    total += s;
  }
  if (!(total > 0)) d.Fail("class_mix", "expected shares summing to > 0");
  for (auto& [k, s] : mix) s /= total;
  cm->Finish();
  return mix;
}

/// Reads where a named vehicle or person goes: the list `list_key` of edge
/// ids into *edges, or else both the optional `from` and `to` edges. Fails at
/// `list_key` unless exactly one of the two is given.
void ReadEdgesOrEnds(YamlMap& v, const std::string& list_key, std::vector<std::string>* edges, std::string* from,
                     std::string* to) {
  *edges = v.List<std::string>(list_key);
  *from = v.Optional<std::string>("from", "");
  *to = v.Optional<std::string>("to", "");
  if (edges->empty() == (from->empty() || to->empty())) {
    v.Fail(list_key, "expected either '" + list_key + "' or both 'from' and 'to'");
  }
}

VehicleSpec ParseNamedVehicle(YamlMap& v) {
  VehicleSpec s;
  s.id = v.Required<std::string>("id");
  if (s.id == "ego" || s.id == "lead" || s.id.rfind("occloop_", 0) == 0) v.Fail("id", "'" + s.id + "' is reserved");
  s.type = v.Optional<std::string>("type", "passenger");
  if (!kVehicleTypes.count(s.type)) v.Fail("type", "unknown vehicle class '" + s.type + "'");
  ReadEdgesOrEnds(v, "route", &s.route, &s.from, &s.to);
  s.depart_s = v.Optional<double>("depart_s", 0.0);
  s.depart_pos_m = v.Optional<double>("depart_pos_m", 0.0);
  s.depart_speed_mps = v.Optional<double>("depart_speed_mps", 0.0);
  YAML::Node lane = v.Raw("lane");
  if (lane.IsDefined() && !lane.IsNull()) s.depart_lane = lane.Scalar();
  v.Finish();
  return s;
}

PersonSpec ParseNamedPerson(YamlMap& v) {
  PersonSpec s;
  s.id = v.Required<std::string>("id");
  ReadEdgesOrEnds(v, "edges", &s.edges, &s.from, &s.to);
  s.depart_s = v.Optional<double>("depart_s", 0.0);
  s.depart_pos_m = v.Optional<double>("depart_pos_m", 0.0);
  s.arrival_pos_m = v.Optional<double>("arrival_pos_m", -1.0);
  v.Finish();
  return s;
}

DemandSpec ParseDemand(YamlMap& d) {
  DemandSpec demand;
  for (const auto& r : d.List<std::string>("route_files")) demand.route_files.push_back(RequireFile(d, "route_files", r));
  demand.vehicles_per_hour = d.Optional<double>("vehicles_per_hour", 0.0);
  NeedPositiveAtMost(d, "vehicles_per_hour", demand.vehicles_per_hour, kMaxFlowPerHour, /*allow_zero=*/true);
  demand.class_mix = ParseClassMix(d);
  demand.near_ego = d.Optional<double>("near_ego", 0.5);
  if (!(demand.near_ego >= 0 && demand.near_ego <= 1)) d.Fail("near_ego", "expected a share in [0, 1]");
  demand.pedestrians_per_hour = d.Optional<double>("pedestrians_per_hour", 0.0);
  NeedPositiveAtMost(d, "pedestrians_per_hour", demand.pedestrians_per_hour, kMaxFlowPerHour, /*allow_zero=*/true);
  demand.pedestrian_edges = d.List<std::string>("pedestrian_edges");
  demand.exclude_origins = d.List<std::string>("exclude_origins");
  demand.begin_s = d.Optional<double>("begin_s", 0.0);
  demand.end_s = d.Optional<double>("end_s", -1.0);
  NeedAtMost(d, "begin_s", demand.begin_s, kMaxDepart_s + kMaxDuration_s);
  NeedAtMost(d, "end_s", demand.end_s, kMaxDepart_s + kMaxDuration_s);
  for (YamlMap v : d.MapList("vehicles")) demand.vehicles.push_back(ParseNamedVehicle(v));
  for (YamlMap v : d.MapList("persons")) demand.persons.push_back(ParseNamedPerson(v));
  d.Finish();
  return demand;
}

SimEvent ParseEvent(YamlMap& e) {
  SimEvent ev;
  const std::string kind = e.Required<std::string>("kind");
  if (kind == "brake_to") ev.kind = SimEvent::Kind::kBrakeTo;
  else if (kind == "stop") ev.kind = SimEvent::Kind::kStop;
  else if (kind == "lane_change") ev.kind = SimEvent::Kind::kLaneChange;
  else if (kind == "speed_change") ev.kind = SimEvent::Kind::kSpeedChange;
  else e.Fail("kind", "expected brake_to, stop, lane_change or speed_change, got '" + kind + "'");
  ev.t_s = e.Required<double>("t_s");
  NeedPositiveAtMost(e, "t_s", ev.t_s, kMaxDuration_s, /*allow_zero=*/true);
  ev.vehicle_id = e.Optional<std::string>("vehicle", "lead");
  ev.speed_mps = e.Optional<double>("speed_mps", 0.0);
  NeedPositive(e, "speed_mps", ev.speed_mps, true);
  ev.decel_mps2 = e.Optional<double>("decel_mps2", 4.5);
  NeedPositive(e, "decel_mps2", ev.decel_mps2);
  ev.lane_offset = e.Optional<int>("lane_offset", 0);
  if (ev.kind == SimEvent::Kind::kLaneChange && ev.lane_offset == 0) e.Fail("lane_offset", "lane_change needs lane_offset +1 (left) or -1 (right)");
  ev.duration_s = e.Optional<double>("duration_s", 3.0);
  NeedPositive(e, "duration_s", ev.duration_s, true);
  e.Finish();
  return ev;
}

/// One entry of `props`; `prop_ids` holds the ids seen so far (a duplicate fails).
PropSetup ParseProp(YamlMap& q, std::set<std::string>* prop_ids) {
  PropSetup pr;
  pr.id = q.Required<std::string>("id");
  if (!prop_ids->insert(pr.id).second) q.Fail("id", "duplicate prop id '" + pr.id + "'");
  pr.cls = PropClass(q, q.Required<std::string>("class"));
  double l, w, h;
  DefaultPropSize(pr.cls, &l, &w, &h);
  pr.box_W.length = q.Optional<double>("length_m", l);
  pr.box_W.width = q.Optional<double>("width_m", w);
  pr.box_W.height = q.Optional<double>("height_m", h);
  NeedPositive(q, "length_m", pr.box_W.length);
  NeedPositive(q, "width_m", pr.box_W.width);
  NeedPositive(q, "height_m", pr.box_W.height);
  pr.lane_id = q.Optional<std::string>("lane", "");
  pr.lane_pos_m = q.Optional<double>("pos_m", 0.0);
  pr.lateral_m = q.Optional<double>("lateral_m", 0.0);
  const double yaw_deg = q.Optional<double>("yaw_deg", 0.0);
  pr.box_W.yaw = yaw_deg * kPi / 180.0;
  if (pr.lane_id.empty()) {
    const double x = q.Required<double>("x"), y = q.Required<double>("y");
    pr.box_W.center = Vec3(x, y, 0.5 * pr.box_W.height);
  } else if (q.Has("x") || q.Has("y")) {
    q.Fail("x", "give either 'lane' (with pos_m, lateral_m) or 'x'/'y', not both");
  }
  pr.blocks_lane = q.Optional<bool>("blocks_lane", false);
  q.Finish();
  return pr;
}

Parsed ParseScenario(const std::string& text, const std::string& file) {
  YamlMap m = YamlMap::LoadString(text, file);
  Parsed p;
  p.spec.file = file;
  p.spec.yaml_text = text;
  ParseScenarioHeader(m, &p);
  p.net = ParseNetwork(m.Map("network"));
  for (const auto& a : m.List<std::string>("additional_files")) p.additional_files.push_back(RequireFile(m, "additional_files", a));
  p.ego = ParseEgo(m.Map("ego"));
  if (auto dm = m.MaybeMap("demand")) p.demand = ParseDemand(*dm);
  for (YamlMap e : m.MapList("events")) p.events.push_back(ParseEvent(e));
  std::set<std::string> prop_ids;
  for (YamlMap q : m.MapList("props")) p.props.push_back(ParseProp(q, &prop_ids));
  m.Finish();
  return p;
}

// ---- generation helpers ----


std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string UniqueSuffix() {
  static int counter = 0;
  return ".tmp." + std::to_string(getpid()) + "." + std::to_string(counter++);
}

/// A file of the user's that a SUMO tool reads, and the scenario key naming it.
struct UserInput {
  std::string path, key;
};

/// The user's files a run of a tool on the scenario's network reads.
std::vector<UserInput> NetInputs(const NetworkSpec& n) {
  if (n.kind.empty()) return {{n.file, "network.file"}};
  if (n.kind != "plain") return {{n.connections, "network.generate.connections"}};
  return {{n.nodes, "network.plain.nodes"}, {n.edges, "network.plain.edges"}, {n.connections, "network.plain.connections"}};
}

/// Runs a SUMO tool. When it fails on one of the user's files (SUMO names it:
/// "In file '<path>'"), that is bad input: an InputError naming the key and
/// SUMO's first error. Otherwise a SimError with the tool's whole output.
void RunTool(const std::string& scenario_file, const std::string& what, const std::string& cmd, const std::string& log,
             const std::vector<UserInput>& inputs = {}) {
  const std::string full = "SUMO_HOME=/usr/share/sumo " + cmd + " > " + Quote(log) + " 2>&1";
  Log().debug("running {}", full);
  const int rc = std::system(full.c_str());
  if (rc != 0) {
    std::string out = ReadText(log);
    std::replace(out.begin(), out.end(), '\n', ' ');
    for (const UserInput& in : inputs) {
      if (in.path.empty() || out.find("'" + in.path + "'") == std::string::npos) continue;
      std::string first = out.substr(std::min(out.size(), out.find("Error: ")));
      const size_t next = first.find("Error: ", 7), in_file = first.find(" In file");
      first = first.substr(0, std::min({first.size(), next, in_file}));
      while (!first.empty() && first.back() == ' ') first.pop_back();
      throw InputError(scenario_file, in.key, "SUMO cannot read '" + in.path + "': " + first);
    }
    throw SimError(scenario_file + ": " + what + " failed (exit " + std::to_string(rc) + "): " + out);
  }
}

/// SUMO's tools do not check their writes: on a full disk (or under a file
/// size limit) they exit 0 leaving a cut-off file. Their XML output is whole
/// only when it ends with its closing tag.
void RequireWholeXml(const std::string& scenario_file, const std::string& what, const std::string& path,
                     const std::string& root_tag) {
  std::string text = IsRegularFile(path) ? ReadText(path) : "";
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  const std::string closing = "</" + root_tag + ">";
  const bool closed = text.size() >= closing.size() && text.compare(text.size() - closing.size(), closing.size(), closing) == 0;
  const size_t last_open = text.rfind('<');
  const bool self_closed = text.size() >= 2 && text.compare(text.size() - 2, 2, "/>") == 0 && last_open != std::string::npos &&
                           text.compare(last_open, root_tag.size() + 1, "<" + root_tag) == 0;  // an empty <routes .../>
  if (!closed && !self_closed) {
    throw SimError(scenario_file + ": " + what + " wrote an incomplete " + path + " (no closing </" + root_tag +
                   ">; is the disk full?)");
  }
}

/// SUMO tools start their XML output with a comment holding the date and
/// the command line (temporary paths): removed so that the same inputs give
/// the same bytes. Rewrites the file in place; a file without it is unchanged.
void StripGeneratorComment(const std::string& path) {
  std::string text = ReadText(path);
  const size_t begin = text.find("<!-- generated on");
  if (begin == std::string::npos) return;
  size_t end = text.find("-->", begin);
  if (end == std::string::npos) return;
  end += 3;
  while (end < text.size() && (text[end] == '\n' || text[end] == '\r')) ++end;
  text.erase(begin, end - begin);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
}

std::string Fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.3f", v);
  return buf;
}

std::string Join(const std::vector<std::string>& v, const char* sep = " ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

std::string GenerateNet(const Parsed& p, const std::string& cache_dir) {
  const NetworkSpec& n = p.net;
  if (n.kind.empty()) return n.file;
  const std::string dir = cache_dir + "/nets";
  fs::create_directories(dir);
  const std::string out = dir + "/" + n.kind + "-" + Hex64(Fnv1a64(n.key_text)) + ".net.xml";
  const CacheEntryState cached = CheckCachedFile(out);
  if (cached == CacheEntryState::kValid) return out;
  ReportRemadeCacheEntry(cached, p.spec.file, "network", out);
  const std::string tmp = out + UniqueSuffix() + ".net.xml";
  std::ostringstream cmd;
  std::string tool;
  if (n.kind == "plain") {
    tool = "netconvert";
    cmd << "netconvert -n " << Quote(n.nodes) << " -e " << Quote(n.edges);
    if (!n.connections.empty()) cmd << " -x " << Quote(n.connections);
    if (n.roundabouts_guess) cmd << " --roundabouts.guess true";
    if (n.traffic_lights) cmd << " --tls.guess true";
  } else {
    tool = "netgenerate";
    cmd << "netgenerate --seed " << n.net_seed << " -L " << n.lanes << " -S " << Fmt(n.speed_mps);
    if (n.kind == "grid") {
      cmd << " --grid --grid.x-number " << n.x_number << " --grid.y-number " << n.y_number << " --grid.length "
          << Fmt(n.length_m);
      if (n.attach_length_m > 0) cmd << " --grid.attach-length " << Fmt(n.attach_length_m);
    } else if (n.kind == "spider") {
      cmd << " --spider --spider.arm-number " << n.arms << " --spider.circle-number " << n.circles
          << " --spider.space-radius " << Fmt(n.length_m);
    } else {
      cmd << " --rand --rand.iterations " << n.iterations << " --rand.max-distance " << Fmt(n.length_m)
          << " --rand.min-distance " << Fmt(0.4 * n.length_m);
    }
    if (n.traffic_lights) cmd << " -j traffic_light";
  }
  if (n.sidewalks) cmd << " --sidewalks.guess true";
  if (n.crossings) cmd << " --crossings.guess true";
  if (!n.turnarounds) cmd << " --no-turnarounds true";
  cmd << " --no-warnings true -o " << Quote(tmp);
  RunTool(p.spec.file, tool, cmd.str(), tmp + ".log", NetInputs(n));
  fs::remove(tmp + ".log");
  if (n.kind != "plain" && !n.connections.empty()) {
    // Connection patches (e.g. visibility) on the generated network.
    const std::string patched = tmp + ".patched.net.xml";
    RunTool(p.spec.file, "netconvert (connections " + n.connections + ")",
            "netconvert -s " + Quote(tmp) + " -x " + Quote(n.connections) + " --no-warnings true -o " + Quote(patched),
            tmp + ".log", NetInputs(n));
    fs::remove(tmp + ".log");
    fs::rename(patched, tmp);
  }
  RequireWholeXml(p.spec.file, tool, tmp, "net");
  StripGeneratorComment(tmp);
  // Checksum first, then the network: a reader that sees the network finds its checksum.
  WriteFileChecksum(tmp);
  fs::rename(tmp + ".fnv1a", out + ".fnv1a");
  fs::rename(tmp, out);
  return out;
}

struct NetEdges {
  std::vector<std::string> vehicle_edges;     // normal edges with a lane allowing passenger cars
  std::vector<std::string> pedestrian_edges;  // normal edges with a lane allowing pedestrians
  std::map<std::string, std::vector<std::string>> next;  // edge -> edges it connects to

  /// Vehicle edges reachable from `from` (excluding it), sorted.
  std::vector<std::string> Reachable(const std::string& from) const {
    std::set<std::string> seen = {from};
    std::vector<std::string> stack = {from};
    while (!stack.empty()) {
      const std::string e = stack.back();
      stack.pop_back();
      auto it = next.find(e);
      if (it == next.end()) continue;
      for (const auto& n : it->second) if (seen.insert(n).second) stack.push_back(n);
    }
    std::vector<std::string> out;
    for (const auto& e : vehicle_edges) if (e != from && seen.count(e)) out.push_back(e);
    return out;
  }
};

bool Allows(const std::string& lane_tag, const std::string& cls) {
  std::smatch m;
  // "\\s" before the name: "allow=" must not match inside "disallow=".
  static const std::regex allow_re("\\sallow=\"([^\"]*)\""), disallow_re("\\sdisallow=\"([^\"]*)\"");
  if (std::regex_search(lane_tag, m, allow_re)) {
    const auto v = SplitList(m[1].str());
    return std::find(v.begin(), v.end(), cls) != v.end() || std::find(v.begin(), v.end(), "all") != v.end();
  }
  if (std::regex_search(lane_tag, m, disallow_re)) {
    const auto v = SplitList(m[1].str());
    return std::find(v.begin(), v.end(), cls) == v.end();
  }
  return true;
}

NetEdges ReadNetEdges(const std::string& net_file) {
  NetEdges out;
  const std::string text = ReadText(net_file);
  static const std::regex edge_re("<edge id=\"([^\"]+)\"([^>]*)>");
  static const std::regex lane_re("<lane [^>]*>");
  auto it = std::sregex_iterator(text.begin(), text.end(), edge_re);
  for (; it != std::sregex_iterator(); ++it) {
    const std::string id = (*it)[1].str();
    if (id[0] == ':' || (*it)[2].str().find("function=") != std::string::npos) continue;
    const size_t start = it->position() + it->length();
    const size_t end = text.find("</edge>", start);
    const std::string body = text.substr(start, end - start);
    bool veh = false, ped = false;
    for (auto l = std::sregex_iterator(body.begin(), body.end(), lane_re); l != std::sregex_iterator(); ++l) {
      veh |= Allows(l->str(), "passenger");
      ped |= Allows(l->str(), "pedestrian");
    }
    if (veh) out.vehicle_edges.push_back(id);
    if (ped) out.pedestrian_edges.push_back(id);
  }
  std::sort(out.vehicle_edges.begin(), out.vehicle_edges.end());
  std::sort(out.pedestrian_edges.begin(), out.pedestrian_edges.end());
  static const std::regex conn_re("<connection from=\"([^\"]+)\" to=\"([^\"]+)\"");
  for (auto c = std::sregex_iterator(text.begin(), text.end(), conn_re); c != std::sregex_iterator(); ++c) {
    const std::string f = (*c)[1].str(), t = (*c)[2].str();
    if (f[0] == ':' || t[0] == ':') continue;
    auto& v = out.next[f];
    if (std::find(v.begin(), v.end(), t) == v.end()) v.push_back(t);
  }
  return out;
}

/// Deterministic uniform numbers from the seed (independent of the standard
/// library's distribution implementations).
class Rng {
 public:
  explicit Rng(uint64_t seed) : gen_(seed ^ 0x9E3779B97F4A7C15ULL) {}
  double Uniform() { return static_cast<double>(gen_() >> 11) * (1.0 / 9007199254740992.0); }
  size_t Index(size_t n) { return std::min(n - 1, static_cast<size_t>(Uniform() * n)); }

 private:
  std::mt19937_64 gen_;
};

/// occloop's own vType ids carry a prefix so that they never collide with the
/// vTypes of a user's route files (OSM Web Wizard declares "passenger", ...).
std::string DemandTypeId(const std::string& vehicle_class) { return "occloop_" + vehicle_class; }

const char* kTypesXml = R"(<additional>
  <!-- occloop demand vehicle types (SUMO's class defaults for sizes and dynamics) -->
  <vType id="occloop_passenger" vClass="passenger" speedDev="0.1"/>
  <vType id="occloop_delivery" vClass="delivery"/>
  <vType id="occloop_truck" vClass="truck"/>
  <vType id="occloop_trailer" vClass="trailer"/>
  <vType id="occloop_bus" vClass="bus"/>
  <vType id="occloop_motorcycle" vClass="motorcycle"/>
  <vType id="occloop_moped" vClass="moped"/>
  <vType id="occloop_bicycle" vClass="bicycle"/>
  <vType id="occloop_construction" vClass="truck" length="7.0" width="2.5" height="3.0" maxSpeed="8">
    <param key="occ3d_class" value="construction_vehicle"/>
  </vType>
  <vType id="occloop_pedestrian" vClass="pedestrian"/>
</additional>
)";

/// The ego's route: the given edges, or duarouter's route from -> to.
std::vector<std::string> EgoRoute(const Parsed& p, const std::string& net, const std::string& work_dir) {
  if (!p.ego.route.empty()) return p.ego.route;
  const std::string trips = work_dir + "/ego.trips.xml", out = work_dir + "/ego.rou.xml";
  std::ofstream(trips) << "<routes>\n  <trip id=\"ego\" depart=\"0\" from=\"" << XmlEscape(p.ego.from) << "\" to=\""
                       << XmlEscape(p.ego.to) << "\"/>\n</routes>\n";
  RunTool(p.spec.file, "duarouter (ego route " + p.ego.from + " -> " + p.ego.to + ")",
          "duarouter -n " + Quote(net) + " -r " + Quote(trips) + " -o " + Quote(out) +
              " --no-step-log true --no-warnings true --xml-validation never",
          work_dir + "/ego.log", NetInputs(p.net));
  static const std::regex edges_re("<route edges=\"([^\"]*)\"");
  std::smatch m;
  const std::string text = ReadText(out);
  if (!std::regex_search(text, m, edges_re)) {
    throw SimError(p.spec.file + ": duarouter found no route for the ego from '" + p.ego.from + "' to '" + p.ego.to + "'");
  }
  return SplitList(m[1].str());
}

/// A piece of route-file XML and the time it departs (the file lists them in time order).
struct TimedXml {
  double t;
  std::string xml;
};

/// The order SUMO wants in a route file: by departure, ties kept as listed.
void SortByDeparture(std::vector<TimedXml>* items) {
  std::stable_sort(items->begin(), items->end(), [](const TimedXml& a, const TimedXml& b) { return a.t < b.t; });
}

std::string RoutesXml(const std::vector<TimedXml>& items) {
  std::ostringstream out;
  out << "<routes>\n";
  for (const auto& it : items) out << it.xml;
  out << "</routes>\n";
  return out.str();
}

/// Where random vehicle trips start and end. Origins: vehicle edges from which
/// some other edge is reachable (a dead end would waste the draw and lower the
/// rate below vehicles_per_hour), or, for a trip travelling with the ego, the
/// first half of the ego's route; none of the excluded origins.
class TripEndpoints {
 public:
  TripEndpoints(const NetEdges& edges, const std::vector<std::string>& ego_route, const std::vector<std::string>& exclude_origins)
      : edges_(edges), ego_route_(ego_route) {
    const size_t n_near = std::max<size_t>(1, (ego_route.size() + 1) / 2);
    const std::set<std::string> excluded(exclude_origins.begin(), exclude_origins.end());
    for (size_t k = 0; k < n_near; ++k) {
      if (!excluded.count(ego_route[k])) origins_near_.push_back(ego_route[k]);
    }
    beyond_ego_ = edges.Reachable(ego_route.back());
    for (const auto& e : edges.vehicle_edges) reach_.emplace(e, edges.Reachable(e));
    for (const auto& e : edges.vehicle_edges) if (!reach_[e].empty() && !excluded.count(e)) origins_any_.push_back(e);
  }

  const std::vector<std::string>& origins_near() const { return origins_near_; }
  const std::vector<std::string>& origins_any() const { return origins_any_; }

  /// The destinations of a trip from `from`: the edges reachable from it, or
  /// for a trip `near` the ego those along the ego's way (later edges of its
  /// route, then edges beyond its end) when there are any. Empty when nothing
  /// is reachable. The reference stays valid for the object's lifetime.
  const std::vector<std::string>& Destinations(const std::string& from, bool near) {
    auto it = reach_.find(from);
    if (it == reach_.end()) it = reach_.emplace(from, edges_.Reachable(from)).first;
    if (it->second.empty() || !near) return it->second;
    auto nd = near_dest_.find(from);
    if (nd == near_dest_.end()) nd = near_dest_.emplace(from, AlongEgo(from, it->second)).first;
    return nd->second.empty() ? it->second : nd->second;
  }

 private:
  std::vector<std::string> AlongEgo(const std::string& from, const std::vector<std::string>& reach) const {
    std::set<std::string> reachable(reach.begin(), reach.end());
    std::vector<std::string> cand;
    const size_t at = std::find(ego_route_.begin(), ego_route_.end(), from) - ego_route_.begin();
    for (size_t k = at + 1; k < ego_route_.size(); ++k) {
      if (reachable.count(ego_route_[k]) && std::find(cand.begin(), cand.end(), ego_route_[k]) == cand.end()) cand.push_back(ego_route_[k]);
    }
    for (const auto& e : beyond_ego_) {
      if (reachable.count(e) && std::find(cand.begin(), cand.end(), e) == cand.end()) cand.push_back(e);
    }
    return cand;
  }

  const NetEdges& edges_;
  const std::vector<std::string>& ego_route_;
  std::vector<std::string> origins_near_, origins_any_, beyond_ego_;
  std::map<std::string, std::vector<std::string>> reach_;
  std::map<std::string, std::vector<std::string>> near_dest_;  // origin -> destinations along the ego's way
};

/// A class drawn from the mix (its shares sum to 1).
std::string DrawClass(const std::vector<std::pair<std::string, double>>& mix, Rng& rng) {
  double u = rng.Uniform();
  std::string cls = mix.back().first;
  for (const auto& [c, share] : mix) {
    if (u < share) { cls = c; break; }
    u -= share;
  }
  return cls;
}

/// Random vehicle trips until end_s: Poisson arrivals at vehicles_per_hour
/// from begin_s; each picks a class from the mix, an origin and a destination
/// reachable from it. With probability near_ego the trip travels with the ego:
/// it starts on the first half of the ego's route and ends on a later edge of
/// it or on an edge reachable from its last edge.
std::vector<TimedXml> RandomVehicleTrips(const DemandSpec& d, const NetEdges& edges, const std::vector<std::string>& ego_route,
                                         double end_s, Rng& rng) {
  std::vector<TimedXml> items;
  if (!(d.vehicles_per_hour > 0 && edges.vehicle_edges.size() >= 2)) return items;
  const std::vector<std::pair<std::string, double>> mix(d.class_mix.begin(), d.class_mix.end());
  TripEndpoints ends(edges, ego_route, d.exclude_origins);
  const double rate = d.vehicles_per_hour / 3600.0;
  double t = d.begin_s;
  for (int i = 0;; ++i) {
    t += -std::log(1.0 - rng.Uniform()) / rate;
    if (t >= end_s) break;
    const std::string cls = DrawClass(mix, rng);
    const bool near = rng.Uniform() < d.near_ego && !ends.origins_near().empty();
    if (!near && ends.origins_any().empty()) continue;
    const std::string from = near ? ends.origins_near()[rng.Index(ends.origins_near().size())]
                                  : ends.origins_any()[rng.Index(ends.origins_any().size())];
    const std::vector<std::string>& dests = ends.Destinations(from, near);
    if (dests.empty()) continue;
    const std::string to = dests[rng.Index(dests.size())];
    std::ostringstream x;
    x << "  <trip id=\"v" << i << "_" << cls << "\" type=\"" << DemandTypeId(cls) << "\" depart=\"" << Fmt(t) << "\" from=\"" << from
      << "\" to=\"" << to << "\" departLane=\"best\" departSpeed=\"max\" departPos=\"base\"/>\n";
    items.push_back({t, x.str()});
  }
  return items;
}

/// Random walkers until end_s: Poisson arrivals at pedestrians_per_hour from
/// begin_s between two edges of pedestrian_edges (default: every edge that
/// allows pedestrians).
std::vector<TimedXml> RandomWalkers(const DemandSpec& d, const NetEdges& edges, double end_s, Rng& rng) {
  std::vector<TimedXml> items;
  if (!(d.pedestrians_per_hour > 0)) return items;
  const std::vector<std::string> pool = d.pedestrian_edges.empty() ? edges.pedestrian_edges : d.pedestrian_edges;
  if (pool.size() < 2) return items;
  const double rate = d.pedestrians_per_hour / 3600.0;
  double t = d.begin_s;
  for (int i = 0;; ++i) {
    t += -std::log(1.0 - rng.Uniform()) / rate;
    if (t >= end_s) break;
    const std::string from = pool[rng.Index(pool.size())];
    std::string to = from;
    for (int guard = 0; to == from && guard < 20; ++guard) to = pool[rng.Index(pool.size())];
    std::ostringstream x;
    x << "  <person id=\"p" << i << "\" type=\"occloop_pedestrian\" depart=\"" << Fmt(t) << "\" departPos=\"random\">\n"
      << "    <walk from=\"" << from << "\" to=\"" << to << "\" arrivalPos=\"random\"/>\n  </person>\n";
    items.push_back({t, x.str()});
  }
  return items;
}

/// The random demand in `work_dir`: random.trips.xml (SUMO inserts each trip
/// at its time), routed by duarouter into random.rou.xml.
void GenerateRandomDemand(const Parsed& p, uint64_t seed, const std::string& net_file, const std::vector<std::string>& ego_route,
                          const std::string& work_dir) {
  const DemandSpec& d = p.demand;
  const double end_s = d.end_s > 0 ? d.end_s : p.ego.depart_s + p.spec.duration_s + 30.0;
  const NetEdges edges = ReadNetEdges(net_file);
  Rng rng(seed);
  std::vector<TimedXml> items = RandomVehicleTrips(d, edges, ego_route, end_s, rng);
  for (TimedXml& walker : RandomWalkers(d, edges, end_s, rng)) items.push_back(std::move(walker));
  SortByDeparture(&items);
  std::ofstream(work_dir + "/random.trips.xml") << RoutesXml(items);
  RunTool(p.spec.file, "duarouter (random demand)",
          "duarouter -n " + Quote(net_file) + " -a " + Quote(work_dir + "/types.add.xml") + " -r " +
              Quote(work_dir + "/random.trips.xml") + " -o " + Quote(work_dir + "/random.rou.xml") + " --vtype-output " +
              Quote(work_dir + "/vtypes.out.xml") + " --ignore-errors true --no-step-log true --no-warnings true --seed " +
              std::to_string(seed % 2147483647ULL) + " --xml-validation never --write-license false",
          work_dir + "/duarouter.log", NetInputs(p.net));
  RequireWholeXml(p.spec.file, "duarouter (random demand)", work_dir + "/random.rou.xml", "routes");
  for (const char* f : {"/random.rou.xml", "/random.rou.alt.xml", "/vtypes.out.xml"}) {
    if (IsRegularFile(work_dir + f)) StripGeneratorComment(work_dir + f);
  }
}

/// A named vehicle: a <vehicle> with its route, or a <trip> from -> to.
std::string NamedVehicleXml(const VehicleSpec& v) {
  std::ostringstream x;
  x << "  <" << (v.route.empty() ? "trip" : "vehicle") << " id=\"" << XmlEscape(v.id) << "\" type=\"" << DemandTypeId(v.type)
    << "\" depart=\"" << Fmt(v.depart_s) << "\" departPos=\"" << Fmt(v.depart_pos_m) << "\" departSpeed=\""
    << Fmt(v.depart_speed_mps) << "\" departLane=\"" << XmlEscape(v.depart_lane) << "\"";
  if (v.route.empty()) {
    x << " from=\"" << XmlEscape(v.from) << "\" to=\"" << XmlEscape(v.to) << "\"/>\n";
  } else {
    x << ">\n    <route edges=\"" << XmlEscape(Join(v.route)) << "\"/>\n  </vehicle>\n";
  }
  return x.str();
}

/// A named person: one <walk> along its edges, or from -> to.
std::string NamedPersonXml(const PersonSpec& q) {
  std::ostringstream x;
  x << "  <person id=\"" << XmlEscape(q.id) << "\" type=\"occloop_pedestrian\" depart=\"" << Fmt(q.depart_s)
    << "\" departPos=\"" << Fmt(q.depart_pos_m) << "\">\n    <walk ";
  if (q.edges.empty()) x << "from=\"" << XmlEscape(q.from) << "\" to=\"" << XmlEscape(q.to) << "\"";
  else x << "edges=\"" << XmlEscape(Join(q.edges)) << "\"";
  if (q.arrival_pos_m >= 0) x << " arrivalPos=\"" << Fmt(q.arrival_pos_m) << "\"";
  x << "/>\n  </person>\n";
  return x.str();
}

/// The named vehicles and persons, with their routes as given.
std::string ExplicitRoutesXml(const DemandSpec& d) {
  std::vector<TimedXml> named;
  for (const auto& v : d.vehicles) named.push_back({v.depart_s, NamedVehicleXml(v)});
  for (const auto& q : d.persons) named.push_back({q.depart_s, NamedPersonXml(q)});
  SortByDeparture(&named);
  return RoutesXml(named);
}

/// One seed's demand folder in the cache (see DemandFolder).
struct DemandFiles {
  std::string dir, types, random_rou, explicit_rou, ego_file;
};

/// Demand: keyed by everything that shapes it.
DemandFiles DemandFolder(const Parsed& p, uint64_t seed, const std::string& net_file, const std::string& cache_dir) {
  // The version prefix changes with the generator, so old caches are not reused.
  const std::string key = "demand-v5|" + p.net.key_text + "|" + net_file + "|" + std::to_string(seed) + "|" + p.spec.yaml_text;
  DemandFiles f;
  f.dir = cache_dir + "/demand/" + p.spec.name + "-s" + std::to_string(seed) + "-" + Hex64(Fnv1a64(key));
  f.types = f.dir + "/types.add.xml";
  f.random_rou = f.dir + "/random.rou.xml";
  f.explicit_rou = f.dir + "/explicit.rou.xml";
  f.ego_file = f.dir + "/ego.txt";
  return f;
}

/// Writes the demand folder (types, random and explicit routes, the ego's
/// route, a manifest) through a temporary folder renamed into place.
void GenerateDemand(const Parsed& p, uint64_t seed, const std::string& net_file, const std::string& dir) {
  const std::string tmp = dir + UniqueSuffix();
  fs::create_directories(tmp);
  std::ofstream(tmp + "/types.add.xml") << kTypesXml;
  const std::vector<std::string> ego_route = EgoRoute(p, net_file, tmp);
  GenerateRandomDemand(p, seed, net_file, ego_route, tmp);
  std::ofstream(tmp + "/explicit.rou.xml") << ExplicitRoutesXml(p.demand);
  std::ofstream(tmp + "/ego.txt") << Join(ego_route) << "\n";
  WriteFolderManifest(tmp);
  std::error_code ec;
  fs::rename(tmp, dir, ec);  // another process may have won the race: its copy is identical
  if (ec) fs::remove_all(tmp, ec);
}

/// The demand folder for this seed, generated unless the cache holds a valid one.
DemandFiles CachedDemand(const Parsed& p, uint64_t seed, const std::string& net_file, const std::string& cache_dir) {
  const DemandFiles f = DemandFolder(p, seed, net_file, cache_dir);
  const CacheEntryState cached = CheckCachedFolder(f.dir);
  if (cached != CacheEntryState::kValid) {
    ReportRemadeCacheEntry(cached, p.spec.file, "demand", f.dir);
    std::error_code ec;
    fs::remove_all(f.dir, ec);
  }
  if (!IsRegularFile(f.ego_file)) GenerateDemand(p, seed, net_file, f.dir);
  return f;
}

/// The ego's route edges as ego.txt stores them (one line).
std::vector<std::string> ReadEgoRouteFile(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return SplitList(line);
}

}  // namespace

// ---------------------------------------------------------------------------

ScenarioSpec LoadScenario(const std::string& path) {
  if (!IsRegularFile(path)) throw InputError(path, "", "scenario file not found");
  return ParseScenario(ReadText(path), path).spec;
}

SimSetup MaterialiseScenario(const ScenarioSpec& spec, uint64_t seed, const std::string& cache_dir) {
  const Parsed p = ParseScenario(spec.yaml_text, spec.file);
  SimSetup s;
  s.scenario_file = spec.file;
  s.seed = seed;
  s.duration_s = p.spec.duration_s;
  s.agent_radius_m = p.agent_radius_m;
  s.events = p.events;
  s.props = p.props;
  fs::create_directories(cache_dir);
  s.net_file = GenerateNet(p, cache_dir);
  s.route_files = p.net.cfg_routes;
  s.additional_files = p.net.cfg_additionals;
  for (const auto& a : p.additional_files) s.additional_files.push_back(a);
  for (const auto& r : p.demand.route_files) s.route_files.push_back(r);

  const DemandFiles demand = CachedDemand(p, seed, s.net_file, cache_dir);
  s.additional_files.insert(s.additional_files.begin(), demand.types);
  s.route_files.push_back(demand.random_rou);
  s.route_files.push_back(demand.explicit_rou);
  s.ego.route_edges = ReadEgoRouteFile(demand.ego_file);
  s.ego.depart_s = p.ego.depart_s;
  s.ego.depart_speed_mps = p.ego.depart_speed_mps;
  s.ego.depart_pos_m = p.ego.depart_pos_m;
  s.ego.depart_lane = p.ego.lane;
  s.expert_drives_ego = true;
  return s;
}

std::string SuiteEntry::run_id() const { return scenario_name + "-s" + std::to_string(seed); }

Suite LoadSuite(const std::string& path) {
  YamlMap m = YamlMap::LoadFile(path);
  Suite suite;
  suite.file = path;
  suite.name = m.Optional<std::string>("name", fs::path(path).stem().string());
  std::set<std::string> ids;
  for (YamlMap e : m.MapList("scenarios")) {
    const std::string rel = e.Required<std::string>("file");
    const std::string f = Resolve(path, rel);
    if (!IsRegularFile(f)) e.Fail("file", "scenario file '" + rel + "' not found (resolved to '" + f + "')");
    const ScenarioSpec spec = LoadScenario(f);
    std::vector<uint64_t> seeds;
    if (e.Has("seeds")) {
      seeds = e.List<uint64_t>("seeds");
      if (seeds.empty()) e.Fail("seeds", "expected a non-empty list of seeds");
    } else {
      seeds = {spec.seed};
    }
    std::sort(seeds.begin(), seeds.end());
    e.Finish();
    for (uint64_t sd : seeds) {
      SuiteEntry se;
      se.scenario_file = f;
      se.scenario_name = spec.name;
      se.scenario_type = spec.type;
      se.seed = sd;
      if (!ids.insert(se.run_id()).second) e.Fail("seeds", "run '" + se.run_id() + "' appears twice in the suite");
      suite.entries.push_back(se);
    }
  }
  if (suite.entries.empty()) m.Fail("scenarios", "expected a non-empty list of {file, seeds}");
  m.Finish();
  return suite;
}

}  // namespace occloop
