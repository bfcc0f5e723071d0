#include "runner/video.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/box.h"
#include "core/occ3d.h"

namespace occloop {

namespace {
constexpr int kCellWidth = 320;
constexpr int kBevScale = 2;
constexpr int kLabelBand = 24;

int Even(int x) { return x + (x & 1); }
}  // namespace

std::vector<uint8_t> BevImage(const OccupancyGrid& grid) {
  const OccGridSpec& s = grid.spec;
  std::vector<uint8_t> rgb(static_cast<size_t>(s.nx) * s.ny * 3, 40);
  for (int i = 0; i < s.nx; ++i) {
    for (int j = 0; j < s.ny; ++j) {
      for (int k = s.nz - 1; k >= 0; --k) {
        const uint8_t label = grid.labels[s.Index(i, j, k)];
        if (label == kFreeLabel) continue;
        const auto c = Occ3dColor(static_cast<Occ3dClass>(label));
        const int row = s.nx - 1 - i, col = s.ny - 1 - j;
        uint8_t* px = &rgb[(static_cast<size_t>(row) * s.ny + col) * 3];
        px[0] = c[0];
        px[1] = c[1];
        px[2] = c[2];
        break;
      }
    }
  }
  return rgb;
}

struct EpisodeVideo::Impl {
  std::string path, tmp_path;
  int cam_w = 0, cam_h = 0, cell_h = 0, width = 0, height = 0, bev = 0;
  cv::VideoWriter writer;
  cv::Mat frame;
};

EpisodeVideo::EpisodeVideo(const std::string& path, int camera_width, int camera_height) : impl_(std::make_unique<Impl>()) {
  if (camera_width <= 0 || camera_height <= 0) {
    throw std::invalid_argument("EpisodeVideo: camera size must be positive, got " + std::to_string(camera_width) + "x" +
                                std::to_string(camera_height));
  }
  Impl& m = *impl_;
  m.path = path;
  m.tmp_path = path + ".tmp.mp4";
  m.cam_w = camera_width;
  m.cam_h = camera_height;
  m.cell_h = Even(std::max(2, static_cast<int>(std::lround(static_cast<double>(kCellWidth) * camera_height / camera_width))));
  m.bev = Occ3dGrid().nx * kBevScale;
  m.width = 3 * kCellWidth;
  m.height = 2 * m.cell_h + kLabelBand + m.bev;
  m.frame = cv::Mat(m.height, m.width, CV_8UC3, cv::Scalar(0, 0, 0));
  m.writer.open(m.tmp_path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), kFps, cv::Size(m.width, m.height));
  if (!m.writer.isOpened()) throw std::runtime_error("EpisodeVideo: OpenCV cannot open an mp4v writer for " + m.tmp_path);
}

EpisodeVideo::~EpisodeVideo() {
  try {
    Close();
  } catch (...) {
  }
}

int EpisodeVideo::width() const { return impl_->width; }
int EpisodeVideo::height() const { return impl_->height; }

