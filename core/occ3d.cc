#include "core/occ3d.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace occloop {
namespace {
constexpr std::array<std::string_view, kNumOcc3dClasses> kNames = {
    "others", "barrier", "bicycle", "bus", "car", "construction_vehicle",
    "motorcycle", "pedestrian", "traffic_cone", "trailer", "truck", "driveable_surface",
    "other_flat", "sidewalk", "terrain", "manmade", "vegetation", "free"};
// Occ3D's own visualisation colours.
constexpr std::array<std::array<uint8_t, 3>, kNumOcc3dClasses> kColors = {{
    {0, 0, 0},       {255, 120, 50},  {255, 192, 203}, {255, 255, 0},   {0, 150, 245},
    {0, 255, 255},   {200, 180, 0},   {255, 0, 0},     {255, 240, 150}, {135, 60, 0},
    {160, 32, 240},  {255, 0, 255},   {139, 137, 137}, {75, 0, 75},     {150, 240, 80},
    {230, 230, 250}, {0, 175, 0},     {255, 255, 255},
}};
}  // namespace

std::string_view Occ3dClassName(Occ3dClass c) { return kNames.at(static_cast<size_t>(c)); }

std::optional<Occ3dClass> Occ3dClassFromName(std::string_view name) {
  for (size_t i = 0; i < kNames.size(); ++i) {
    if (kNames[i] == name) return static_cast<Occ3dClass>(i);
  }
  return std::nullopt;
}

std::array<uint8_t, 3> Occ3dColor(Occ3dClass c) { return kColors.at(static_cast<size_t>(c)); }

bool IsDynamicClass(Occ3dClass c) {
  switch (c) {
    case Occ3dClass::kBicycle: case Occ3dClass::kBus: case Occ3dClass::kCar:
    case Occ3dClass::kConstructionVehicle: case Occ3dClass::kMotorcycle:
    case Occ3dClass::kPedestrian: case Occ3dClass::kTrailer: case Occ3dClass::kTruck:
      return true;
    default:
      return false;
  }
}

bool IsVehicleClass(Occ3dClass c) { return IsDynamicClass(c); }

bool OccGridSpec::VoxelOf(double x, double y, double z, int* i, int* j, int* k) const {
  const double fi = std::floor((x - x_min_m) / voxel_size_m);
  const double fj = std::floor((y - y_min_m) / voxel_size_m);
  const double fk = std::floor((z - z_min_m) / voxel_size_m);
  if (fi < 0 || fj < 0 || fk < 0 || fi >= nx || fj >= ny || fk >= nz) return false;
  *i = static_cast<int>(fi);
  *j = static_cast<int>(fj);
  *k = static_cast<int>(fk);
  return true;
}

void OccGridSpec::VoxelCenter(int i, int j, int k, double* x, double* y, double* z) const {
  *x = x_min_m + (i + 0.5) * voxel_size_m;
  *y = y_min_m + (j + 0.5) * voxel_size_m;
  *z = z_min_m + (k + 0.5) * voxel_size_m;
}

void OccGridSpec::Validate() const {
  auto check = [&](const char* axis, double lo, double hi, int n) {
    if (!(voxel_size_m > 0)) {
      throw std::invalid_argument("voxel_size_m must be > 0, got " + std::to_string(voxel_size_m));
    }
    const double expect = (hi - lo) / voxel_size_m;
    if (n <= 0 || std::abs(expect - n) > 1e-6) {
      std::ostringstream os;
      os << "grid " << axis << ": extent [" << lo << ", " << hi << "] at " << voxel_size_m << " m gives "
         << expect << " voxels, but n" << axis << " = " << n;
      throw std::invalid_argument(os.str());
    }
  };
  check("x", x_min_m, x_max_m, nx);
  check("y", y_min_m, y_max_m, ny);
  check("z", z_min_m, z_max_m, nz);
}

const OccGridSpec& Occ3dGrid() {
  static const OccGridSpec spec;
  return spec;
}

}  // namespace occloop
