#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "keystone/dataset.hpp"
#include "keystone/rig.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

namespace fs = std::filesystem;
using test_support::throws_input_error;

// A ROS camera_info pair as camera_calibration writes it for a stereo rig: the
// right projection's Tx = -fx' * baseline.
std::string ros_camera(const std::string& name, double tx, const std::string& rectification) {
  return "image_width: 640\nimage_height: 480\ncamera_name: " + name +
         "\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n"
         "distortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n"
         "  data: [-0.2, 0.05, 0.001, -0.001, 0]\n"
         "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [" +
         rectification +
         "]\nprojection_matrix:\n  rows: 3\n  cols: 4\n  data: [480, 0, 330, " + std::to_string(tx) +
         ", 0, 480, 245, 0, 0, 0, 1, 0]\n";
}

// A rotation of 0.1 rad about y, row-major.
const std::string kRotatedY = "0.995004165, 0, 0.0998334166, 0, 1, 0, -0.0998334166, 0, 0.995004165";
const std::string kIdentity = "1, 0, 0, 0, 1, 0, 0, 0, 1";

TEST(Rig, RosCameraInfoPairGivesTheRectificationAndThePose) {
  const StereoRig rig = parse_ros_camera_info(ros_camera("left", 0, kRotatedY), ros_camera("right", -48, kRotatedY),
                                              "left.yaml", "right.yaml");
  EXPECT_EQ(rig.left.width, 640);
  EXPECT_EQ(rig.right.height, 480);
  EXPECT_EQ(rig.left.distortion.size(), 5u);
  EXPECT_DOUBLE_EQ(rig.left.matrix[0], 500);
  ASSERT_TRUE(rig.rectification.has_value());
  EXPECT_DOUBLE_EQ(rig.rectification->right_projection[3], -48);
  // Both cameras turned alike: no rotation between them, and the baseline
  // (48 / 480 = 0.1 m) turned back into the cameras' frame.
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(rig.rotation[i], kIdentity3[i], 1e-8) << i;
  EXPECT_NEAR(rig.translation[0], -0.1 * 0.995004165, 1e-8);
  EXPECT_NEAR(rig.translation[2], -0.1 * 0.0998334166, 1e-8);
}

TEST(Rig, RosCameraInfoRefusesWhatItCannotUse) {
  const std::string left = ros_camera("left", 0, kIdentity), right = ros_camera("right", -48, kIdentity);
  const auto refuses = [&](const std::string& l, const std::string& expected) {
    return throws_input_error([&] { parse_ros_camera_info(l, right, "left.yaml", "right.yaml"); }, expected);
  };
  const auto replaced = [](std::string text, const std::string& from, const std::string& to) {
    return text.replace(text.find(from), from.size(), to);
  };
  EXPECT_TRUE(refuses(replaced(left, "plumb_bob", "equidistant"), "left.yaml: distortion_model equidistant"));
  EXPECT_TRUE(refuses(replaced(left, "image_width: 640\n", ""), "left.yaml: no image_width"));
  EXPECT_TRUE(refuses(replaced(left, "cols: 4", "cols: 3"), "projection_matrix: data has 12 values"));
  EXPECT_TRUE(refuses(replaced(left, "  data: [-0.2, 0.05, 0.001, -0.001, 0]",
                                      "  data: [-0.2, 0.05, 0.001, -0.001, 0, 0]"),
                      "distortion_coefficients: data has 6 values"));
  EXPECT_TRUE(refuses("[1, 2", "left.yaml: malformed YAML"));
  EXPECT_TRUE(throws_input_error([&] { parse_ros_camera_info(left, left, "left.yaml", "right.yaml"); },
                                 "zero translation"));
  // One camera's file alone says nothing about the other.
  EXPECT_TRUE(throws_input_error([&] { parse_camera_calibration(left, "left.yaml"); }, "describes one camera"));
}

std::string euroc_camera(const std::string& pose) {
  return "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n  data: [" + pose +
         "]\nrate_hz: 20\nresolution: [752, 480]\ncamera_model: pinhole\n"
         "intrinsics: [458.654, 457.296, 367.215, 248.375]\ndistortion_model: radial-tangential\n"
         "distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]\n";
}

