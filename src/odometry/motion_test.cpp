// Motion from line correspondences on synthetic 3-D segments seen by a KITTI-like
// stereo pair before and after a known motion.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <set>

#include "keystone/error.hpp"
#include "keystone/odometry.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

StereoCalibration kitti_like() { return test_support::ideal_calibration(721.5, 609.6, 172.9, 0.537); }

Point2 project(const Eigen::Vector3d& p, bool right_view, const StereoCalibration& c) {
  const double x = right_view ? p.x() - c.baseline_m : p.x();
  return {c.fx * x / p.z() + c.cx + (right_view ? c.doffs : 0.0), c.fy * p.y() / p.z() + c.cy};
}

Eigen::Vector3d line_through(Point2 p, Point2 q) {
  const Eigen::Vector2d n = Eigen::Vector2d(q.y - p.y, p.x - q.x).normalized();
  return {n.x(), n.y(), -(n.x() * p.x + n.y() * p.y)};
}

// The segment a..b as the stereo matcher would report it: ends projected into both
// views with pixel noise, triangulated from their disparity; its lines through the
// noisy projections of the 3-D line's points line_a and line_b (other points of the
// same line: the image segments need not end where the matched part does).
LineFeature observe(int track, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& line_a,
                    const Eigen::Vector3d& line_b, const StereoCalibration& c, double noise_px, std::mt19937& random) {
  std::normal_distribution<double> noise(0.0, noise_px);
  const auto noisy = [&](Point2 p) { return noise_px > 0 ? Point2{p.x + noise(random), p.y + noise(random)} : p; };
  const auto triangulate = [&](const Eigen::Vector3d& p) {
    const Point2 left = noisy(project(p, false, c));
    const double right_x = noisy(project(p, true, c)).x;
    const double z = c.disparity_to_depth(left.x - right_x);
    return Eigen::Vector3d((left.x - c.cx) * z / c.fx, (left.y - c.cy) * z / c.fy, z);
  };
  LineFeature f;
  f.track = track;
  f.top = triangulate(a);
  f.bottom = triangulate(b);
  f.left_line = line_through(noisy(project(line_a, false, c)), noisy(project(line_b, false, c)));
  f.right_line = line_through(noisy(project(line_a, true, c)), noisy(project(line_b, true, c)));
  return f;
}

