// video.mp4 of one run (docs/architecture.md "Outputs"): one frame per decision (2 fps,
// real time), the six camera views as a mosaic (front-left, front, front-right
// over back-left, back, back-right) above two bird's-eye views of occupancy:
// what the gate was given (the model's prediction or the oracle's grid at t)
// and the voxelised ground truth, each column coloured by its highest
// occupied voxel's class (Occ3D palette), the ego as a white box, and on both
// the trajectories of the decision (VideoOverlay): the proposed candidate
// (orange), the driven choice (green) and the path driven so far (cyan).
// Beside them the time and the gate's status, word-wrapped to fit.
// OpenCV VideoWriter with the FFmpeg backend, H.264 ("avc1", Debian's
// libx264) in .mp4, which browsers play.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/occupancy.h"
#include "render/rasteriser.h"

namespace occloop {

/// What is drawn over the bird's-eye views, in the ego frame of the frame
/// (x forward, y left, metres).
struct VideoOverlay {
  std::vector<Vec2> candidate_E;  ///< the planner's or model's proposal
  std::vector<Vec2> chosen_E;     ///< what the gate let through (or the fallback, or the stop)
  std::vector<Vec2> driven_E;     ///< the ego's path so far
};

class EpisodeVideo {
 public:
  static constexpr double kFps = 2.0;
  /// @param path  the .mp4 to write (replaced on Close; written to path.tmp.mp4 first).
  /// @param camera_width, camera_height  the size of each view given to AddFrame.
  /// @throws std::runtime_error when OpenCV cannot open an H.264 writer.
  EpisodeVideo(const std::string& path, int camera_width, int camera_height);
  ~EpisodeVideo();
  EpisodeVideo(const EpisodeVideo&) = delete;
  EpisodeVideo& operator=(const EpisodeVideo&) = delete;

  /// @param perceived  null when the gate had no occupancy (drawn as "none").
  /// @throws std::invalid_argument when the views are not six of the size given at construction.
  void AddFrame(const std::vector<CameraImages>& views, const OccupancyGrid* perceived, const OccupancyGrid& ground_truth,
                double t_s, const std::string& caption, const VideoOverlay& overlay = {});
  /// Finishes the file and moves it to `path`. Idempotent.
  void Close();
  int frames() const { return frames_; }
  int width() const;
  int height() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int frames_ = 0;
};

/// The BEV image of a grid (nx x ny pixels, x forward = up, y left = left),
/// RGB row-major: each column's highest occupied voxel's class colour, free
/// columns dark grey. For the video and tests.
std::vector<uint8_t> BevImage(const OccupancyGrid& grid);

/// `text` split at spaces into lines no wider than `width_px` when drawn with
/// OpenCV's Hershey simplex font at `scale` (a word wider than a line is cut).
std::vector<std::string> WrapText(const std::string& text, double scale, int width_px);

}  // namespace occloop
