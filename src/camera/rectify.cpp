// Rectification maps built once with OpenCV's calib3d, applied to every frame.
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "camera/opencv_views.hpp"
#include "keystone/camera.hpp"
#include "keystone/error.hpp"

namespace keystone {

namespace {

// Pixel centres sit at integers, so resizing by s maps a coordinate c to (c + 0.5) s - 0.5.
double scaled_centre(double c, double s) { return (c + 0.5) * s - 0.5; }

cv::Mat matrix_mat(const double* values, int rows, int cols) {
  return cv::Mat(rows, cols, CV_64F, const_cast<double*>(values)).clone();
}

// Rows 0 and 1 of an intrinsic (3 x 3) or projection (3 x 4) matrix, for images
// resized by sx, sy: focal lengths and offsets scale, principal points move as centres do.
void scale_rows(cv::Mat& m, double sx, double sy) {
  m.row(0) *= sx;
  m.row(1) *= sy;
  m.at<double>(0, 2) = scaled_centre(m.at<double>(0, 2) / sx, sx);
  m.at<double>(1, 2) = scaled_centre(m.at<double>(1, 2) / sy, sy);
}

}  // namespace

struct StereoRectifier::Maps {
  cv::Mat left_xy, left_fraction, right_xy, right_fraction;  // initUndistortRectifyMap, CV_16SC2 + CV_16UC1
};

StereoRectifier::StereoRectifier(const CameraCalibration& calibration, int width, int height, const std::string& name)
    : width_(width), height_(height) {
  if (const auto* rectified = std::get_if<StereoCalibration>(&calibration)) {
    rectified_ = rectified->for_image_size(width, height, name);
    return;
  }
  const StereoRig& rig = std::get<StereoRig>(calibration);
  const double sx = static_cast<double>(width) / rig.left.width, sy = static_cast<double>(height) / rig.left.height;
  require(std::abs(sx / sy - 1) <= 0.01, name + ": the calibration is for " +
                                             size_text(rig.left.width, rig.left.height) + " images, these are " +
                                             size_text(width, height) + ": not a resized copy (different aspect ratio)");
  cv::Mat k1 = matrix_mat(rig.left.matrix.data(), 3, 3), k2 = matrix_mat(rig.right.matrix.data(), 3, 3);
  scale_rows(k1, sx, sy);
  scale_rows(k2, sx, sy);
  const cv::Mat d1(rig.left.distortion, true), d2(rig.right.distortion, true);
  const cv::Size size(width, height);
  cv::Mat r1, r2, p1, p2;
  if (rig.rectification) {
    r1 = matrix_mat(rig.rectification->left_rotation.data(), 3, 3);
    r2 = matrix_mat(rig.rectification->right_rotation.data(), 3, 3);
    p1 = matrix_mat(rig.rectification->left_projection.data(), 3, 4);
    p2 = matrix_mat(rig.rectification->right_projection.data(), 3, 4);
    scale_rows(p1, sx, sy);
    scale_rows(p2, sx, sy);
  } else {
    cv::Mat q;
    // Zero disparity at infinity (the rectified principal points coincide), and
    // alpha 0: the rectified views hold valid pixels only.
    cv::stereoRectify(k1, d1, k2, d2, size, matrix_mat(rig.rotation.data(), 3, 3),
                      matrix_mat(rig.translation.data(), 3, 1), r1, r2, p1, p2, q, cv::CALIB_ZERO_DISPARITY, 0);
  }
  require(std::abs(p2.at<double>(1, 3)) <= 1e-9 * std::abs(p2.at<double>(0, 3)),
          name + ": the cameras are stacked vertically; only side-by-side rigs are supported");
  rectified_.fx = p1.at<double>(0, 0);
  rectified_.fy = p1.at<double>(1, 1);
  rectified_.cx = p1.at<double>(0, 2);
  rectified_.cy = p1.at<double>(1, 2);
  rectified_.baseline_m = p1.at<double>(0, 3) / p1.at<double>(0, 0) - p2.at<double>(0, 3) / p2.at<double>(0, 0);
  rectified_.doffs = p2.at<double>(0, 2) - p1.at<double>(0, 2);
  rectified_.width = width;
  rectified_.height = height;
  rectified_.validate(name);
  maps_ = std::make_unique<Maps>();
  cv::initUndistortRectifyMap(k1, d1, r1, p1, size, CV_16SC2, maps_->left_xy, maps_->left_fraction);
  cv::initUndistortRectifyMap(k2, d2, r2, p2, size, CV_16SC2, maps_->right_xy, maps_->right_fraction);
}

void set_camera_threads(int threads) { cv::setNumThreads(threads); }

StereoRectifier::~StereoRectifier() = default;
StereoRectifier::StereoRectifier(StereoRectifier&&) noexcept = default;
StereoRectifier& StereoRectifier::operator=(StereoRectifier&&) noexcept = default;

bool StereoRectifier::remaps() const { return maps_ != nullptr; }

void StereoRectifier::rectify(const Photo& left, const Photo& right, Photo& rectified_left,
                              Photo& rectified_right) const {
  require(maps_ != nullptr, "rectify: the calibration describes rectified images already");
  require(left.is_gray() == right.is_gray(), "rectify: one view is gray, the other colour");
  for (const Photo* view : {&left, &right}) {
    require(view->width() == width_ && view->height() == height_,
            "rectify: a " + size_text(view->width(), view->height()) + " view, the maps are for " +
                size_text(width_, height_));
  }
  const auto remap = [](const Photo& source, Photo& target, const cv::Mat& xy, const cv::Mat& fraction) {
    std::visit(
        [&](const auto& image) {
          using Pixels = std::decay_t<decltype(image)>;
          auto* buffer = std::get_if<Pixels>(&target.pixels());
          if (buffer == nullptr || buffer->width() != image.width() || buffer->height() != image.height()) {
            target = Photo(Pixels(image.width(), image.height()));
            buffer = std::get_if<Pixels>(&target.pixels());
          }
          cv::Mat out = opencv_view(buffer->view());
          cv::remap(opencv_view(image.view()), out, xy, fraction, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
        },
        source.pixels());
  };
  remap(left, rectified_left, maps_->left_xy, maps_->left_fraction);
  remap(right, rectified_right, maps_->right_xy, maps_->right_fraction);
}

}  // namespace keystone
