// The map mask of a nuScenes export, as the nuScenes devkit reads it
// (nuscenes/utils/map_mask.py, MapMask): the `filename` of a map.json row
// (category "semantic_prior"), a single-channel 8-bit PNG at 0.1 m per pixel
// whose pixel (column c, row r) is the global point (c * 0.1, (H - r) * 0.1):
// the devkit's transform px = x / 0.1, py = H - y / 0.1, rounded. 255 marks the
// drivable area (StaticMap lanes and junctions), 0 the rest.
//
// Global = SUMO world + kExportGlobalOffset_m in x and y: SUMO normalises a
// network's node coordinates to start at (0, 0), but its lanes reach below by
// up to half a road width, and the devkit's mask has no negative coordinates.
// The image spans global [0, max x] x [0, max y] of the drivable area; what
// would still lie below 0 (more than 100 m under the network's first node) is
// left out.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/static_map.h"

namespace occloop {

/// Added to SUMO's world x and y for the global frame of a `gen` export.
constexpr double kExportGlobalOffset_m = 100.0;

struct MapMask {
  double resolution_m = 0.1;
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;  ///< height * width, row-major, top row first
  /// The devkit's MapMask.is_on_mask(x, y) without dilation.
  bool IsOnMask(double x_W, double y_W) const;
};

/// Rasterises the lanes and junctions of `map` (pixel centres inside a polygon);
/// source_file (the scenario) names the input in errors.
/// @throws InputError when the drivable area exceeds max_side_px pixels a side
///   (4 km at 0.1 m; nuScenes' largest map is about 3 km).
/// Polygons are shifted by offset_m (world -> global) first.
MapMask DrivableAreaMask(const StaticMap& map, double offset_m, const std::string& source_file,
                         int max_side_px = 40000);

/// PNG bytes of the mask (deterministic: same mask, same bytes).
std::string EncodeMapMaskPng(const MapMask& mask);

/// Reads a mask PNG back (any 8-bit single-channel PNG at 0.1 m per pixel).
/// @throws InputError naming the file when it is missing or not such a PNG.
MapMask ReadMapMaskPng(const std::string& path);

}  // namespace occloop
