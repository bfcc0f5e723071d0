// Image files of rendered views (OpenCV imgcodecs).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "core/io.h"
#include "render/rasteriser.h"

namespace occloop {
namespace {
void Write(const std::string& path, const cv::Mat& m, const std::vector<int>& params) {
  const std::filesystem::path p(path);
  if (p.has_parent_path()) MakeDirs(p.parent_path().string());
  std::vector<uchar> buf;
  const std::string ext = p.extension().string();
  if (!cv::imencode(ext.empty() ? ".png" : ext, m, buf, params)) throw std::runtime_error("cannot encode image " + path);
  WriteFileAtomic(path, std::string(buf.begin(), buf.end()));
}
void CheckSize(const CameraImages& im, size_t channels, size_t have, const char* what) {
  if (have != static_cast<size_t>(im.width) * im.height * channels) {
    throw std::invalid_argument(std::string("image ") + what + " of " + im.camera_name + " has " + std::to_string(have) +
                                " values for " + std::to_string(im.width) + "x" + std::to_string(im.height));
  }
}
}  // namespace

void WriteRgbImage(const std::string& path, const CameraImages& im, int jpeg_quality) {
  CheckSize(im, 3, im.rgb.size(), "rgb");
  cv::Mat rgb(im.height, im.width, CV_8UC3, const_cast<uint8_t*>(im.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  Write(path, bgr, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality, cv::IMWRITE_PNG_COMPRESSION, 3});
}

void WriteSemanticPng(const std::string& path, const CameraImages& im) {
  CheckSize(im, 1, im.semantic.size(), "semantic");
  cv::Mat m(im.height, im.width, CV_8UC1, const_cast<uint8_t*>(im.semantic.data()));
  Write(path, m, {cv::IMWRITE_PNG_COMPRESSION, 3});
}

void WriteDepthPngMm(const std::string& path, const CameraImages& im) {
  CheckSize(im, 1, im.depth_m.size(), "depth");
  cv::Mat m(im.height, im.width, CV_16UC1);
  for (int r = 0; r < im.height; ++r) {
    for (int c = 0; c < im.width; ++c) {
      const double d = im.depth_m[static_cast<size_t>(r) * im.width + c];
      m.at<uint16_t>(r, c) = static_cast<uint16_t>(d > 0 ? std::min(65535.0, std::round(d * 1000.0)) : 0.0);
    }
  }
  Write(path, m, {cv::IMWRITE_PNG_COMPRESSION, 3});
}

}  // namespace occloop
