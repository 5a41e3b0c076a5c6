// Stage 5: Graham's scan, hull signatures and region simplification.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "keystone/image.hpp"
#include "keystone/regions.hpp"

namespace keystone {
namespace {

// (b - a) x (c - a) in screen coordinates (y down). Negative means a -> b -> c turns
// counter-clockwise as seen on the screen: (0,0) -> (0,1) -> (1,1) goes down the
// left side and then right along the bottom.
double cross(Point2 a, Point2 b, Point2 c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }

bool lex_less(Point2 a, Point2 b) { return a.y < b.y || (a.y == b.y && a.x < b.x); }

std::set<std::pair<double, double>> as_set(const std::vector<Point2>& pts) {
  std::set<std::pair<double, double>> s;
  for (const Point2& p : pts) s.insert({p.x, p.y});
  return s;
}

// Andrew's monotone chain, an independent reference: the extreme points only.
std::vector<Point2> reference_hull(std::vector<Point2> pts) {
  std::sort(pts.begin(), pts.end(), [](Point2 a, Point2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  std::vector<Point2> h(2 * pts.size());
  std::size_t k = 0;
  for (const Point2& p : pts) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p) <= 0) --k;
    h[k++] = p;
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], pts[i - 1]) <= 0) --k;
    h[k++] = pts[i - 1];
  }
  h.resize(k - 1);
  return h;
}

double polygon_area(const std::vector<Point2>& h) {
  double a = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const Point2 p = h[i], q = h[(i + 1) % h.size()];
    a += p.x * q.y - q.x * p.y;
  }
  return std::abs(a) / 2;
}

// Checks every documented property of graham_scan(points).
void expect_valid_hull(const std::vector<Point2>& points, const std::vector<Point2>& hull) {
  const auto input = as_set(points);
  ASSERT_GE(hull.size(), 3u);
  // Vertices are input points, none repeated.
  for (const Point2& v : hull) ASSERT_TRUE(input.count({v.x, v.y})) << "vertex " << v.x << "," << v.y << " not an input";
  ASSERT_EQ(as_set(hull).size(), hull.size()) << "repeated vertex";
  // Starts at the top-most, then left-most input point.
  const Point2 first = *std::min_element(points.begin(), points.end(), lex_less);
  EXPECT_EQ(hull.front(), first);
  // Strictly convex, counter-clockwise on screen: every turn is strictly negative
  // (so no three consecutive vertices are collinear), and the boundary winds once.
  const std::size_t n = hull.size();
  double turning = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Point2 a = hull[i], b = hull[(i + 1) % n], c = hull[(i + 2) % n];
    ASSERT_LT(cross(a, b, c), 0) << "turn at vertex " << (i + 1) % n << " of " << n;
    const double t0 = std::atan2(b.y - a.y, b.x - a.x), t1 = std::atan2(c.y - b.y, c.x - b.x);
    double d = t1 - t0;
    while (d <= -std::numbers::pi) d += 2 * std::numbers::pi;
    while (d > std::numbers::pi) d -= 2 * std::numbers::pi;
    turning += d;
  }
  EXPECT_NEAR(turning, -2 * std::numbers::pi, 1e-6) << "the hull must wind exactly once";
  // Every input point is inside or on the hull.
  for (const Point2& p : points) {
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_LE(cross(hull[i], hull[(i + 1) % n], p), 1e-9) << "point " << p.x << "," << p.y << " outside edge " << i;
    }
  }
  // And it is the convex hull: exactly the extreme points of the reference.
  EXPECT_EQ(as_set(hull), as_set(reference_hull(points)));
}

