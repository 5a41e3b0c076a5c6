// Line stereo on scenes rendered in code: two fronto-parallel surfaces with slanted
// stripes at known disparities, the right view optionally shifted vertically.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "keystone/error.hpp"
#include "keystone/image.hpp"
#include "keystone/line_stereo.hpp"

namespace keystone {
namespace {

constexpr int kWidth = 320, kHeight = 240;
constexpr double kBackground = 6, kForeground = 18;
// The foreground rectangle in left-view pixels.
constexpr int kFx0 = 110, kFx1 = 220, kFy0 = 60, kFy1 = 190;

// Stripes of random gray, slanted about 17 degrees off vertical, of random widths.
struct Stripes {
  std::vector<double> edges;
  std::vector<Gray8> levels;
  explicit Stripes(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> width(9, 22);
    std::uniform_int_distribution<int> level(20, 235);
    Gray8 previous = 128;
    for (double x = -200; x < kWidth + 200; x += width(rng)) {
      edges.push_back(x);
      Gray8 v = 0;
      do v = static_cast<Gray8>(level(rng));
      while (std::abs(v - previous) < 40);  // every stripe edge has real contrast
      levels.push_back(previous = v);
    }
  }
  Gray8 at(double x, double y) const {
    const double u = x + 0.3 * y;
    std::size_t k = 0;
    while (k + 1 < edges.size() && edges[k + 1] <= u) ++k;
    return levels[k];
  }
};

struct Scene {
  Image<Gray8> left, right;
  Image<GrayF> truth;  // left-view disparity
};

// The right view sees the left-view point (x, y) at (x - d, y - dy).
Scene render(double dy) {
  const Stripes background(1), foreground(2);
  Scene s{Image<Gray8>(kWidth, kHeight), Image<Gray8>(kWidth, kHeight), Image<GrayF>(kWidth, kHeight)};
  auto in_front = [](double x, double y) { return x >= kFx0 && x < kFx1 && y >= kFy0 && y < kFy1; };
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const bool front = in_front(x, y);
      s.left(x, y) = front ? foreground.at(x, y) : background.at(x, y);
      s.truth(x, y) = static_cast<float>(front ? kForeground : kBackground);
      // The right pixel (x, y) shows the left-view point (x + d, y + dy).
      const double ly = y + dy;
      const bool right_front = in_front(x + kForeground, ly);
      s.right(x, y) = right_front ? foreground.at(x + kForeground, ly) : background.at(x + kBackground, ly);
    }
  }
  return s;
}

struct MapQuality {
  int estimated = 0, within_one = 0;
};

MapQuality quality(const LineStereoResult& r, const Image<GrayF>& truth) {
  MapQuality q;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      if (!std::isfinite(r.disparity(x, y))) continue;
      ++q.estimated;
      q.within_one += std::abs(r.disparity(x, y) - truth(x, y)) <= 1 ? 1 : 0;
      EXPECT_GT(r.confidence(x, y), 0.0f);
    }
  }
  return q;
}

LineStereoParams test_params() {
  LineStereoParams p;
  p.max_disparity = 32;
  return p;
}

TEST(LineStereo, MatchesSlantedStripesOfTwoSurfacesAtTheirDisparities) {
  const Scene s = render(0);
  const LineStereoParams p = test_params();
  const LineStereoResult r = line_stereo(s.left, s.right, p);
  EXPECT_NEAR(r.offset.dy, 0, 0.25);
  EXPECT_NEAR(r.offset.slope, 0, 0.002);
  ASSERT_GE(r.matches.size(), 20u);
  int right_disparity = 0;
  for (const LineMatch& m : r.matches) {
    // An edge pixel of the foreground rectangle belongs to both surfaces: the
    // disparity must be that of the surface on one side or the other.
    const double mid_x = 0.5 * (m.left_top.x + m.left_bottom.x), mid_y = 0.5 * (m.left_top.y + m.left_bottom.y);
    const double d = 0.5 * (m.disparity_top + m.disparity_bottom);
    const auto near = [&](int dx) {
      return std::abs(d - s.truth(static_cast<int>(std::lround(mid_x)) + dx, static_cast<int>(mid_y))) <= 1;
    };
    right_disparity += near(-2) || near(0) || near(2) ? 1 : 0;
    EXPECT_GE(m.votes, p.min_votes);
    EXPECT_GT(m.confidence, 0);
    EXPECT_LE(m.confidence, 1);
    EXPECT_LE(m.left_top.y, m.left_bottom.y);
  }
  EXPECT_GE(right_disparity, static_cast<int>(0.95 * r.matches.size()));
  const MapQuality q = quality(r, s.truth);
  EXPECT_GT(q.estimated, kWidth * kHeight / 20);
  EXPECT_GE(q.within_one, 0.95 * q.estimated);
}

