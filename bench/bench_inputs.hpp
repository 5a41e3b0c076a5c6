// Input loading shared by the benchmarks: one real stereo pair, resized once per
// benchmark size and cached for the whole run.
//
// The pair is OpenCV's "aloe" (Debian package opencv-doc, always installed):
//   /usr/share/doc/opencv-doc/examples/data/aloeL.jpg and aloeR.jpg
// Set KEYSTONE_BENCH_LEFT and KEYSTONE_BENCH_RIGHT (both) to substitute another pair.
// The pair is read with keystone::read_rgb8 and resized to each size with
// cv::resize(INTER_AREA); the aspect ratio is not preserved.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "keystone/image.hpp"

namespace keystone::bench {

struct StereoInput {
  int width = 0, height = 0;
  std::string left_path, right_path;
  std::string error;             // non-empty when the pair could not be loaded
  Image<Rgb8> left, right;       // resized, RGB
  cv::Mat left_gray, right_gray; // CV_8UC1, cv::cvtColor(RGB2GRAY) of the resized pair

  bool ok() const { return error.empty(); }
};

// The paths used: $KEYSTONE_BENCH_LEFT / $KEYSTONE_BENCH_RIGHT if set, else the aloe pair.
std::string bench_left_path();
std::string bench_right_path();

// The pair at width x height, loaded and resized on first use, then cached. Never
// throws: a missing or unreadable file is reported through StereoInput::error.
const StereoInput& stereo_input(int width, int height);

// "320x240"
std::string size_label(int width, int height);

// Conversions by copying rows (the image's pixel order, r g b, is kept as is).
cv::Mat to_mat(ImageView<const Rgb8> image);
Image<Rgb8> to_image(const cv::Mat& rgb);  // CV_8UC3

}  // namespace keystone::bench