TEST(Rig, EurocSensorsGiveTheRightCameraPose) {
  // Both cameras turned 90 degrees about z, cam1 0.11 m along the body's +y, which
  // is the cameras' +x: cam1 is the right camera, and T = (-0.11, 0, 0).
  const std::string cam0 = euroc_camera("0, -1, 0, 0.0,  1, 0, 0, 0.0,  0, 0, 1, 0,  0, 0, 0, 1");
  const std::string cam1 = euroc_camera("0, -1, 0, 0.0,  1, 0, 0, 0.11,  0, 0, 1, 0,  0, 0, 0, 1");
  const StereoRig rig = parse_euroc_sensors(cam0, cam1, "cam0.yaml", "cam1.yaml");
  EXPECT_EQ(rig.left.width, 752);
  EXPECT_FALSE(rig.rectification.has_value());
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(rig.rotation[i], kIdentity3[i], 1e-12) << i;
  EXPECT_NEAR(rig.translation[0], -0.11, 1e-12);
  EXPECT_NEAR(rig.translation[1], 0, 1e-12);
  EXPECT_TRUE(throws_input_error(
      [&] { parse_euroc_sensors(cam0, cam1.substr(0, cam1.find("camera_model")), "cam0.yaml", "cam1.yaml"); },
      "cam1.yaml: no camera_model"));
}

TEST(Rig, EurocFolderOfTheSharedDataSet) {
  const fs::path folder = data_root() / "euroc" / "v1_01-micro";
  if (!fs::exists(folder / "mav0" / "cam0" / "sensor.yaml")) GTEST_SKIP() << folder << " is missing (shared data)";
  const CameraCalibration calibration = read_camera_calibration({folder});
  ASSERT_TRUE(std::holds_alternative<StereoRig>(calibration));
  const StereoRig& rig = std::get<StereoRig>(calibration);
  // The VI-Sensor's baseline is 11 cm, the right camera to the left's +x.
  EXPECT_NEAR(std::hypot(rig.translation[0], rig.translation[1], rig.translation[2]), 0.110, 0.001);
  EXPECT_LT(rig.translation[0], -0.1);
  EXPECT_EQ(rig.right.distortion.size(), 4u);
}

TEST(Rig, RectifiedFormatsStayRectified) {
  const std::string middlebury =
      "cam0=[1038.018 0 322.037; 0 1038.018 243.393; 0 0 1]\ncam1=[1038.018 0 375.308; 0 1038.018 243.393; 0 0 1]\n"
      "doffs=53.271\nbaseline=176.252\nwidth=718\nheight=496\n";
  const CameraCalibration calibration = parse_camera_calibration(middlebury, "calib.txt");
  ASSERT_TRUE(std::holds_alternative<StereoCalibration>(calibration));
  EXPECT_NEAR(std::get<StereoCalibration>(calibration).baseline_m, 0.176252, 1e-9);
}

TEST(Rig, OpenCvStereoCalibrationIsARawRig) {
  const std::string yaml =
      "%YAML:1.0\n---\nimageSize: [ 640, 480 ]\n"
      "M1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
      "D1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.1, 0.01, 0., 0., 0. ]\n"
      "M2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 505., 0., 322., 0., 505., 238., 0., 0., 1. ]\n"
      "D2: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.1, 0.01, 0., 0., 0. ]\n"
      "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n"
      "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ -0.12, 0., 0. ]\n";
  const CameraCalibration calibration = parse_camera_calibration(yaml, "stereo.yml");
  ASSERT_TRUE(std::holds_alternative<StereoRig>(calibration));
  const StereoRig& rig = std::get<StereoRig>(calibration);
  EXPECT_DOUBLE_EQ(rig.right.matrix[2], 322);
  EXPECT_DOUBLE_EQ(rig.translation[0], -0.12);
  EXPECT_FALSE(rig.rectification.has_value());
  EXPECT_TRUE(throws_input_error(
      [&] { parse_camera_calibration(yaml.substr(0, yaml.find("imageSize")) + yaml.substr(yaml.find("M1")), "s.yml"); },
      "imageSize: a raw rig needs"));
}

TEST(Rig, FoldersAndFileCounts) {
  test_support::TempDir dir;
  EXPECT_TRUE(throws_input_error([&] { read_camera_calibration({dir.path()}); }, "no calibration found"));
  EXPECT_TRUE(throws_input_error([&] { read_camera_calibration({}); }, "--calib"));
  test_support::write_string(dir / "a.txt", "width=1\n");
  test_support::write_string(dir / "b.txt", "width=1\n");
  EXPECT_TRUE(throws_input_error([&] { read_camera_calibration({dir / "a.txt", dir / "b.txt"}); },
                                 "ROS camera_info or EuRoC sensor.yaml"));
}

}  // namespace
}  // namespace keystone