// Dark vertical bars 20 px wide with gaps of 6 (the foreground rectangle) in front
// of a background of per-pixel noise, which shows through the gaps. Both edges of a
// gap lie at the bars' disparity, and boxes of noise average alike wherever they
// are taken: only the pixels themselves tell that a gap is not on the bars.
Scene render_bars() {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> noise(100, 220);
  Image<Gray8> background(kWidth + static_cast<int>(kBackground), kHeight);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < background.width(); ++x) background(x, y) = static_cast<Gray8>(noise(rng));
  }
  const auto on_bar = [](int x, int y) { return y >= kFy0 && y < kFy1 && x >= kFx0 && x < kFx1 && (x - kFx0) % 26 < 20; };
  Scene s{Image<Gray8>(kWidth, kHeight), Image<Gray8>(kWidth, kHeight), Image<GrayF>(kWidth, kHeight)};
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      s.left(x, y) = on_bar(x, y) ? Gray8{20} : background(x, y);
      s.truth(x, y) = static_cast<float>(on_bar(x, y) ? kForeground : kBackground);
      const int seen = x + static_cast<int>(kForeground);
      s.right(x, y) = on_bar(seen, y) ? Gray8{20} : background(x + static_cast<int>(kBackground), y);
    }
  }
  return s;
}

TEST(LineStereo, ThePixelsBesideABarInFrontOfAGapKeepTheGapsDisparity) {
  const Scene s = render_bars();
  const LineStereoResult r = line_stereo(s.left, s.right, test_params());
  int bar_disparity = 0, in_gaps = 0;
  for (int y = kFy0; y < kFy1; ++y) {
    for (int x = kFx0; x < kFx1; ++x) {
      if (std::abs(r.disparity(x, y) - kForeground) > 1) continue;
      ++bar_disparity;
      in_gaps += s.truth(x, y) != kForeground ? 1 : 0;
    }
  }
  ASSERT_GT(bar_disparity, 500);
  EXPECT_LE(in_gaps, bar_disparity / 20);
  const MapQuality q = quality(r, s.truth);
  EXPECT_GE(q.within_one, 0.95 * q.estimated);
}

TEST(LineStereo, EstimatesAndToleratesAVerticalShake) {
  for (const double shake : {-3.0, 2.0, 1.0}) {
    const Scene s = render(shake);
    EXPECT_NEAR(estimate_vertical_offset(s.left, s.right, 4).dy, shake, 0.3) << "shake " << shake;
    const LineStereoResult r = line_stereo(s.left, s.right, test_params());
    const MapQuality q = quality(r, s.truth);
    EXPECT_GT(q.estimated, kWidth * kHeight / 20) << "shake " << shake;
    EXPECT_GE(q.within_one, 0.9 * q.estimated) << "shake " << shake;
  }
}

TEST(LineStereo, AShakeBeyondTheSearchRangeIsNotFound) {
  const Scene s = render(3);
  EXPECT_LE(estimate_vertical_offset(s.left, s.right, 2).dy, 2.0);
  EXPECT_EQ(estimate_vertical_offset(s.left, s.right, 0).dy, 0.0);
}

TEST(LineStereo, DisparitiesStayInsideTheSearchRange) {
  const Scene s = render(0);
  LineStereoParams p = test_params();
  p.min_disparity = 10;  // the background (6) is out of range
  const LineStereoResult r = line_stereo(s.left, s.right, p);
  ASSERT_FALSE(r.matches.empty());
  for (const LineMatch& m : r.matches) {
    EXPECT_GE(m.disparity_top, p.min_disparity - 1e-9);
    EXPECT_GE(m.disparity_bottom, p.min_disparity - 1e-9);
    EXPECT_LE(m.disparity_top, p.max_disparity + 1e-9);
  }
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      if (std::isfinite(r.disparity(x, y))) {
        EXPECT_GE(r.disparity(x, y), p.min_disparity - 1e-6);
      }
    }
  }
}