void EpisodeVideo::AddFrame(const std::vector<CameraImages>& views, const OccupancyGrid* perceived,
                            const OccupancyGrid& ground_truth, double t_s, const std::string& caption) {
  Impl& m = *impl_;
  if (!m.writer.isOpened()) throw std::logic_error("EpisodeVideo::AddFrame after Close");
  if (views.size() != 6) throw std::invalid_argument("EpisodeVideo: expected 6 views, got " + std::to_string(views.size()));
  m.frame.setTo(cv::Scalar(0, 0, 0));
  // Rig order: FRONT, FRONT_RIGHT, BACK_RIGHT, BACK, BACK_LEFT, FRONT_LEFT.
  const int layout[6] = {5, 0, 1, 4, 3, 2};
  for (int cell = 0; cell < 6; ++cell) {
    const CameraImages& v = views[static_cast<size_t>(layout[cell])];
    if (v.width != m.cam_w || v.height != m.cam_h || v.rgb.size() != static_cast<size_t>(v.width) * v.height * 3) {
      throw std::invalid_argument("EpisodeVideo: view " + v.camera_name + " is " + std::to_string(v.width) + "x" +
                                  std::to_string(v.height) + ", expected " + std::to_string(m.cam_w) + "x" + std::to_string(m.cam_h));
    }
    const cv::Mat rgb(v.height, v.width, CV_8UC3, const_cast<uint8_t*>(v.rgb.data()));
    cv::Mat bgr, scaled;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    cv::resize(bgr, scaled, cv::Size(kCellWidth, m.cell_h), 0, 0, cv::INTER_AREA);
    scaled.copyTo(m.frame(cv::Rect((cell % 3) * kCellWidth, (cell / 3) * m.cell_h, kCellWidth, m.cell_h)));
  }
  const int band_y = 2 * m.cell_h;
  const int bev_y = band_y + kLabelBand;
  auto draw_bev = [&](const OccupancyGrid* grid, int x0, const char* title) {
    cv::putText(m.frame, title, cv::Point(x0 + 4, band_y + 17), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
    const cv::Rect roi(x0, bev_y, m.bev, m.bev);
    if (grid == nullptr) {
      m.frame(roi).setTo(cv::Scalar(30, 30, 30));
      cv::putText(m.frame, "no occupancy", cv::Point(x0 + m.bev / 2 - 55, bev_y + m.bev / 2), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                  cv::Scalar(200, 200, 200), 1, cv::LINE_AA);
      return;
    }
    std::vector<uint8_t> rgb = BevImage(*grid);
    const cv::Mat img(grid->spec.nx, grid->spec.ny, CV_8UC3, rgb.data());
    cv::Mat bgr, scaled;
    cv::cvtColor(img, bgr, cv::COLOR_RGB2BGR);
    cv::resize(bgr, scaled, cv::Size(m.bev, m.bev), 0, 0, cv::INTER_NEAREST);
    scaled.copyTo(m.frame(roi));
    // The ego box (rear axle at the grid centre), in pixels.
    const double px_per_m = m.bev / (grid->spec.x_max_m - grid->spec.x_min_m);
    const Box ego = EgoBox(Pose2());
    std::vector<cv::Point> poly;
    for (const Vec2& c : ego.Corners2()) {
      poly.emplace_back(x0 + static_cast<int>(std::lround(m.bev / 2.0 - c.y() * px_per_m)),
                        bev_y + static_cast<int>(std::lround(m.bev / 2.0 - c.x() * px_per_m)));
    }
    cv::polylines(m.frame, poly, true, cv::Scalar(255, 255, 255), 1);
  };
  draw_bev(perceived, 0, "perceived / predicted");
  draw_bev(&ground_truth, m.bev, "ground truth");
  char t_text[64];
  std::snprintf(t_text, sizeof(t_text), "t = %.1f s", t_s);
  const int text_x = 2 * m.bev + 8;
  cv::putText(m.frame, t_text, cv::Point(text_x, bev_y + 24), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(255, 255, 255), 1,
              cv::LINE_AA);
  // The caption wrapped at ~22 characters per line.
  int y = bev_y + 52;
  for (size_t start = 0; start < caption.size() && y < m.height - 8; start += 22, y += 20) {
    cv::putText(m.frame, caption.substr(start, 22), cv::Point(text_x, y), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(220, 220, 220), 1, cv::LINE_AA);
  }
  m.writer.write(m.frame);
  ++frames_;
}

void EpisodeVideo::Close() {
  Impl& m = *impl_;
  if (!m.writer.isOpened()) return;
  m.writer.release();
  std::error_code ec;
  std::filesystem::rename(m.tmp_path, m.path, ec);
  if (ec) throw std::runtime_error("EpisodeVideo: cannot rename " + m.tmp_path + " to " + m.path + ": " + ec.message());
}

}  // namespace occloop
