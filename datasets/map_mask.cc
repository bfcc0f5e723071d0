#include "datasets/map_mask.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace occloop {

bool MapMask::IsOnMask(double x_W, double y_W) const {
  const long px = std::lround(x_W / resolution_m), py = std::lround(height - y_W / resolution_m);
  if (px < 0 || py < 0 || px >= width || py >= height) return false;
  return pixels[static_cast<size_t>(py) * width + px] == 255;
}

MapMask DrivableAreaMask(const StaticMap& map, double offset_m, const std::string& source_file, int max_side_px) {
  MapMask m;
  double max_x = 0.0, max_y = 0.0;
  std::vector<const MapArea*> drivable;
  for (const MapArea& a : map.areas()) {
    if (a.kind != MapAreaKind::kLane && a.kind != MapAreaKind::kJunction) continue;
    drivable.push_back(&a);
    for (const Vec2& p : a.polygon_W) {
      max_x = std::max(max_x, p.x() + offset_m);
      max_y = std::max(max_y, p.y() + offset_m);
    }
  }
  m.width = static_cast<int>(std::ceil(max_x / m.resolution_m)) + 1;
  m.height = static_cast<int>(std::ceil(max_y / m.resolution_m)) + 1;
  if (m.width > max_side_px || m.height > max_side_px) {
    throw InputError(source_file, "network", "the drivable area spans " + std::to_string(m.width) + " x " +
                                         std::to_string(m.height) + " pixels at 0.1 m, more than " +
                                         std::to_string(max_side_px) + " a side");
  }
  cv::Mat img = cv::Mat::zeros(m.height, m.width, CV_8UC1);
  constexpr int kShift = 4;  // sub-pixel vertices: 1/16 pixel
  for (const MapArea* a : drivable) {
    std::vector<cv::Point> pts;
    pts.reserve(a->polygon_W.size());
    for (const Vec2& p_W : a->polygon_W) {
      // Pixel centre (c, r) is the global point (c * res, (H - r) * res).
      const double x = p_W.x() + offset_m, y = p_W.y() + offset_m;
      pts.emplace_back(static_cast<int>(std::lround(x / m.resolution_m * (1 << kShift))),
                       static_cast<int>(std::lround((m.height - y / m.resolution_m) * (1 << kShift))));
    }
    const cv::Point* poly = pts.data();
    const int n = static_cast<int>(pts.size());
    cv::fillPoly(img, &poly, &n, 1, cv::Scalar(255), cv::LINE_8, kShift);
  }
  m.pixels.assign(img.data, img.data + img.total());
  return m;
}

std::string EncodeMapMaskPng(const MapMask& mask) {
  const cv::Mat img(mask.height, mask.width, CV_8UC1, const_cast<uint8_t*>(mask.pixels.data()));
  std::vector<uint8_t> buf;
  if (!cv::imencode(".png", img, buf, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
    throw std::runtime_error("PNG encoding of the map mask failed");
  }
  return std::string(buf.begin(), buf.end());
}

MapMask ReadMapMaskPng(const std::string& path) {
  const cv::Mat img = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (img.empty()) throw InputError(path, "", "not a readable PNG map mask");
  if (img.type() != CV_8UC1) throw InputError(path, "", "expected an 8-bit single-channel map mask");
  MapMask m;
  m.width = img.cols;
  m.height = img.rows;
  m.pixels.assign(img.data, img.data + img.total());
  return m;
}

}  // namespace occloop
