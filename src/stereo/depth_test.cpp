#include "keystone/depth.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "keystone/io.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

constexpr float kUnknown = std::numeric_limits<float>::infinity();

// f = 500 px, baseline 0.1 m, principal point (2, 1), right principal point 0.5 px
// further right: d = 49.5 px is 1 m away.
StereoCalibration calibration() {
  StereoCalibration c = test_support::ideal_calibration(500, 2, 1, 0.1);
  c.doffs = 0.5;
  return c;
}

TEST(Depth, FollowsTheCalibrationAndKeepsUnknownsUnknown) {
  Image<GrayF> disparity(4, 2, kUnknown);
  disparity(0, 0) = 49.5f;                                      // 1 m
  disparity(1, 0) = 24.5f;                                      // 2 m
  disparity(2, 0) = -0.5f;                                      // d + doffs = 0: at infinity
  disparity(3, 0) = -3.0f;                                      // beyond infinity
  disparity(0, 1) = std::numeric_limits<float>::quiet_NaN();  // unknown, as PFM readers may give it
  const Image<GrayF> depth = disparity_to_depth(disparity, calibration());
  ASSERT_EQ(depth.width(), 4);
  ASSERT_EQ(depth.height(), 2);
  EXPECT_FLOAT_EQ(depth(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(depth(1, 0), 2.0f);
  for (const auto& [x, y] : {std::pair{2, 0}, {3, 0}, {0, 1}, {1, 1}})
    EXPECT_EQ(depth(x, y), kUnknown) << x << "," << y;
  // The same as the scalar conversion, pixel by pixel.
  for (int x = 0; x < 4; ++x)
    EXPECT_FLOAT_EQ(static_cast<float>(calibration().disparity_to_depth(disparity(x, 0))), depth(x, 0));
}

TEST(Depth, RefusesACalibrationOfAnotherSize) {
  StereoCalibration c = calibration();
  c.width = 640;
  c.height = 480;
  const Image<GrayF> disparity(4, 2, 10.0f);
  EXPECT_TRUE(test_support::throws_input_error([&] { disparity_to_depth(disparity, c, "calib.yml"); }, "calib.yml"));
  EXPECT_TRUE(test_support::throws_input_error([&] { point_cloud(disparity, Image<Rgb8>(4, 2), c); }, "640x480"));
  EXPECT_TRUE(test_support::throws_input_error(
      [&] { point_cloud(disparity, Image<Rgb8>(3, 2), calibration()); }, "differ in size"));
}

TEST(PointCloud, BackProjectsKnownPixelsIntoTheLeftCameraFrame) {
  Image<GrayF> disparity(4, 2, kUnknown);
  disparity(3, 0) = 49.5f;  // 1 m, one pixel right of and one above the principal point
  disparity(0, 1) = 24.5f;  // 2 m, two pixels left of it, on its row
  Image<Rgb8> left(4, 2);
  left(3, 0) = {255, 0, 0};
  left(0, 1) = {0, 0, 255};
  const std::vector<CloudPoint> points = point_cloud(disparity, left, calibration());
  ASSERT_EQ(points.size(), 2u);
  // x right, y down, z forward.
  EXPECT_FLOAT_EQ(points[0].x, 1.0f / 500);
  EXPECT_FLOAT_EQ(points[0].y, -1.0f / 500);
  EXPECT_FLOAT_EQ(points[0].z, 1.0f);
  EXPECT_EQ(points[0].color, (Rgb8{255, 0, 0}));
  EXPECT_FLOAT_EQ(points[1].x, -2.0f * 2 / 500);
  EXPECT_FLOAT_EQ(points[1].y, 0.0f);
  EXPECT_FLOAT_EQ(points[1].z, 2.0f);
  EXPECT_EQ(points[1].color, (Rgb8{0, 0, 255}));
}

TEST(PointCloud, WritesBinaryPlyWithEveryPoint) {
  const std::vector<CloudPoint> points = {{0.5f, -0.25f, 2.0f, {1, 2, 3}}, {1, 2, 3, {250, 251, 252}}};
  const test_support::TempDir dir;
  write_ply(dir / "cloud.ply", points);
  const std::vector<std::uint8_t> bytes = test_support::read_bytes(dir / "cloud.ply");
  const std::string text(bytes.begin(), bytes.end());
  const std::string end = "end_header\n";
  const std::size_t body = text.find(end);
  ASSERT_NE(body, std::string::npos);
  const std::string header = text.substr(0, body);
  EXPECT_EQ(header.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_NE(header.find("element vertex 2\n"), std::string::npos);
  EXPECT_NE(header.find("property float x\nproperty float y\nproperty float z\n"
                        "property uchar red\nproperty uchar green\nproperty uchar blue\n"),
            std::string::npos);
  ASSERT_EQ(bytes.size(), body + end.size() + 2 * 15);
  const std::uint8_t* vertex = bytes.data() + body + end.size();
  float xyz[3];
  std::memcpy(xyz, vertex, sizeof xyz);
  EXPECT_EQ(xyz[0], 0.5f);
  EXPECT_EQ(xyz[1], -0.25f);
  EXPECT_EQ(xyz[2], 2.0f);
  EXPECT_EQ(vertex[12], 1);
  EXPECT_EQ(vertex[15 + 14], 252);
  EXPECT_EQ(dir.entries(), (std::set<std::string>{"cloud.ply"}));
}

}  // namespace
}  // namespace keystone
