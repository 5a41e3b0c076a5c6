// Stereo visual odometry from tracked stereo line segments, its evaluation against
// GPS/IMU poses, and an occupancy grid of the ground plane built with its poses.
//
// One frame goes through:
//   1. line_stereo() on the rectified pair: matched left / right segments with the
//      disparity at the ends of their common rows,
//   2. LineTracker::track() on the left segments: stable track ids,
//   3. each matched segment is triangulated into a 3-D segment (its two ends),
//   4. segments of the same track in the previous and the current frame form a
//      correspondence; RANSAC draws sample_size of them, fits the motion to the
//      sample by Gauss-Newton from the constant-velocity prediction, and counts
//      the correspondences it explains; the best hypothesis is refined over its
//      inliers by iteratively reweighted (Huber) Gauss-Newton, and the inliers are
//      chosen again,
//   5. the motion is chained into the camera's pose; a frame whose motion cannot be
//      estimated (too few correspondences or inliers) takes the previous motion
//      (constant velocity) and is reported as bridged.
//
// The residuals suit lines: a 3-D segment of one frame, moved by the motion and
// projected into both views of the other frame, should have its two ends on the
// infinite 2-D lines of the same track's segments there (point-to-line distance,
// px), however far the ends slid along the line. Both directions are used
// (previous segment into the current views, current into the previous views), so
// triangulation noise of either frame weighs alike: 8 residuals per correspondence.
//
// Conventions:
//   - Camera frame: the left (reference) rectified camera, metres, origin at its
//     optical centre, x right, y down, z forward (as in depth.hpp).
//   - A motion maps points of the previous camera frame into the current one:
//     X_current = motion * X_previous.
//   - A pose is camera-to-world: X_world = pose * X_camera; the world is the left
//     camera of frame 0 (its pose is the identity). pose_t = pose_{t-1} * motion^-1.
//   - KITTI pose text: each frame's pose as 12 numbers on a line, the 3 x 4 matrix
//     [R | t] row by row.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "keystone/calibration.hpp"
#include "keystone/image.hpp"
#include "keystone/line_stereo.hpp"
#include "keystone/line_track.hpp"

namespace keystone {

using Pose3 = Eigen::Isometry3d;
using Trajectory = std::vector<Pose3, Eigen::aligned_allocator<Pose3>>;

struct OdometryParams {
  // Line stereo for a rectified pair of a car or robot: disparities up to 128 px
  // (KITTI: 3 m away), no shake search (the pair is rectified).
  LineStereoParams stereo = [] {
    LineStereoParams p;
    p.max_disparity = 128;
    p.max_dy = 0;
    return p;
  }();
  LineTrackParams tracking;
  // Triangulated ends must lie between min_depth_m and max_depth_m: far ends
  // carry little but noise (KITTI: 60 m is a disparity of 6.5 px).
  double min_depth_m = 1.0;
  double max_depth_m = 60.0;
  // A matched part shorter than this (px, left view) is not used: its direction is
  // ill-determined.
  double min_segment_length = 10.0;
  // RANSAC: sample size (2 non-parallel lines determine the motion; 3 make the
  // fit of a sample less fragile), hypotheses drawn, and the residual (rms of a
  // correspondence's 8 point-to-line distances, px) within which it is an inlier.
  int sample_size = 3;
  int ransac_iterations = 300;
  double inlier_threshold_px = 1.5;
  // Gauss-Newton iterations fitting a sample, and refining over the inliers;
  // residuals beyond huber_px are down-weighted in the refinement.
  int sample_iterations = 4;
  int refine_iterations = 10;
  double huber_px = 1.0;
  // A frame with fewer correspondences or inliers than this is bridged.
  int min_inliers = 10;
  // Seed of the RANSAC sampler: a run is repeatable.
  std::uint64_t seed = 1;