TEST(LineStereo, AFeaturelessPairGivesNoMatchesAndAnEmptyMap) {
  const Image<Gray8> flat(64, 48, 100);
  const LineStereoResult r = line_stereo(flat, flat);
  EXPECT_TRUE(r.matches.empty());
  EXPECT_EQ(r.offset.dy, 0.0);
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) EXPECT_FALSE(std::isfinite(r.disparity(x, y)));
  }
}

// A result kept from frame to frame: the same output as a fresh one, in the same
// map storage; a pair of another size gets maps of its size, and bad input leaves
// the result as it was.
TEST(LineStereo, RefillsAResultInPlace) {
  const Scene s = render(0), shaken = render(2);
  LineStereoResult kept;
  line_stereo(s.left, s.right, test_params(), kept);
  const GrayF* storage = kept.disparity.data();
  line_stereo(shaken.left, shaken.right, test_params(), kept);
  const LineStereoResult fresh = line_stereo(shaken.left, shaken.right, test_params());
  EXPECT_EQ(kept.disparity.data(), storage);
  EXPECT_EQ(kept.matches.size(), fresh.matches.size());
  EXPECT_EQ(kept.left.size(), fresh.left.size());
  EXPECT_EQ(kept.offset.dy, fresh.offset.dy);
  for (std::size_t i = 0; i < fresh.disparity.size(); ++i) {
    ASSERT_EQ(std::isfinite(kept.disparity.data()[i]), std::isfinite(fresh.disparity.data()[i])) << i;
    if (std::isfinite(fresh.disparity.data()[i])) {
      ASSERT_EQ(kept.disparity.data()[i], fresh.disparity.data()[i]) << i;
    }
    ASSERT_EQ(kept.confidence.data()[i], fresh.confidence.data()[i]) << i;
  }
  const Image<Gray8> flat(64, 48, 100), shorter(64, 47, 100);
  line_stereo(flat, flat, LineStereoParams{}, kept);
  EXPECT_EQ(kept.disparity.width(), 64);
  EXPECT_EQ(kept.confidence.height(), 48);
  EXPECT_TRUE(kept.matches.empty());
  const LineStereoResult before = kept;
  EXPECT_THROW(line_stereo(flat, shorter, LineStereoParams{}, kept), InputError);
  EXPECT_EQ(kept.disparity.height(), before.disparity.height());
  EXPECT_EQ(kept.left.size(), before.left.size());
}

TEST(LineStereo, RefusesImagesOfDifferentSizesAndBadParameters) {
  const Image<Gray8> a(64, 48, 0), b(64, 47, 0);
  EXPECT_THROW(line_stereo(a, b), InputError);
  EXPECT_THROW(estimate_vertical_offset(a, b, 2), InputError);
  const auto refused = [&](auto change) {
    LineStereoParams p;
    change(p);
    EXPECT_THROW(line_stereo(a, a, p), InputError);
  };
  refused([](LineStereoParams& p) { p.max_disparity = p.min_disparity; });
  refused([](LineStereoParams& p) { p.min_disparity = -1; });
  refused([](LineStereoParams& p) { p.max_dy = -1; });
  refused([](LineStereoParams& p) { p.band_height = 0; });
  refused([](LineStereoParams& p) { p.occlusion_cost = 0; });
  refused([](LineStereoParams& p) { p.min_votes = 0; });
  refused([](LineStereoParams& p) { p.side_width = 0; });
  refused([](LineStereoParams& p) { p.lines.min_length = 0; });
  refused([](LineStereoParams& p) { p.lines.min_edge_angle = -0.1; });
  refused([](LineStereoParams& p) { p.lines.min_edge_angle = std::numbers::pi / 2; });
  refused([](LineStereoParams& p) { p.max_paint_difference = -1; });
}

}  // namespace
}  // namespace keystone
