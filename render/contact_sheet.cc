#include "render/contact_sheet.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <map>
#include <stdexcept>

#include "core/io.h"

namespace occloop {

RgbImage OccupancyBev(const OccupancyGrid& grid, const std::vector<uint8_t>* mask, int ppv) {
  const OccGridSpec& s = grid.spec;
  RgbImage out;
  out.width = s.ny * ppv;
  out.height = s.nx * ppv;
  out.rgb.assign(static_cast<size_t>(out.width) * out.height * 3, 40);
  for (int i = 0; i < s.nx; ++i) {
    for (int j = 0; j < s.ny; ++j) {
      int top = -1;
      for (int k = s.nz - 1; k >= 0; --k) {
        if (grid.at(i, j, k) != kFreeLabel) { top = k; break; }
      }
      if (top < 0) continue;
      auto c = Occ3dColor(static_cast<Occ3dClass>(grid.at(i, j, top)));
      if (mask && !(*mask)[s.Index(i, j, top)]) for (auto& v : c) v = static_cast<uint8_t>(v / 3);
      // Ego x (forward) is up, ego y (left) is left.
      const int row0 = (s.nx - 1 - i) * ppv, col0 = (s.ny - 1 - j) * ppv;
      for (int r = 0; r < ppv; ++r) {
        for (int q = 0; q < ppv; ++q) {
          uint8_t* px = &out.rgb[(static_cast<size_t>(row0 + r) * out.width + col0 + q) * 3];
          px[0] = c[0]; px[1] = c[1]; px[2] = c[2];
        }
      }
    }
  }
  // The ego at the centre: a white box of its footprint.
  const double vs = s.voxel_size_m;
  for (double x = -1.54; x <= 2.54; x += vs / ppv) {
    for (double y = -0.92; y <= 0.92; y += vs / ppv) {
      const int row = static_cast<int>((s.x_max_m - x) / vs * ppv), col = static_cast<int>((s.y_max_m - y) / vs * ppv);
      if (row < 0 || col < 0 || row >= out.height || col >= out.width) continue;
      uint8_t* px = &out.rgb[(static_cast<size_t>(row) * out.width + col) * 3];
      px[0] = px[1] = px[2] = 255;
    }
  }
  return out;
}

RgbImage ContactSheet(const std::vector<CameraImages>& views, const OccupancyGrid& grid, const std::vector<uint8_t>* mask) {
  std::map<std::string, const CameraImages*> by_name;
  for (const auto& v : views) by_name[v.camera_name] = &v;
  const char* top_row[3] = {"CAM_FRONT_LEFT", "CAM_FRONT", "CAM_FRONT_RIGHT"};
  const char* bottom_row[3] = {"CAM_BACK_LEFT", "CAM_BACK", "CAM_BACK_RIGHT"};
  for (const char* n : top_row) if (!by_name.count(n)) throw std::invalid_argument(std::string("ContactSheet: no view ") + n);
  for (const char* n : bottom_row) if (!by_name.count(n)) throw std::invalid_argument(std::string("ContactSheet: no view ") + n);
  const int w = by_name["CAM_FRONT"]->width, h = by_name["CAM_FRONT"]->height;
  auto view_mat = [&](const CameraImages* v) {
    cv::Mat m(v->height, v->width, CV_8UC3, const_cast<uint8_t*>(v->rgb.data()));
    cv::Mat r;
    cv::resize(m, r, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    return r;
  };
  const RgbImage bev = OccupancyBev(grid, mask, 2);
  const int bev_side = std::min(3 * w, std::max(h, 400));
  cv::Mat bev_m(bev.height, bev.width, CV_8UC3, const_cast<uint8_t*>(bev.rgb.data()));
  cv::Mat bev_r;
  cv::resize(bev_m, bev_r, cv::Size(bev_side, bev_side), 0, 0, cv::INTER_NEAREST);
  cv::Mat sheet(2 * h + bev_side, 3 * w, CV_8UC3, cv::Scalar(20, 20, 20));
  for (int c = 0; c < 3; ++c) {
    view_mat(by_name[top_row[c]]).copyTo(sheet(cv::Rect(c * w, 0, w, h)));
    // The back row is mirrored in position so left stays left when seen from above.
    view_mat(by_name[bottom_row[c]]).copyTo(sheet(cv::Rect(c * w, h + bev_side, w, h)));
  }
  bev_r.copyTo(sheet(cv::Rect((3 * w - bev_side) / 2, h, bev_side, bev_side)));
  RgbImage out;
  out.width = sheet.cols;
  out.height = sheet.rows;
  out.rgb.assign(sheet.data, sheet.data + sheet.total() * 3);
  return out;
}

void WritePng(const std::string& path, const RgbImage& image) {
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<uchar> buf;
  if (!cv::imencode(".png", bgr, buf)) throw std::runtime_error("cannot encode " + path);
  const std::filesystem::path p(path);
  if (p.has_parent_path()) MakeDirs(p.parent_path().string());
  WriteFileAtomic(path, std::string(buf.begin(), buf.end()));
}

}  // namespace occloop
