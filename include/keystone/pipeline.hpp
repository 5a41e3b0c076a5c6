// Every perception Keystone has, run on one rectified stereo frame after another:
// the core of the live loop (`keystone run`). Regions (the six-stage pipeline),
// lines (semi-dense line stereo with the frame-to-frame tracks) and faces (Haar
// cascade with the distance of each face), each optional, each timed.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "keystone/calibration.hpp"
#include "keystone/cascade.hpp"
#include "keystone/face_distance.hpp"
#include "keystone/faces.hpp"
#include "keystone/image.hpp"
#include "keystone/line_stereo.hpp"
#include "keystone/line_track.hpp"
#include "keystone/odometry.hpp"
#include "keystone/regions.hpp"

namespace keystone {

struct PerceptionParams {
  bool regions = false;
  // The region pipeline runs on the frame average-pooled by this factor: its cost
  // grows with the pixel count while its regions stay the same; 2 turns 640x480
  // into the paper's 320x240.
  int region_scale = 2;
  // The robot preset: disparity and vertical bands, mutual best, ratio test.
  RegionStereoParams region = RegionStereoParams::robot();

  bool lines = false;
  LineStereoParams line;
  // Tracking pairs the left view's segments from frame to frame (its own extraction
  // parameters are not used: the stereo matcher's segments are tracked).
  LineTrackParams track;

  // Ego-motion from the line perception's matches and tracks (keystone/odometry.hpp):
  // needs lines and a calibration. Its own stereo and tracking parameters are not
  // used; the rest (depth range, RANSAC) is.
  bool odometry = false;
  OdometryParams motion;

  // Faces run when the Perception has a cascade; their distance needs a calibration.
  FaceDistanceParams faces;

  // 1: every perception in turn on the calling thread. 2: the regions on a second
  // thread while lines, tracks and faces run on the calling one (a two-core board).
  int threads = 1;

  void validate() const;
};

struct PerceptionTiming {
  double gray = 0, regions = 0, lines = 0, tracking = 0, odometry = 0, faces = 0, total = 0;  // ms
};

struct FramePerception {
  int width = 0, height = 0;
  std::optional<RegionStereoResult> regions;  // in the pooled frame's pixels (region_scale)
  int region_scale = 1;
  std::optional<LineStereoResult> lines;
  std::vector<TrackedSegment> tracks;  // one per left segment of lines, in its order
  std::optional<OdometryFrame> odometry;
  // With a calibration every face carries its distance; without one only its box
  // (match.found false, distance +inf).
  std::optional<std::vector<FaceDistance>> faces;
  PerceptionTiming timing;
};

// Holds what lasts from frame to frame: the face detector's buffers and the line
// tracks. One object per camera stream and thread.
class Perception {
 public:
  // cascade: faces are detected when given; calibration: of the rectified frames, for
  // face distances and depths (frames of another size use it scaled, see
  // StereoCalibration::for_image_size).
  Perception(const PerceptionParams& params, std::optional<HaarCascade> cascade,
             std::optional<StereoCalibration> calibration);

  // One rectified pair of equal size. Gray pairs give the same results as their
  // expansion to RGB would, without the expansion.
  FramePerception process(ImageView<const Rgb8> left, ImageView<const Rgb8> right);
  FramePerception process(ImageView<const Gray8> left, ImageView<const Gray8> right);
  FramePerception process(const Photo& left, const Photo& right);  // views of one kind

  const std::optional<StereoCalibration>& calibration() const { return calibration_; }

 private:
  PerceptionParams params_;
  std::optional<FaceDetector> detector_;
  std::optional<StereoCalibration> calibration_;
  LineTracker tracker_;
  std::optional<StereoOdometry> odometry_;  // made at the first frame, for its size

  template <typename Pixel>
  FramePerception process_views(ImageView<const Pixel> left, ImageView<const Pixel> right);
};

// The frame's record, one line of `keystone run`'s frames.jsonl (without the
// source's fields). Positions and disparities are in the frame's pixels, depths in
// metres (null without a calibration or at infinity):
// {"width","height",
//  "regions":{"matches":[{"centroid":[x,y],"area","disparity","dy","similarity","depth_m"}],"dy"},
//  "lines":{"left_segments","right_segments","dy","dy_slope","density",
//           "matches":[{"left":[x1,y1,x2,y2],"disparity":[d1,d2],"confidence","track","age","depth_m":[z1,z2]}],
//           "tracks":n, "tracked_5":n},
//  "odometry":{"pose":[3x4 camera-to-world, row-major],"features","correspondences","inliers","rms_px","bridged"},
//  "faces":[{"box","patch","disparity","dy","distance_m","confidence","zncc","second_zncc"}],
//  "timing_ms":{"gray","regions","lines","tracking","odometry","faces","total"}}
// Absent perceptions are absent keys.
nlohmann::json perception_record(const FramePerception& frame, const std::optional<StereoCalibration>& calibration);

// The left view with the matched regions' hulls (thin, own colours), the matched
// line segments coloured by disparity from blue (0) to red (max_disparity) and the
// face boxes in white.
Image<Rgb8> draw_perception(const Photo& left, const FramePerception& frame, double max_disparity);

}  // namespace keystone
