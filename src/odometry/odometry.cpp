// The odometry of a sequence: stereo, tracking, triangulation and motion per frame,
// chained into camera poses; frames without a motion are bridged.
#include <cstdio>

#include "calib/parse.hpp"
#include "core/text_lines.hpp"
#include "keystone/error.hpp"
#include "keystone/odometry.hpp"
#include "keystone/timing.hpp"

namespace keystone {

StereoOdometry::StereoOdometry(const StereoCalibration& calibration, const OdometryParams& params)
    : calibration_(calibration), params_(params), tracker_(params.tracking) {
  params_.validate();
  calibration_.validate("calibration");
}

OdometryFrame StereoOdometry::process(ImageView<const Gray8> left, ImageView<const Gray8> right) {
  Stopwatch total, stage;
  line_stereo(left, right, params_.stereo, stereo_);
  const double stereo_ms = stage.lap_ms();
  const std::vector<TrackedSegment> tracks = tracker_.track(left, stereo_.left);
  const double tracking_ms = stage.lap_ms();
  OdometryFrame frame = update(stereo_, tracks);
  frame.timing.stereo = stereo_ms;
  frame.timing.tracking = tracking_ms;
  frame.timing.total = total.lap_ms();
  return frame;
}

OdometryFrame StereoOdometry::update(const LineStereoResult& stereo, const std::vector<TrackedSegment>& tracks) {
  OdometryFrame frame;
  Stopwatch stage;
  std::vector<LineFeature> features = triangulate_line_features(stereo, tracks, calibration_, params_);
  frame.features = static_cast<int>(features.size());
  if (!first_) {
    const std::vector<LineCorrespondence> correspondences = associate_line_features(previous_, features);
    const MotionEstimate estimate = estimate_motion(correspondences, calibration_, params_, velocity_);
    frame.correspondences = static_cast<int>(correspondences.size());
    frame.inliers = static_cast<int>(estimate.inliers.size());
    frame.rms_px = estimate.rms_px;
    frame.bridged = !estimate.found;
    // A bridged frame keeps the previous motion: constant velocity.
    frame.motion = estimate.found ? estimate.motion : velocity_;
    velocity_ = frame.motion;
    pose_ = pose_ * frame.motion.inverse();
  }
  first_ = false;
  previous_ = std::move(features);
  frame.pose = pose_;
  frame.timing.motion = stage.lap_ms();
  frame.timing.total = frame.timing.motion;
  return frame;
}

std::string kitti_pose_text(const Trajectory& poses) {
  std::string text;
  char number[32];
  for (const Pose3& pose : poses) {
    const Eigen::Matrix<double, 3, 4> m = pose.matrix().topRows<3>();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) {
        std::snprintf(number, sizeof number, "%.9e", m(r, c));
        text += number;
        text += r == 2 && c == 3 ? '\n' : ' ';
      }
    }
  }
  return text;
}

Trajectory parse_kitti_pose_text(std::string_view text, const std::string& name) {
  Trajectory poses;
  for_each_line(text, [&](std::string_view line, int number) {
    const std::string where = "line " + std::to_string(number);
    const std::vector<double> values = calib::parse_numbers(line, name, where);
    if (values.empty()) return;
    require(values.size() == 12, name + ": " + where + " has " + std::to_string(values.size()) +
                                     " numbers; a pose is 12 (3x4, row-major)");
    Pose3 pose = Pose3::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) pose.matrix()(r, c) = values[static_cast<std::size_t>(r * 4 + c)];
    }
    const Eigen::Matrix3d rotation = pose.linear();
    require((rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-6,
            name + ": " + where + ": the rotation is not orthonormal");
    poses.push_back(pose);
  });
  return poses;
}

}  // namespace keystone
