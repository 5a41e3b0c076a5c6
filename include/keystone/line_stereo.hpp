// Semi-dense stereo from line segments (McKinnon & Baltes 2008): segments are
// extracted in both views and matched band by band with dynamic programming.
//
// One frame goes through:
//   1. extract_lines() on each view,
//   2. the shake estimate: the vertical offset (left y - right y), a shift and a
//      slope across the image, that best aligns the two views' row profiles,
//      searched within +-max_dy px, so cheap cameras that shake or turn need no
//      fixed epipolar lines: each scanline is followed in the right view along
//      y - offset(x),
//   3. per horizontal band (a scanline every band_height rows), the segments
//      crossing it, ordered by x, each described by the mean gray level of small
//      boxes on its two sides (summed on integral images kept only for the rows
//      the scanlines reach), its direction and strength; dynamic programming
//      pairs left and right crossings in order (the ordering constraint), paying
//      the descriptor distance for a pair and occlusion_cost for each crossing
//      left unpaired,
//   4. each left segment takes the right segment it was paired with in most
//      bands, when that choice is mutual; the pair is matched over the rows where
//      both segments exist (segments that overlap only partly still match),
//   5. the semi-dense map: disparity along every matched segment and a few pixels
//      beside it (at an occluding edge, on the side whose gray levels agreed
//      only), unknown (+inf) elsewhere.
//
// Segments within min_angle of horizontal are not matched: their crossing with
// a row slides along them, so their disparity is ill-determined.
//
// Thread safety: line_stereo and estimate_vertical_offset keep no state between
// calls; any number of threads may run them at once, each into a result of its own
// where the overload that refills one is used.
#pragma once

#include <numbers>
#include <vector>

#include "keystone/image.hpp"
#include "keystone/lines.hpp"

namespace keystone {

struct LineStereoParams {
  // Extraction as by default, but keeping segments from 5 px: short edges in
  // texture are many, and their matches survive the verification below. And none
  // of the pixels of edges within 10 degrees of horizontal, half of min_angle:
  // their segments would not be matched, and a segment at min_angle keeps its
  // pixels (their orientations scatter by less). 17 % less time on five Middlebury
  // pairs (best of 100 runs each), and 0.1 point of density less (docs/lines.md).
  LineParams lines = [] {
    LineParams p;
    p.min_length = 5;
    p.min_edge_angle = 10.0 * std::numbers::pi / 180;
    return p;
  }();
  // Disparity search range, px (left x - right x).
  double min_disparity = 0;
  double max_disparity = 64;
  // Shake tolerance: the vertical offset between the views is searched within
  // +-max_dy px (0: the pair is taken as rectified).
  int max_dy = 4;
  // Segments closer than this to horizontal are not matched (radians).
  double min_angle = 20.0 * std::numbers::pi / 180;
  // Rows between two matching scanlines; each scanline votes for its pairs. Every
  // third row, with one vote enough (min_votes): the verification below keeps the
  // map as accurate as every second row with two votes, in about 4 % less time
  // (docs/lines.md).
  int band_height = 3;
  // Side boxes: side_width px wide, 2 side_half_height + 1 rows tall, starting
  // side_gap px (measured across the segment) away from it, clear of the edge's blur.
  int side_width = 4;
  int side_half_height = 1;
  double side_gap = 1.5;
  // Directions of paired segments differ by at most this (radians); the direction
  // carries the polarity (see LineSegment), so opposite edges never pair.
  double max_angle_difference = 10.0 * std::numbers::pi / 180;
  // Cost of a pair: the smaller side difference plus other_side_weight times the
  // larger (at an occluding edge only the foreground side agrees), in gray
  // levels, plus angle_weight per degree of direction difference.
  double other_side_weight = 0.25;
  double angle_weight = 0.5;
  // Cost of leaving a crossing unpaired. A pair is worth making when it costs
  // less than two unpaired crossings.
  double occlusion_cost = 10;
  // A segment pair needs this many scanline votes to be reported.
  int min_votes = 1;
  // Verification: the pixels within verify_radius columns of a matched segment
  // must correlate (zero-mean normalised) at least min_agreement with the right
  // pixels the match's disparity points at; and the match's confidence must reach
  // min_confidence.
  int verify_radius = 3;
  double min_agreement = 0.8;
  double min_confidence = 0;
  // Map pixels painted beside a matched segment, on each side that lies on its
  // surface, beyond the segment's own pixels (those that look alike, below).
  int paint_width = 4;
  // A pixel beside a segment is painted only where it looks alike in both views at
  // the match's disparity: its gray level differs from the right view's, mapped by
  // the match's gain and bias, by at most max_paint_difference levels, the right
  // view's levels taken as a range a little either side of the match point (a
  // Birchfield-Tomasi dissimilarity, which sampling hardly raises). It keeps the
  // disparity of a bar in front of a hole out of the hole. 4 levels is about the
  // difference two views' noise gives.
  double max_paint_difference = 4;
  // Which sides lie on the segment's surface: a side does when the neighbouring
  // pairs on that side of the scanlines mostly lie within surface_tolerance px of
  // its disparity (or there are none), unless that side's gray levels differ
  // between the views by occluding_margin more than the other side's. Beside an
  // occluding edge (one surface side) painting starts occluding_clearance px off
  // the line and is paint_width + 1 pixels wide.
  double surface_tolerance = 2.5;
  double occluding_margin = 8;
  double occluding_clearance = 1;