  void validate() const;
};

// A matched stereo segment triangulated: its 3-D ends (camera frame, metres), and
// the infinite 2-D lines of its left and right segments, as a x + b y + c = 0 with
// a^2 + b^2 = 1, in left-image pixel coordinates (the right line shifted by the
// estimated vertical offset, so it is the line in row coordinates of the left view).
struct LineFeature {
  int track = 0;
  Eigen::Vector3d top, bottom;
  Eigen::Vector3d left_line, right_line;
};

// The segment's 3-D ends: the matched part of each stereo match, triangulated with
// the calibration, and kept when both ends' depths lie within the parameters'
// range. `tracks` are the tracker's results for result.left, in the same order.
std::vector<LineFeature> triangulate_line_features(const LineStereoResult& result,
                                                   const std::vector<TrackedSegment>& tracks,
                                                   const StereoCalibration& calibration, const OdometryParams& params);

// The same track seen in two frames.
struct LineCorrespondence {
  LineFeature previous, current;
};
std::vector<LineCorrespondence> associate_line_features(const std::vector<LineFeature>& previous,
                                                        const std::vector<LineFeature>& current);

// The rms of a correspondence's 8 point-to-line distances (px) under a motion.
double correspondence_error(const LineCorrespondence& c, const Pose3& motion, const StereoCalibration& calibration);

struct MotionEstimate {
  Pose3 motion = Pose3::Identity();  // previous camera frame -> current
  std::vector<int> inliers;          // indices of the correspondences it explains
  double rms_px = 0;                 // residual rms over the inliers
  bool found = false;                // false: fewer than min_inliers (motion = prediction)
};

// RANSAC over the correspondences, then refinement over the inliers. `prediction`
// (e.g. the previous frame's motion) starts every fit.
MotionEstimate estimate_motion(const std::vector<LineCorrespondence>& correspondences,
                               const StereoCalibration& calibration, const OdometryParams& params,
                               const Pose3& prediction = Pose3::Identity());

struct OdometryTiming {
  double stereo = 0, tracking = 0, motion = 0, total = 0;  // ms
};

struct OdometryFrame {
  Pose3 pose = Pose3::Identity();    // camera-to-world
  Pose3 motion = Pose3::Identity();  // from the previous frame (identity for the first)
  int features = 0;                  // triangulated segments
  int correspondences = 0;           // of them, tracked from the previous frame
  int inliers = 0;
  double rms_px = 0;
  bool bridged = false;  // motion taken from the previous frame: too few inliers
  OdometryTiming timing;
};

// Frame-to-frame odometry over a sequence of rectified stereo pairs of one size.
class StereoOdometry {
 public:
  StereoOdometry(const StereoCalibration& calibration, const OdometryParams& params = {});

  OdometryFrame process(ImageView<const Gray8> left, ImageView<const Gray8> right);
  // The same from stereo matches and their tracks made elsewhere (the live loop's
  // line perception, with its own parameters): triangulation, association and
  // motion only; the tracks are one per left segment of `stereo`, in its order.
  OdometryFrame update(const LineStereoResult& stereo, const std::vector<TrackedSegment>& tracks);
  // The stereo result of the frame last processed (its disparity map feeds the map).
  const LineStereoResult& last_stereo() const { return stereo_; }

