// Line segments tracked from frame to frame of one camera: each segment of a new
// frame is paired with a segment of the previous frame that lies near it, runs in
// nearly the same direction with the same polarity, and has like gray levels on
// its two sides; a paired segment keeps its track id, an unpaired one starts a
// new track. A track is expected where its last motion carries it (constant
// velocity). Pairs are chosen best first (smallest cost) and one to one.
#pragma once

#include <numbers>
#include <vector>

#include "keystone/image.hpp"
#include "keystone/integral.hpp"
#include "keystone/lines.hpp"

namespace keystone {

struct LineTrackParams {
  LineParams lines;
  // The largest motion between frames: how far the new segment's midpoint may lie
  // from the previous segment's line across it, and from its middle along it, px.
  double max_distance_across = 12;
  double max_distance_along = 30;
  // Largest change of direction between frames (radians; same polarity only).
  double max_turn = 10.0 * std::numbers::pi / 180;
  // Side descriptor: mean gray level of a square box of side_box px, side_offset px
  // from the segment's middle across it on each side; a pair's sides may differ by
  // at most max_side_difference gray levels each.
  int side_box = 5;
  double side_offset = 4;
  double max_side_difference = 24;
  // Segments shorter than min_length_ratio times the other one's length never pair
  // (a segment broken in one frame still pairs with its longer part).
  double min_length_ratio = 0.5;

  void validate() const;
};

struct TrackedSegment {
  LineSegment segment;
  int track = 0;  // stable id, from 0 in order of first appearance
  int age = 1;    // frames the track has been seen in, this one included
};

// Thread safety: one object per thread (and per camera): track() updates the previous
// frame it keeps. Trackers on different threads share nothing.
class LineTracker {
 public:
  explicit LineTracker(const LineTrackParams& params = {});

  // Extracts the frame's segments and pairs them with the previous frame's.
  // Frames must keep one size.
  std::vector<TrackedSegment> track(ImageView<const Gray8> frame);

  // Pairs given segments, with their frame, with the previous ones (extraction
  // done elsewhere, e.g. by the stereo matcher).
  std::vector<TrackedSegment> track(ImageView<const Gray8> frame, const std::vector<LineSegment>& segments);

 private:
  // Checks the frame keeps the size of the previous ones, and records it.
  void require_frame_size(ImageView<const Gray8> frame);
  // The pairing, the side boxes summed on `sums`, the frame's integral image.
  std::vector<TrackedSegment> pair_with_previous(const std::vector<LineSegment>& segments, const IntegralSum& sums);

  struct Described {
    TrackedSegment tracked;
    float side_a = 0, side_b = 0;  // left and right of p1 -> p2
    double vx = 0, vy = 0;         // the midpoint's motion over the last frame, px
  };
  LineTrackParams params_;
  // The extraction's integral image, kept from frame to frame so that track(frame)
  // refills its table in place.
  IntegralSum extraction_sums_;
  std::vector<Described> previous_;
  int width_ = 0, height_ = 0;
  int next_track_ = 0;
};

}  // namespace keystone
