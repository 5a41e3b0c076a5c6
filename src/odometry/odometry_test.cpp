// The sequence odometry: bridging of frames without features, triangulation of a
// stereo result, the pose text, and the first frames of the KITTI drive.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "keystone/dataset.hpp"
#include "keystone/io.hpp"
#include "keystone/odometry.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

namespace fs = std::filesystem;

StereoCalibration calibration() { return test_support::ideal_calibration(700, 80, 60, 0.5); }

TEST(StereoOdometry, FramesWithoutFeaturesAreBridgedAtConstantVelocity) {
  StereoOdometry odometry(calibration());
  const Image<Gray8> blank(160, 120, 128);
  for (int i = 0; i < 4; ++i) {
    const OdometryFrame f = odometry.process(blank, blank);
    EXPECT_EQ(f.features, 0);
    EXPECT_EQ(f.bridged, i > 0) << "frame " << i;
    EXPECT_TRUE(f.pose.isApprox(Pose3::Identity()));  // at rest, the only velocity known
  }
}

TEST(StereoOdometry, TriangulatesMatchedSegmentsWithTheirTracks) {
  // One vertical segment at x = 100, rows 20..80, 35 px of disparity (10 m away).
  LineStereoResult result;
  result.left.push_back({{100, 20}, {100, 80}, 0, 60, 50, 60});
  result.right.push_back({{65, 20}, {65, 80}, 0, 60, 50, 60});
  LineMatch m;
  m.left_top = {100, 30};
  m.left_bottom = {100, 70};
  m.right_top = {65, 30};
  m.right_bottom = {65, 70};
  m.disparity_top = m.disparity_bottom = 35;
  result.matches.push_back(m);
  TrackedSegment t;
  t.track = 7;
  const std::vector<LineFeature> features = triangulate_line_features(result, {t}, calibration(), OdometryParams{});
  ASSERT_EQ(features.size(), 1u);
  EXPECT_EQ(features[0].track, 7);
  EXPECT_NEAR(features[0].top.z(), 10.0, 1e-9);
  EXPECT_NEAR(features[0].top.x(), 20 * 10.0 / 700, 1e-9);
  EXPECT_NEAR(features[0].top.y(), -30 * 10.0 / 700, 1e-9);
  EXPECT_NEAR(features[0].bottom.y(), 10 * 10.0 / 700, 1e-9);
  // The lines: x = 100 on the left, x = 65 on the right.
  EXPECT_NEAR(std::abs(features[0].left_line.x() * 100 + features[0].left_line.z()), 0, 1e-9);
  EXPECT_NEAR(std::abs(features[0].right_line.x() * 65 + features[0].right_line.z()), 0, 1e-9);
  // Too far (beyond max_depth_m) is dropped.
  result.matches[0].disparity_top = 1;
  EXPECT_TRUE(triangulate_line_features(result, {t}, calibration(), OdometryParams{}).empty());
}

TEST(StereoOdometry, PoseTextHasTwelveNumbersALine) {
  Pose3 p = Pose3::Identity();
  p.translation() = Eigen::Vector3d(1, 2, 3);
  const std::string text = kitti_pose_text({Pose3::Identity(), p});
  std::istringstream in(text);
  std::vector<double> values;
  for (double v; in >> v;) values.push_back(v);
  ASSERT_EQ(values.size(), 24u);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 2);
  EXPECT_DOUBLE_EQ(values[12 + 3], 1);
  EXPECT_DOUBLE_EQ(values[12 + 7], 2);
  EXPECT_DOUBLE_EQ(values[12 + 11], 3);
}

TEST(StereoOdometry, PoseTextReadsBackWhatWasWritten) {
  Pose3 p = Pose3::Identity();
  p.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  p.translation() = Eigen::Vector3d(-4, 0.5, 80);
  const Trajectory back = parse_kitti_pose_text(kitti_pose_text({Pose3::Identity(), p}) + "\n", "poses.txt");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_LT((back[1].matrix() - p.matrix()).cwiseAbs().maxCoeff(), 1e-8);
  const auto refuses = [](const std::string& text, const std::string& mention) {
    return test_support::throws_input_error([&] { parse_kitti_pose_text(text, "poses.txt"); }, mention);
  };
  EXPECT_TRUE(refuses("1 0 0 0 0 1 0 0 0 0 1\n", "poses.txt: line 1 has 11 numbers"));
  EXPECT_TRUE(refuses("1 0 0 0 0 1 0 0 0 0 1 0\n2 0 0 0 0 1 0 0 0 0 1 0\n", "line 2: the rotation is not orthonormal"));
  EXPECT_TRUE(refuses("1 0 0 0 0 1 0 0 0 0 1 nan\n", "line 1"));
}

TEST(StereoOdometry, FollowsTheFirstFramesOfTheKittiDrive) {
  const fs::path drive = data_root() / "kitti" / "raw-2011_09_26_drive_0001";
  if (!fs::exists(drive / "image_00")) GTEST_SKIP() << drive << " is missing (the shared data set)";
  const Trajectory truth = kitti_ground_truth(drive, drive);
  StereoOdometry odometry(read_calibration(drive / "calib_cam_to_cam.txt"));
  constexpr int kFrames = 11;
  Trajectory poses;
  for (int i = 0; i < kFrames; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%010d.png", i);
    const OdometryFrame f =
        odometry.process(read_gray8(drive / "image_00" / "data" / name), read_gray8(drive / "image_01" / "data" / name));
    poses.push_back(f.pose);
    if (i > 0) {
      EXPECT_FALSE(f.bridged) << "frame " << i;
      EXPECT_GE(f.inliers, 12) << "frame " << i;
    }
  }
  // About 10 m travelled: the end point within 3 % of it, the heading within 1 degree.
  const Pose3 error = poses.back().inverse() * truth[kFrames - 1];
  const double travelled = truth[kFrames - 1].translation().norm();
  EXPECT_GT(travelled, 8.0);
  EXPECT_LT(error.translation().norm(), 0.03 * travelled);
  EXPECT_LT(Eigen::AngleAxisd(error.linear()).angle() * 180 / 3.14159265358979, 1.0);
}

}  // namespace
}  // namespace keystone
