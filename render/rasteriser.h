// The OSMesa rasteriser: renders the cameras of a rig from a RenderScene.
// All OpenGL/OSMesa code lives in render/rasteriser_osmesa.cc.
//
// One OSMesa context per process (llvmpipe, OpenGL 3.3 core), created by the
// first Rasteriser and shared by all; rendering is serialised by a mutex, so
// any thread may call Render. One pass per camera writes three pixel-aligned
// attachments (no multisampling): lit RGB, metric depth and the class id.
//
// Images are row-major, top row first, pixel (u, v) centred at the OpenCV
// pixel coordinate (u, v) of the camera's intrinsics.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/camera_rig.h"
#include "core/geometry.h"
#include "render/scene.h"

namespace occloop {

struct CameraImages {
  std::string camera_name;
  PinholeIntrinsics intrinsics;
  Isometry3 X_EC = Isometry3::Identity();
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;       ///< height*width*3, RGB
  std::vector<float> depth_m;     ///< height*width, z in the camera frame (m); 0 where nothing was hit (sky)
  std::vector<uint8_t> semantic;  ///< height*width, Occ3D class id; 17 (free) where nothing was hit
  int drawn_objects = 0;          ///< static chunks + instances drawn after frustum culling
  int culled_objects = 0;         ///< ... and culled
};

struct RasteriserConfig {
  double near_m = 0.2;    ///< near clip plane (camera z)
  double far_m = 250.0;   ///< far clip plane (camera z)
  Vec3 sun_dir_W{-0.45, -0.55, 0.70};  ///< towards the sun (world frame; normalised on use)
  double ambient = 0.42;  ///< ambient light, diffuse = 1 - ambient
  double static_tile_m = 40.0;  ///< static geometry is cut into tiles this size for frustum culling
  /// Draw and read back the RGB attachment only (CameraImages::depth_m and
  /// ::semantic stay empty): what a camera-only model needs.
  bool rgb_only = false;
};

class Rasteriser {
 public:
  /// @throws std::runtime_error if OSMesa cannot create its OpenGL 3.3 core context.
  explicit Rasteriser(const RasteriserConfig& config = {});
  ~Rasteriser();
  Rasteriser(const Rasteriser&) = delete;
  Rasteriser& operator=(const Rasteriser&) = delete;

  /// Renders each camera of the rig at the scene's ego pose (scene.X_SE(),
  /// set by RenderScene::Update). Static geometry is uploaded on first use
  /// (and again only when scene.static_version() changes); instances are
  /// drawn from shared template meshes with per-instance transforms.
  /// @throws std::invalid_argument if a camera has a non-positive size.
  std::vector<CameraImages> Render(const RenderScene& scene, const CameraRig& rig);
  /// The same into `views`, reusing its buffers (no allocation once sized;
  /// fresh multi-megabyte buffers cost page faults at 1600x900).
  void Render(const RenderScene& scene, const CameraRig& rig, std::vector<CameraImages>* views);
  /// One camera at an ego pose in the scene frame.
  CameraImages RenderCamera(const RenderScene& scene, const CameraSpec& camera, const Pose2& X_SE);

  /// llvmpipe's fill rate on this machine: full-screen quads through the
  /// same shader and attachments, `repeats` frames at width x height.
  /// Returns pixels per second.
  double MeasureFillRate(int width, int height, int repeats);

  /// "OpenGL 4.5 (Core Profile) Mesa ... llvmpipe ...".
  std::string RendererInfo() const;

  class Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Writes RGB as PNG/JPEG (by extension), semantics as 8-bit PNG and depth as
/// 16-bit PNG in millimetres (0 = no surface, saturating at 65.535 m).
/// @throws std::runtime_error when the image cannot be written.
void WriteRgbImage(const std::string& path, const CameraImages& images, int jpeg_quality = 92);
void WriteSemanticPng(const std::string& path, const CameraImages& images);
void WriteDepthPngMm(const std::string& path, const CameraImages& images);

}  // namespace occloop
