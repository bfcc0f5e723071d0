// The Occ3D-nuScenes class taxonomy (METRICS.md) and grid (DESIGN.md).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace occloop {

enum class Occ3dClass : uint8_t {
  kOthers = 0,
  kBarrier = 1,
  kBicycle = 2,
  kBus = 3,
  kCar = 4,
  kConstructionVehicle = 5,
  kMotorcycle = 6,
  kPedestrian = 7,
  kTrafficCone = 8,
  kTrailer = 9,
  kTruck = 10,
  kDriveableSurface = 11,
  kOtherFlat = 12,
  kSidewalk = 13,
  kTerrain = 14,
  kManmade = 15,
  kVegetation = 16,
  kFree = 17,
};

constexpr int kNumOcc3dClasses = 18;     ///< including free
constexpr int kNumOccupiedClasses = 17;  ///< 0..16
constexpr uint8_t kFreeLabel = 17;

/// "car", "driveable_surface", ... as Occ3D names them.
std::string_view Occ3dClassName(Occ3dClass c);
std::optional<Occ3dClass> Occ3dClassFromName(std::string_view name);
/// The Occ3D visualisation palette (RGB).
std::array<uint8_t, 3> Occ3dColor(Occ3dClass c);

/// Agents that move: vehicles, two-wheelers, pedestrians.
bool IsDynamicClass(Occ3dClass c);
/// Classes an at-fault collision can involve (vehicle, two-wheeler, pedestrian).
bool IsVehicleClass(Occ3dClass c);

/// The Occ3D-nuScenes occupancy grid: ego-centred, [x][y][z] indexing.
struct OccGridSpec {
  double x_min_m = -40.0, x_max_m = 40.0;
  double y_min_m = -40.0, y_max_m = 40.0;
  double z_min_m = -1.0, z_max_m = 5.4;
  double voxel_size_m = 0.4;
  int nx = 200, ny = 200, nz = 16;

  size_t num_voxels() const { return static_cast<size_t>(nx) * ny * nz; }
  /// Flat index of voxel (i, j, k), numpy C order for shape (nx, ny, nz).
  size_t Index(int i, int j, int k) const { return (static_cast<size_t>(i) * ny + j) * nz + k; }
  /// Voxel containing the ego-frame point, or false when outside the grid.
  bool VoxelOf(double x_m, double y_m, double z_m, int* i, int* j, int* k) const;
  /// Centre of voxel (i, j, k) in the ego frame.
  void VoxelCenter(int i, int j, int k, double* x_m, double* y_m, double* z_m) const;
  /// @throws std::invalid_argument when sizes and extents disagree.
  void Validate() const;
};

/// The standard Occ3D-nuScenes grid, 200 x 200 x 16 at 0.4 m.
const OccGridSpec& Occ3dGrid();

}  // namespace occloop