TEST(GrahamScan, PropertiesHoldOnRandomIntegerPointSetsWithDuplicatesAndCollinearPoints) {
  std::mt19937 rng(20060101u);
  for (int trial = 0; trial < 400; ++trial) {
    SCOPED_TRACE(trial);
    // A small grid makes duplicates and collinear triples (rows, columns, diagonals)
    // common; integer coordinates keep every cross product exact.
    const int range = 2 + static_cast<int>(rng() % 12);
    const int count = 3 + static_cast<int>(rng() % 60);
    std::vector<Point2> pts;
    for (int i = 0; i < count; ++i) {
      pts.push_back({static_cast<double>(rng() % static_cast<std::uint32_t>(range)),
                     static_cast<double>(rng() % static_cast<std::uint32_t>(range))});
    }
    // Explicit duplicates and points on a line through two of them.
    pts.push_back(pts[0]);
    pts.push_back(pts[count / 2]);
    for (int k = 2; k <= 4; ++k) pts.push_back({pts[1].x + k * (pts[2].x - pts[1].x), pts[1].y + k * (pts[2].y - pts[1].y)});
    std::shuffle(pts.begin(), pts.end(), rng);
    if (reference_hull(pts).size() < 3) continue;  // all collinear: tested below
    expect_valid_hull(pts, graham_scan(pts));
  }
}

TEST(GrahamScan, PropertiesHoldOnRandomRealPointSets) {
  std::mt19937 rng(42u);
  for (int trial = 0; trial < 200; ++trial) {
    SCOPED_TRACE(trial);
    std::vector<Point2> pts;
    const int count = 3 + static_cast<int>(rng() % 200);
    for (int i = 0; i < count; ++i) {
      // Half-integer pixel corners plus generic reals, like the region hulls see.
      const double x = (rng() % 2 ? 0.5 : 0.0) + static_cast<double>(rng() % 64);
      const double y = (rng() % 2 ? 0.5 : 0.0) + static_cast<double>(rng() % 64);
      pts.push_back({x, y});
    }
    std::shuffle(pts.begin(), pts.end(), rng);
    expect_valid_hull(pts, graham_scan(pts));
  }
}

TEST(GrahamScan, SquareWithEdgeAndInteriorPointsGivesItsCornersInOrder) {
  std::vector<Point2> pts;
  for (int y = 0; y <= 4; ++y) {
    for (int x = 0; x <= 4; ++x) pts.push_back({double(x), double(y)});
  }
  std::shuffle(pts.begin(), pts.end(), std::mt19937(7u));
  const std::vector<Point2> hull = graham_scan(pts);
  // Counter-clockwise on screen from the top-left: down the left side, along the
  // bottom, up the right side.
  const std::vector<Point2> expected{{0, 0}, {0, 4}, {4, 4}, {4, 0}};
  EXPECT_EQ(hull, expected);
}

TEST(GrahamScan, TriangleOrderIsCounterClockwiseOnScreen) {
  // Top vertex first, then the lower-left, then the lower-right one.
  const std::vector<Point2> hull = graham_scan({{10, 20}, {5, 0}, {0, 20}, {5, 10}, {5, 20}});
  const std::vector<Point2> expected{{5, 0}, {0, 20}, {10, 20}};
  EXPECT_EQ(hull, expected);
}

TEST(GrahamScan, TopMostTieIsBrokenByLeftMost) {
  const std::vector<Point2> hull = graham_scan({{3, 0}, {1, 0}, {2, 5}, {0, 3}, {4, 3}});
  ASSERT_FALSE(hull.empty());
  EXPECT_EQ(hull.front(), (Point2{1, 0}));
  EXPECT_EQ(hull.size(), 5u);
}

TEST(GrahamScan, FewerThanThreeDistinctPointsComeBackAsTheyAre) {
  EXPECT_TRUE(graham_scan({}).empty());
  EXPECT_EQ(graham_scan({{2.5, 3}}), (std::vector<Point2>{{2.5, 3}}));
  EXPECT_EQ(as_set(graham_scan({{4, 1}, {1, 7}})), as_set({{4, 1}, {1, 7}}));
  EXPECT_EQ(graham_scan({{4, 1}, {1, 7}}).size(), 2u);
  // Duplicates do not count as distinct points.
  EXPECT_EQ(graham_scan({{1, 1}, {1, 1}, {1, 1}}), (std::vector<Point2>{{1, 1}}));
  const std::vector<Point2> two = graham_scan({{1, 1}, {5, 2}, {1, 1}, {5, 2}});
  EXPECT_EQ(as_set(two), as_set({{1, 1}, {5, 2}}));
  EXPECT_EQ(two.size(), 2u);
}

