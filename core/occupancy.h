// Occupancy on the Occ3D grid, ego-centred at some ego pose.
#pragma once

#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "core/occ3d.h"

namespace occloop {

struct OccupancyGrid {
  OccGridSpec spec = Occ3dGrid();
  std::vector<uint8_t> labels;   ///< spec.num_voxels() class ids, [x][y][z] C order; 17 = free
  Pose2 X_WE;                    ///< the ego pose the grid is centred on
  double t_s = 0.0;              ///< the time the grid describes

  uint8_t at(int i, int j, int k) const { return labels[spec.Index(i, j, k)]; }
  static OccupancyGrid Free(const Pose2& X_WE, double t_s);
};

/// Current occupancy plus forecasts (t, t+1 s, t+2 s, t+3 s); forecasts may be absent.
struct OccupancyForecast {
  std::vector<OccupancyGrid> grids;  ///< ascending t_s; grids[0] is the current one
};

inline OccupancyGrid OccupancyGrid::Free(const Pose2& X_WE, double t_s) {
  OccupancyGrid g;
  g.labels.assign(g.spec.num_voxels(), kFreeLabel);
  g.X_WE = X_WE;
  g.t_s = t_s;
  return g;
}

}  // namespace occloop
