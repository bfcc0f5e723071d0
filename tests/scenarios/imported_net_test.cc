// A network imported the way OSM Web Wizard builds one: an OpenStreetMap file
// (written here: a 4 x 4 street grid with OSM way ids, so SUMO edge ids like
// "-123#2", signals at the four inner nodes, a building and a wood), converted
// with the wizard's netconvert options (actuated signals, joined junctions)
// and polyconvert, its own trips file declaring its own "passenger" vType, and
// an .sumocfg tying them together. The scenario points at the .sumocfg, routes
// the ego with from/to and adds occloop's random demand on top.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "core/camera_rig.h"
#include "core/static_map.h"
#include "metrics/closed_loop.h"
#include "render/rasteriser.h"
#include "render/scene.h"
#include "render/voxeliser.h"
#include "scenarios/scenario.h"
#include "sim/traffic_sim.h"
#include "tests/test_util.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;
using testing::BinaryDir;

constexpr double kLat0 = 48.0, kLon0 = 11.0, kSpacing_m = 150.0;

std::string LatLon(double north_m, double east_m) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(7) << "lat=\"" << kLat0 + north_m / 111320.0 << "\" lon=\""
    << kLon0 + east_m / (111320.0 * 0.6691) << "\"";
  return o.str();
}

/// Rows are ways 123..126 (west to east, 4 lanes, secondary), columns ways
/// 127..130 (south to north, residential); inner nodes are traffic signals.
std::string OsmGrid() {
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<osm version=\"0.6\" generator=\"occloop-test\">\n";
  auto node_id = [](int i, int j) { return 1000 + 4 * i + j; };
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      const bool signal = i >= 1 && i <= 2 && j >= 1 && j <= 2;
      o << "<node id=\"" << node_id(i, j) << "\" " << LatLon(i * kSpacing_m, j * kSpacing_m) << " version=\"1\">"
        << (signal ? "<tag k=\"highway\" v=\"traffic_signals\"/>" : "") << "</node>\n";
    }
  }
  for (int i = 0; i < 4; ++i) {
    o << "<way id=\"" << 123 + i << "\" version=\"1\">";
    for (int j = 0; j < 4; ++j) o << "<nd ref=\"" << node_id(i, j) << "\"/>";
    o << "<tag k=\"highway\" v=\"secondary\"/><tag k=\"lanes\" v=\"4\"/><tag k=\"maxspeed\" v=\"50\"/></way>\n";
  }
  for (int j = 0; j < 4; ++j) {
    o << "<way id=\"" << 127 + j << "\" version=\"1\">";
    for (int i = 0; i < 4; ++i) o << "<nd ref=\"" << node_id(i, j) << "\"/>";
    o << "<tag k=\"highway\" v=\"residential\"/><tag k=\"maxspeed\" v=\"30\"/></way>\n";
  }
  // A building in the south-west block and a wood in the central block.
  const std::pair<int, const char*> areas[] = {{0, "<tag k=\"building\" v=\"yes\"/>"},
                                               {1, "<tag k=\"landuse\" v=\"forest\"/>"}};
  int id = 2000;
  for (const auto& [block, tag] : areas) {
    const double lo = (block + 0.2) * kSpacing_m, hi = (block + 0.8) * kSpacing_m;
    const int first = id;
    for (const auto& [n, e] : {std::pair{lo, lo}, {lo, hi}, {hi, hi}, {hi, lo}}) {
      o << "<node id=\"" << id++ << "\" " << LatLon(n, e) << " version=\"1\"/>\n";
    }
    o << "<way id=\"" << 900 + block << "\" version=\"1\">";
    for (int k = 0; k < 4; ++k) o << "<nd ref=\"" << first + k << "\"/>";
    o << "<nd ref=\"" << first << "\"/>" << tag << "</way>\n";
  }
  o << "</osm>\n";
  return o.str();
}

void Run(const std::string& cmd) { ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd; }