TEST(GrahamScan, AllCollinearPointsReduceToTheTwoEndpoints) {
  // Horizontal, vertical and diagonal lines, with duplicates and shuffled.
  const std::vector<std::vector<Point2>> lines{
      {{3, 2}, {0, 2}, {7, 2}, {5, 2}, {3, 2}},
      {{1, 9}, {1, 0}, {1, 4}, {1, 4}},
      {{2, 2}, {0, 0}, {4, 4}, {1, 1}, {3, 3}},
      {{0, 6}, {6, 0}, {2, 4}, {4, 2}},  // rising to the right on screen
  };
  const std::vector<std::pair<Point2, Point2>> ends{
      {{0, 2}, {7, 2}}, {{1, 0}, {1, 9}}, {{0, 0}, {4, 4}}, {{6, 0}, {0, 6}}};
  for (std::size_t i = 0; i < lines.size(); ++i) {
    SCOPED_TRACE(i);
    const std::vector<Point2> hull = graham_scan(lines[i]);
    EXPECT_EQ(as_set(hull), as_set({ends[i].first, ends[i].second}));
    EXPECT_EQ(hull.size(), 2u);
  }
}

// ---- hull_signature ------------------------------------------------------------

TEST(HullSignature, SquareCentredOnTheOriginGivesTheAnalyticDistances) {
  const double a = 10;  // half side
  const std::vector<Point2> square{{-a, -a}, {-a, a}, {a, a}, {a, -a}};
  const Signature sig = hull_signature(square, {0, 0});
  for (int k = 0; k < kSignatureSize; ++k) {
    const double t = k * 5.0 * std::numbers::pi / 180.0;
    const double expected = a / std::max(std::abs(std::cos(t)), std::abs(std::sin(t)));
    EXPECT_NEAR(sig[static_cast<std::size_t>(k)], expected, 1e-4) << "k = " << k;
  }
  // Translation of hull and centre together changes nothing.
  std::vector<Point2> moved;
  for (const Point2& p : square) moved.push_back({p.x + 37.5, p.y - 12.25});
  const Signature sig2 = hull_signature(moved, {37.5, -12.25});
  for (std::size_t k = 0; k < sig.size(); ++k) EXPECT_NEAR(sig2[k], sig[k], 1e-4) << k;
}

TEST(HullSignature, CircleLikePolygonGivesNearConstantValues) {
  const double r = 25;
  std::vector<Point2> circle;
  for (int i = 0; i < 360; ++i) {
    const double t = 2 * std::numbers::pi * i / 360;
    circle.push_back({100 + r * std::cos(t), 50 - r * std::sin(t)});  // any orientation
  }
  const Signature sig = hull_signature(circle, {100, 50});
  for (std::size_t k = 0; k < sig.size(); ++k) {
    EXPECT_GE(sig[k], r * std::cos(std::numbers::pi / 360) - 1e-4) << k;
    EXPECT_LE(sig[k], r + 1e-4) << k;
  }
}

