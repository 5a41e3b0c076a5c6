// Line-segment extraction: a synthetic square and edges at every angle, and the output
// on a real image pinned so that speed work cannot change it unnoticed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <numbers>
#include <random>
#include <tuple>
#include <utility>
#include <vector>

#include "keystone/error.hpp"
#include "keystone/image.hpp"
#include "keystone/integral.hpp"
#include "keystone/io.hpp"
#include "keystone/lines.hpp"

namespace keystone {
namespace {

// A bright square (x, y in [30, 70)) on a dark background.
Image<Gray8> square_image() {
  Image<Gray8> image(100, 100, 50);
  for (int y = 30; y < 70; ++y) {
    for (int x = 30; x < 70; ++x) image(x, y) = 200;
  }
  return image;
}

// The gray level a few pixels to the right (side = 1) or left (side = -1) of a
// segment's midpoint, looking from p1 to p2 with y down.
int beside(const Image<Gray8>& image, const LineSegment& s, int side) {
  const double ux = std::cos(s.angle), uy = std::sin(s.angle);
  const double x = (s.p1.x + s.p2.x) / 2 - side * 3 * uy, y = (s.p1.y + s.p2.y) / 2 + side * 3 * ux;
  return image(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)));
}

TEST(ExtractLines, SquareGivesItsFourSidesWithTheBrightSideOnTheRight) {
  const Image<Gray8> image = square_image();
  for (const int scale : {1, 2, 9}) {
    LineParams params;
    params.haar_scale = scale;
    const LineExtraction lines = extract_lines(image, params);
    ASSERT_EQ(lines.segments.size(), 4u) << "scale " << scale;
    for (const LineSegment& s : lines.segments) {
      EXPECT_GT(s.length, 30) << "scale " << scale;
      EXPECT_NEAR(s.length, std::hypot(s.p2.x - s.p1.x, s.p2.y - s.p1.y), 1e-9);
      // In (-pi, pi]: the bottom side points left, at pi.
      EXPECT_GT(s.angle, -std::numbers::pi);
      EXPECT_LE(s.angle, std::numbers::pi);
      const double turn = std::remainder(s.angle - std::atan2(s.p2.y - s.p1.y, s.p2.x - s.p1.x), 2 * std::numbers::pi);
      EXPECT_NEAR(turn, 0, 1e-9);
      EXPECT_EQ(beside(image, s, 1), 200) << "scale " << scale;
      EXPECT_EQ(beside(image, s, -1), 50) << "scale " << scale;
      // Sides lie on the edge between columns or rows 29 and 30, or 69 and 70 (both
      // ends: at coarse scales the corners' blurred gradients may tilt a side a little).
      const bool vertical = std::abs(s.p1.x - s.p2.x) < std::abs(s.p1.y - s.p2.y);
      for (const double across : {vertical ? s.p1.x : s.p1.y, vertical ? s.p2.x : s.p2.y}) {
        EXPECT_TRUE(std::abs(across - 29.5) <= 0.5 || std::abs(across - 69.5) <= 0.5) << across << " scale " << scale;
      }
    }
  }
}

// A straight edge through the centre of a 160x160 image, bright on the side the unit
// normal at `normal_angle` points to, its pixels the covered share of 4x4 samples.
Image<Gray8> edge_image(double normal_angle) {
  Image<Gray8> image(160, 160, 0);
  const double nx = std::cos(normal_angle), ny = std::sin(normal_angle);
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      int bright = 0;
      for (int sy = 0; sy < 4; ++sy) {
        for (int sx = 0; sx < 4; ++sx) {
          const double px = x + (sx + 0.5) / 4 - 80, py = y + (sy + 0.5) / 4 - 80;
          bright += px * nx + py * ny > 0;
        }
      }
      image(x, y) = static_cast<Gray8>(40 + 10 * bright);
    }
  }
  return image;
}

