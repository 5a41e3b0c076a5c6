// The distance to each face in a rectified stereo pair.
//
// Faces are found in the left image by the Haar detector (faces.hpp). A central
// part of each box (the sides and top of a detection hold background or hair at
// another depth) is then searched for in the right image along its epipolar band:
// every disparity from 0 to the largest that keeps the patch inside the right image
// (or max_disparity), at every row offset within +-vertical_tolerance (residual
// rectification error), scored by zero-mean normalised cross-correlation (ZNCC),
// which ignores the gain and offset differences between two cameras. The best
// disparity is refined to subpixel precision by a parabola through the scores at
// d - 1, d, d + 1, and turned into metres by the calibration.
#pragma once

#include <vector>

#include "keystone/calibration.hpp"
#include "keystone/faces.hpp"
#include "keystone/image.hpp"

namespace keystone {

struct FaceDistanceParams {
  FaceDetectParams detection;  // OpenCV's defaults (faces.hpp)
  // Side of the matched patch as a fraction of the box's side, centred in the box;
  // 0.6 keeps to the eyes, nose and mouth, clear of background at the box's edges.
  double patch_fraction = 0.6;
  // Largest disparity searched, px; 0 = as far as the patch stays inside the right image.
  int max_disparity = 0;
  // Rows searched above and below the epipolar line in the right image, px.
  int vertical_tolerance = 2;
  // Disparities within this many pixels of the best are its own peak, not a rival,
  // when the second-best score is looked for.
  int peak_exclusion = 2;
  // Throws InputError for a value out of range.
  void validate() const;
};

// The best match of a patch in the right image.
struct PatchMatch {
  double disparity = 0;     // subpixel, left x - right x, px
  int dy = 0;               // right row - left row of the best match, px
  double score = -1;        // ZNCC of the best match, -1 .. 1
  double second_score = -1; // best ZNCC away from the peak (a rival match), -1 .. 1
  // 0 .. 1, the peak's lead over its best rival, max(0, score - max(0, second_score)):
  // high only for a strong and unambiguous match (a repeated texture scores ~0).
  double confidence = 0;
  bool found = false;       // false when the patch is flat or no disparity fits
};

struct FaceDistance {
  Rect box;                 // the detection in the left image
  Rect patch;               // the part of it that was matched
  PatchMatch match;
  double distance_m = 0;    // depth from the calibration; +inf when no match or at infinity
};

// The best match of left.sub(patch) in right, which has the left image's size.
PatchMatch match_patch(ImageView<const Gray8> left, ImageView<const Gray8> right, Rect patch,
                       const FaceDistanceParams& params = {});

// The central part of a box that is matched (patch_fraction of each side, at least 3 px).
Rect face_patch(Rect box, double patch_fraction);

// Every face the detector finds in left, with its distance. left and right are a
// rectified pair of the same size; calibration describes them (see
// StereoCalibration::for_image_size for resized images).
std::vector<FaceDistance> face_distances(FaceDetector& detector, ImageView<const Gray8> left,
                                         ImageView<const Gray8> right, const StereoCalibration& calibration,
                                         const FaceDistanceParams& params = {});

// The approach behaviour: drive towards the nearest measured face until it is
// desired_distance_m away, turning to keep it ahead. A proportional controller
// on the distance error and on the face's bearing, each command clamped.
struct ApproachParams {
  double desired_distance_m = 1.0;
  double forward_gain = 0.5;    // (m/s) per metre of distance error
  double turn_gain = 1.5;       // (rad/s) per radian of bearing
  double max_forward = 0.5;     // m/s, forwards and backwards
  double max_turn = 1.0;        // rad/s, either way
  double min_confidence = 0.1;  // faces whose match is less sure are not followed

  void validate() const;
};

struct ApproachCommand {
  int target = -1;              // index of the face followed; -1 = none (stand still)
  double distance_error_m = 0;  // its distance minus the desired one
  double bearing_rad = 0;       // angle of its centre from the optical axis, positive to the right
  double forward = 0;           // m/s, positive forwards
  double turn = 0;              // rad/s, positive to the left (counter-clockwise seen from above)
};

ApproachCommand approach(const std::vector<FaceDistance>& faces, const StereoCalibration& calibration,
                         const ApproachParams& params = {});

}  // namespace keystone
