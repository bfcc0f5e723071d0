// The Occ3D-nuScenes class taxonomy (docs/metrics.md) and grid (docs/architecture.md).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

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
  double voxel_size_m = 0.4;     ///< voxel edge in x and y
  double voxel_height_m = 0.0;   ///< voxel edge in z; 0: voxel_size_m (cubic voxels, as Occ3D's)
  int nx = 200, ny = 200, nz = 16;

  /// The voxel edge in z (voxel_height_m, or voxel_size_m when that is 0).
  double dz_m() const { return voxel_height_m > 0 ? voxel_height_m : voxel_size_m; }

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

/// The grid of `fine`'s extent in nx x ny x nz cells (each dividing fine's
/// counts): voxel_size_m = x extent / nx, voxel_height_m = z extent / nz.
/// @throws std::invalid_argument when a count does not divide.
OccGridSpec CoarserGrid(const OccGridSpec& fine, int nx, int ny, int nz);

/// Labels on `fine` ([x][y][z] C order, 17 = free) pooled onto `coarse`
/// (CoarserGrid): a cell is occupied when more than `min_fraction` of its
/// voxels are (min_fraction 0: any of them; 0.25: at least a quarter, as
/// `labels_ceiling` of the issue on the output grid measured), with its
/// most frequent occupied class (ties: the lower id); else free. Labels
/// above 17 count as free. This is both the rule the trainer reduces 3D
/// labels to the model's grid with (min_fraction 0) and the oracle of an
/// output grid (`occloop openloop --model oracle:NXxNYxNZ`).
/// @throws std::invalid_argument on a size mismatch.
std::vector<uint8_t> PoolLabels(const std::vector<uint8_t>& labels, const OccGridSpec& fine, const OccGridSpec& coarse,
                                double min_fraction = 0.0);

/// Nearest upsampling of labels on `coarse` back to `fine` (each cell's label
/// copied to the voxels it covers). @throws std::invalid_argument on a size mismatch.
std::vector<uint8_t> UnpoolLabels(const std::vector<uint8_t>& coarse_labels, const OccGridSpec& coarse,
                                  const OccGridSpec& fine);

}  // namespace occloop
