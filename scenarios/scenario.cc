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
    NeedPositive(g, "length_m", n.length_m);
    NeedAtMost(g, "length_m", n.length_m, kMaxLength_m);
    n.x_number = g.Optional<int>("x_number", 3);
    n.y_number = g.Optional<int>("y_number", 3);
    if (n.x_number < 2 || n.y_number < 1) g.Fail("x_number", "grid needs x_number >= 2 and y_number >= 1");
    NeedAtMost(g, "x_number", n.x_number, kMaxGridNodes);
    NeedAtMost(g, "y_number", n.y_number, kMaxGridNodes);
    n.attach_length_m = g.Optional<double>("attach_length_m", 0.0);
    NeedPositive(g, "attach_length_m", n.attach_length_m, true);
    NeedAtMost(g, "attach_length_m", n.attach_length_m, kMaxLength_m);
    n.arms = g.Optional<int>("arms", 4);
    n.circles = g.Optional<int>("circles", 2);
    if (n.arms < 3 || n.circles < 1) g.Fail("arms", "spider needs arms >= 3 and circles >= 1");
    NeedAtMost(g, "arms", n.arms, kMaxSpiderArms);
    NeedAtMost(g, "circles", n.circles, kMaxSpiderCircles);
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

Parsed ParseScenario(const std::string& text, const std::string& file) {
  YamlMap m = YamlMap::LoadString(text, file);
  Parsed p;
  p.spec.file = file;
  p.spec.yaml_text = text;
  p.spec.name = m.Required<std::string>("name");
  if (p.spec.name.empty() || p.spec.name.find_first_of("/\\ \t") != std::string::npos) {
    m.Fail("name", "expected a non-empty name without spaces or slashes, got '" + p.spec.name + "'");
  }
  p.spec.type = m.Required<std::string>("type");
  p.spec.description = m.Optional<std::string>("description", "");
  p.spec.seed = m.Optional<uint64_t>("seed", 0);
  p.spec.duration_s = m.Optional<double>("duration_s", 30.0);
  NeedPositive(m, "duration_s", p.spec.duration_s);
  NeedAtMost(m, "duration_s", p.spec.duration_s, kMaxDuration_s);
  p.agent_radius_m = m.Optional<double>("agent_radius_m", 100.0);
  NeedPositive(m, "agent_radius_m", p.agent_radius_m);
  NeedAtMost(m, "agent_radius_m", p.agent_radius_m, kMaxAgentRadius_m);
  p.net = ParseNetwork(m.Map("network"));
  for (const auto& a : m.List<std::string>("additional_files")) p.additional_files.push_back(RequireFile(m, "additional_files", a));

  // ego
  {
    YamlMap e = m.Map("ego");
    p.ego.route = e.List<std::string>("route");
    p.ego.from = e.Optional<std::string>("from", "");
    p.ego.to = e.Optional<std::string>("to", "");
    if (p.ego.route.empty() == (p.ego.from.empty() || p.ego.to.empty())) {
      e.Fail("route", "expected either 'route' (a list of edge ids) or both 'from' and 'to'");
    }
    p.ego.depart_s = e.Optional<double>("depart_s", 0.0);
    NeedPositive(e, "depart_s", p.ego.depart_s, true);
    NeedAtMost(e, "depart_s", p.ego.depart_s, kMaxDepart_s);
    p.ego.depart_speed_mps = e.Optional<double>("depart_speed_mps", 0.0);
    NeedPositive(e, "depart_speed_mps", p.ego.depart_speed_mps, true);
    p.ego.depart_pos_m = e.Optional<double>("depart_pos_m", 0.0);
    NeedPositive(e, "depart_pos_m", p.ego.depart_pos_m, true);
    YAML::Node lane = e.Raw("lane");
    if (lane.IsDefined() && !lane.IsNull()) {
      if (!lane.IsScalar()) e.Fail("lane", "expected a lane index or 'best'/'free'/'random'");
      p.ego.lane = lane.Scalar();
      const bool digits = !p.ego.lane.empty() && std::all_of(p.ego.lane.begin(), p.ego.lane.end(), ::isdigit);
      if (!digits && p.ego.lane != "best" && p.ego.lane != "free" && p.ego.lane != "random" && p.ego.lane != "first") {
        e.Fail("lane", "expected a lane index or best/free/random/first, got '" + p.ego.lane + "'");
      }
    }
    e.Finish();
  }

  // demand
  if (auto dm = m.MaybeMap("demand")) {
    YamlMap& d = *dm;
    for (const auto& r : d.List<std::string>("route_files")) p.demand.route_files.push_back(RequireFile(d, "route_files", r));
    p.demand.vehicles_per_hour = d.Optional<double>("vehicles_per_hour", 0.0);
    NeedPositive(d, "vehicles_per_hour", p.demand.vehicles_per_hour, true);
    NeedAtMost(d, "vehicles_per_hour", p.demand.vehicles_per_hour, kMaxFlowPerHour);
    if (auto cm = d.MaybeMap("class_mix")) {
      double total = 0.0;
      for (const auto& k : cm->Keys()) {
        if (!kVehicleTypes.count(k)) cm->Fail(k, "unknown vehicle class (expected passenger, truck, trailer, bus, motorcycle, moped, bicycle, construction, delivery)");
        const double s = cm->Required<double>(k);
        NeedPositive(*cm, k, s, true);
        p.demand.class_mix[k] = s;
        total += s;
      }
      if (!(total > 0)) d.Fail("class_mix", "expected shares summing to > 0");
      for (auto& [k, s] : p.demand.class_mix) s /= total;
      cm->Finish();
    } else {
      p.demand.class_mix["passenger"] = 1.0;
    }
    p.demand.near_ego = d.Optional<double>("near_ego", 0.5);
    if (!(p.demand.near_ego >= 0 && p.demand.near_ego <= 1)) d.Fail("near_ego", "expected a share in [0, 1]");
    p.demand.pedestrians_per_hour = d.Optional<double>("pedestrians_per_hour", 0.0);
    NeedPositive(d, "pedestrians_per_hour", p.demand.pedestrians_per_hour, true);
    NeedAtMost(d, "pedestrians_per_hour", p.demand.pedestrians_per_hour, kMaxFlowPerHour);
    p.demand.pedestrian_edges = d.List<std::string>("pedestrian_edges");
    p.demand.exclude_origins = d.List<std::string>("exclude_origins");
    p.demand.begin_s = d.Optional<double>("begin_s", 0.0);
    p.demand.end_s = d.Optional<double>("end_s", -1.0);
    NeedAtMost(d, "begin_s", p.demand.begin_s, kMaxDepart_s + kMaxDuration_s);
    NeedAtMost(d, "end_s", p.demand.end_s, kMaxDepart_s + kMaxDuration_s);
    for (YamlMap v : d.MapList("vehicles")) {
      VehicleSpec s;
      s.id = v.Required<std::string>("id");
      if (s.id == "ego" || s.id == "lead" || s.id.rfind("occloop_", 0) == 0) v.Fail("id", "'" + s.id + "' is reserved");
      s.type = v.Optional<std::string>("type", "passenger");
      if (!kVehicleTypes.count(s.type)) v.Fail("type", "unknown vehicle class '" + s.type + "'");
      s.route = v.List<std::string>("route");
      s.from = v.Optional<std::string>("from", "");
      s.to = v.Optional<std::string>("to", "");
      if (s.route.empty() == (s.from.empty() || s.to.empty())) v.Fail("route", "expected either 'route' or both 'from' and 'to'");
      s.depart_s = v.Optional<double>("depart_s", 0.0);
      s.depart_pos_m = v.Optional<double>("depart_pos_m", 0.0);
      s.depart_speed_mps = v.Optional<double>("depart_speed_mps", 0.0);
      YAML::Node lane = v.Raw("lane");
      if (lane.IsDefined() && !lane.IsNull()) s.depart_lane = lane.Scalar();
      v.Finish();
      p.demand.vehicles.push_back(s);
    }
    for (YamlMap v : d.MapList("persons")) {
      PersonSpec s;
      s.id = v.Required<std::string>("id");
      s.edges = v.List<std::string>("edges");
      s.from = v.Optional<std::string>("from", "");
      s.to = v.Optional<std::string>("to", "");
      if (s.edges.empty() == (s.from.empty() || s.to.empty())) v.Fail("edges", "expected either 'edges' or both 'from' and 'to'");
      s.depart_s = v.Optional<double>("depart_s", 0.0);
      s.depart_pos_m = v.Optional<double>("depart_pos_m", 0.0);
      s.arrival_pos_m = v.Optional<double>("arrival_pos_m", -1.0);
      v.Finish();
      p.demand.persons.push_back(s);
    }
    d.Finish();
  }

  // events
  for (YamlMap e : m.MapList("events")) {
    SimEvent ev;
    const std::string kind = e.Required<std::string>("kind");
    if (kind == "brake_to") ev.kind = SimEvent::Kind::kBrakeTo;
    else if (kind == "stop") ev.kind = SimEvent::Kind::kStop;
    else if (kind == "lane_change") ev.kind = SimEvent::Kind::kLaneChange;
    else if (kind == "speed_change") ev.kind = SimEvent::Kind::kSpeedChange;
    else e.Fail("kind", "expected brake_to, stop, lane_change or speed_change, got '" + kind + "'");
    ev.t_s = e.Required<double>("t_s");
    NeedPositive(e, "t_s", ev.t_s, true);
    NeedAtMost(e, "t_s", ev.t_s, kMaxDuration_s);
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
    p.events.push_back(ev);
  }

  // props
  std::set<std::string> prop_ids;
  for (YamlMap q : m.MapList("props")) {
    PropSetup pr;
    pr.id = q.Required<std::string>("id");
    if (!prop_ids.insert(pr.id).second) q.Fail("id", "duplicate prop id '" + pr.id + "'");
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
    p.props.push_back(pr);
  }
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

/// Runs a SUMO tool; @throws SimError with its output on failure.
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

std::string XmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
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

  // Demand: keyed by everything that shapes it.
  // The version prefix changes with the generator, so old caches are not reused.
  const std::string key = "demand-v5|" + p.net.key_text + "|" + s.net_file + "|" + std::to_string(seed) + "|" + spec.yaml_text;
  const std::string dir = cache_dir + "/demand/" + p.spec.name + "-s" + std::to_string(seed) + "-" + Hex64(Fnv1a64(key));
  const std::string types = dir + "/types.add.xml", random_rou = dir + "/random.rou.xml",
                    explicit_rou = dir + "/explicit.rou.xml", ego_file = dir + "/ego.txt";
  const CacheEntryState cached = CheckCachedFolder(dir);
  if (cached != CacheEntryState::kValid) {
    ReportRemadeCacheEntry(cached, spec.file, "demand", dir);
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  if (!IsRegularFile(ego_file)) {
    const std::string tmp = dir + UniqueSuffix();
    fs::create_directories(tmp);
    std::ofstream(tmp + "/types.add.xml") << kTypesXml;
    const std::vector<std::string> ego_route = EgoRoute(p, s.net_file, tmp);
    const DemandSpec& d = p.demand;
    const double end_s = d.end_s > 0 ? d.end_s : p.ego.depart_s + p.spec.duration_s + 30.0;
    const NetEdges edges = ReadNetEdges(s.net_file);
    Rng rng(seed);
    // Random flows (SUMO inserts each with a per-second probability, from its seed).
    std::ostringstream trips;
    trips << "<routes>\n";
    struct Item { double t; std::string xml; };
    std::vector<Item> items;
    if (d.vehicles_per_hour > 0 && edges.vehicle_edges.size() >= 2) {
      // Individual trips, Poisson arrivals at the requested rate; each picks a
      // class from the mix, an origin and a destination reachable from it.
      // With probability near_ego the trip travels with the ego: it starts
      // on the first half of the ego's route and ends on a later edge of it
      // or on an edge reachable from its last edge.
      std::vector<std::pair<std::string, double>> mix(d.class_mix.begin(), d.class_mix.end());
      const size_t n_near = std::max<size_t>(1, (ego_route.size() + 1) / 2);
      const std::set<std::string> excluded(d.exclude_origins.begin(), d.exclude_origins.end());
      std::vector<std::string> origins_near;
      for (size_t k = 0; k < n_near; ++k) {
        if (!excluded.count(ego_route[k])) origins_near.push_back(ego_route[k]);
      }
      std::map<std::string, std::vector<std::string>> reach;
      std::map<std::string, std::vector<std::string>> near_dest;  // origin -> destinations along the ego's way
      const std::vector<std::string> beyond_ego = edges.Reachable(ego_route.back());
      // Origins: edges from which some other edge is reachable (a dead end
      // would waste the draw and lower the rate below vehicles_per_hour).
      for (const auto& e : edges.vehicle_edges) reach.emplace(e, edges.Reachable(e));
      std::vector<std::string> origins_any;
      for (const auto& e : edges.vehicle_edges) if (!reach[e].empty() && !excluded.count(e)) origins_any.push_back(e);
      const double rate = d.vehicles_per_hour / 3600.0;
      double t = d.begin_s;
      for (int i = 0;; ++i) {
        t += -std::log(1.0 - rng.Uniform()) / rate;
        if (t >= end_s) break;
        double u = rng.Uniform();
        std::string cls = mix.back().first;
        for (const auto& [c, share] : mix) {
          if (u < share) { cls = c; break; }
          u -= share;
        }
        const bool near = rng.Uniform() < d.near_ego && !origins_near.empty();
        if (!near && origins_any.empty()) continue;
        const std::string from = near ? origins_near[rng.Index(origins_near.size())]
                                      : origins_any[rng.Index(origins_any.size())];
        auto it = reach.find(from);
        if (it == reach.end()) it = reach.emplace(from, edges.Reachable(from)).first;
        if (it->second.empty()) continue;
        const std::vector<std::string>* dests = &it->second;
        if (near) {
          auto nd = near_dest.find(from);
          if (nd == near_dest.end()) {
            std::set<std::string> reachable(it->second.begin(), it->second.end());
            std::vector<std::string> cand;
            const size_t at = std::find(ego_route.begin(), ego_route.end(), from) - ego_route.begin();
            for (size_t k = at + 1; k < ego_route.size(); ++k) {
              if (reachable.count(ego_route[k]) && std::find(cand.begin(), cand.end(), ego_route[k]) == cand.end()) cand.push_back(ego_route[k]);
            }
            for (const auto& e : beyond_ego) {
              if (reachable.count(e) && std::find(cand.begin(), cand.end(), e) == cand.end()) cand.push_back(e);
            }
            nd = near_dest.emplace(from, cand).first;
          }
          if (!nd->second.empty()) dests = &nd->second;
        }
        const std::string to = (*dests)[rng.Index(dests->size())];
        std::ostringstream x;
        x << "  <trip id=\"v" << i << "_" << cls << "\" type=\"" << DemandTypeId(cls) << "\" depart=\"" << Fmt(t) << "\" from=\"" << from
          << "\" to=\"" << to << "\" departLane=\"best\" departSpeed=\"max\" departPos=\"base\"/>\n";
        items.push_back({t, x.str()});
      }
    }
    if (d.pedestrians_per_hour > 0) {
      std::vector<std::string> pool = d.pedestrian_edges.empty() ? edges.pedestrian_edges : d.pedestrian_edges;
      if (pool.size() >= 2) {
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
      }
    }
    std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.t < b.t; });
    for (const auto& it : items) trips << it.xml;
    trips << "</routes>\n";
    std::ofstream(tmp + "/random.trips.xml") << trips.str();
    RunTool(spec.file, "duarouter (random demand)",
            "duarouter -n " + Quote(s.net_file) + " -a " + Quote(tmp + "/types.add.xml") + " -r " +
                Quote(tmp + "/random.trips.xml") + " -o " + Quote(tmp + "/random.rou.xml") + " --vtype-output " +
                Quote(tmp + "/vtypes.out.xml") + " --ignore-errors true --no-step-log true --no-warnings true --seed " +
                std::to_string(seed % 2147483647ULL) + " --xml-validation never --write-license false",
            tmp + "/duarouter.log", NetInputs(p.net));
    RequireWholeXml(spec.file, "duarouter (random demand)", tmp + "/random.rou.xml", "routes");
    for (const char* f : {"/random.rou.xml", "/random.rou.alt.xml", "/vtypes.out.xml"}) {
      if (IsRegularFile(tmp + f)) StripGeneratorComment(tmp + f);
    }
    // Named vehicles and persons, with their routes as given.
    std::vector<Item> named;
    for (const auto& v : d.vehicles) {
      std::ostringstream x;
      x << "  <" << (v.route.empty() ? "trip" : "vehicle") << " id=\"" << XmlEscape(v.id) << "\" type=\"" << DemandTypeId(v.type)
        << "\" depart=\"" << Fmt(v.depart_s) << "\" departPos=\"" << Fmt(v.depart_pos_m) << "\" departSpeed=\""
        << Fmt(v.depart_speed_mps) << "\" departLane=\"" << XmlEscape(v.depart_lane) << "\"";
      if (v.route.empty()) {
        x << " from=\"" << XmlEscape(v.from) << "\" to=\"" << XmlEscape(v.to) << "\"/>\n";
      } else {
        x << ">\n    <route edges=\"" << XmlEscape(Join(v.route)) << "\"/>\n  </vehicle>\n";
      }
      named.push_back({v.depart_s, x.str()});
    }
    for (const auto& q : d.persons) {
      std::ostringstream x;
      x << "  <person id=\"" << XmlEscape(q.id) << "\" type=\"occloop_pedestrian\" depart=\"" << Fmt(q.depart_s)
        << "\" departPos=\"" << Fmt(q.depart_pos_m) << "\">\n    <walk ";
      if (q.edges.empty()) x << "from=\"" << XmlEscape(q.from) << "\" to=\"" << XmlEscape(q.to) << "\"";
      else x << "edges=\"" << XmlEscape(Join(q.edges)) << "\"";
      if (q.arrival_pos_m >= 0) x << " arrivalPos=\"" << Fmt(q.arrival_pos_m) << "\"";
      x << "/>\n  </person>\n";
      named.push_back({q.depart_s, x.str()});
    }
    std::stable_sort(named.begin(), named.end(), [](const Item& a, const Item& b) { return a.t < b.t; });
    std::ostringstream ex;
    ex << "<routes>\n";
    for (const auto& it : named) ex << it.xml;
    ex << "</routes>\n";
    std::ofstream(tmp + "/explicit.rou.xml") << ex.str();
    std::ofstream(tmp + "/ego.txt") << Join(ego_route) << "\n";
    WriteFolderManifest(tmp);
    std::error_code ec;
    fs::rename(tmp, dir, ec);  // another process may have won the race: its copy is identical
    if (ec) fs::remove_all(tmp, ec);
  }
  s.additional_files.insert(s.additional_files.begin(), types);
  s.route_files.push_back(random_rou);
  s.route_files.push_back(explicit_rou);
  {
    std::ifstream in(ego_file);
    std::string line;
    std::getline(in, line);
    s.ego.route_edges = SplitList(line);
  }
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
