// A contact sheet for a person to look at: the six camera views around a
// bird's-eye view of the ground-truth occupancy in the Occ3D palette.
//
// Layout (3 columns): FRONT_LEFT FRONT FRONT_RIGHT / BEV (centre, spanning) /
// BACK_LEFT BACK BACK_RIGHT. The BEV shows the highest occupied voxel of each
// column, darkened outside mask_camera when a mask is given; ego at the centre
// facing up.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/occupancy.h"
#include "render/rasteriser.h"

namespace occloop {

/// RGB image, row-major, top row first.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
};

/// The BEV of a grid, one pixel per `pixels_per_voxel`^2 block.
RgbImage OccupancyBev(const OccupancyGrid& grid, const std::vector<uint8_t>* mask_camera, int pixels_per_voxel = 2);

/// @throws std::invalid_argument unless `views` holds the six nuScenes cameras.
RgbImage ContactSheet(const std::vector<CameraImages>& views, const OccupancyGrid& grid,
                      const std::vector<uint8_t>* mask_camera);

/// Writes a PNG. @throws std::runtime_error on failure.
void WritePng(const std::string& path, const RgbImage& image);

}  // namespace occloop
