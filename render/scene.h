// The render scene, built on the CPU without OpenGL (MuJoCo's "abstract
// scene, then GL"): triangle meshes per Occ3D class for what does not move
// (built once per StaticMap) and instances of shared low-poly meshes for what
// does (agents, props, traffic lights).
//
// Every mesh is made of Parts: a bottom ring at z0 and a top ring at z1 with
// corresponding vertices (a box, a tapered cabin, a cone, an extruded
// building). The rasteriser draws the meshes; the voxeliser fills the voxels
// the same Parts overlap, so images and ground truth agree.
//
// Frames: the scene frame S is the world frame W translated by origin_W
// (p_S = p_W - origin_W, z kept) so float32 vertices keep millimetre
// precision far from the SUMO network origin. Ground is z = 0.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/occ3d.h"
#include "core/static_map.h"
#include "core/world_state.h"

namespace occloop {

using Rgb = std::array<uint8_t, 3>;

/// One vertex. color[3] == 255 marks a vertex whose RGB is replaced by the
/// instance colour (car paint); 0 keeps its own colour.
struct MeshVertex {
  float position[3];
  float normal[3];
  uint8_t color[4];
};

/// An indexed triangle list (counter-clockwise seen from outside), flat-shaded.
struct Mesh {
  std::vector<MeshVertex> vertices;
  std::vector<uint32_t> indices;
  Vec3 bounds_min = Vec3::Zero();  ///< axis-aligned bounds of the vertices
  Vec3 bounds_max = Vec3::Zero();
  size_t num_triangles() const { return indices.size() / 3; }
};

/// A convex (or, when `convex` is false, prism-shaped simple) solid: the
/// polygon `bottom` at z0 and `top` at z1, vertex i of one joined to vertex i
/// of the other. Counter-clockwise rings. z0 == z1 is a flat surface.
struct Part {
  std::vector<Vec2> bottom;
  std::vector<Vec2> top;
  double z0 = 0.0;
  double z1 = 0.0;
  bool convex = true;  ///< false only for prisms (top == bottom), e.g. buildings
  Rgb color{128, 128, 128};
  bool tinted = false;  ///< takes the instance colour (the bottom cap is drawn when z0 > 0)
};

/// Appends the part's faces to the mesh (flat normals, caps triangulated).
void AppendPart(const Part& part, Mesh* mesh);
/// Builds a mesh from parts.
Mesh MeshFromParts(const std::vector<Part>& parts);

/// Triangulates a simple polygon (either orientation) by ear clipping.
/// Returns index triples into `polygon`; empty for fewer than 3 usable points.
std::vector<std::array<int, 3>> TriangulatePolygon(const std::vector<Vec2>& polygon);

/// Geometry of one class that does not move.
struct ClassLayer {
  Occ3dClass cls = Occ3dClass::kManmade;
  std::vector<Part> parts;  ///< scene frame
  Mesh mesh;                ///< scene frame
};

/// A shared mesh for one kind of object, in its unit frame U: x in
/// [-0.5, 0.5] along the heading, y in [-0.5, 0.5] to the left, z in [0, 1]
/// up; an instance maps it onto its box (scale length, width, height).
struct InstanceTemplate {
  std::string name;  ///< "car", "traffic_light", ...
  Occ3dClass cls = Occ3dClass::kCar;
  std::vector<Part> parts;  ///< unit frame
  Mesh mesh;                ///< unit frame
};

/// An object placed in the scene: a template on a box.
struct Instance {
  std::string id;           ///< agent id, "prop:<id>", "tls:<id>"
  Occ3dClass cls = Occ3dClass::kCar;
  const InstanceTemplate* templ = nullptr;  ///< owned by the RenderScene
  Box box_S;                ///< scene frame; box centre, size
  Rgb color{200, 200, 200};
  /// Unit frame to scene frame (scale by box size, then yaw, then translate).
  Eigen::Matrix4f M_SU() const;
  /// The template's parts mapped into the scene frame.
  std::vector<Part> PartsInScene() const;
};

/// Scene configuration.
struct SceneConfig {
  uint64_t seed = 0;                 ///< per-instance colours, building tints, pole placement
  double default_building_height_m = 9.0;   ///< for building polygons with height 0
  double default_vegetation_height_m = 1.4; ///< hedges, for vegetation polygons with height 0
  double sidewalk_height_m = 0.12;   ///< sidewalk slab (kerb) height
  double terrain_margin_m = 150.0;   ///< terrain ground plane extends this far beyond the map
  double pole_spacing_m = 30.0;      ///< street lamps along sidewalks, 0 = none
  /// When the map has no building polygon: blocks of buildings on a grid of
  /// this pitch wherever a footprint keeps building_clearance_m from the
  /// drivable area and from sidewalks (0 = none).
  double generated_building_pitch_m = 28.0;
  double building_clearance_m = 6.0;
  /// When the map has no vegetation polygon: trees on a jittered grid of this
  /// pitch, at least tree_clearance_m from drivable area, sidewalks and buildings (0 = none).
  double generated_tree_pitch_m = 14.0;
  double tree_clearance_m = 3.0;
};

/// The whole render scene: static layers built once, instances updated per
/// frame. Move-only (instances point at templates it owns).
class RenderScene {
 public:
  /// Builds the static layers from the map (lane markings, crossings,
  /// kerbs, terrain, buildings, vegetation, poles; buildings and trees
  /// generated where the map has none, see SceneConfig) and the props. The map
  /// must outlive the scene (traffic lights are placed beside the drivable
  /// area it describes).
  /// @throws std::invalid_argument if the map has no area at all.
  RenderScene(const StaticMap& map, const SceneConfig& config = {});
  RenderScene(RenderScene&&) = default;
  RenderScene& operator=(RenderScene&&) = default;
  RenderScene(const RenderScene&) = delete;
  RenderScene& operator=(const RenderScene&) = delete;