TEST(HullSignature, SeventyTwoRaysFromPlusXTowardsPlusYDownOnScreen) {
  static_assert(kSignatureSize == 72);
  static_assert(std::tuple_size_v<Signature> == 72);
  // An off-centre rectangle tells the directions apart: the centre (0, 0) is 9 px
  // from the right side, 5 px from the bottom (+y, down on screen), 1 px from the
  // left and 2 px from the top.
  const std::vector<Point2> rect{{-1, -2}, {-1, 5}, {9, 5}, {9, -2}};
  const Signature sig = hull_signature(rect, {0, 0});
  EXPECT_NEAR(sig[0], 9, 1e-5);    // 0 degrees: +x
  EXPECT_NEAR(sig[18], 5, 1e-5);   // 90 degrees: +y, down
  EXPECT_NEAR(sig[36], 1, 1e-5);   // 180 degrees: -x
  EXPECT_NEAR(sig[54], 2, 1e-5);   // 270 degrees: -y, up
  // 45 degrees (k = 9): towards lower right, leaves through the bottom at y = 5.
  EXPECT_NEAR(sig[9], 5 * std::numbers::sqrt2, 1e-4);
  // 5 degrees (k = 1): leaves through the right side, 9 / cos 5deg.
  EXPECT_NEAR(sig[1], 9 / std::cos(5 * std::numbers::pi / 180), 1e-4);
  // 355 degrees (k = 71): also the right side, slightly upwards.
  EXPECT_NEAR(sig[71], 9 / std::cos(5 * std::numbers::pi / 180), 1e-4);
  // Every value against the exact rectangle exit distance.
  for (int k = 0; k < kSignatureSize; ++k) {
    const double t = k * 5.0 * std::numbers::pi / 180.0, c = std::cos(t), s = std::sin(t);
    double best = 1e300;
    if (c > 1e-12) best = std::min(best, 9 / c);
    if (c < -1e-12) best = std::min(best, -1 / c);
    if (s > 1e-12) best = std::min(best, 5 / s);
    if (s < -1e-12) best = std::min(best, -2 / s);
    EXPECT_NEAR(sig[static_cast<std::size_t>(k)], best, 1e-4) << "k = " << k;
  }
}

TEST(HullSignature, TriangleMatchesExactRayDistances) {
  // A counter-clockwise (on screen) triangle around the origin, checked against a
  // brute-force ray / edge intersection for every ray.
  const std::vector<Point2> tri{{0, -6}, {-5, 4}, {7, 3}};
  ASSERT_LT(cross(tri[0], tri[1], tri[2]), 0);
  const Signature sig = hull_signature(tri, {0, 0});
  for (int k = 0; k < kSignatureSize; ++k) {
    const double t = k * 5.0 * std::numbers::pi / 180.0, dx = std::cos(t), dy = std::sin(t);
    double hit = -1;
    for (std::size_t i = 0; i < 3; ++i) {
      const Point2 a = tri[i], b = tri[(i + 1) % 3];
      const double ex = b.x - a.x, ey = b.y - a.y, den = dx * ey - dy * ex;
      if (std::abs(den) < 1e-12) continue;
      const double s = (a.x * ey - a.y * ex) / den, u = (a.x * dy - a.y * dx) / den;
      if (s > 0 && u >= -1e-12 && u <= 1 + 1e-12) hit = std::max(hit, s);
    }
    ASSERT_GT(hit, 0) << k;
    EXPECT_NEAR(sig[static_cast<std::size_t>(k)], hit, 1e-4) << "k = " << k;
  }
  // Fewer than three vertices: no boundary, all zeros.
  const Signature none = hull_signature({{0, 0}, {3, 0}}, {1, 0});
  for (float v : none) EXPECT_EQ(v, 0.0f);
}

TEST(HullSignature, HullStartingAnywhereGivesTheSameSignature) {
  // Same polygon, vertices rotated so that the walk starts elsewhere.
  std::vector<Point2> hex;
  for (int i = 0; i < 6; ++i) {
    const double t = -2 * std::numbers::pi * i / 6 + 0.3;  // decreasing angle: counter-clockwise on screen
    hex.push_back({10 + 8 * std::cos(t), 20 + 5 * std::sin(t)});
  }
  const Signature a = hull_signature(hex, {10.5, 19.5});
  for (int shift = 1; shift < 6; ++shift) {
    std::vector<Point2> rotated(hex.begin() + shift, hex.end());
    rotated.insert(rotated.end(), hex.begin(), hex.begin() + shift);
    const Signature b = hull_signature(rotated, {10.5, 19.5});
    for (std::size_t k = 0; k < a.size(); ++k) EXPECT_NEAR(a[k], b[k], 1e-4) << shift << " " << k;
  }
}

