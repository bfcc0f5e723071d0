#include "core/occ3d.h"

#include <algorithm>
#include <array>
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
  const double fk = std::floor((z - z_min_m) / dz_m());
  if (fi < 0 || fj < 0 || fk < 0 || fi >= nx || fj >= ny || fk >= nz) return false;
  *i = static_cast<int>(fi);
  *j = static_cast<int>(fj);
  *k = static_cast<int>(fk);
  return true;
}

void OccGridSpec::VoxelCenter(int i, int j, int k, double* x, double* y, double* z) const {
  *x = x_min_m + (i + 0.5) * voxel_size_m;
  *y = y_min_m + (j + 0.5) * voxel_size_m;
  *z = z_min_m + (k + 0.5) * dz_m();
}

void OccGridSpec::Validate() const {
  if (!(voxel_size_m > 0) || !(voxel_height_m >= 0)) {
    throw std::invalid_argument("voxel_size_m must be > 0 and voxel_height_m >= 0, got " +
                                std::to_string(voxel_size_m) + " and " + std::to_string(voxel_height_m));
  }
  auto check = [&](const char* axis, double lo, double hi, int n) {
    const double edge = axis[0] == 'z' ? dz_m() : voxel_size_m;
    const double expect = (hi - lo) / edge;
    if (n <= 0 || std::abs(expect - n) > 1e-6) {
      std::ostringstream os;
      os << "grid " << axis << ": extent [" << lo << ", " << hi << "] at " << edge << " m gives "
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

namespace {
void CheckDivides(const OccGridSpec& fine, const OccGridSpec& coarse, const char* who) {
  if (coarse.nx <= 0 || coarse.ny <= 0 || coarse.nz <= 0 || fine.nx % coarse.nx || fine.ny % coarse.ny ||
      fine.nz % coarse.nz) {
    throw std::invalid_argument(std::string(who) + ": grid " + std::to_string(coarse.nx) + "x" +
                                std::to_string(coarse.ny) + "x" + std::to_string(coarse.nz) + " does not divide " +
                                std::to_string(fine.nx) + "x" + std::to_string(fine.ny) + "x" + std::to_string(fine.nz));
  }
}
}  // namespace

OccGridSpec CoarserGrid(const OccGridSpec& fine, int nx, int ny, int nz) {
  OccGridSpec g = fine;
  g.nx = nx;
  g.ny = ny;
  g.nz = nz;
  CheckDivides(fine, g, "CoarserGrid");
  if ((fine.x_max_m - fine.x_min_m) / nx != (fine.y_max_m - fine.y_min_m) / ny) {
    throw std::invalid_argument("CoarserGrid: cells must be square in x, y");
  }
  g.voxel_size_m = (fine.x_max_m - fine.x_min_m) / nx;
  g.voxel_height_m = (fine.z_max_m - fine.z_min_m) / nz;
  g.Validate();
  return g;
}

std::vector<uint8_t> PoolLabels(const std::vector<uint8_t>& labels, const OccGridSpec& fine, const OccGridSpec& coarse,
                                double min_fraction) {
  CheckDivides(fine, coarse, "PoolLabels");
  if (labels.size() != fine.num_voxels()) {
    throw std::invalid_argument("PoolLabels: " + std::to_string(labels.size()) + " labels for a grid of " +
                                std::to_string(fine.num_voxels()) + " voxels");
  }
  const int fx = fine.nx / coarse.nx, fy = fine.ny / coarse.ny, fz = fine.nz / coarse.nz;
  const int cell = fx * fy * fz;
  std::vector<uint8_t> out(coarse.num_voxels(), kFreeLabel);
  std::array<int, kNumOccupiedClasses> counts{};
  for (int I = 0; I < coarse.nx; ++I)
    for (int J = 0; J < coarse.ny; ++J)
      for (int K = 0; K < coarse.nz; ++K) {
        counts.fill(0);
        int occupied = 0;
        for (int i = I * fx; i < (I + 1) * fx; ++i)
          for (int j = J * fy; j < (J + 1) * fy; ++j)
            for (int k = K * fz; k < (K + 1) * fz; ++k) {
              const uint8_t l = labels[fine.Index(i, j, k)];
              if (l < kNumOccupiedClasses) {
                ++counts[l];
                ++occupied;
              }
            }
        if (occupied == 0 || occupied < min_fraction * cell) continue;
        int best = 0;
        for (int c = 1; c < kNumOccupiedClasses; ++c)
          if (counts[c] > counts[best]) best = c;
        out[coarse.Index(I, J, K)] = static_cast<uint8_t>(best);
      }
  return out;
}

std::vector<uint8_t> UnpoolLabels(const std::vector<uint8_t>& coarse_labels, const OccGridSpec& coarse,
                                  const OccGridSpec& fine) {
  CheckDivides(fine, coarse, "UnpoolLabels");
  if (coarse_labels.size() != coarse.num_voxels()) {
    throw std::invalid_argument("UnpoolLabels: " + std::to_string(coarse_labels.size()) + " labels for a grid of " +
                                std::to_string(coarse.num_voxels()) + " cells");
  }
  const int fx = fine.nx / coarse.nx, fy = fine.ny / coarse.ny, fz = fine.nz / coarse.nz;
  std::vector<uint8_t> out(fine.num_voxels());
  std::vector<uint8_t> column(fine.nz);
  for (int I = 0; I < coarse.nx; ++I)
    for (int J = 0; J < coarse.ny; ++J) {
      const uint8_t* row = coarse_labels.data() + coarse.Index(I, J, 0);
      for (int k = 0; k < fine.nz; ++k) column[k] = row[k / fz];
      for (int i = I * fx; i < (I + 1) * fx; ++i)
        for (int j = J * fy; j < (J + 1) * fy; ++j)
          std::copy(column.begin(), column.end(), out.begin() + static_cast<std::ptrdiff_t>(fine.Index(i, j, 0)));
    }
  return out;
}

}  // namespace occloop
