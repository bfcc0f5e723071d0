#include "render/scene.h"

#include <gtest/gtest.h>

#include <set>

#include "fixtures/street_scene.h"

namespace occloop {
namespace {

TEST(Triangulate, SquareAndLShape) {
  const std::vector<Vec2> square = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_EQ(TriangulatePolygon(square).size(), 2u);
  // An L (non-convex, 6 points) needs 4 triangles of total area 3.
  const std::vector<Vec2> l = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  const auto tris = TriangulatePolygon(l);
  ASSERT_EQ(tris.size(), 4u);
  double area = 0;
  for (const auto& t : tris) {
    const Vec2 a = l[t[0]], b = l[t[1]], c = l[t[2]];
    const double cr = 0.5 * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
    EXPECT_GT(cr, 0) << "triangle not counter-clockwise";
    area += cr;
  }
  EXPECT_NEAR(area, 3.0, 1e-12);
  // Clockwise input gives the same area.
  std::vector<Vec2> cw(l.rbegin(), l.rend());
  EXPECT_EQ(TriangulatePolygon(cw).size(), 4u);
}

TEST(Mesh, BoxPartHasTwelveTrianglesWithOutwardNormals) {
  Part p;
  p.bottom = p.top = {{0, 0}, {2, 0}, {2, 1}, {0, 1}};
  p.z0 = 0.5;
  p.z1 = 1.5;
  const Mesh m = MeshFromParts({p});
  EXPECT_EQ(m.num_triangles(), 12u);  // 4 sides x 2 + top 2 + bottom 2 (z0 > 0)
  EXPECT_EQ(m.bounds_min, Vec3(0, 0, 0.5));
  EXPECT_EQ(m.bounds_max, Vec3(2, 1, 1.5));
  const Vec3 centre(1, 0.5, 1.0);
  for (size_t t = 0; t < m.num_triangles(); ++t) {
    const MeshVertex& v = m.vertices[m.indices[3 * t]];
    const Vec3 p0(v.position[0], v.position[1], v.position[2]);
    const Vec3 n(v.normal[0], v.normal[1], v.normal[2]);
    EXPECT_GT(n.dot(p0 - centre), 0) << "inward normal on triangle " << t;
  }
  // On the ground, the bottom cap is left out.
  p.z0 = 0.0;
  EXPECT_EQ(MeshFromParts({p}).num_triangles(), 10u);
}

TEST(RenderScene, StaticLayersPerClass) {
  const StaticMap map = testing::TestStreet();
  const RenderScene scene(map, SceneConfig{});
  std::set<Occ3dClass> classes;
  for (const ClassLayer& l : scene.static_layers()) {
    classes.insert(l.cls);
    EXPECT_GT(l.mesh.num_triangles(), 0u) << Occ3dClassName(l.cls);
  }
  EXPECT_EQ(classes, (std::set<Occ3dClass>{Occ3dClass::kDriveableSurface, Occ3dClass::kSidewalk, Occ3dClass::kTerrain,
                                           Occ3dClass::kManmade, Occ3dClass::kVegetation}));
  ASSERT_EQ(scene.instances().size(), 2u);  // the props
  EXPECT_EQ(scene.instances()[0].id, "prop:parked");
  EXPECT_EQ(scene.instances()[0].templ->name, "car");
  EXPECT_EQ(scene.instances()[1].templ->name, "traffic_cone");
  // Distinct meshes per class.
  std::vector<const Mesh*> meshes;
  for (Occ3dClass c : {Occ3dClass::kCar, Occ3dClass::kTruck, Occ3dClass::kBus, Occ3dClass::kTrailer,
                       Occ3dClass::kConstructionVehicle, Occ3dClass::kMotorcycle, Occ3dClass::kBicycle,
                       Occ3dClass::kPedestrian}) {
    EXPECT_EQ(scene.TemplateFor(c).cls, c);
    meshes.push_back(&scene.TemplateFor(c).mesh);
  }
  auto same = [](const Mesh& a, const Mesh& b) {
    if (a.vertices.size() != b.vertices.size()) return false;
    for (size_t i = 0; i < a.vertices.size(); ++i) {
      for (int k = 0; k < 3; ++k) if (a.vertices[i].position[k] != b.vertices[i].position[k]) return false;
    }
    return true;
  };
  for (size_t a = 0; a < meshes.size(); ++a) {
    for (size_t b = a + 1; b < meshes.size(); ++b) EXPECT_FALSE(same(*meshes[a], *meshes[b])) << a << " vs " << b;
  }
  EXPECT_THROW(RenderScene(StaticMap({}, {}, Polyline2()), SceneConfig{}), std::invalid_argument);
}

TEST(RenderScene, GeneratesBuildingsAndTreesOffTheRoadWhenTheMapHasNone) {
  std::vector<MapArea> areas = {{"lane", MapAreaKind::kLane, testing::RectW(-150, 150, -3.6, 3.6), 0.0}};
  const StaticMap map(areas, {}, Polyline2());
  SceneConfig config;
  config.seed = 5;
  const RenderScene scene(map, config);
  size_t buildings = 0, trees = 0;
  for (const ClassLayer& l : scene.static_layers()) {
    for (const Part& p : l.parts) {
      if (l.cls == Occ3dClass::kManmade) ++buildings;
      if (l.cls == Occ3dClass::kVegetation) ++trees;
      if (l.cls != Occ3dClass::kManmade && l.cls != Occ3dClass::kVegetation) continue;
      for (const Vec2& v : p.bottom) {
        EXPECT_FALSE(map.IsDrivable(v + scene.origin_W())) << Occ3dClassName(l.cls) << " on the road";
        const Vec2 v_W = v + scene.origin_W();
        if (std::abs(v_W.x() - testing::kEgoX) > 150.0) continue;  // beyond the road's ends
        EXPECT_GT(std::abs(v_W.y() - testing::kEgoY), 3.6 + config.tree_clearance_m - 0.01) << Occ3dClassName(l.cls);
      }
    }
  }
  EXPECT_GT(buildings, 5u);
  EXPECT_GT(trees, 3u * 5u);  // 3 parts per tree
  // Deterministic from the seed; another seed places them elsewhere.
  const RenderScene again(map, config);
  EXPECT_EQ(again.static_layers().back().parts.front().bottom, scene.static_layers().back().parts.front().bottom);
  config.seed = 6;
  const RenderScene other(map, config);
  EXPECT_NE(other.static_layers().back().parts.front().bottom, scene.static_layers().back().parts.front().bottom);
  // A map with its own buildings and vegetation gets none generated.
  const RenderScene street(testing::TestStreet(), SceneConfig{});
  for (const ClassLayer& l : street.static_layers()) {
    if (l.cls == Occ3dClass::kVegetation) {
      EXPECT_EQ(l.parts.size(), 1u);
    }
  }
}

TEST(RenderScene, UpdateTouchesOnlyWhatMoved) {
  const StaticMap map = testing::TestStreet();
  RenderScene scene(map, SceneConfig{});
  WorldState s = testing::TestState();
  auto st = scene.Update(s);
  EXPECT_EQ(st.added, 6);
  EXPECT_EQ(st.moved + st.unchanged + st.removed, 0);
  ASSERT_EQ(scene.instances().size(), 8u);
  const Rgb car1_colour = scene.instances()[3].color;
  EXPECT_EQ(scene.instances()[3].id, "car_1");
  st = scene.Update(s);
  EXPECT_EQ(st.unchanged, 6);
  EXPECT_EQ(st.added + st.moved + st.removed, 0);
  s.agents[1].box_W.center.x() += 0.5;  // car_1 drives on
  s.agents.pop_back();                  // moto_1 leaves
  st = scene.Update(s);
  EXPECT_EQ(st.moved, 1);
  EXPECT_EQ(st.unchanged, 4);
  EXPECT_EQ(st.removed, 1);
  EXPECT_EQ(scene.instances()[3].color, car1_colour) << "colour must persist while the agent lives";
  EXPECT_NEAR(scene.instances()[3].box_S.center.x() + scene.origin_W().x(), testing::kEgoX + 12.8, 1e-9);
  // Colours come from the seed.
  EXPECT_EQ(InstanceColor(7, "car_1", Occ3dClass::kCar), InstanceColor(7, "car_1", Occ3dClass::kCar));
  int differ = 0;
  for (int i = 0; i < 20; ++i) differ += InstanceColor(i, "car_1", Occ3dClass::kCar) != InstanceColor(i + 100, "car_1", Occ3dClass::kCar);
  EXPECT_GT(differ, 10);
}

TEST(RenderScene, TrafficLightBesideTheRoadShowsItsState) {
  const StaticMap map = testing::TestStreet();
  RenderScene scene(map, SceneConfig{});
  WorldState s = testing::TestState();
  s.agents.clear();
  s.signals.push_back({"J1", 'r', 30.0});
  scene.Update(s);
  ASSERT_EQ(scene.instances().size(), 3u);
  const Instance& tl = scene.instances()[2];
  EXPECT_EQ(tl.id, "tls:J1");
  EXPECT_EQ(tl.cls, Occ3dClass::kManmade);
  EXPECT_EQ(tl.color, (Rgb{235, 30, 25}));
  const Vec2 c = Vec2(tl.box_S.center.x(), tl.box_S.center.y()) + scene.origin_W();
  EXPECT_NEAR(c.x(), testing::kEgoX + 30.0, 1e-6);
  EXPECT_FALSE(map.IsDrivable(c)) << "the pole stands off the road";
  EXPECT_LT(c.y(), testing::kEgoY - 3.6);  // right of the ego's lane, on the sidewalk
  EXPECT_GT(c.y(), testing::kEgoY - 6.8);
  s.signals[0].state = 'G';
  const auto st = scene.Update(s);
  EXPECT_EQ(st.unchanged, 1);
  EXPECT_EQ(scene.instances()[2].color, (Rgb{40, 220, 60}));
}

}  // namespace
}  // namespace occloop