/// Builds the imported scenario folder once; returns the scenario file.
std::string ImportedScenario() {
  const std::string dir = BinaryDir() + "/imported_net_test";
  const std::string yaml = dir + "/osm_city.yaml";
  if (fs::is_regular_file(yaml)) return yaml;
  fs::create_directories(dir);
  std::ofstream(dir + "/map.osm") << OsmGrid();
  const char* home = std::getenv("SUMO_HOME");
  const std::string sumo_home = home ? home : "/usr/share/sumo";
  // OSM Web Wizard's netconvert and polyconvert options (tools/osmBuild.py).
  Run("cd " + dir + " && netconvert --osm-files map.osm -o osm.net.xml --geometry.remove --ramps.guess "
      "--junctions.join --tls.guess-signals --tls.discard-simple --tls.join --tls.default-type actuated "
      "--roundabouts.guess --output.street-names --output.original-names --keep-edges.by-vclass passenger "
      "--xml-validation never --no-warnings > netconvert.log 2>&1");
  Run("cd " + dir + " && polyconvert --osm-files map.osm -n osm.net.xml --type-file " + sumo_home +
      "/data/typemap/osmPolyconvert.typ.xml -o osm.poly.xml --xml-validation never > polyconvert.log 2>&1");
  // Its own demand: a trips file with its own "passenger" vType, as randomTrips writes it.
  std::ofstream trips(dir + "/osm.passenger.trips.xml");
  trips << "<routes>\n  <vType id=\"passenger\" vClass=\"passenger\"/>\n";
  const char* od[][2] = {{"123#0", "-126#2"}, {"-130#2", "127#2"}, {"126#0", "-123#2"}, {"-127#2", "130#2"},
                         {"124#0", "-125#2"}, {"128#0", "-129#0"}};
  for (int k = 0; k < 60; ++k) {
    trips << "  <trip id=\"veh" << k << "\" type=\"passenger\" depart=\"" << k << ".00\" departLane=\"best\" from=\""
          << od[k % 6][0] << "\" to=\"" << od[k % 6][1] << "\"/>\n";
  }
  trips << "</routes>\n";
  trips.close();
  std::ofstream(dir + "/osm.sumocfg") << R"(<configuration>
  <input>
    <net-file value="osm.net.xml"/>
    <route-files value="osm.passenger.trips.xml"/>
    <additional-files value="osm.poly.xml"/>
  </input>
  <processing><ignore-route-errors value="true"/></processing>
</configuration>
)";
  std::ofstream(yaml) << R"(name: osm_city
type: urban
duration_s: 30
network:
  file: osm.sumocfg
ego:
  from: "123#0"
  to: "129#2"
  depart_s: 20
demand:
  vehicles_per_hour: 1200
  near_ego: 0.5
  class_mix: {passenger: 0.8, truck: 0.2}
)";
  return yaml;
}

TEST(ImportedNetwork, OsmWizardScenarioLoadsRendersItsPolygonsAndTheExpertDrivesItCleanly) {
  const std::string yaml = ImportedScenario();
  ASSERT_FALSE(HasFatalFailure());
  const SimSetup setup = MaterialiseScenario(LoadScenario(yaml), 0, BinaryDir() + "/imported_net_test/cache");
  // The ego is routed through the grid: east along row 123, north up column 129.
  ASSERT_FALSE(setup.ego.route_edges.empty());
  EXPECT_EQ(setup.ego.route_edges.front(), "123#0");
  EXPECT_EQ(setup.ego.route_edges.back(), "129#2");

  auto sim = TrafficSim::Start(setup);
  // The polygons became the static map's building and vegetation.
  int buildings = 0, vegetation = 0;
  for (const MapArea& a : sim->static_map().areas()) {
    buildings += a.kind == MapAreaKind::kBuilding;
    vegetation += a.kind == MapAreaKind::kVegetation;
  }
  EXPECT_EQ(buildings, 1);
  EXPECT_EQ(vegetation, 1);

  // Rendered: the building stands in the cameras and in the ground-truth occupancy.
  RenderScene scene(sim->static_map(), SceneConfig{});
  scene.Update(sim->state());
  Rasteriser raster;
  long manmade_pixels = 0;
  for (const CameraImages& v : raster.Render(scene, NuScenesRig().Scaled(160, 90))) {
    for (uint8_t c : v.semantic) manmade_pixels += c == static_cast<uint8_t>(Occ3dClass::kManmade);
  }
  EXPECT_GT(manmade_pixels, 100);
  const Occ3dLabels labels = Voxeliser().Compute(scene, NuScenesRig());
  long manmade_voxels = 0;
  for (uint8_t c : labels.semantics.labels) manmade_voxels += c == static_cast<uint8_t>(Occ3dClass::kManmade);
  EXPECT_GT(manmade_voxels, 100);

  ClosedLoopRecorder rec(sim->static_map());
  rec.AddStep(sim->state());
  int steps_with_traffic = 0;
  bool user_vehicle_seen = false, occloop_vehicle_seen = false;
  while (!sim->Finished()) {
    const WorldState& w = sim->Step();
    rec.AddStep(w);
    steps_with_traffic += !w.agents.empty();
    for (const AgentState& a : w.agents) {
      user_vehicle_seen |= a.id.rfind("veh", 0) == 0;
      occloop_vehicle_seen |= a.id.rfind("v", 0) == 0 && a.id.rfind("veh", 0) != 0;
    }
  }
  EXPECT_GT(steps_with_traffic, 100);
  EXPECT_TRUE(user_vehicle_seen);     // the user's own demand, with its own vType
  EXPECT_TRUE(occloop_vehicle_seen);  // occloop's random demand beside it
  EXPECT_TRUE(sim->sim_warnings().empty()) << sim->sim_warnings().front();
  const ClosedLoopMetrics m = rec.Finish(nullptr);
  EXPECT_EQ(m.at_fault_collisions, 0);
  EXPECT_EQ(m.red_light_violations, 0);
  EXPECT_FALSE(m.offroad);
  EXPECT_GT(m.progress_m, 100.0);
}

}  // namespace
}  // namespace occloop