// ---- simplify_regions ------------------------------------------------------------

// One region per distinct colour: no barriers, every region kept.
Segmentation segment(const Image<Rgb8>& img) {
  RegionGrowingParams p;
  p.min_area = 1;
  p.max_area_fraction = 1.0;
  const Image<Gray8> no_barrier(img.width(), img.height(), 0);
  Segmentation seg = grow_segmentation(img, no_barrier, 0, p);
  simplify_regions(seg);
  return seg;
}

const Region& region_at(const Segmentation& seg, int x, int y) {
  const std::int32_t label = seg.labels(x, y);
  EXPECT_GE(label, 0);
  return seg.regions.at(static_cast<std::size_t>(label));
}

TEST(SimplifyRegions, RectangleOfPixelsGivesItsFourCornersAtHalfPixelOffsets) {
  // A 7 x 4 rectangle of pixels x = 5..11, y = 3..6 on a different background.
  Image<Rgb8> img(20, 12, Rgb8{10, 10, 10});
  for (int y = 3; y <= 6; ++y) {
    for (int x = 5; x <= 11; ++x) img(x, y) = {200, 50, 50};
  }
  const Segmentation seg = segment(img);
  ASSERT_EQ(seg.regions.size(), 2u);
  const Region& r = region_at(seg, 8, 4);
  const std::vector<Point2> expected{{4.5, 2.5}, {4.5, 6.5}, {11.5, 6.5}, {11.5, 2.5}};
  EXPECT_EQ(r.hull, expected);
  EXPECT_DOUBLE_EQ(polygon_area(r.hull), 7.0 * 4.0);
  // Its signature is that of the rectangle seen from the centroid (8, 4.5).
  ASSERT_DOUBLE_EQ(r.centroid.x, 8.0);
  ASSERT_DOUBLE_EQ(r.centroid.y, 4.5);
  const Signature ref = hull_signature(expected, {8.0, 4.5});
  for (std::size_t k = 0; k < ref.size(); ++k) EXPECT_FLOAT_EQ(r.signature[k], ref[k]) << k;
  EXPECT_NEAR(r.signature[0], 3.5, 1e-5);
  EXPECT_NEAR(r.signature[18], 2.0, 1e-5);
  EXPECT_NEAR(r.signature[36], 3.5, 1e-5);
  EXPECT_NEAR(r.signature[54], 2.0, 1e-5);

  // The background (with the rectangle as a hole) spans the whole image.
  const Region& bg = region_at(seg, 0, 0);
  EXPECT_EQ(bg.hull, (std::vector<Point2>{{-0.5, -0.5}, {-0.5, 11.5}, {19.5, 11.5}, {19.5, -0.5}}));
}

TEST(SimplifyRegions, OnePixelRegionHasAUnitSquareHull) {
  Image<Rgb8> img(5, 5, Rgb8{0, 0, 0});
  img(2, 3) = {255, 255, 255};
  const Segmentation seg = segment(img);
  const Region& r = region_at(seg, 2, 3);
  EXPECT_EQ(r.area, 1);
  EXPECT_EQ(r.hull, (std::vector<Point2>{{1.5, 2.5}, {1.5, 3.5}, {2.5, 3.5}, {2.5, 2.5}}));
  EXPECT_DOUBLE_EQ(polygon_area(r.hull), 1.0);
  EXPECT_NEAR(r.signature[0], 0.5, 1e-6);
  EXPECT_NEAR(r.signature[9], 0.5 * std::numbers::sqrt2, 1e-6);
}

