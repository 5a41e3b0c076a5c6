// cv::Mat headers over Keystone's images, sharing the pixels (no copy). Internal
// to keystone_camera.
#pragma once

#include <opencv2/core.hpp>

#include "keystone/image.hpp"

namespace keystone {

inline cv::Mat opencv_view(ImageView<const Rgb8> view) {
  // OpenCV only reads through this header; the channel order is the caller's concern.
  return cv::Mat(view.height(), view.width(), CV_8UC3, const_cast<Rgb8*>(view.data()),
                 static_cast<std::size_t>(view.stride()) * sizeof(Rgb8));
}

inline cv::Mat opencv_view(ImageView<Rgb8> view) {
  return cv::Mat(view.height(), view.width(), CV_8UC3, view.data(), static_cast<std::size_t>(view.stride()) * sizeof(Rgb8));
}

inline cv::Mat opencv_view(ImageView<const Gray8> view) {
  return cv::Mat(view.height(), view.width(), CV_8UC1, const_cast<Gray8*>(view.data()),
                 static_cast<std::size_t>(view.stride()));
}

inline cv::Mat opencv_view(ImageView<Gray8> view) {
  return cv::Mat(view.height(), view.width(), CV_8UC1, view.data(), static_cast<std::size_t>(view.stride()));
}

}  // namespace keystone
