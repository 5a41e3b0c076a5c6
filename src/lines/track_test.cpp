// Line tracking on frames rendered in code: a pattern of bars that moves.
#include <gtest/gtest.h>

#include <map>
#include <vector>

#include "keystone/error.hpp"
#include "keystone/image.hpp"
#include "keystone/line_track.hpp"

namespace keystone {
namespace {

// Bars of different gray levels on a mid-gray background, moved by (dx, dy).
Image<Gray8> frame(int dx, int dy) {
  Image<Gray8> image(200, 150, 120);
  const int bars[][5] = {{20, 20, 12, 90, 230}, {60, 30, 10, 80, 30}, {100, 15, 14, 100, 200}, {150, 40, 12, 70, 60}};
  for (const auto& b : bars) {
    for (int y = b[1] + dy; y < b[1] + dy + b[3]; ++y) {
      for (int x = b[0] + dx; x < b[0] + dx + b[2]; ++x) {
        if (image.contains(x, y)) image(x, y) = static_cast<Gray8>(b[4]);
      }
    }
  }
  return image;
}

TEST(LineTracker, KeepsTrackIdsWhileThePatternMoves) {
  LineTracker tracker;
  const std::vector<TrackedSegment> first = tracker.track(frame(0, 0));
  ASSERT_GE(first.size(), 8u);
  for (std::size_t i = 0; i < first.size(); ++i) {
    EXPECT_EQ(first[i].track, static_cast<int>(i));
    EXPECT_EQ(first[i].age, 1);
  }
  std::vector<TrackedSegment> now;
  for (int k = 1; k <= 4; ++k) now = tracker.track(frame(3 * k, k));  // constant velocity
  int continued = 0;
  for (const TrackedSegment& t : now) {
    if (t.age != 5) continue;
    ++continued;
    // The same segment of the first frame, moved by (12, 4).
    const LineSegment& s = first[static_cast<std::size_t>(t.track)].segment;
    EXPECT_NEAR(t.segment.p1.x + t.segment.p2.x, s.p1.x + s.p2.x + 24, 2.0);
    EXPECT_NEAR(t.segment.p1.y + t.segment.p2.y, s.p1.y + s.p2.y + 8, 2.0);
  }
  EXPECT_GE(continued, static_cast<int>(first.size()) * 3 / 4);
}

TEST(LineTracker, AJumpBeyondTheMotionLimitStartsNewTracks) {
  LineTrackParams p;
  p.max_distance_across = 5;
  p.max_distance_along = 5;
  LineTracker tracker(p);
  const std::vector<TrackedSegment> first = tracker.track(frame(0, 0));
  const std::vector<TrackedSegment> jumped = tracker.track(frame(25, 0));
  for (const TrackedSegment& t : jumped) {
    EXPECT_EQ(t.age, 1);
    EXPECT_GE(t.track, static_cast<int>(first.size()));
  }
}

TEST(LineTracker, RefusesBadParametersAndAChangeOfFrameSize) {
  LineTrackParams p;
  p.max_turn = 0;
  EXPECT_THROW(LineTracker{p}, InputError);
  p = {};
  p.min_length_ratio = 2;
  EXPECT_THROW(LineTracker{p}, InputError);
  LineTracker tracker;
  tracker.track(frame(0, 0));
  EXPECT_THROW(tracker.track(Image<Gray8>(100, 100, 0)), InputError);
}

}  // namespace
}  // namespace keystone