TEST(SimplifyRegions, LShapedRegionHullCutsTheCorner) {
  // Column x = 2, y = 1..5, plus the bottom row y = 5, x = 2..6.
  Image<Rgb8> img(10, 8, Rgb8{0, 0, 0});
  for (int y = 1; y <= 5; ++y) img(2, y) = {0, 200, 0};
  for (int x = 2; x <= 6; ++x) img(x, 5) = {0, 200, 0};
  const Segmentation seg = segment(img);
  const Region& r = region_at(seg, 2, 1);
  EXPECT_EQ(r.area, 9);
  const std::vector<Point2> expected{{1.5, 0.5}, {1.5, 5.5}, {6.5, 5.5}, {6.5, 4.5}, {2.5, 0.5}};
  EXPECT_EQ(r.hull, expected);
  expect_valid_hull(r.hull, r.hull);
}

TEST(SimplifyRegions, EveryHullIsValidAndContainsItsPixelsAndCentroid) {
  // Random blobs of a few colours: every region's hull must be a valid hull that
  // contains all its pixels' corners and its centroid, with positive signature.
  std::mt19937 rng(5u);
  Image<Rgb8> img(40, 30);
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 40; ++x) img(x, y) = rng() % 4 == 0 ? Rgb8{250, 0, 0} : Rgb8{0, 0, 250};
  }
  const Segmentation seg = segment(img);
  ASSERT_GT(seg.regions.size(), 10u);
  for (std::size_t i = 0; i < seg.regions.size(); ++i) {
    SCOPED_TRACE(i);
    const Region& r = seg.regions[i];
    std::vector<Point2> corners;
    for (int y = 0; y < 30; ++y) {
      for (int x = 0; x < 40; ++x) {
        if (seg.labels(x, y) != static_cast<std::int32_t>(i)) continue;
        for (double dx : {-0.5, 0.5}) {
          for (double dy : {-0.5, 0.5}) corners.push_back({x + dx, y + dy});
        }
      }
    }
    expect_valid_hull(corners, r.hull);
    for (std::size_t k = 0; k < r.signature.size(); ++k) EXPECT_GT(r.signature[k], 0.0f) << k;
  }
}

TEST(SimplifyRegions, ConcaveOutlinesGiveExactlyGrahamScanOfAllCorners) {
  // Large ragged regions (a random field smoothed and cut at one level): their
  // outlines turn back and forth, so the corner candidates come far from angular
  // order and the sort has real work. The hull must still be exactly the one
  // graham_scan() finds over every pixel corner.
  std::mt19937 rng(11u);
  const int w = 160, h = 120;
  std::vector<double> field(static_cast<std::size_t>(w * h));
  for (double& v : field) v = static_cast<double>(rng() % 1000);
  for (int pass = 0; pass < 6; ++pass) {
    std::vector<double> next(field.size());
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        double sum = 0;
        for (int d = -2; d <= 2; ++d) {
          sum += field[static_cast<std::size_t>(y * w + std::clamp(x + d, 0, w - 1))] +
                 field[static_cast<std::size_t>(std::clamp(y + d, 0, h - 1) * w + x)];
        }
        next[static_cast<std::size_t>(y * w + x)] = sum / 10;
      }
    }
    field.swap(next);
  }
  Image<Rgb8> img(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      img(x, y) = field[static_cast<std::size_t>(y * w + x)] > 500 ? Rgb8{250, 0, 0} : Rgb8{0, 0, 250};
    }
  }
  const Segmentation seg = segment(img);
  std::vector<std::vector<Point2>> corners(seg.regions.size());
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (double dx : {-0.5, 0.5}) {
        for (double dy : {-0.5, 0.5}) corners[static_cast<std::size_t>(seg.labels(x, y))].push_back({x + dx, y + dy});
      }
    }
  }
  std::size_t large = 0;
  for (std::size_t i = 0; i < seg.regions.size(); ++i) {
    SCOPED_TRACE(i);
    large += seg.regions[i].rows.size() >= 20;
    EXPECT_EQ(seg.regions[i].hull, graham_scan(corners[i]));
  }
  EXPECT_GE(large, 5u);
}

}  // namespace
}  // namespace keystone
