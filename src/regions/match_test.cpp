// Stage 6: matching regions between the views, with both matchers and every
// constraint. The segmentations come straight from the synthetic images (no blur,
// no barriers), so each shape is exactly one region in each view.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "keystone/error.hpp"
#include "keystone/image.hpp"
#include "keystone/regions.hpp"
#include "regions/stereo_scene_test_util.hpp"

namespace keystone {
namespace {

using test::Shape;

struct Pair {
  std::vector<Shape> shapes;
  Segmentation left, right;
};

// Threshold 8, min_area 40, max_area_fraction 0.2: the background is dropped and
// the shapes remain, with hulls and signatures. Each shape is outlined by a barrier
// drawn on the background, as edge detection would.
Segmentation segment(const Image<Rgb8>& img) {
  Segmentation seg = grow_segmentation(img, test::outline_barrier(img), 8);
  simplify_regions(seg);
  return seg;
}

Pair make_pair(std::vector<Shape> shapes) {
  Pair p{std::move(shapes), {}, {}};
  p.left = segment(test::render(p.shapes, false));
  p.right = segment(test::render(p.shapes, true));
  return p;
}

// The shape a region of the left (or right) segmentation shows, from its first pixel.
int left_shape(const Pair& p, int region) {
  const RowExtent& row = p.left.regions.at(static_cast<std::size_t>(region)).rows.front();
  return test::shape_at(p.shapes, row.x0, row.y);
}
int right_shape(const Pair& p, int region) {
  const RowExtent& row = p.right.regions.at(static_cast<std::size_t>(region)).rows.front();
  for (std::size_t i = p.shapes.size(); i-- > 0;) {
    if (p.shapes[i].in_right_image(row.x0, row.y)) return static_cast<int>(i);
  }
  return -1;
}

// The match of the left region showing shape s, if any.
std::optional<RegionMatch> match_of_shape(const Pair& p, const std::vector<RegionMatch>& ms, int s) {
  for (const RegionMatch& m : ms) {
    if (left_shape(p, m.left) == s) return m;
  }
  return std::nullopt;
}


const Region& L(const Pair& p, const RegionMatch& m) { return p.left.regions.at(static_cast<std::size_t>(m.left)); }
const Region& R(const Pair& p, const RegionMatch& m) { return p.right.regions.at(static_cast<std::size_t>(m.right)); }

void expect_all_correct(const Pair& p, const std::vector<RegionMatch>& ms, RegionMatcher matcher) {
  for (const RegionMatch& m : ms) {
    const int s = left_shape(p, m.left);
    ASSERT_GE(s, 0);
    SCOPED_TRACE(testing::Message() << "shape " << s);
    EXPECT_EQ(right_shape(p, m.right), s);
    EXPECT_NEAR(m.disparity, p.shapes[static_cast<std::size_t>(s)].disparity, 0.5);
    EXPECT_NEAR(m.dy, -p.shapes[static_cast<std::size_t>(s)].right_dy, 0.5);
    // The reported geometry is the centroids'.
    EXPECT_DOUBLE_EQ(m.disparity, L(p, m).centroid.x - R(p, m).centroid.x);
    EXPECT_DOUBLE_EQ(m.dy, L(p, m).centroid.y - R(p, m).centroid.y);
    EXPECT_GT(m.similarity, 0.0);
    EXPECT_LE(m.similarity, 1.0);
    (void)matcher;
  }
}

class BothMatchers : public testing::TestWithParam<RegionMatcher> {};

INSTANTIATE_TEST_SUITE_P(Matchers, BothMatchers, testing::Values(RegionMatcher::signature, RegionMatcher::pixels),
                         [](const testing::TestParamInfo<RegionMatcher>& param_info) {
                           return param_info.param == RegionMatcher::signature ? "signature" : "pixels";
                         });

TEST_P(BothMatchers, RecoversEachShapesDisparity) {
  const Pair p = make_pair(test::standard_shapes());
  ASSERT_EQ(p.left.regions.size(), 4u);
  ASSERT_EQ(p.right.regions.size(), 4u);
  const std::vector<RegionMatch> ms = match_regions(p.left, p.right, GetParam()).matches;
  ASSERT_EQ(ms.size(), 4u);
  expect_all_correct(p, ms, GetParam());
  for (int s = 0; s < 4; ++s) {
    const auto m = match_of_shape(p, ms, s);
    ASSERT_TRUE(m.has_value()) << "shape " << s;
    EXPECT_NEAR(m->dy, 0.0, 1e-9);
    // The views show identical pixel shapes: a perfect score.
    EXPECT_NEAR(m->score, 0.0, 1e-6);
    EXPECT_NEAR(m->similarity, 1.0, 1e-6);
  }
}

TEST_P(BothMatchers, DisparityRangeExcludesCandidates) {
  const Pair p = make_pair(test::standard_shapes());  // disparities 6, 10, 3, 8
  MatchConstraints c;
  c.min_disparity = 0;
  c.max_disparity = 7;
  {
    const std::vector<RegionMatch> ms = match_regions(p.left, p.right, GetParam(), c).matches;
    for (const RegionMatch& m : ms) {
      EXPECT_GE(m.disparity, 0);
      EXPECT_LE(m.disparity, 7);
    }
    // The rectangle (6) and disc (3) keep their partners; the triangle (10) and the
    // ellipse (8) have no right region in range at all.
    ASSERT_EQ(ms.size(), 2u);
    expect_all_correct(p, ms, GetParam());
    EXPECT_TRUE(match_of_shape(p, ms, 0).has_value());
    EXPECT_TRUE(match_of_shape(p, ms, 2).has_value());
  }
  c.min_disparity = 4;
  c.max_disparity = 12;
  {
    const std::vector<RegionMatch> ms = match_regions(p.left, p.right, GetParam(), c).matches;
    ASSERT_EQ(ms.size(), 3u);  // the disc (3) is excluded
    expect_all_correct(p, ms, GetParam());
    EXPECT_FALSE(match_of_shape(p, ms, 2).has_value());
  }
  // The bounds are inclusive.
  c.min_disparity = 3;
  c.max_disparity = 3;
  const std::vector<RegionMatch> ms = match_regions(p.left, p.right, GetParam(), c).matches;
  ASSERT_EQ(ms.size(), 1u);
  EXPECT_EQ(left_shape(p, ms[0].left), 2);
}

TEST_P(BothMatchers, MaxAbsDyExcludesCandidates) {
  std::vector<Shape> shapes = test::standard_shapes();
  shapes[2].right_dy = 3;  // the disc sits 3 px lower in the right image
  const Pair p = make_pair(shapes);
  {
    const std::vector<RegionMatch> ms = match_regions(p.left, p.right, GetParam()).matches;
    ASSERT_EQ(ms.size(), 4u);
    expect_all_correct(p, ms, GetParam());
    EXPECT_NEAR(match_of_shape(p, ms, 2)->dy, -3.0, 1e-9);
  }
  MatchConstraints c;
  c.max_abs_dy = 2.5;
  {
    const std::vector<RegionMatch> ms = match_regions(p.left, p.right, GetParam(), c).matches;
    ASSERT_EQ(ms.size(), 3u);
    expect_all_correct(p, ms, GetParam());
    EXPECT_FALSE(match_of_shape(p, ms, 2).has_value());
    for (const RegionMatch& m : ms) EXPECT_LE(std::abs(m.dy), 2.5);
  }
  c.max_abs_dy = 3;  // inclusive
  EXPECT_EQ(match_regions(p.left, p.right, GetParam(), c).matches.size(), 4u);
}

TEST_P(BothMatchers, LeftRightCheckKeepsOnlyMutualBest) {
  std::vector<Shape> shapes = test::standard_shapes();
  // A second rectangle, a little taller than the first and occluded in the right
  // image: its best right partner is the first rectangle's, which prefers the first.
  Shape extra = test::rect_shape(60, 8, 21, 17, {220, 60, 60}, 6);
  extra.in_right = false;
  shapes.push_back(extra);
  const Pair p = make_pair(shapes);
  ASSERT_EQ(p.left.regions.size(), 5u);
  ASSERT_EQ(p.right.regions.size(), 4u);
  {
    const std::vector<RegionMatch> ms = match_regions(p.left, p.right, GetParam()).matches;
    ASSERT_EQ(ms.size(), 5u);
    const auto m = match_of_shape(p, ms, 4);
    ASSERT_TRUE(m.has_value());
    EXPECT_EQ(right_shape(p, m->right), 0) << "the occluded rectangle should fall back on the other rectangle";
  }
  MatchConstraints c;
  c.left_right_check = true;
  const std::vector<RegionMatch> ms = match_regions(p.left, p.right, GetParam(), c).matches;
  ASSERT_EQ(ms.size(), 4u);
  expect_all_correct(p, ms, GetParam());
  EXPECT_FALSE(match_of_shape(p, ms, 4).has_value());
  // Every surviving match is mutual: no other left region claims its right region.
  for (std::size_t i = 0; i < ms.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) EXPECT_NE(ms[i].right, ms[j].right);
  }
}

TEST(MatchRegions, RatioTestDropsMatchesWithAnAlmostAsGoodSecondCandidate) {
  // Left: one 21x15 rectangle (315 px). Right: a 21x17 and a 23x15 rectangle, each
  // centred like it. Pixel scores: 357 + 315 - 2 * 315 = 42 and 345 + 315 - 630 = 30,
  // so best / second = 30 / 42 = 0.714.
  Shape left = test::rect_shape(20, 10, 21, 15, {200, 100, 50}, 0);
  left.in_right = false;
  Shape tall = test::rect_shape(70, 9, 21, 17, {200, 100, 50}, 0);
  tall.in_left = false;
  Shape wide = test::rect_shape(109, 10, 23, 15, {200, 100, 50}, 0);
  wide.in_left = false;
  const Pair p = make_pair({left, tall, wide});
  ASSERT_EQ(p.left.regions.size(), 1u);
  ASSERT_EQ(p.right.regions.size(), 2u);

  const std::vector<RegionMatch> plain = match_regions(p.left, p.right, RegionMatcher::pixels).matches;
  ASSERT_EQ(plain.size(), 1u);
  EXPECT_EQ(right_shape(p, plain[0].right), 2);
  EXPECT_DOUBLE_EQ(plain[0].score, 30.0);
  EXPECT_DOUBLE_EQ(plain[0].similarity, 1.0 - 30.0 / (315 + 345));

  MatchConstraints c;
  c.max_score_ratio = 0.7;
  EXPECT_TRUE(match_regions(p.left, p.right, RegionMatcher::pixels, c).matches.empty());
  c.max_score_ratio = 0.72;
  const std::vector<RegionMatch> kept = match_regions(p.left, p.right, RegionMatcher::pixels, c).matches;
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(right_shape(p, kept[0].right), 2);

  // With a single candidate there is no second best to compare with: kept.
  const Pair single = make_pair({left, wide});
  c.max_score_ratio = 0.1;
  EXPECT_EQ(match_regions(single.left, single.right, RegionMatcher::pixels, c).matches.size(), 1u);
}

TEST_P(BothMatchers, RatioTestDropsAmbiguousMatchesOfIdenticalShapes) {
  // Two identical rectangles of the same colour, with different disparities: for
  // each left one, both right ones fit equally well, so neither match is sure.
  std::vector<Shape> shapes{test::rect_shape(20, 20, 21, 15, {200, 100, 50}, 5),
                            test::rect_shape(100, 70, 21, 15, {200, 100, 50}, 9)};
  const Pair p = make_pair(shapes);
  ASSERT_EQ(p.left.regions.size(), 2u);
  ASSERT_EQ(p.right.regions.size(), 2u);
  MatchConstraints c;
  c.max_score_ratio = 0.8;
  const std::vector<RegionMatch> ms = match_regions(p.left, p.right, GetParam(), c).matches;
  EXPECT_TRUE(ms.empty()) << ms.size() << " ambiguous match(es) kept, first with disparity "
                          << (ms.empty() ? 0.0 : ms[0].disparity);
}

TEST_P(BothMatchers, ColourConstraintComparesMeanColours) {
  std::vector<Shape> shapes = test::standard_shapes();
  shapes[2].right_recolored = true;  // the disc: red 60 -> 80 in the right image
  shapes[2].right_color = {80, 60, 220};
  const Pair p = make_pair(shapes);
  MatchConstraints c;
  c.max_color_distance = 19.5;
  {
    const std::vector<RegionMatch> ms = match_regions(p.left, p.right, GetParam(), c).matches;
    ASSERT_EQ(ms.size(), 3u);
    expect_all_correct(p, ms, GetParam());
    EXPECT_FALSE(match_of_shape(p, ms, 2).has_value());
    for (const RegionMatch& m : ms) {
      for (std::size_t ch = 0; ch < 3; ++ch) EXPECT_LE(std::abs(L(p, m).mean_color[ch] - R(p, m).mean_color[ch]), 19.5);
    }
  }
  c.max_color_distance = 20;  // inclusive
  const std::vector<RegionMatch> ms = match_regions(p.left, p.right, GetParam(), c).matches;
  ASSERT_EQ(ms.size(), 4u);
  expect_all_correct(p, ms, GetParam());
}

TEST_P(BothMatchers, AreaConstraintComparesAreaRatios) {
  std::vector<Shape> shapes = test::standard_shapes();
  // The rectangle is 21x15 = 315 px on the left and 21x17 = 357 px on the right
  // (one row more above and below): area ratio 357 / 315 = 1.1333.
  shapes[0].in_right = false;
  Shape taller = test::rect_shape(20 - 6, 9, 21, 17, {220, 60, 60}, 0);
  taller.in_left = false;
  shapes.push_back(taller);
  const Pair p = make_pair(shapes);
  ASSERT_EQ(p.left.regions.size(), 4u);
  ASSERT_EQ(p.right.regions.size(), 4u);
  auto partner_of_rect = [&](const std::vector<RegionMatch>& ms) {
    const auto m = match_of_shape(p, ms, 0);
    return m ? right_shape(p, m->right) : -1;
  };
  MatchConstraints c;
  c.max_area_ratio = 1.14;
  EXPECT_EQ(partner_of_rect(match_regions(p.left, p.right, GetParam(), c).matches), 4);
  c.max_area_ratio = 1.13;
  const std::vector<RegionMatch> ms = match_regions(p.left, p.right, GetParam(), c).matches;
  EXPECT_NE(partner_of_rect(ms), 4);
  for (const RegionMatch& m : ms) {
    const double a = L(p, m).area, b = R(p, m).area;
    EXPECT_LE(std::max(a, b) / std::min(a, b), 1.13) << "shape " << left_shape(p, m.left);
  }
}

bool touches_border(const Region& r, int w, int h) {
  return r.bounds.x == 0 || r.bounds.y == 0 || r.bounds.x + r.bounds.width == w || r.bounds.y + r.bounds.height == h;
}

TEST_P(BothMatchers, SkipBorderRegions) {
  std::vector<Shape> shapes = test::standard_shapes();
  shapes.push_back(test::rect_shape(0, 30, 12, 21, {250, 120, 0}, 4));                           // left border
  shapes.push_back(test::rect_shape(60, test::kSceneH - 12, 20, 12, {120, 250, 250}, 5));        // bottom border
  const Pair p = make_pair(shapes);
  ASSERT_EQ(p.left.regions.size(), 6u);
  ASSERT_EQ(p.right.regions.size(), 6u);
  const std::vector<RegionMatch> all = match_regions(p.left, p.right, GetParam()).matches;
  EXPECT_EQ(all.size(), 6u);
  EXPECT_TRUE(match_of_shape(p, all, 4).has_value());
  EXPECT_TRUE(match_of_shape(p, all, 5).has_value());

  MatchConstraints c;
  c.skip_border_regions = true;
  const std::vector<RegionMatch> ms = match_regions(p.left, p.right, GetParam(), c).matches;
  ASSERT_EQ(ms.size(), 4u);
  expect_all_correct(p, ms, GetParam());
  for (const RegionMatch& m : ms) {
    EXPECT_FALSE(touches_border(L(p, m), test::kSceneW, test::kSceneH));
    EXPECT_FALSE(touches_border(R(p, m), test::kSceneW, test::kSceneH));
  }
}

TEST_P(BothMatchers, NoRightRegionsMeansNoMatches) {
  std::vector<Shape> shapes = test::standard_shapes();
  for (Shape& s : shapes) s.in_right = false;
  const Pair p = make_pair(shapes);
  ASSERT_TRUE(p.right.regions.empty());
  EXPECT_TRUE(match_regions(p.left, p.right, GetParam()).matches.empty());
  EXPECT_TRUE(match_regions(p.right, p.left, GetParam()).matches.empty());
}

// A left rectangle of 21x15 whose only right partner is 21x17 (pixel score 42,
// difference 42 / (315 + 357) = 0.0625): a shape difference the limits can refuse.
Pair taller_partner() {
  Shape a = test::rect_shape(20, 10, 21, 15, {200, 100, 50}, 0);
  a.in_right = false;
  Shape b = test::rect_shape(70, 9, 21, 17, {200, 100, 50}, 0);
  b.in_left = false;
  return make_pair({a, b});
}

TEST(MatchRegions, MaxSignatureRmsRefusesDissimilarShapes) {
  const Pair p = taller_partner();
  const std::vector<RegionMatch> plain = match_regions(p.left, p.right, RegionMatcher::signature).matches;
  ASSERT_EQ(plain.size(), 1u);
  const double rms = std::sqrt(plain[0].score / kSignatureSize);
  ASSERT_GT(rms, 0.1);
  MatchConstraints c;
  c.max_signature_rms = rms * 0.99;
  EXPECT_TRUE(match_regions(p.left, p.right, RegionMatcher::signature, c).matches.empty());
  c.max_signature_rms = rms * 1.01;
  EXPECT_EQ(match_regions(p.left, p.right, RegionMatcher::signature, c).matches.size(), 1u);
  // The signature limit does not apply to the pixel matcher.
  c.max_signature_rms = 0;
  EXPECT_EQ(match_regions(p.left, p.right, RegionMatcher::pixels, c).matches.size(), 1u);
  // Identical shapes pass even a zero limit.
  const Pair same = make_pair(test::standard_shapes());
  EXPECT_EQ(match_regions(same.left, same.right, RegionMatcher::signature, c).matches.size(), 4u);
}

TEST(MatchRegions, MaxPixelDifferenceRefusesDissimilarMasks) {
  const Pair p = taller_partner();
  const std::vector<RegionMatch> plain = match_regions(p.left, p.right, RegionMatcher::pixels).matches;
  ASSERT_EQ(plain.size(), 1u);
  EXPECT_DOUBLE_EQ(plain[0].score, 42.0);
  EXPECT_DOUBLE_EQ(plain[0].similarity, 1.0 - 42.0 / 672.0);
  MatchConstraints c;
  c.max_pixel_difference = 0.06;
  EXPECT_TRUE(match_regions(p.left, p.right, RegionMatcher::pixels, c).matches.empty());
  c.max_pixel_difference = 0.0625;  // inclusive
  EXPECT_EQ(match_regions(p.left, p.right, RegionMatcher::pixels, c).matches.size(), 1u);
  // The pixel limit does not apply to the signature matcher.
  c.max_pixel_difference = 0;
  EXPECT_EQ(match_regions(p.left, p.right, RegionMatcher::signature, c).matches.size(), 1u);
}

TEST_P(BothMatchers, VerticalOffsetIsTheMedianDyAndDeviationsAreDropped) {
  // The right camera sits 2 px higher for everything (dy = +2 on every shape),
  // except the disc, which appears 5 px lower than the rest (dy = -3).
  std::vector<Shape> shapes = test::standard_shapes();
  for (Shape& s : shapes) s.right_dy = -2;
  shapes[2].right_dy = 3;
  const Pair p = make_pair(shapes);
  const RegionMatches all = match_regions(p.left, p.right, GetParam());
  ASSERT_EQ(all.matches.size(), 4u);
  expect_all_correct(p, all.matches, GetParam());
  // Median of {2, 2, -3, 2}: 2.
  EXPECT_NEAR(all.vertical_offset, 2.0, 1e-9);

  MatchConstraints c;
  c.max_dy_deviation = 4.9;
  const RegionMatches kept = match_regions(p.left, p.right, GetParam(), c);
  EXPECT_NEAR(kept.vertical_offset, 2.0, 1e-9);
  ASSERT_EQ(kept.matches.size(), 3u);
  EXPECT_FALSE(match_of_shape(p, kept.matches, 2).has_value());
  for (const RegionMatch& m : kept.matches) EXPECT_NEAR(m.dy, 2.0, 1e-9);
  c.max_dy_deviation = 5;  // inclusive
  EXPECT_EQ(match_regions(p.left, p.right, GetParam(), c).matches.size(), 4u);

  // No matches: the offset is 0.
  for (Shape& s : shapes) s.in_right = false;
  const Pair none = make_pair(shapes);
  const RegionMatches empty = match_regions(none.left, none.right, GetParam(), c);
  EXPECT_TRUE(empty.matches.empty());
  EXPECT_EQ(empty.vertical_offset, 0.0);
}

TEST(MatchRegions, SignatureScoreIsTheSsdOfSignatures) {
  // A 21x15 rectangle on the left, a 21x17 one on the right: the score is the sum
  // of squared signature differences and similarity is 1 / (1 + rms difference).
  Shape a = test::rect_shape(20, 10, 21, 15, {200, 100, 50}, 0);
  a.in_right = false;
  Shape b = test::rect_shape(70, 9, 21, 17, {200, 100, 50}, 0);
  b.in_left = false;
  const Pair p = make_pair({a, b});
  const std::vector<RegionMatch> ms = match_regions(p.left, p.right, RegionMatcher::signature).matches;
  ASSERT_EQ(ms.size(), 1u);
  double ssd = 0;
  for (std::size_t k = 0; k < kSignatureSize; ++k) {
    const double d = double(p.left.regions[0].signature[k]) - p.right.regions[0].signature[k];
    ssd += d * d;
  }
  EXPECT_GT(ssd, 1.0);
  EXPECT_NEAR(ms[0].score, ssd, 1e-3 * ssd);
  EXPECT_NEAR(ms[0].similarity, 1.0 / (1.0 + std::sqrt(ssd / kSignatureSize)), 1e-6);
  EXPECT_DOUBLE_EQ(ms[0].disparity, 30.0 - 80.0);
}

TEST(MatchRegions, ValidateRefusesBadConstraints) {
  const Pair p = make_pair(test::standard_shapes());
  auto refuse = [&](auto change) {
    MatchConstraints c;
    change(c);
    EXPECT_THROW(c.validate(), InputError);
    EXPECT_THROW(match_regions(p.left, p.right, RegionMatcher::signature, c), InputError);
  };
  EXPECT_NO_THROW(MatchConstraints{}.validate());
  refuse([](auto& c) { c.min_disparity = 5, c.max_disparity = 4; });
  refuse([](auto& c) { c.max_abs_dy = -1; });
  refuse([](auto& c) { c.max_score_ratio = 0; });
  refuse([](auto& c) { c.max_score_ratio = 1.5; });
  refuse([](auto& c) { c.max_color_distance = -0.1; });
  refuse([](auto& c) { c.max_area_ratio = 0.9; });
  refuse([](auto& c) { c.max_signature_rms = -1; });
  refuse([](auto& c) { c.max_pixel_difference = -0.1; });
  refuse([](auto& c) { c.max_pixel_difference = 1.1; });
  refuse([](auto& c) { c.max_dy_deviation = -0.5; });
  MatchConstraints ok;
  ok.min_disparity = ok.max_disparity = 2;
  ok.max_abs_dy = 0;
  ok.max_color_distance = 0;
  ok.max_area_ratio = 1;
  ok.max_signature_rms = 0;
  ok.max_pixel_difference = 0;
  ok.max_dy_deviation = 0;
  EXPECT_NO_THROW(ok.validate());
}

}  // namespace
}  // namespace keystone