  struct UpdateStats {
    int added = 0;      ///< new instances (template and colour chosen)
    int moved = 0;      ///< instances whose box changed
    int unchanged = 0;  ///< instances left untouched
    int removed = 0;
  };
  /// Brings the dynamic instances to the state: adds agents that appeared,
  /// moves those whose box changed, drops those that left, sets traffic
  /// light colours. Static layers and props are never touched.
  UpdateStats Update(const WorldState& state);

  const std::vector<ClassLayer>& static_layers() const { return static_layers_; }
  /// Props first (in map order), then agents and traffic lights sorted by id.
  const std::vector<Instance>& instances() const { return instances_; }
  const std::vector<std::unique_ptr<InstanceTemplate>>& templates() const { return templates_; }
  const Vec2& origin_W() const { return origin_W_; }
  /// The ego pose of the last Update, in the scene frame.
  const Pose2& X_SE() const { return X_SE_; }
  /// Unique across the process for each static geometry (a new scene gets a
  /// new number); lets a rasteriser keep its uploaded buffers.
  uint64_t static_version() const { return static_version_; }
  const SceneConfig& config() const { return config_; }

  /// The template used for a class (cars, trucks, ... and "traffic_light").
  const InstanceTemplate& TemplateFor(Occ3dClass cls) const;

 private:
  void BuildTemplates();
  void BuildStatic(const StaticMap& map);
  void GenerateFiller(const StaticMap& map, double x0, double y0, double x1, double y1,
                      std::map<Occ3dClass, std::vector<Part>>* parts) const;
  Instance MakeInstance(const std::string& id, Occ3dClass cls, const Box& box_W) const;

  SceneConfig config_;
  Vec2 origin_W_ = Vec2::Zero();
  std::vector<ClassLayer> static_layers_;
  std::vector<std::unique_ptr<InstanceTemplate>> templates_;
  std::map<Occ3dClass, const InstanceTemplate*> template_by_class_;
  const InstanceTemplate* traffic_light_ = nullptr;
  std::vector<Instance> instances_;
  size_t num_props_ = 0;
  Pose2 X_SE_;
  uint64_t static_version_ = 0;
  std::vector<Polyline2> route_;  ///< route in scene frame (traffic light placement), 0 or 1 entries
  const StaticMap* map_ = nullptr;  ///< for IsDrivable (traffic light placement)
};

/// A deterministic colour for an instance id under a seed (car paints).
Rgb InstanceColor(uint64_t seed, const std::string& id, Occ3dClass cls);

}  // namespace occloop
