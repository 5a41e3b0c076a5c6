// The cameras of a stereo rig as they deliver their images: intrinsics, lens
// distortion and the pose of the right camera relative to the left, the input of
// rectification (keystone/camera.hpp), which turns each raw pair into a rectified
// one whose StereoCalibration gives depth.
//
// Files read, recognised by their content:
//   - OpenCV FileStorage YAML / XML with M1, D1, M2, D2, R, T (stereoCalibrate, as
//     `keystone calibrate` writes it), and R1, R2, P1, P2 when stereoRectify's
//     result is stored too (then used as they are);
//   - ROS camera_info YAML, one file per camera (image_width, image_height,
//     camera_matrix, distortion_model, distortion_coefficients,
//     rectification_matrix, projection_matrix), left file first;
//   - EuRoC sensor.yaml, one per camera (T_BS, resolution, intrinsics [fu fv cu cv],
//     distortion_model radial-tangential, distortion_coefficients), cam0 first;
//   - files describing a rectified pair (Middlebury calib.txt, KITTI
//     calib_cam_to_cam.txt, an OpenCV file without distortion): see
//     keystone/calibration.hpp; no remapping is needed for those.
// Distortion follows OpenCV's plumb-bob / radial-tangential model (k1 k2 p1 p2
// [k3 [k4 k5 k6]]); ROS `equidistant` (fisheye) lenses are refused by name.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "keystone/calibration.hpp"

namespace keystone {

using Matrix3 = std::array<double, 9>;   // row-major
using Matrix34 = std::array<double, 12>; // row-major

inline constexpr Matrix3 kIdentity3 = {1, 0, 0, 0, 1, 0, 0, 0, 1};

struct CameraModel {
  int width = 0, height = 0;       // the image size the model describes, px
  Matrix3 matrix{};                // K: [fx 0 cx; 0 fy cy; 0 0 1]
  std::vector<double> distortion;  // k1 k2 p1 p2 [k3 [k4 k5 k6]]; empty = none
};

// stereoRectify's result: the rotation that turns each camera into the common
// rectified orientation and each rectified camera's projection.
struct RectifyingTransform {
  Matrix3 left_rotation{}, right_rotation{};
  Matrix34 left_projection{}, right_projection{};
};

struct StereoRig {
  CameraModel left, right;
  // The right camera's pose: a point x in left camera coordinates is R x + T in
  // right camera coordinates; T in metres.
  Matrix3 rotation = kIdentity3;
  std::array<double, 3> translation{};
  // Given by the file (ROS, OpenCV R1 R2 P1 P2); computed from the rest otherwise.
  std::optional<RectifyingTransform> rectification;

  // Throws InputError naming `name` for sizes, focal lengths or values out of range.
  void validate(const std::string& name) const;
};

// What calibration files say about the images: already a rectified pair, or raw
// views of a rig that must be rectified first.
using CameraCalibration = std::variant<StereoCalibration, StereoRig>;

// One file (any format above), two files (ROS camera_info or EuRoC sensor.yaml,
// left first) or a folder holding its calibration (an EuRoC sequence or its mav0/,
// a KITTI raw drive, a Middlebury 2014 scene).
CameraCalibration read_camera_calibration(const std::vector<std::filesystem::path>& paths);

// The readers by format; `names` prefix error messages.
CameraCalibration parse_camera_calibration(std::string_view text, const std::string& name);
StereoRig parse_ros_camera_info(std::string_view left, std::string_view right, const std::string& left_name,
                                const std::string& right_name);
StereoRig parse_euroc_sensors(std::string_view cam0, std::string_view cam1, const std::string& cam0_name,
                              const std::string& cam1_name);

}  // namespace keystone