  void validate() const;
};

// The vertical offset between the views (left y - right y) as a function of x: a
// shift (dy at the image centre) and a slope, as a camera turned slightly about
// its optical axis gives.
struct VerticalOffset {
  double dy = 0;      // px, at x = centre
  double slope = 0;   // px per px
  double centre = 0;  // x of the image centre
  double at(double x) const { return dy + slope * (x - centre); }
};

// A matched pair over the rows both segments span (left image rows y_top..y_bottom).
// Along a straight segment the disparity is linear in y: disparity_top at y_top,
// disparity_bottom at y_bottom.
struct LineMatch {
  int left = 0, right = 0;  // indices into LineStereoResult::left / right segments
  Point2 left_top, left_bottom;    // the matched part of the left segment
  Point2 right_top, right_bottom;  // and of the right one
  double disparity_top = 0, disparity_bottom = 0;
  int votes = 0;          // scanlines that paired the two
  double cost = 0;        // mean pair cost over those scanlines, gray levels
  double confidence = 0;  // in (0, 1]: share of the common scanlines that voted, discounted by the cost
  double agreement = 0;   // correlation of the pixels across the segment between the views, in [-1, 1]
  // Those pixels' least-squares map from the right view's gray levels to the left's:
  // left = gain * right + bias.
  double gain = 1, bias = 0;
  // Whether the pixels west (smaller x) and east of the segment lie on its
  // surface; at an occluding edge only the foreground side does.
  bool west_surface = true, east_surface = true;
};

struct LineStereoTiming {
  double lines = 0, shake = 0, matching = 0, map = 0, total = 0;  // ms
};

struct LineStereoResult {
  std::vector<LineSegment> left, right;
  std::vector<LineMatch> matches;
  VerticalOffset offset;     // estimated vertical offset, left y - right y
  Image<GrayF> disparity;    // left view, +inf where unknown
  Image<GrayF> confidence;   // the match's confidence on painted pixels, 0 elsewhere
  LineStereoTiming timing;
};

// Estimates the offset within +-max_dy px by aligning the derivatives of the two
// views' row-mean profiles, the whole width for the shift and four vertical strips
// for the slope, each peak refined between rows. Rows are means over many
// columns, so horizontal disparity hardly changes them.
VerticalOffset estimate_vertical_offset(ImageView<const Gray8> left, ImageView<const Gray8> right, int max_dy);

LineStereoResult line_stereo(ImageView<const Gray8> left, ImageView<const Gray8> right,
                             const LineStereoParams& params = {});
// The same into `result`, whose disparity and confidence images are refilled in place
// when they have the pair's size: a robot matching frame after frame keeps one
// result and allocates its maps once. On bad input (an exception) `result` is left
// as it was.
void line_stereo(ImageView<const Gray8> left, ImageView<const Gray8> right, const LineStereoParams& params,
                 LineStereoResult& result);

// Draws each match's left segment in its disparity's colour (draw.hpp's
// disparity_color, blue at 0 to red at max_disparity): the overlays of `keystone
// stereo --method lines` and of the live loop.
void draw_line_matches(ImageView<Rgb8> canvas, const std::vector<LineMatch>& matches, double max_disparity);

}  // namespace keystone