// Every direction, all four quadrants of the scatter's principal axis: the longest
// segment follows the edge, oriented with the bright side on its right.
TEST(ExtractLines, EdgesAtEveryAngleGiveTheirDirection) {
  for (int step = 0; step < 48; ++step) {
    const double normal_angle = step * 2 * std::numbers::pi / 48 + 0.01;
    const std::vector<LineSegment> segments = extract_lines(edge_image(normal_angle)).segments;
    ASSERT_FALSE(segments.empty()) << "step " << step;
    const LineSegment& longest = *std::max_element(
        segments.begin(), segments.end(), [](const LineSegment& a, const LineSegment& b) { return a.length < b.length; });
    EXPECT_GT(longest.length, 100) << "step " << step;
    const double turn = std::remainder(longest.angle - (normal_angle - std::numbers::pi / 2), 2 * std::numbers::pi);
    EXPECT_NEAR(turn, 0, 1.0 * std::numbers::pi / 180) << "step " << step;
  }
}

// With min_edge_angle at 10 degrees, edges within 5 degrees of horizontal give no
// segment, and edges 20 degrees or more off it (the stereo matcher's min_angle) are
// extracted as without it.
TEST(ExtractLines, MinEdgeAngleDropsNearHorizontalEdgesOnly) {
  LineParams params;
  params.min_edge_angle = 10.0 * std::numbers::pi / 180;
  int dropped = 0, kept = 0;
  for (int step = 0; step < 72; ++step) {
    const double normal_angle = step * 2 * std::numbers::pi / 72 + 0.01;
    const double off_horizontal = std::abs(std::remainder(normal_angle - std::numbers::pi / 2, std::numbers::pi));
    const std::vector<LineSegment> segments = extract_lines(edge_image(normal_angle), params).segments;
    if (off_horizontal <= 5.0 * std::numbers::pi / 180) {
      EXPECT_TRUE(segments.empty()) << "step " << step;
      ++dropped;
    } else if (off_horizontal >= 20.0 * std::numbers::pi / 180) {
      const std::vector<LineSegment> all = extract_lines(edge_image(normal_angle)).segments;
      ASSERT_EQ(segments.size(), all.size()) << "step " << step;
      for (std::size_t i = 0; i < all.size(); ++i) EXPECT_EQ(segments[i].support, all[i].support) << "step " << step;
      ++kept;
    }
  }
  EXPECT_EQ(dropped, 4);
  EXPECT_GT(kept, 40);
}

// A bar five rows tall: at its left end a vertical edge of three thinned pixels, in
// a row and agreeing with nothing else. A segment of min_length 2 may be that short;
// one of 5 may not, and the pruning drops those pixels before region growing.
TEST(ExtractLines, ThreePixelsMakeASegmentOnlyWhereMinLengthAllowsIt) {
  Image<Gray8> image(24, 24, 60);
  for (int y = 10; y < 15; ++y) {
    for (int x = 12; x < 24; ++x) image(x, y) = 200;
  }
  const auto three_pixel_segments = [&](double min_length) {
    LineParams params;
    params.min_length = min_length;
    const std::vector<LineSegment> segments = extract_lines(image, params).segments;
    return std::count_if(segments.begin(), segments.end(), [](const LineSegment& s) { return s.support == 3; });
  };
  EXPECT_EQ(three_pixel_segments(2), 1);
  EXPECT_EQ(three_pixel_segments(5), 0);
}

// Seeds are sorted stripe by stripe of 64 rows: an edge through three stripes (rows 1
// to 64, 65 to 128 and the one-row stripe 129) whose contrast peaks in the middle one
// is still one segment from top to bottom, grown from the first stripe; and an edge
// within each stripe alone is found in each.
TEST(ExtractLines, AnEdgeAcrossSeedStripesIsOneSegment) {
  Image<Gray8> image(40, 131, 50);
  for (int y = 0; y < image.height(); ++y) {
    const int bright = 120 + 100 * (65 - std::abs(y - 65)) / 65;
    for (int x = 20; x < image.width(); ++x) image(x, y) = static_cast<Gray8>(bright);
  }
  const std::vector<LineSegment> segments = extract_lines(image).segments;
  ASSERT_EQ(segments.size(), 1u);
  const LineSegment& s = segments[0];
  EXPECT_LE(std::min(s.p1.y, s.p2.y), 2.0);
  EXPECT_GE(std::max(s.p1.y, s.p2.y), 128.0);
  EXPECT_NEAR(s.p1.x, 19.5, 0.5);
  EXPECT_NEAR(s.p2.x, 19.5, 0.5);
  // An edge within each of the first two stripes alone: each stripe gives its own.
  Image<Gray8> two(40, 131, 50);
  for (int y = 10; y < 50; ++y) {
    for (int x = 10; x < two.width(); ++x) two(x, y) = 200;
  }
  for (int y = 80; y < 120; ++y) {
    for (int x = 30; x < two.width(); ++x) two(x, y) = 200;
  }
  std::vector<LineSegment> vertical;
  for (const LineSegment& v : extract_lines(two).segments) {
    if (std::abs(v.p1.x - v.p2.x) < 1) vertical.push_back(v);
  }
  ASSERT_EQ(vertical.size(), 2u);
  std::sort(vertical.begin(), vertical.end(),
            [](const LineSegment& a, const LineSegment& b) { return a.p1.x < b.p1.x; });
  EXPECT_NEAR(vertical[0].p1.x, 9.5, 0.5);
  EXPECT_NEAR(vertical[1].p1.x, 29.5, 0.5);
}

