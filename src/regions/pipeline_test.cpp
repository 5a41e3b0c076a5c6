// The six stages together (region_stereo, sparse_disparity) and the evaluation
// helpers, on synthetic stereo pairs of flat shapes with known disparities.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <vector>

#include "keystone/error.hpp"
#include "keystone/evaluate.hpp"
#include "keystone/image.hpp"
#include "keystone/regions.hpp"
#include "regions/stereo_scene_test_util.hpp"

namespace keystone {
namespace {

using test::Shape;

constexpr float kInf = std::numeric_limits<float>::infinity();

// Bounding boxes of the shapes in the left image.
std::vector<Rect> shape_bounds(const std::vector<Shape>& shapes) {
  std::vector<Rect> out;
  for (const Shape& s : shapes) {
    int x0 = test::kSceneW, x1 = -1, y0 = test::kSceneH, y1 = -1;
    for (int y = 0; y < test::kSceneH; ++y) {
      for (int x = 0; x < test::kSceneW; ++x) {
        if (s.in_left_image(x, y)) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
    }
    out.push_back({x0, y0, x1 - x0 + 1, y1 - y0 + 1});
  }
  return out;
}

// The shape a blurred region belongs to: the one whose bounding box, grown by the
// blur and edge reach, holds the region's bounding box.
int owner(const std::vector<Rect>& bounds, const Region& r, int margin = 4) {
  for (std::size_t i = 0; i < bounds.size(); ++i) {
    const Rect& b = bounds[i];
    if (r.bounds.x >= b.x - margin && r.bounds.y >= b.y - margin && r.bounds.x + r.bounds.width <= b.x + b.width + margin &&
        r.bounds.y + r.bounds.height <= b.y + b.height + margin) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

struct Checked {
  std::set<int> shapes_matched;  // shapes with at least one correct match
};

// Every match of the best segmentation lies on one shape and carries its disparity.
Checked expect_matches_correct(const RegionStereoResult& res, const std::vector<Shape>& shapes) {
  Checked out;
  const std::vector<Rect> bounds = shape_bounds(shapes);
  const Segmentation& left = res.left.at(static_cast<std::size_t>(res.best_segmentation));
  const Segmentation& right = res.right.at(static_cast<std::size_t>(res.best_segmentation));
  for (const RegionMatch& m : res.best_matches()) {
    const Region& l = left.regions.at(static_cast<std::size_t>(m.left));
    const Region& r = right.regions.at(static_cast<std::size_t>(m.right));
    const int s = owner(bounds, l);
    EXPECT_GE(s, 0) << "a matched left region at " << l.centroid.x << "," << l.centroid.y << " is on no shape";
    if (s < 0) continue;
    const Shape& shape = shapes[static_cast<std::size_t>(s)];
    EXPECT_NEAR(m.disparity, shape.disparity, 0.5) << "shape " << s;
    EXPECT_NEAR(m.dy, -shape.right_dy, 0.5) << "shape " << s;
    EXPECT_NEAR(m.disparity, l.centroid.x - r.centroid.x, 1e-9);
    if (std::abs(m.disparity - shape.disparity) <= 0.5) out.shapes_matched.insert(s);
  }
  return out;
}

TEST(RegionStereo, PaperParametersRecoverEveryShapesDisparity) {
  const std::vector<Shape> shapes = test::standard_shapes();
  const Image<Rgb8> left = test::render(shapes, false), right = test::render(shapes, true);
  for (RegionMatcher matcher : {RegionMatcher::signature, RegionMatcher::pixels}) {
    SCOPED_TRACE(matcher == RegionMatcher::signature ? "signature" : "pixels");
    RegionStereoParams params = RegionStereoParams::paper();
    params.matcher = matcher;
    const RegionStereoResult res = region_stereo(left, right, params);
    EXPECT_EQ(res.width, test::kSceneW);
    EXPECT_EQ(res.height, test::kSceneH);
    // One segmentation per threshold, each side, with its matches and score.
    ASSERT_EQ(res.left.size(), 3u);
    ASSERT_EQ(res.right.size(), 3u);
    ASSERT_EQ(res.matches.size(), 3u);
    ASSERT_EQ(res.segmentation_scores.size(), 3u);
    ASSERT_GE(res.best_segmentation, 0);
    ASSERT_LT(res.best_segmentation, 3);
    EXPECT_EQ(res.segmentation_scores[static_cast<std::size_t>(res.best_segmentation)],
              *std::max_element(res.segmentation_scores.begin(), res.segmentation_scores.end()));
    for (std::size_t k = 0; k < 3; ++k) {
      double sum = 0;
      for (const RegionMatch& m : res.matches[k].matches) sum += m.similarity;
      EXPECT_NEAR(res.segmentation_scores[k], sum, 1e-9);
      EXPECT_EQ(res.left[k].color_threshold, params.growing.color_thresholds[k]);
    }
    const Checked c = expect_matches_correct(res, shapes);
    EXPECT_EQ(c.shapes_matched, (std::set<int>{0, 1, 2, 3})) << "every shape should be matched";
    EXPECT_NEAR(res.vertical_offset(), 0.0, 0.5);
    // Identical views up to the shifts: the colour correction is the identity.
    for (const ChannelMap& ch : res.correction.channels) {
      EXPECT_NEAR(ch.gain, 1.0, 1e-6);
      EXPECT_NEAR(ch.offset, 0.0, 1e-4);
    }
    // Hulls are reported for both matchers (the pixel baseline computes them late).
    for (const Segmentation& s : res.left) {
      for (const Region& r : s.regions) EXPECT_GE(r.hull.size(), 3u);
    }
  }
}

TEST(RegionStereo, RobotParametersKeepOnlySureCorrectMatches) {
  std::vector<Shape> shapes = test::standard_shapes();
  shapes.push_back(test::rect_shape(0, 30, 12, 21, {250, 120, 0}, 4));  // touches the border
  const Image<Rgb8> left = test::render(shapes, false), right = test::render(shapes, true);
  const RegionStereoResult res = region_stereo(left, right, RegionStereoParams::robot(32, 2));
  ASSERT_FALSE(res.best_matches().empty());
  EXPECT_NEAR(res.vertical_offset(), 0.0, 0.5);
  const Checked c = expect_matches_correct(res, shapes);
  EXPECT_EQ(c.shapes_matched, (std::set<int>{0, 1, 2, 3}));
  for (const RegionMatch& m : res.best_matches()) {
    EXPECT_GE(m.disparity, 0);
    EXPECT_LE(m.disparity, 32);
    EXPECT_LE(std::abs(m.dy), 2);
  }
}

// The right camera sees the scene under a light that brightens from 0.6 to 1.4
// across the image: region growing on the views as they are splits the shapes into
// bands that differ between the views, and none matches; on their lighting
// normalisation shapes grow whole, win the choice of segmentation and are matched.
TEST(RegionStereo, RobotParametersMatchAcrossAChangeOfLight) {
  std::vector<Shape> shapes = test::standard_shapes();
  const Image<Rgb8> left = test::render(shapes, false);
  Image<Rgb8> right = test::render(shapes, true);
  for (int y = 0; y < right.height(); ++y) {
    for (int x = 0; x < right.width(); ++x) {
      const double light = 0.6 + 0.8 * x / (right.width() - 1.0);
      Rgb8& p = right(x, y);
      const auto lit = [light](std::uint8_t v) {
        return static_cast<std::uint8_t>(std::min(255.0, std::round(v * light)));
      };
      p = {lit(p.r), lit(p.g), lit(p.b)};
    }
  }
  const RegionStereoParams robot = RegionStereoParams::robot(32, 2);
  const RegionStereoResult res = region_stereo(left, right, robot);
  ASSERT_EQ(res.left.size(), 3u);
  EXPECT_FALSE(res.left[0].lighting_normalized);
  EXPECT_FALSE(res.left[1].lighting_normalized);
  EXPECT_TRUE(res.left[2].lighting_normalized);
  EXPECT_TRUE(res.right[2].lighting_normalized);
  EXPECT_EQ(res.left[2].color_threshold, 7);
  EXPECT_EQ(res.best_segmentation, 2);
  const Checked c = expect_matches_correct(res, shapes);
  // Near a shape the local mean changes, so the normalised shapes are not quite flat
  // and some still split; those that grow whole match.
  EXPECT_GE(c.shapes_matched.size(), 2u);
  RegionStereoParams plain = robot;
  plain.growing.normalized_thresholds.clear();
  const RegionStereoResult without = region_stereo(left, right, plain);
  EXPECT_TRUE(without.best_matches().empty());
}

TEST(RegionStereo, TimingFieldsAreNonNegativeAndAddUp) {
  const std::vector<Shape> shapes = test::standard_shapes();
  const Image<Rgb8> left = test::render(shapes, false), right = test::render(shapes, true);
  const RegionStereoResult res = region_stereo(left, right);
  const RegionStereoTiming& t = res.timing;
  for (double v : {t.color, t.blur, t.edges, t.regions, t.hulls, t.matching, t.total}) EXPECT_GE(v, 0.0);
  const double sum = t.color + t.blur + t.edges + t.regions + t.hulls + t.matching;
  EXPECT_GT(t.total, 0.0);
  EXPECT_GE(t.total, sum - 1e-6);
  EXPECT_LE(t.total, sum + 20.0) << "total should be the stages plus a negligible overhead";
}

TEST(RegionStereo, SparseDisparityCarriesMatchedRegionsDisparities) {
  std::vector<Shape> shapes = test::standard_shapes();
  shapes[2].right_dy = 6;  // the disc moves down 6 px: with |dy| <= 2 it cannot match
  const Image<Rgb8> left = test::render(shapes, false), right = test::render(shapes, true);
  RegionStereoParams params = RegionStereoParams::paper();
  params.constraints.max_abs_dy = 2;
  const RegionStereoResult res = region_stereo(left, right, params);
  const Image<GrayF> sparse = sparse_disparity(res);
  ASSERT_EQ(sparse.width(), test::kSceneW);
  ASSERT_EQ(sparse.height(), test::kSceneH);

  // Against the result: a matched left region's pixels carry its disparity, and
  // everything else (barriers, dropped regions, unmatched regions) is +inf.
  const Segmentation& seg = res.left[static_cast<std::size_t>(res.best_segmentation)];
  std::vector<double> by_region(seg.regions.size(), kInf);
  for (const RegionMatch& m : res.best_matches()) by_region[static_cast<std::size_t>(m.left)] = m.disparity;
  int finite = 0;
  for (int y = 0; y < test::kSceneH; ++y) {
    for (int x = 0; x < test::kSceneW; ++x) {
      const std::int32_t l = seg.labels(x, y);
      const float expected = l >= 0 ? static_cast<float>(by_region[static_cast<std::size_t>(l)]) : kInf;
      ASSERT_EQ(sparse(x, y), expected) << x << "," << y;
      finite += std::isfinite(sparse(x, y));
    }
  }
  EXPECT_GT(finite, 300);

  // Against the scene: shape centres carry their true disparity, the unmatched disc
  // and the (dropped) background are unknown.
  EXPECT_NEAR(sparse(30, 17), 6.0f, 0.5f);    // rectangle
  EXPECT_NEAR(sparse(94, 54), 10.0f, 0.5f);   // triangle
  EXPECT_NEAR(sparse(115, 100), 8.0f, 0.5f);  // ellipse
  EXPECT_EQ(sparse(40, 78), kInf);             // disc: no match within |dy| <= 2
  EXPECT_EQ(sparse(2, 2), kInf);
  EXPECT_EQ(sparse(150, 60), kInf);
  for (int y = 0; y < test::kSceneH; ++y) {
    for (int x = 0; x < test::kSceneW; ++x) {
      if (!std::isfinite(sparse(x, y))) continue;
      const int s = test::shape_at(shapes, x, y);
      ASSERT_GE(s, 0) << "a finite disparity off every shape at " << x << "," << y;
      EXPECT_NEAR(sparse(x, y), shapes[static_cast<std::size_t>(s)].disparity, 0.5) << x << "," << y;
    }
  }
}

TEST(RegionStereo, RefusesImagesOfDifferentSizesAndEmptyImages) {
  const Image<Rgb8> a(40, 30, Rgb8{1, 2, 3}), b(41, 30, Rgb8{1, 2, 3}), c(40, 29, Rgb8{1, 2, 3});
  EXPECT_THROW(region_stereo(a, b), InputError);
  EXPECT_THROW(region_stereo(a, c), InputError);
  EXPECT_THROW(region_stereo(Image<Rgb8>(), Image<Rgb8>()), InputError);
  EXPECT_THROW(region_stereo(a, Image<Rgb8>()), InputError);
  EXPECT_THROW(region_stereo(Image<Rgb8>(0, 30), a), InputError);
  // Also without colour correction, which would otherwise notice the empty image.
  RegionStereoParams p;
  p.color_correction = false;
  EXPECT_THROW(region_stereo(Image<Rgb8>(), Image<Rgb8>(), p), InputError);
  EXPECT_THROW(region_stereo(a, b, p), InputError);
  // Bad parameters of any stage.
  p = RegionStereoParams::paper();
  p.blur.radius = -1;
  EXPECT_THROW(region_stereo(a, a, p), InputError);
  p = RegionStereoParams::paper();
  p.growing.color_thresholds.clear();
  EXPECT_THROW(region_stereo(a, a, p), InputError);
  p = RegionStereoParams::robot();
  p.growing.normalized_thresholds = {300};
  EXPECT_THROW(region_stereo(a, a, p), InputError);
  p = RegionStereoParams::robot();
  p.lighting.radius = 0;
  EXPECT_THROW(region_stereo(a, a, p), InputError);
  EXPECT_NO_THROW(region_stereo(a, a));
}

TEST(RegionStereo, PresetsSetTheDocumentedConstraints) {
  const RegionStereoParams paper = RegionStereoParams::paper();
  EXPECT_FALSE(paper.constraints.left_right_check);
  EXPECT_EQ(paper.constraints.max_score_ratio, 1.0);
  EXPECT_TRUE(std::isinf(paper.constraints.max_disparity));
  const RegionStereoParams robot = RegionStereoParams::robot(64, 3);
  EXPECT_EQ(robot.constraints.min_disparity, 0);
  EXPECT_EQ(robot.constraints.max_disparity, 64);
  EXPECT_EQ(robot.constraints.max_abs_dy, 3);
  EXPECT_TRUE(robot.constraints.left_right_check);
  EXPECT_LT(robot.constraints.max_score_ratio, 1.0);
  EXPECT_TRUE(std::isfinite(robot.constraints.max_color_distance));
  EXPECT_TRUE(std::isfinite(robot.constraints.max_area_ratio));
  EXPECT_TRUE(robot.constraints.skip_border_regions);
  EXPECT_EQ(robot.growing.color_thresholds, (std::vector<int>{4, 7}));
  EXPECT_EQ(robot.growing.normalized_thresholds, (std::vector<int>{7}));
  EXPECT_TRUE(paper.growing.normalized_thresholds.empty());
  EXPECT_NO_THROW(robot.validate());
}

// ---- evaluate ------------------------------------------------------------------

TEST(Evaluate, MedianDisparityInHullOfConstantGroundTruthIsTheConstant) {
  const Image<GrayF> gt(50, 40, 7.25f);
  EXPECT_DOUBLE_EQ(median_disparity_in_hull({{9.5, 4.5}, {9.5, 20.5}, {30.5, 20.5}, {30.5, 4.5}}, gt), 7.25);
  EXPECT_DOUBLE_EQ(median_disparity_in_hull({{20, 5}, {10, 25}, {35, 30}}, gt), 7.25);
  // A hull partly outside the image only looks at the pixels inside it.
  EXPECT_DOUBLE_EQ(median_disparity_in_hull({{-10, -10}, {-10, 5}, {5, 5}, {5, -10}}, gt), 7.25);
}

TEST(Evaluate, MedianDisparityIsInfiniteWhenTheHullCoversOnlyUnknownPixels) {
  Image<GrayF> gt(50, 40, kInf);
  for (int y = 0; y < 40; ++y) {
    for (int x = 30; x < 50; ++x) gt(x, y) = 4.0f;
  }
  gt(5, 5) = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Point2> unknown{{1.5, 1.5}, {1.5, 20.5}, {20.5, 20.5}, {20.5, 1.5}};
  EXPECT_TRUE(std::isinf(median_disparity_in_hull(unknown, gt)));
  EXPECT_GT(median_disparity_in_hull(unknown, gt), 0);
  // Fewer than three vertices, or a hull entirely outside the image: nothing known.
  EXPECT_TRUE(std::isinf(median_disparity_in_hull({{35, 5}, {40, 10}}, gt)));
  EXPECT_TRUE(std::isinf(median_disparity_in_hull({{60, 5}, {60, 10}, {70, 10}}, gt)));
  // A hull over both halves ignores the unknown pixels.
  EXPECT_DOUBLE_EQ(median_disparity_in_hull({{20.5, 1.5}, {20.5, 20.5}, {40.5, 20.5}, {40.5, 1.5}}, gt), 4.0);
}

TEST(Evaluate, MedianDisparityTakesTheMedianOfPixelCentresInside) {
  // Columns 0..9 at 2, columns 10..19 at 10, 20.. at 30. A hull over the pixel
  // centres x = 8..13, y = 3..6 sees 8 values of 2 and 16 of 10: median 10; one over
  // x = 4..11 sees 24 values of 2 and 8 of 10: median 2.
  Image<GrayF> gt(40, 10);
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 40; ++x) gt(x, y) = x < 10 ? 2.0f : x < 20 ? 10.0f : 30.0f;
  }
  EXPECT_DOUBLE_EQ(median_disparity_in_hull({{7.5, 2.5}, {7.5, 6.5}, {13.5, 6.5}, {13.5, 2.5}}, gt), 10.0);
  EXPECT_DOUBLE_EQ(median_disparity_in_hull({{3.5, 2.5}, {3.5, 6.5}, {11.5, 6.5}, {11.5, 2.5}}, gt), 2.0);
  // Pixel centres on the hull boundary count.
  EXPECT_DOUBLE_EQ(median_disparity_in_hull({{20, 2}, {20, 6}, {21, 6}, {21, 2}}, gt), 30.0);
}

TEST(Evaluate, EvaluateRegionMatchesCountsCorrectMatches) {
  const std::vector<Shape> shapes = test::standard_shapes();
  const Image<Rgb8> left = test::render(shapes, false), right = test::render(shapes, true);
  const RegionStereoResult res = region_stereo(left, right);
  const Image<GrayF> gt = test::ground_truth(shapes);
  const RegionMatchAccuracy acc = evaluate_region_matches(res, gt);
  EXPECT_EQ(acc.matches, static_cast<int>(res.best_matches().size()));
  EXPECT_GE(acc.evaluated, 4);
  EXPECT_LE(acc.evaluated, acc.matches);
  EXPECT_EQ(acc.correct, acc.evaluated);
  EXPECT_DOUBLE_EQ(acc.fraction(), 1.0);

  // A ground truth that is wrong by 5 everywhere: nothing is correct at tolerance 2,
  // everything at tolerance 5.
  Image<GrayF> off = gt;
  for (int y = 0; y < off.height(); ++y) {
    for (int x = 0; x < off.width(); ++x) off(x, y) += 5.0f;
  }
  EXPECT_EQ(evaluate_region_matches(res, off).correct, 0);
  EXPECT_EQ(evaluate_region_matches(res, off, 5.0).correct, acc.evaluated);

  EXPECT_THROW(evaluate_region_matches(res, Image<GrayF>(10, 10, 1.0f)), InputError);
  EXPECT_EQ(RegionMatchAccuracy{}.fraction(), 0.0);
}

}  // namespace
}  // namespace keystone
