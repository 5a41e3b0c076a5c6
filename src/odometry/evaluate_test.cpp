// Ground truth from OXTS records, the relative trajectory errors and the plot, on
// records and trajectories made in code, and on the KITTI drive when present.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "keystone/dataset.hpp"
#include "keystone/error.hpp"
#include "keystone/odometry.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

namespace fs = std::filesystem;

// A straight drive along +z, one metre a frame, turning `yaw_deg` a frame about y.
Trajectory drive(int frames, double metres_per_frame, double yaw_deg = 0) {
  Trajectory poses;
  Pose3 pose = Pose3::Identity();
  Pose3 step = Pose3::Identity();
  step.linear() = Eigen::AngleAxisd(yaw_deg * std::numbers::pi / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  step.translation() = Eigen::Vector3d(0, 0, metres_per_frame);
  for (int i = 0; i < frames; ++i) {
    poses.push_back(pose);
    pose = pose * step;
  }
  return poses;
}

TEST(OdometryEvaluation, OxtsPosesFollowTheDevkit) {
  // Due north by 1e-5 degrees of latitude (1.11 m), then east by 1e-5 degrees of
  // longitude at the first latitude's scale, heading turned by 0.1 rad.
  const double lat = 49.0, lon = 8.4;
  const std::vector<OxtsRecord> records = {{lat, lon, 110, 0, 0, 0.3},
                                           {lat + 1e-5, lon, 110, 0, 0, 0.3},
                                           {lat + 1e-5, lon + 1e-5, 111, 0, 0, 0.4}};
  const Trajectory imu = oxts_to_imu_poses(records);
  ASSERT_EQ(imu.size(), 3u);
  EXPECT_TRUE(imu[0].isApprox(Pose3::Identity()));
  const double north = 6378137.0 * std::cos(lat * std::numbers::pi / 180) *
                       (std::log(std::tan((90 + lat + 1e-5) * std::numbers::pi / 360)) -
                        std::log(std::tan((90 + lat) * std::numbers::pi / 360)));
  const double east = 6378137.0 * std::cos(lat * std::numbers::pi / 180) * 1e-5 * std::numbers::pi / 180;
  EXPECT_NEAR(north, 1.11, 0.01);
  // Relative to the first pose, heading 0.3 rad: world north (0, n) in its frame.
  const Eigen::Vector3d moved = imu[1].translation();
  EXPECT_NEAR(moved.x(), north * std::sin(0.3), 1e-6);
  EXPECT_NEAR(moved.y(), north * std::cos(0.3), 1e-6);
  EXPECT_NEAR(imu[2].translation().z(), 1.0, 1e-9);
  EXPECT_NEAR((imu[2].translation() - imu[1].translation()).norm(), std::hypot(east, 1.0), 1e-6);
  EXPECT_NEAR(Eigen::AngleAxisd(imu[2].linear()).angle(), 0.1, 1e-9);
  EXPECT_THROW(parse_oxts_record("49.0 8.4 110", "record"), InputError);
  EXPECT_THROW(parse_oxts_record("149.0 8.4 110 0 0 0", "record"), InputError);
  EXPECT_THROW(parse_oxts_record("49.0 8.4 x 0 0 0", "record"), InputError);
}

TEST(OdometryEvaluation, RelativeErrorsMeasureScaleAndHeadingDrift) {
  const Trajectory truth = drive(60, 1.0, 0.0);
  const TrajectoryErrors same = relative_errors(truth, truth, {5, 10, 20});
  EXPECT_NEAR(same.path_length_m, 59.0, 1e-9);
  ASSERT_FALSE(same.segments.empty());
  EXPECT_NEAR(same.translation_percent, 0.0, 1e-9);
  EXPECT_NEAR(same.rotation_deg_per_m, 0.0, 1e-9);
  // 2 % too long a stride: 2 % translation error on every sub-sequence.
  const TrajectoryErrors longer = relative_errors(drive(60, 1.02), truth, {5, 10, 20});
  EXPECT_NEAR(longer.translation_percent, 2.0, 0.3);  // sub-sequences end just past each length
  EXPECT_NEAR(longer.rotation_deg_per_m, 0.0, 1e-9);
  // A turn of 0.01 degrees a metre that the truth lacks.
  const TrajectoryErrors turning = relative_errors(drive(60, 1.0, 0.01), truth, {10});
  EXPECT_NEAR(turning.rotation_deg_per_m, 0.01, 0.002);
  EXPECT_THROW(relative_errors(drive(5, 1.0), truth, {10}), InputError);
}

TEST(OdometryEvaluation, PosesAreInterpolatedAtTheImageTimes) {
  Pose3 turned = Pose3::Identity();
  turned.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  turned.translation() = Eigen::Vector3d(0, 0, 2);
  const Trajectory at = interpolate_poses({Pose3::Identity(), turned}, {10.0, 10.1}, {9.9, 10.025, 10.2});
  ASSERT_EQ(at.size(), 3u);
  EXPECT_TRUE(at[0].isApprox(Pose3::Identity()));  // before the first: held
  EXPECT_NEAR(at[1].translation().z(), 0.5, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(at[1].linear()).angle(), 0.05, 1e-12);
  EXPECT_TRUE(at[2].isApprox(turned));

  const test_support::TempDir dir;
  test_support::write_string(dir / "timestamps.txt",
                             "2011-09-26 13:02:25.964389445\n2011-09-26 13:02:26.074464000\n");
  const std::vector<double> times = read_kitti_timestamps(dir / "timestamps.txt");
  ASSERT_EQ(times.size(), 2u);
  EXPECT_NEAR(times[0], 13 * 3600 + 2 * 60 + 25.964389445, 1e-9);
  EXPECT_NEAR(times[1] - times[0], 0.110074555, 1e-9);
  test_support::write_string(dir / "backwards.txt", "2011-09-26 13:02:26.0\n2011-09-26 13:02:25.0\n");
  EXPECT_THROW(read_kitti_timestamps(dir / "backwards.txt"), InputError);
  test_support::write_string(dir / "garbage.txt", "yesterday\n");
  EXPECT_THROW(read_kitti_timestamps(dir / "garbage.txt"), InputError);
}

TEST(OdometryEvaluation, SvgPlotsBothTrajectories) {
  const std::string svg = trajectory_svg(drive(10, 1.02, 1), drive(10, 1.0));
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_EQ(std::count(svg.begin(), svg.end(), '\n') > 3, true);
  size_t polylines = 0;
  for (size_t at = svg.find("<polyline"); at != std::string::npos; at = svg.find("<polyline", at + 1)) ++polylines;
  EXPECT_EQ(polylines, 2u);
}

TEST(OdometryEvaluation, KittiGroundTruthDrivesForwardAlongTheCameraAxis) {
  const fs::path drive_dir = data_root() / "kitti" / "raw-2011_09_26_drive_0001";
  if (!fs::exists(drive_dir / "oxts")) GTEST_SKIP() << drive_dir << " is missing (the shared data set)";
  const Trajectory truth = kitti_ground_truth(drive_dir, drive_dir);
  ASSERT_EQ(truth.size(), 70u);
  EXPECT_TRUE(truth[0].isApprox(Pose3::Identity(), 1e-6));
  // The car drives forward (camera z) at about 10 m/s, 10 frames a second, on a flat road.
  const Eigen::Vector3d first_step = truth[1].translation();
  EXPECT_GT(first_step.z(), 0.8);
  EXPECT_LT(std::abs(first_step.x()), 0.1 * first_step.z());
  EXPECT_LT(std::abs(first_step.y()), 0.1 * first_step.z());
}

}  // namespace
}  // namespace keystone
