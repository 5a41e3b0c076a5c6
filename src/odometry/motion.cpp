// Frame-to-frame motion from line correspondences: RANSAC over small samples, each
// fitted by Gauss-Newton on the point-to-line residuals, then a Huber-weighted
// refinement over the inliers.
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <limits>
#include <numeric>
#include <random>

#include "keystone/error.hpp"
#include "keystone/odometry.hpp"

namespace keystone {

namespace {

using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Jacobian = Eigen::Matrix<double, 1, 6>;

// Points closer than this to the camera plane do not project (behind the camera).
constexpr double kMinProjectionDepth = 0.1;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// The signed distance (px) of a camera-frame point, projected into the left view
// (right_view false) or the right one, from a line given in left-view rows, and its
// derivative with respect to the point.
struct LineDistance {
  double distance = 0;
  Eigen::RowVector3d d_point;
};

LineDistance line_distance(const Eigen::Vector3d& point, const Eigen::Vector3d& line, bool right_view,
                           const StereoCalibration& c) {
  const double x = right_view ? point.x() - c.baseline_m : point.x();
  const double u = c.fx * x / point.z() + c.cx + (right_view ? c.doffs : 0.0);
  const double v = c.fy * point.y() / point.z() + c.cy;
  const double a = line.x(), b = line.y();
  LineDistance r;
  r.distance = a * u + b * v + line.z();
  r.d_point << a * c.fx / point.z(), b * c.fy / point.z(), -(a * c.fx * x + b * c.fy * point.y()) / (point.z() * point.z());
  return r;
}

// Calls visit(distance, jacobian) for each of a correspondence's 8 residuals under
// the motion; the jacobian is with respect to a left perturbation
// (omega, delta t): motion' = exp(omega, delta t) * motion. Returns false (visiting
// nothing) when a moved end point falls behind a camera.
template <typename Visit>
bool visit_residuals(const LineCorrespondence& c, const Pose3& motion, const StereoCalibration& calibration,
                     Visit&& visit) {
  const Eigen::Matrix3d rotation = motion.rotation();
  const Pose3 inverse = motion.inverse();
  std::array<Eigen::Vector3d, 4> moved = {motion * c.previous.top, motion * c.previous.bottom,
                                          inverse * c.current.top, inverse * c.current.bottom};
  if (std::any_of(moved.begin(), moved.end(), [](const Eigen::Vector3d& p) { return p.z() < kMinProjectionDepth; })) {
    return false;
  }
  for (int k = 0; k < 4; ++k) {
    const bool forward = k < 2;  // previous ends into the current views
    // d(moved point) / d(omega, delta t): forward X = R P + t moves by omega x X + delta t;
    // backward X = R^T (Q - t) by -R^T (omega x Q + delta t).
    Eigen::Matrix<double, 3, 6> d_moved;
    if (forward) {
      d_moved << -skew(moved[k]), Eigen::Matrix3d::Identity();
    } else {
      const Eigen::Vector3d& source = k == 2 ? c.current.top : c.current.bottom;
      d_moved << rotation.transpose() * skew(source), -rotation.transpose();
    }
    const LineFeature& target = forward ? c.current : c.previous;
    for (const bool right_view : {false, true}) {
      const LineDistance r = line_distance(moved[k], right_view ? target.right_line : target.left_line, right_view,
                                           calibration);
      visit(r.distance, Jacobian(r.d_point * d_moved));
    }
  }
  return true;
}

Pose3 apply_update(const Vector6& delta, const Pose3& motion) {
  const Eigen::Vector3d omega = delta.head<3>();
  const double angle = omega.norm();
  Pose3 step = Pose3::Identity();
  if (angle > 0) step.linear() = Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
  step.translation() = delta.tail<3>();
  return step * motion;
}

// Gauss-Newton over the given correspondences from `start`; with huber_px > 0 the
// residuals are Huber-weighted (iteratively reweighted least squares). A small
// Levenberg damping keeps directions the lines do not constrain at the start's value.
Pose3 fit_motion(const std::vector<LineCorrespondence>& correspondences, const std::vector<int>& chosen,
                 const StereoCalibration& calibration, Pose3 motion, int iterations, double huber_px) {
  constexpr double kDamping = 1e-6;
  for (int it = 0; it < iterations; ++it) {
    Matrix6 normal = Matrix6::Zero();
    Vector6 gradient = Vector6::Zero();
    for (const int i : chosen) {
      visit_residuals(correspondences[static_cast<std::size_t>(i)], motion, calibration,
                      [&](double r, const Jacobian& j) {
                        const double w = huber_px > 0 && std::abs(r) > huber_px ? huber_px / std::abs(r) : 1.0;
                        normal.noalias() += w * j.transpose() * j;
                        gradient.noalias() += w * r * j.transpose();
                      });
    }
    normal.diagonal().array() += kDamping * (normal.diagonal().array() + 1.0);
    const Vector6 delta = normal.ldlt().solve(-gradient);
    if (!delta.allFinite()) break;
    motion = apply_update(delta, motion);
    if (delta.norm() < 1e-10) break;
  }
  return motion;
}

std::vector<int> inliers_of(const std::vector<LineCorrespondence>& correspondences, const Pose3& motion,
                            const StereoCalibration& calibration, double threshold_px, double* score) {
  std::vector<int> inliers;
  double truncated = 0;  // MSAC: every residual counts, outliers at the threshold
  for (std::size_t i = 0; i < correspondences.size(); ++i) {
    const double e = correspondence_error(correspondences[i], motion, calibration);
    if (e <= threshold_px) inliers.push_back(static_cast<int>(i));
    truncated += std::min(e * e, threshold_px * threshold_px);
  }
  if (score != nullptr) *score = truncated;
  return inliers;
}

// Hypotheses needed to draw one all-inlier sample with 99.9 % confidence.
int needed_iterations(double inlier_share, int sample_size) {
  const double all_inliers = std::pow(inlier_share, sample_size);
  if (all_inliers >= 1) return 1;
  if (all_inliers <= 0) return std::numeric_limits<int>::max();
  return static_cast<int>(std::ceil(std::log(1e-3) / std::log1p(-all_inliers)));
}

}  // namespace

void OdometryParams::validate() const {
  stereo.validate();
  tracking.validate();
  require(min_depth_m > 0 && max_depth_m > min_depth_m && std::isfinite(max_depth_m),
          "odometry: need 0 < min depth < max depth");
  require(min_segment_length >= 0 && std::isfinite(min_segment_length), "odometry: min segment length must be >= 0");
  require(sample_size >= 2, "odometry: a RANSAC sample needs at least 2 lines");
  require(ransac_iterations >= 1, "odometry: RANSAC needs at least 1 iteration");
  require(inlier_threshold_px > 0 && std::isfinite(inlier_threshold_px), "odometry: inlier threshold must be > 0 px");
  require(sample_iterations >= 1 && refine_iterations >= 0, "odometry: need >= 1 sample and >= 0 refinement iterations");
  require(huber_px > 0 && std::isfinite(huber_px), "odometry: Huber threshold must be > 0 px");
  require(min_inliers >= sample_size, "odometry: min inliers must be at least the sample size");
}

double correspondence_error(const LineCorrespondence& c, const Pose3& motion, const StereoCalibration& calibration) {
  double sum = 0;
  int count = 0;
  const bool projected = visit_residuals(c, motion, calibration, [&](double r, const Jacobian&) {
    sum += r * r;
    ++count;
  });
  return projected ? std::sqrt(sum / count) : std::numeric_limits<double>::infinity();
}

MotionEstimate estimate_motion(const std::vector<LineCorrespondence>& correspondences,
                               const StereoCalibration& calibration, const OdometryParams& params,
                               const Pose3& prediction) {
  MotionEstimate best;
  best.motion = prediction;
  const int n = static_cast<int>(correspondences.size());
  if (n < std::max(params.sample_size, params.min_inliers)) return best;

  // The prediction itself is the first hypothesis: a smooth ride needs no luck.
  double best_score = 0;
  best.inliers = inliers_of(correspondences, prediction, calibration, params.inlier_threshold_px, &best_score);
  std::mt19937_64 random(params.seed);
  std::vector<int> all(static_cast<std::size_t>(n));
  std::iota(all.begin(), all.end(), 0);
  std::vector<int> sample;
  int needed = params.ransac_iterations;
  for (int it = 0; it < std::min(needed, params.ransac_iterations); ++it) {
    sample.clear();
    std::sample(all.begin(), all.end(), std::back_inserter(sample), params.sample_size, random);
    const Pose3 hypothesis =
        fit_motion(correspondences, sample, calibration, prediction, params.sample_iterations, /*huber_px=*/0);
    double score = 0;
    std::vector<int> inliers = inliers_of(correspondences, hypothesis, calibration, params.inlier_threshold_px, &score);
    if (score < best_score) {
      best_score = score;
      best.motion = hypothesis;
      best.inliers = std::move(inliers);
      needed = needed_iterations(static_cast<double>(best.inliers.size()) / n, params.sample_size);
    }
  }
  if (static_cast<int>(best.inliers.size()) < params.sample_size) return best;

  // Refine over the inliers, choose them again under the refined motion, refine again.
  for (int round = 0; round < 2; ++round) {
    best.motion = fit_motion(correspondences, best.inliers, calibration, best.motion, params.refine_iterations,
                             params.huber_px);
    best.inliers = inliers_of(correspondences, best.motion, calibration, params.inlier_threshold_px, nullptr);
    if (static_cast<int>(best.inliers.size()) < params.sample_size) break;
  }
  double sum = 0;
  for (const int i : best.inliers) {
    const double e = correspondence_error(correspondences[static_cast<std::size_t>(i)], best.motion, calibration);
    sum += e * e;
  }
  best.rms_px = best.inliers.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(best.inliers.size()));
  best.found = static_cast<int>(best.inliers.size()) >= params.min_inliers;
  if (!best.found) best.motion = prediction;
  return best;
}

}  // namespace keystone