 private:
  StereoCalibration calibration_;
  OdometryParams params_;
  LineTracker tracker_;
  LineStereoResult stereo_;
  std::vector<LineFeature> previous_;
  Pose3 pose_ = Pose3::Identity();
  Pose3 velocity_ = Pose3::Identity();
  bool first_ = true;
};

// KITTI odometry pose text of a trajectory: one line of 12 numbers per pose.
std::string kitti_pose_text(const Trajectory& poses);
// And back: every non-empty line 12 finite numbers (a 3x4 row-major pose whose
// rotation is orthonormal to 1e-6), or an InputError naming `name` and the line.
Trajectory parse_kitti_pose_text(std::string_view text, const std::string& name);

// ---- Evaluation against GPS/IMU ---------------------------------------------------

// One OXTS record's position and attitude (the first six values of a KITTI
// oxts/data/*.txt line): degrees, metres, radians.
struct OxtsRecord {
  double lat = 0, lon = 0, alt = 0, roll = 0, pitch = 0, yaw = 0;
};
OxtsRecord parse_oxts_record(std::string_view text, const std::string& name);

// IMU poses as the KITTI raw devkit's convertOxtsToPose computes them: Mercator
// position with the scale of the first latitude, rotation Rz(yaw) Ry(pitch)
// Rx(roll), all relative to the first record (whose pose is the identity).
Trajectory oxts_to_imu_poses(const std::vector<OxtsRecord>& records);

// The ground truth of a KITTI raw drive in Keystone's convention: the poses of the
// rectified left camera (camera 0 after R_rect_00) relative to its first pose,
// from the OXTS records with T_cam_imu = R_rect_00 * T_cam_velo * T_velo_imu read
// from calib_imu_to_velo.txt, calib_velo_to_cam.txt and calib_cam_to_cam.txt in
// `calib_dir`. Each camera pose is T_cam_imu * imu_pose * T_cam_imu^-1.
//
// The devkit pairs the i-th OXTS record with the i-th image. The records of a
// synced drive are not evenly spaced (0.10 and 0.11 s apart) while the camera's
// frames are (0.103 s), so at 10 m/s a record lies up to ~7 cm from where the
// camera was. With at_image_times the IMU poses are instead interpolated at the
// left camera's timestamps (image_00/timestamps.txt).
Pose3 read_kitti_cam_to_imu(const std::filesystem::path& calib_dir);
Trajectory kitti_ground_truth(const std::filesystem::path& drive, const std::filesystem::path& calib_dir,
                              bool at_image_times = false);

// Seconds since the first line's midnight of a KITTI timestamps.txt
// ("YYYY-MM-DD HH:MM:SS.fraction" a line); times must not decrease, and there must
// be one. The frame sources read image_00/timestamps.txt with it too.
std::vector<double> parse_kitti_timestamps(std::string_view text, const std::string& name);
std::vector<double> read_kitti_timestamps(const std::filesystem::path& path);
// The poses at times `at`, interpolated between poses known at increasing `times`
// (translation linearly, rotation by slerp), held at the ends beyond them.
Trajectory interpolate_poses(const Trajectory& poses, const std::vector<double>& times, const std::vector<double>& at);

// The KITTI odometry benchmark's relative errors (devkit calcSequenceErrors): from
// every step-th frame, for each length, the first frame at least that far along the
// ground truth path closes a sub-sequence; its relative pose error is measured as
// translation in percent of the length and rotation in degrees per metre.
struct SegmentError {
  int first = 0, last = 0;
  double length_m = 0;
  double translation_percent = 0;
  double rotation_deg_per_m = 0;
};
struct TrajectoryErrors {
  std::vector<SegmentError> segments;
  double translation_percent = 0;  // mean over the segments
  double rotation_deg_per_m = 0;
  double path_length_m = 0;  // of the ground truth
};
TrajectoryErrors relative_errors(const Trajectory& estimate, const Trajectory& ground_truth,
                                 const std::vector<double>& lengths_m, int step = 1);

// Both trajectories from above (x to the right, z up the page), as SVG.
std::string trajectory_svg(const Trajectory& estimate, const Trajectory& ground_truth);

// ---- Occupancy grid of the ground plane -------------------------------------------

struct OccupancyParams {
  double resolution_m = 0.2;  // side of a cell
  // The ground lies camera_height_m below the world frame's origin (y down; the
  // KITTI camera is 1.65 m above the road). A point between min_obstacle_m and
  // max_obstacle_m above it is an obstacle; lower points are ground (free).
  double camera_height_m = 1.65;
  double min_obstacle_m = 0.3;
  double max_obstacle_m = 2.5;
  // Points further than this from the camera are not used (their depth is noise).
  double max_range_m = 30.0;
  // Every pixel_step-th pixel of the disparity map in each direction is used.
  int pixel_step = 2;
  // Log-odds added by an obstacle point to its cell and by a ray passing a cell.
  double hit_log_odds = 0.85;
  double miss_log_odds = -0.4;
  // Grids larger than this many cells on a side are refused.
  int max_cells = 8192;

  void validate() const;
};

// Log-odds occupancy on the world's x-z plane, grown as points arrive.
class OccupancyGrid {
 public:
  explicit OccupancyGrid(const OccupancyParams& params = {});

  // The pixels of a disparity map with a finite depth, moved into the world by the
  // camera pose: obstacles mark their cell occupied and the cells on the way from
  // the camera free; ground points mark their cell free.
  void add(ImageView<const GrayF> disparity, const StereoCalibration& calibration, const Pose3& pose);
  // The grid as an image (x to the right, z up; white free, black occupied, gray
  // unknown), the camera path drawn over it in red, covering the cells seen and the
  // path. log_odds(x, z) is the cell's value (0 unknown).
  Image<Rgb8> render(const Trajectory& path) const;
  double log_odds(double x_m, double z_m) const;

 private:
  struct Cell {
    int ix = 0, iz = 0;
  };
  Cell cell_of(double x_m, double z_m) const;
  void update(Cell c, double delta);

  static std::int64_t key(Cell c);

  OccupancyParams params_;
  std::unordered_map<std::int64_t, float> cells_;  // only the cells seen
};

}  // namespace keystone
