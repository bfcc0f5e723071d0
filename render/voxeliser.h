// Ground-truth Occ3D occupancy from the render scene's Parts, with the
// camera and lidar visibility masks (Occ3D-nuScenes definitions).
//
// Grid: core/occ3d.h Occ3dGrid(), ego-centred at the scene's ego pose
// (RenderScene::X_SE()), [x][y][z] C order, uint8, 17 = free.
//
// Labelling: a voxel takes the class of a Part that overlaps it (boxes,
// tapered cabins, extruded buildings; conservative: any overlap counts).
// Ground classes (driveable_surface, sidewalk, other_flat, terrain) are
// surfaces: they fill the voxel layer their surface lies in. When several
// classes overlap a voxel the higher-ranked wins: moving agents > props
// (barrier, cone, others) > manmade > vegetation > sidewalk (its kerb face
// lies on its edge) > driveable_surface > other_flat > terrain.
//
// mask_camera (Occ3D's definition): for every camera and every occupied voxel
// on a solid's surface whose centre projects into the image, a ray from the
// camera centre to the voxel centre marks the voxels it traverses up to and
// including the first occupied one; everything else is unobserved. A voxel
// whose six face neighbours are all occupied (inside the grid) is buried: a
// ray to it enters it through one of them and stops there, so none is cast
// to it. (Occ3D casts to every occupied voxel; the rays to buried ones only
// add marks at grazing directions between the surface rays': 0.37 % of the
// observed voxels of 24 exported keyframes, for half the ray-casting time;
// docs/metrics.md "mask_camera".)
// A camera's centre is fixed in the ego-centred grid, so the voxels its ray
// to a given voxel traverses never change: the first mask that targets a
// voxel traces its rays and keeps their steps for the rest of the process
// (kept per process, for the last rig and grid used; at most about 30 MB),
// and later masks walk the stored steps.
// mask_lidar: the same for the rays of a simulated 32-beam roof lidar
// (core/camera_rig.h LidarTopInEgo()); a beam that leaves the grid through its
// top without hitting anything returned nothing and marks nothing.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/camera_rig.h"
#include "core/occupancy.h"
#include "render/scene.h"

namespace occloop {

struct VoxeliserConfig {
  int lidar_beams = 32;
  double lidar_elevation_min_deg = -30.67;  ///< Velodyne HDL-32E, as nuScenes' LIDAR_TOP
  double lidar_elevation_max_deg = 10.67;
  int lidar_azimuth_steps = 1080;           ///< 1/3 degree
  int threads = 2;                          ///< worker threads for the ray casts
};

struct Occ3dLabels {
  OccupancyGrid semantics;            ///< class ids, 17 = free
  std::vector<uint8_t> mask_camera;   ///< 0/1 per voxel, same layout
  std::vector<uint8_t> mask_lidar;    ///< 0/1 per voxel
};

/// The unit direction of the simulated lidar's beam `beam` (0 = lowest) at
/// azimuth step `azimuth_step` (0 = straight ahead, counter-clockwise), in the
/// lidar's frame (core/camera_rig.h LidarTopInEgo()).
Vec3 LidarBeamDirection(const VoxeliserConfig& config, int azimuth_step, int beam);

/// Rank of a class when several overlap a voxel (higher wins; free is 0).
int Occ3dVoxelRank(Occ3dClass cls);

class Voxeliser {
 public:
  /// @throws std::invalid_argument on a non-positive beam, azimuth or thread count.
  explicit Voxeliser(const VoxeliserConfig& config = {});

  /// Semantic occupancy at the scene's ego pose (t_s = 0; set it yourself).
  OccupancyGrid Voxelise(const RenderScene& scene) const;
  /// Camera visibility on a labelled grid.
  std::vector<uint8_t> CameraMask(const OccupancyGrid& grid, const CameraRig& rig) const;
  /// Lidar visibility on a labelled grid.
  std::vector<uint8_t> LidarMask(const OccupancyGrid& grid) const;
  /// All three, the two masks cast in parallel.
  Occ3dLabels Compute(const RenderScene& scene, const CameraRig& rig) const;
  /// The same into `out`, reusing its buffers: fresh 640 kB arrays cost more
  /// in page faults than the voxelisation itself.
  void Compute(const RenderScene& scene, const CameraRig& rig, Occ3dLabels* out) const;
  /// Semantics and mask_camera only (mask_lidar left empty): what the closed
  /// loop's online scores read; the lidar's 34,560 rays were half the cost.
  void ComputeWithCameraMask(const RenderScene& scene, const CameraRig& rig, Occ3dLabels* out) const;

  const VoxeliserConfig& config() const { return config_; }

 private:
  void VoxeliseInto(const RenderScene& scene, OccupancyGrid* grid) const;

  VoxeliserConfig config_;
  // Scratch buffers reused across calls (rank per voxel, per-thread masks);
  // calls on one Voxeliser are serialised by the mutex.
  struct Scratch;
  std::shared_ptr<Scratch> scratch_;
};

}  // namespace occloop
