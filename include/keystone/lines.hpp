// Line segments from integral images and Haar features (McKinnon & Baltes 2008,
// "Fast line-segment extraction for semi-dense stereo matching").
//
// The extraction runs the paper's five stages:
//   1. integral image of the gray image,
//   2. Haar gradient features: the difference of two adjacent boxes, horizontal
//      and vertical, at a chosen scale: above scale 1, eight table look-ups each
//      whatever the scale; at scale 1 each box is three pixels, summed from the
//      pixels themselves to the same sums, and stage 1 runs only for a caller that
//      keeps the table,
//   3. gradient thinning: a pixel stays only where its gradient magnitude peaks
//      across the edge; of those, only pixels in a group of four or more that
//      agree in orientation with a neighbour go on (three where min_length is at
//      most 2 sqrt(2); smaller groups make no segment),
//   4. binary segmentation: thinned pixels are grouped into line-support regions
//      of 8-connected pixels whose gradient orientation agrees, and a line is
//      fitted to each (principal axis, sub-pixel end points),
//   5. overlap cleanup: collinear fragments that overlap or nearly touch are
//      merged, and segments lying on a longer one are dropped.
//
// Coordinates: pixel centres at integer (x, y), y down. A segment runs from p1 to
// p2 with the brighter side on its right (looking from p1 to p2, y down), so the
// direction tells the edge's polarity.
//
// Thread safety: extract_lines keeps no state between calls; any number of threads
// may run it at once, on different images or the same one, each with its own
// IntegralSum where the overload that hands the table back is used.
#pragma once

#include <numbers>
#include <vector>

#include "keystone/geometry.hpp"
#include "keystone/image.hpp"
#include "keystone/integral.hpp"

namespace keystone {

struct LineParams {
  // Half-width of the Haar boxes: the gradient at a pixel compares the box of
  // scale x (2 scale + 1) pixels on one side with the box on the other. 1 is
  // Prewitt-like; larger scales see coarser, noisier edges.
  int haar_scale = 1;
  // Smallest gradient kept, as the mean gray-level difference between the two
  // boxes. Webcam noise is a few levels; 8 keeps edges of real contrast.
  double min_gradient = 8.0;
  // Pixels join a line-support region while their gradient orientation is within
  // this angle of the region's (radians); 22.5 degrees as in LSD.
  double angle_tolerance = std::numbers::pi / 8;
  // Thinned pixels whose edge runs within this angle of horizontal (radians) are
  // dropped, 0 keeps every one. A stereo matcher on horizontal scanlines has no use
  // for near-horizontal segments: it sets this to save growing them.
  double min_edge_angle = 0;
  // Shortest segment reported, in pixels.
  double min_length = 10.0;
  // A region whose pixels spread more than this across the fitted line (rms, px)
  // is not a line (a corner, a blob of texture): dropped.
  double max_width = 1.0;
  // Cleanup: two segments merge when their directions differ by at most
  // merge_angle (radians), each end point lies within merge_distance px of the
  // other's line, and the gap between them along the line is at most merge_gap px.
  double merge_angle = 2.0 * std::numbers::pi / 180;
  double merge_distance = 1.5;
  double merge_gap = 4.0;

  void validate() const;
};

struct LineSegment {
  Point2 p1, p2;
  double angle = 0;     // direction of p1 -> p2, radians in (-pi, pi], y down
  double length = 0;    // pixels
  double strength = 0;  // mean Haar gradient magnitude along the segment, gray levels
  int support = 0;      // thinned pixels that support it
};

// Stages 1 to 3 run band by band down the image; each figure sums a stage over the
// bands. `integral` is about 0 where stage 1 does not run (scale 1, no table kept).
// `thinning` includes the agreement test and listing the thinned pixels for the
// segmentation.
struct LineTiming {
  double integral = 0, gradients = 0, thinning = 0, segmentation = 0, cleanup = 0, total = 0;  // ms
};

struct LineExtraction {
  std::vector<LineSegment> segments;
  LineTiming timing;
};

LineExtraction extract_lines(ImageView<const Gray8> image, const LineParams& params = {});
// The same, also handing back stage 1's integral image of `image`, for a caller
// that reads more box sums from it (the line tracker's descriptors).
LineExtraction extract_lines(ImageView<const Gray8> image, const LineParams& params, IntegralSum& integral);

}  // namespace keystone