TEST(ExtractLines, TimesEveryStage) {
  const LineTiming t = extract_lines(square_image()).timing;
  for (const double ms : {t.integral, t.gradients, t.thinning, t.segmentation, t.cleanup}) {
    EXPECT_GE(ms, 0);
    EXPECT_LE(ms, t.total);
  }
}

void expect_same_segments(const std::vector<LineSegment>& found, const std::vector<LineSegment>& expected) {
  ASSERT_EQ(found.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const LineSegment &a = found[i], &b = expected[i];
    EXPECT_EQ(std::tie(a.p1.x, a.p1.y, a.p2.x, a.p2.y, a.angle, a.length, a.strength, a.support),
              std::tie(b.p1.x, b.p1.y, b.p2.x, b.p2.y, b.angle, b.length, b.strength, b.support))
        << "segment " << i;
  }
}

// The overload that keeps stage 1's table gives the same segments and the integral
// image integral_sum() gives, refilling a table of the right size in place.
TEST(ExtractLines, HandsBackItsIntegralImage) {
  Image<Gray8> image = square_image();
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) image(x, y) = static_cast<Gray8>(image(x, y) + (x * 7 + y * 13) % 23);
  }
  const IntegralSum expected = integral_sum(image);
  IntegralSum kept(Image<std::uint32_t>(3, 2, 7u));  // the wrong size: replaced
  for (int pass = 0; pass < 2; ++pass) {
    const std::uint32_t* storage = kept.table().data();
    const LineExtraction lines = extract_lines(image, LineParams{}, kept);
    if (pass == 1) {
      EXPECT_EQ(kept.table().data(), storage) << "a table of the right size is refilled in place";
    }
    ASSERT_EQ(kept.width(), image.width());
    ASSERT_EQ(kept.height(), image.height());
    EXPECT_TRUE(std::equal(expected.table().data(), expected.table().data() + expected.table().size(),
                           kept.table().data()));
    expect_same_segments(lines.segments, extract_lines(image).segments);
  }
}

// At scale 1 the extraction sums the Haar boxes from the pixels, unless the caller
// keeps the table, when it takes them from the table: on a textured picture of
// overlapping rectangles and noise both give the same segments, to the bit.
TEST(ExtractLines, ScaleOneBoxesFromThePixelsGiveTheTablesSegments) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> level(0, 255), noise(-6, 6), corner_x(-20, 220), corner_y(-20, 160), side(8, 90);
  Image<Gray8> image(233, 157, 128);
  for (int r = 0; r < 40; ++r) {
    const int x0 = corner_x(rng), y0 = corner_y(rng), x1 = x0 + side(rng), y1 = y0 + side(rng);
    const int v = level(rng);
    for (int y = std::max(y0, 0); y < std::min(y1, image.height()); ++y) {
      for (int x = std::max(x0, 0); x < std::min(x1, image.width()); ++x) image(x, y) = static_cast<Gray8>(v);
    }
  }
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      image(x, y) = static_cast<Gray8>(std::clamp(image(x, y) + noise(rng), 0, 255));
    }
  }
  LineParams stereo_like;
  stereo_like.min_length = 5;
  stereo_like.min_edge_angle = 10 * std::numbers::pi / 180;
  for (const LineParams& p : {LineParams{}, stereo_like}) {
    IntegralSum table;
    const std::vector<LineSegment> from_table = extract_lines(image, p, table).segments;
    ASSERT_GT(from_table.size(), 50u);
    expect_same_segments(extract_lines(image, p).segments, from_table);
  }
}

