// The render tests' common start: the test street of fixtures/street_scene.h
// as a render scene with a world state placed.
#pragma once

#include "fixtures/street_scene.h"
#include "render/scene.h"

namespace occloop::testing {

/// The ego alone at world (kEgoX, kEgoY) heading +x: TestState() without its
/// agents.
inline WorldState EgoOnlyState() {
  WorldState s;
  s.ego.X_WE = Pose2(kEgoX, kEgoY, 0.0);
  return s;
}

/// TestStreet(wall_x) and a RenderScene of it (default SceneConfig) updated
/// once with `state`. Neither copied nor moved: the scene points into `map`.
struct StreetRenderScene {
  explicit StreetRenderScene(double wall_x = 0.0, const WorldState& state = TestState()) : map(TestStreet(wall_x)) {
    scene.Update(state);
  }
  StreetRenderScene(const StreetRenderScene&) = delete;
  StreetRenderScene& operator=(const StreetRenderScene&) = delete;

  const StaticMap map;
  RenderScene scene{map, SceneConfig{}};
};

}  // namespace occloop::testing
