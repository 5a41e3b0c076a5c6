// Line-segment repeatability against stereo ground truth.
//
// A left segment is "repeated" when the right image's detector found the same
// physical edge where the ground-truth disparity says it must be. Precisely:
//
//   1. Sampling. Each left segment is sampled every pixel or less along its length:
//      n = max(1, ceil(length)) + 1 evenly spaced points from p1 to p2 inclusive.
//   2. Ground truth. A sample has known ground truth when its nearest pixel
//      (rounded x, y) lies in the disparity image, the disparity there is finite,
//      and the shifted position x - d is still inside the image (x - d >= -0.5);
//      otherwise the right camera's view of it is unknown and the sample is left out.
//      A known sample is moved to (x - d, y) in the right image.
//   3. Evaluated. A segment is evaluated when at least half its samples are known
//      (2 * known >= n). Segments that are not evaluated count neither way.
//   4. Repeated. An evaluated segment is repeated when at least half its known
//      samples (2 * hits >= known) lie within max_distance (Euclidean, to the closed
//      segment, not its infinite line) of ONE AND THE SAME right segment whose
//      direction differs from the left segment's by at most max_angle.
//   5. Directions. Directions are taken from p1 -> p2 (the LineSegment::angle field
//      is not read). With directed = true they are compared modulo 360 degrees,
//      which for keystone::extract_lines segments (brighter side on the right) also
//      demands the same edge polarity. Detectors with another or no direction
//      convention (OpenCV's LSD and FLD) must be compared with directed = false,
//      modulo 180 degrees; use undirected for any comparison across detectors so
//      that all are judged alike.
//
// repeatability = repeated / evaluated (0 when nothing is evaluated). It is one-sided
// (left segments looked for in the right set), and a detector reporting few, strong
// segments is favoured over one reporting many: read it beside the segment counts.
//
// Cost: the right segments are bucketed once into a grid of 8 px cells (each segment
// is entered in every cell that holds a point within max_distance of it), so each
// sample tests only the few right segments near it: about O(samples + right cells).
#pragma once

#include <numbers>
#include <vector>

#include "keystone/image.hpp"
#include "keystone/lines.hpp"

namespace keystone {

struct LineRepeatabilityParams {
  double max_distance = 1.0;                     // pixels
  double max_angle = 10.0 * std::numbers::pi / 180;  // radians
  bool directed = true;                          // compare p1 -> p2 directions modulo 2 pi (else modulo pi)

  void validate() const;  // throws InputError: max_distance >= 0, max_angle in [0, pi]
};

struct LineRepeatability {
  int segments = 0;   // left segments given
  int evaluated = 0;  // of those, segments with known ground truth on at least half their samples
  int repeated = 0;   // of those, segments found again in the right set
  double fraction() const { return evaluated > 0 ? static_cast<double>(repeated) / evaluated : 0.0; }
};

// left_disparity: the left view's ground truth in pixels, +inf (or any non-finite
// value) where unknown, in the coordinates of the left segments.
LineRepeatability evaluate_line_repeatability(const std::vector<LineSegment>& left,
                                              const std::vector<LineSegment>& right,
                                              ImageView<const GrayF> left_disparity,
                                              const LineRepeatabilityParams& params = {});

// The fraction alone: evaluate_line_repeatability(...).fraction().
double line_repeatability(const std::vector<LineSegment>& left, const std::vector<LineSegment>& right,
                          ImageView<const GrayF> left_disparity, double max_distance = 1.0,
                          double max_angle = 10.0 * std::numbers::pi / 180, bool directed = true);

}  // namespace keystone