Pose3 car_motion() {
  Pose3 m = Pose3::Identity();
  m.linear() = (Eigen::AngleAxisd(2.0 * std::numbers::pi / 180, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(0.5 * std::numbers::pi / 180, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  m.translation() = Eigen::Vector3d(0.05, -0.02, -1.0);  // forward: the scene comes 1 m closer
  return m;
}

// Segments of poles and oblique edges 4 to 40 m ahead, 2 to 5 m tall, each seen
// before and after the motion; the matched part slides along the line between the
// frames (a segment's ends are not features).
std::vector<LineCorrespondence> scene(const Pose3& motion, int count, double noise_px, unsigned seed) {
  const StereoCalibration c = kitti_like();
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> x(-8, 8), z(6, 40), lean(-0.8, 0.8), height(2, 5), slide(-0.15, 0.15);
  std::vector<LineCorrespondence> out;
  while (static_cast<int>(out.size()) < count) {
    const Eigen::Vector3d bottom(x(random), 1.5, z(random));
    const double h = height(random);
    const Eigen::Vector3d top = bottom + Eigen::Vector3d(lean(random) * h, -h, lean(random) * h * 0.3);
    const Eigen::Vector3d along = bottom - top;
    const Eigen::Vector3d moved_top = motion * top, moved_along = motion.linear() * along;
    const double s0 = slide(random), s1 = slide(random);
    LineCorrespondence pair;
    pair.previous = observe(static_cast<int>(out.size()), top, bottom, top, bottom, c, noise_px, random);
    pair.current = observe(static_cast<int>(out.size()), moved_top + s0 * moved_along,
                           moved_top + (1 + s1) * moved_along, moved_top, moved_top + moved_along, c, noise_px, random);
    out.push_back(pair);
  }
  return out;
}

double rotation_error_deg(const Pose3& a, const Pose3& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180 / std::numbers::pi;
}

TEST(OdometryMotion, RecoversAKnownMotionExactlyWithoutNoise) {
  const Pose3 truth = car_motion();
  const std::vector<LineCorrespondence> pairs = scene(truth, 40, 0.0, 1);
  const StereoCalibration c = kitti_like();
  for (const LineCorrespondence& p : pairs) EXPECT_LT(correspondence_error(p, truth, c), 1e-9);
  const MotionEstimate e = estimate_motion(pairs, c, OdometryParams{});
  ASSERT_TRUE(e.found);
  EXPECT_EQ(e.inliers.size(), pairs.size());
  EXPECT_LT(rotation_error_deg(e.motion, truth), 1e-6);
  EXPECT_LT((e.motion.translation() - truth.translation()).norm(), 1e-6);
  EXPECT_LT(e.rms_px, 1e-6);
}

TEST(OdometryMotion, RejectsInjectedOutliersUnderNoise) {
  const Pose3 truth = car_motion();
  std::vector<LineCorrespondence> pairs = scene(truth, 60, 0.3, 2);
  // 25 wrong associations: the current segments of other tracks, so every one is a
  // plausible line that the motion does not explain.
  const std::vector<LineCorrespondence> others = scene(truth, 25, 0.3, 3);
  std::set<int> outliers;
  for (std::size_t i = 0; i < others.size(); ++i) {
    outliers.insert(static_cast<int>(pairs.size()));
    pairs.push_back({others[i].previous, others[(i + 7) % others.size()].current});
  }
  const StereoCalibration c = kitti_like();
  // Started from rest, as the first moving frame of a sequence is.
  const MotionEstimate e = estimate_motion(pairs, c, OdometryParams{});
  ASSERT_TRUE(e.found);
  EXPECT_LT(rotation_error_deg(e.motion, truth), 0.05);
  EXPECT_LT((e.motion.translation() - truth.translation()).norm(), 0.02);
  int outliers_kept = 0;
  for (const int i : e.inliers) outliers_kept += outliers.count(i) ? 1 : 0;
  EXPECT_LE(outliers_kept, 1);
  EXPECT_GE(static_cast<int>(e.inliers.size()), 50);
}

TEST(OdometryMotion, TooFewCorrespondencesKeepThePrediction) {
  const Pose3 truth = car_motion();
  Pose3 prediction = Pose3::Identity();
  prediction.translation() = Eigen::Vector3d(0, 0, -0.9);
  OdometryParams params;
  const MotionEstimate e = estimate_motion(scene(truth, params.min_inliers - 1, 0.0, 4), kitti_like(), params, prediction);
  EXPECT_FALSE(e.found);
  EXPECT_TRUE(e.motion.isApprox(prediction));
  EXPECT_FALSE(estimate_motion({}, kitti_like(), params, prediction).found);
}

TEST(OdometryMotion, ParallelLinesAloneLeaveTheMotionAlongThemToThePrediction) {
  // Vertical poles say nothing about vertical motion: the damped fit keeps the
  // prediction's value there instead of drifting.
  Pose3 truth = Pose3::Identity();
  truth.translation() = Eigen::Vector3d(0.1, 0, -1.0);
  const StereoCalibration c = kitti_like();
  std::mt19937 random(5);
  std::uniform_real_distribution<double> x(-8, 8), z(6, 30);
  std::vector<LineCorrespondence> pairs;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d bottom(x(random), 1.5, z(random)), top = bottom - Eigen::Vector3d(0, 3, 0);
    pairs.push_back({observe(i, top, bottom, top, bottom, c, 0.0, random),
                     observe(i, truth * top, truth * bottom, truth * top, truth * bottom, c, 0.0, random)});
  }
  const MotionEstimate e = estimate_motion(pairs, c, OdometryParams{});
  ASSERT_TRUE(e.found);
  EXPECT_NEAR(e.motion.translation().x(), 0.1, 1e-4);
  EXPECT_NEAR(e.motion.translation().z(), -1.0, 1e-4);
  EXPECT_NEAR(e.motion.translation().y(), 0.0, 1e-3);
}

TEST(OdometryParams, ValidateRefusesNonsense) {
  EXPECT_NO_THROW(OdometryParams{}.validate());
  OdometryParams p;
  p.sample_size = 1;
  EXPECT_THROW(p.validate(), InputError);
  p = {};
  p.max_depth_m = p.min_depth_m;
  EXPECT_THROW(p.validate(), InputError);
  p = {};
  p.inlier_threshold_px = 0;
  EXPECT_THROW(p.validate(), InputError);
  p = {};
  p.min_inliers = 2;
  EXPECT_THROW(p.validate(), InputError);
}

}  // namespace
}  // namespace keystone