// Bad input leaves the caller's table as it was; a table moved from is replaced.
TEST(ExtractLines, KeepsTheCallersTableOnBadInputAndReplacesAnEmptiedOne) {
  const Image<Gray8> image = square_image();
  IntegralSum kept = integral_sum(image);
  EXPECT_THROW(extract_lines(Image<Gray8>(4, 4, 9), LineParams{}, kept), InputError);
  LineParams bad;
  bad.min_length = 0;
  EXPECT_THROW(extract_lines(image, bad, kept), InputError);
  EXPECT_EQ(kept.width(), image.width());
  EXPECT_EQ(kept.box({0, 0, image.width(), image.height()}), integral_sum(image).box({0, 0, 100, 100}));
  IntegralSum taker = std::move(kept);
  extract_lines(image, LineParams{}, kept);
  EXPECT_EQ(kept.box({30, 30, 40, 40}), 40u * 40u * 200u);
}

// Thinned pixels are numbered in 32 bits, over rows rounded up to multiples of 64
// pixels: an image whose rows so rounded hold 2^31 pixels is refused before any of
// them is read (the view's one pixel would not hold them), even with 32768 fewer.
TEST(ExtractLines, RefusesImagesTooLargeToNumberTheirPixels) {
  const Gray8 pixel = 0;
  EXPECT_THROW(extract_lines(ImageView<const Gray8>(&pixel, 65536, 32768, 65536)), InputError);
  EXPECT_THROW(extract_lines(ImageView<const Gray8>(&pixel, 65535, 32768, 65535)), InputError);
}

// The left Aloe view (Debian package opencv-doc) halved to 641x555. The figures were
// recorded when thinned pixels whose agreeing neighbours and theirs are fewer than
// three were first dropped, regions first grown breadth first, seeds first sorted by
// absolute strength within stripes of 64 rows, the cleanup's ties first ordered by
// end point and lines pointing left first given pi rather than -pi; speed work that
// keeps every operation that decides or rounds keeps them to the last bit.
TEST(ExtractLines, AloeOutputIsPinned) {
  const std::filesystem::path path = "/usr/share/doc/opencv-doc/examples/data/aloeL.jpg";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is missing (Debian package opencv-doc)";
  const Image<Gray8> image = downsample<Gray8>(read_gray8(path), 2);
  ASSERT_EQ(image.width(), 641);
  ASSERT_EQ(image.height(), 555);
  const std::vector<LineSegment> segments = extract_lines(image).segments;
  ASSERT_EQ(segments.size(), 708u);
  long support = 0;
  double length = 0, strength = 0;
  for (const LineSegment& s : segments) support += s.support, length += s.length, strength += s.strength;
  EXPECT_EQ(support, 13013);
  EXPECT_NEAR(length, 11646.2644739737, 1e-6);
  EXPECT_NEAR(strength, 27400.5296517923, 1e-6);
  struct Pinned {
    std::size_t index;
    double x1, y1, x2, y2;
    int support;
  };
  for (const Pinned& p : {Pinned{0, 465.998743, 447.543646, 412.999026, 447.421091, 54},
                          Pinned{354, 390.955759, 84.815642, 400.865064, 82.437699, 11},
                          Pinned{707, 616.000000, 518.000000, 601.000000, 518.000000, 16}}) {
    const LineSegment& s = segments[p.index];
    EXPECT_NEAR(s.p1.x, p.x1, 1e-6) << p.index;
    EXPECT_NEAR(s.p1.y, p.y1, 1e-6) << p.index;
    EXPECT_NEAR(s.p2.x, p.x2, 1e-6) << p.index;
    EXPECT_NEAR(s.p2.y, p.y2, 1e-6) << p.index;
    EXPECT_EQ(s.support, p.support) << p.index;
  }
}

}  // namespace
}  // namespace keystone
