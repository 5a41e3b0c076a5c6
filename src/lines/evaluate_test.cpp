// Line-segment repeatability against ground-truth disparity, on synthetic segments.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "keystone/error.hpp"
#include "keystone/image.hpp"
#include "keystone/line_evaluate.hpp"
#include "keystone/lines.hpp"

namespace keystone {
namespace {

constexpr double kDeg = std::numbers::pi / 180;
constexpr float kUnknown = std::numeric_limits<float>::infinity();

LineSegment seg(double x1, double y1, double x2, double y2) {
  LineSegment s;
  s.p1 = {x1, y1};
  s.p2 = {x2, y2};
  s.angle = std::atan2(y2 - y1, x2 - x1);
  s.length = std::hypot(x2 - x1, y2 - y1);
  return s;
}

std::vector<LineSegment> shifted(std::vector<LineSegment> v, double dx) {
  for (LineSegment& s : v) s.p1.x -= dx, s.p2.x -= dx;
  return v;
}

LineSegment reversed(const LineSegment& s) { return seg(s.p2.x, s.p2.y, s.p1.x, s.p1.y); }

// Rotated by a about its midpoint.
LineSegment rotated(const LineSegment& s, double a) {
  const double cx = (s.p1.x + s.p2.x) / 2, cy = (s.p1.y + s.p2.y) / 2;
  auto rot = [&](Point2 p) {
    const double x = p.x - cx, y = p.y - cy;
    return Point2{cx + x * std::cos(a) - y * std::sin(a), cy + x * std::sin(a) + y * std::cos(a)};
  };
  const Point2 a1 = rot(s.p1), a2 = rot(s.p2);
  return seg(a1.x, a1.y, a2.x, a2.y);
}

// Vertical and diagonal segments well apart: a shift along x moves each off itself.
// (A horizontal segment shifted along x mostly stays on itself, so it is left out of
// the wrong-disparity test.)
std::vector<LineSegment> scene_segments() {
  return {seg(30, 10, 30, 60), seg(60, 70, 80, 20), seg(100, 15, 120, 55), seg(150, 60, 150, 25),
          seg(40, 100, 140, 100)};
}

TEST(LineRepeatability, IdenticalSetsWithZeroDisparityAreAllRepeated) {
  const Image<GrayF> disparity(200, 120, 0.0f);
  const auto left = scene_segments();
  const LineRepeatability r = evaluate_line_repeatability(left, left, disparity);
  EXPECT_EQ(r.segments, 5);
  EXPECT_EQ(r.evaluated, 5);
  EXPECT_EQ(r.repeated, 5);
  EXPECT_DOUBLE_EQ(r.fraction(), 1.0);
  EXPECT_DOUBLE_EQ(line_repeatability(left, left, disparity), 1.0);
  EXPECT_DOUBLE_EQ(line_repeatability(left, left, disparity, 1.0, 10 * kDeg, false), 1.0);
}

TEST(LineRepeatability, ShiftedRightSetWithMatchingDisparityIsRepeated) {
  const Image<GrayF> disparity(200, 120, 7.5f);
  const auto left = scene_segments();
  const auto right = shifted(left, 7.5);
  EXPECT_DOUBLE_EQ(line_repeatability(left, right, disparity), 1.0);
  // Sub-pixel mismatch within max_distance still counts; a shift of 0.5 px on
  // vertical lines is well inside 1 px.
  EXPECT_DOUBLE_EQ(line_repeatability(left, shifted(left, 8.0), disparity), 1.0);
}

TEST(LineRepeatability, WrongDisparityIsNotRepeated) {
  std::vector<LineSegment> left = scene_segments();
  left.pop_back();  // the horizontal one
  const auto right = shifted(left, 7.0);
  const Image<GrayF> zero(200, 120, 0.0f), wrong(200, 120, 3.0f);
  EXPECT_EQ(evaluate_line_repeatability(left, right, zero).evaluated, 4);
  EXPECT_DOUBLE_EQ(line_repeatability(left, right, zero), 0.0);
  EXPECT_DOUBLE_EQ(line_repeatability(left, right, wrong), 0.0);
  // A looser distance accepts the 4 px error on the vertical segments.
  EXPECT_GE(line_repeatability(left, right, wrong, 4.5), 0.5);
}

TEST(LineRepeatability, AngleTolerance) {
  const Image<GrayF> disparity(200, 120, 0.0f);
  const std::vector<LineSegment> left = {seg(50, 30, 50, 50)};  // 20 px, ends move 0.87 px at 5 degrees
  const std::vector<LineSegment> right = {rotated(left[0], 5 * kDeg)};
  EXPECT_DOUBLE_EQ(line_repeatability(left, right, disparity, 1.0, 10 * kDeg), 1.0);
  EXPECT_DOUBLE_EQ(line_repeatability(left, right, disparity, 1.0, 6 * kDeg), 1.0);
  EXPECT_DOUBLE_EQ(line_repeatability(left, right, disparity, 1.0, 4 * kDeg), 0.0);
  // Close enough in position but 45 degrees off: never the same edge.
  const std::vector<LineSegment> crossing = {rotated(left[0], 45 * kDeg)};
  EXPECT_DOUBLE_EQ(line_repeatability(left, crossing, disparity, 20.0, 10 * kDeg), 0.0);
}

TEST(LineRepeatability, DirectedComparesPolarityUndirectedDoesNot) {
  const Image<GrayF> disparity(200, 120, 0.0f);
  const auto left = scene_segments();
  std::vector<LineSegment> flipped;
  for (const LineSegment& s : left) flipped.push_back(reversed(s));
  EXPECT_DOUBLE_EQ(line_repeatability(left, flipped, disparity, 1.0, 10 * kDeg, true), 0.0);
  EXPECT_DOUBLE_EQ(line_repeatability(left, flipped, disparity, 1.0, 10 * kDeg, false), 1.0);
  // Reversed and rotated by 5 degrees: within 10 degrees modulo 180.
  const std::vector<LineSegment> one = {seg(50, 30, 50, 50)}, other = {reversed(rotated(one[0], 5 * kDeg))};
  EXPECT_DOUBLE_EQ(line_repeatability(one, other, disparity, 1.0, 10 * kDeg, false), 1.0);
  EXPECT_DOUBLE_EQ(line_repeatability(one, other, disparity, 1.0, 4 * kDeg, false), 0.0);
}

TEST(LineRepeatability, UnknownGroundTruthIsExcluded) {
  // Unknown in the left half of the image.
  Image<GrayF> disparity(200, 120, 0.0f);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 100; ++x) disparity(x, y) = kUnknown;
  const std::vector<LineSegment> left = {seg(30, 10, 30, 60), seg(150, 10, 150, 60)};
  const std::vector<LineSegment> nothing;
  LineRepeatability r = evaluate_line_repeatability(left, nothing, disparity);
  EXPECT_EQ(r.segments, 2);
  EXPECT_EQ(r.evaluated, 1);  // only the segment in the known half
  EXPECT_EQ(r.repeated, 0);
  r = evaluate_line_repeatability(left, {left[1]}, disparity);
  EXPECT_EQ(r.evaluated, 1);
  EXPECT_EQ(r.repeated, 1);

  // A horizontal segment from x = 80 to 120 (41 samples): 20 unknown (x 80..99),
  // 21 known: evaluated. From x = 78: 22 unknown of 43: not evaluated.
  const std::vector<LineSegment> straddling = {seg(80, 90, 120, 90), seg(78, 80, 120, 80)};
  r = evaluate_line_repeatability(straddling, nothing, disparity);
  EXPECT_EQ(r.evaluated, 1);
  // Only the known samples decide: the right set covers x 100..120, the known part.
  r = evaluate_line_repeatability({straddling[0]}, {seg(100, 90, 120, 90)}, disparity);
  EXPECT_EQ(r.evaluated, 1);
  EXPECT_EQ(r.repeated, 1);

  // Segments outside the image, or whose shifted position leaves the right image,
  // are unknown too.
  const Image<GrayF> far(200, 120, 50.0f);
  r = evaluate_line_repeatability({seg(-40, 10, -40, 60), seg(30, 10, 30, 60), seg(80, 10, 80, 60)}, nothing, far);
  EXPECT_EQ(r.evaluated, 1);

  EXPECT_EQ(evaluate_line_repeatability({}, left, disparity).evaluated, 0);
  EXPECT_DOUBLE_EQ(line_repeatability({}, left, disparity), 0.0);
}

TEST(LineRepeatability, MatchesMustBeOneAndTheSameRightSegment) {
  const Image<GrayF> disparity(200, 120, 0.0f);
  const std::vector<LineSegment> left = {seg(50, 20, 50, 40)};  // 21 samples
  // Two pieces covering 9 samples each: 18 of 21 near some segment, but neither
  // holds half.
  const std::vector<LineSegment> pieces = {seg(50, 20, 50, 28), seg(50, 32, 50, 40)};
  EXPECT_DOUBLE_EQ(line_repeatability(left, pieces, disparity), 0.0);
  // One piece covering 11 of the 21: repeated.
  const std::vector<LineSegment> half = {seg(50, 20, 50, 30)};
  EXPECT_DOUBLE_EQ(line_repeatability(left, half, disparity), 1.0);
}

TEST(LineRepeatability, RejectsBadParameters) {
  const Image<GrayF> disparity(10, 10, 0.0f);
  const std::vector<LineSegment> s = {seg(1, 1, 5, 5)};
  EXPECT_THROW(line_repeatability(s, s, disparity, -1.0), InputError);
  EXPECT_THROW(line_repeatability(s, s, disparity, 1.0, 4.0), InputError);
}

// The grid must not change the answer: compare with every right segment tested.
LineRepeatability brute_force(const std::vector<LineSegment>& left, const std::vector<LineSegment>& right,
                              const Image<GrayF>& disparity, double max_distance, double max_angle, bool directed) {
  auto dist = [](const LineSegment& s, double x, double y) {
    const double dx = s.p2.x - s.p1.x, dy = s.p2.y - s.p1.y, l2 = dx * dx + dy * dy;
    const double t = l2 > 0 ? std::clamp(((x - s.p1.x) * dx + (y - s.p1.y) * dy) / l2, 0.0, 1.0) : 0.0;
    return std::hypot(x - s.p1.x - t * dx, y - s.p1.y - t * dy);
  };
  auto angle_ok = [&](const LineSegment& a, const LineSegment& b) {
    double d = std::abs(std::remainder(std::atan2(a.p2.y - a.p1.y, a.p2.x - a.p1.x) -
                                           std::atan2(b.p2.y - b.p1.y, b.p2.x - b.p1.x),
                                       2 * std::numbers::pi));
    if (!directed) d = std::min(d, std::numbers::pi - d);
    return d <= max_angle + 1e-9;
  };
  LineRepeatability r;
  r.segments = static_cast<int>(left.size());
  for (const LineSegment& s : left) {
    const double len = std::hypot(s.p2.x - s.p1.x, s.p2.y - s.p1.y);
    const int n = std::max(1, static_cast<int>(std::ceil(len))) + 1;
    std::vector<int> hits(right.size(), 0);
    int known = 0;
    for (int k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) / (n - 1);
      const double x = s.p1.x + t * (s.p2.x - s.p1.x), y = s.p1.y + t * (s.p2.y - s.p1.y);
      const int ix = static_cast<int>(std::round(x)), iy = static_cast<int>(std::round(y));
      if (!disparity.contains(ix, iy) || !std::isfinite(disparity(ix, iy))) continue;
      const double rx = x - disparity(ix, iy);
      if (rx < -0.5 || rx > disparity.width() - 0.5) continue;
      ++known;
      for (std::size_t j = 0; j < right.size(); ++j) {
        if (angle_ok(s, right[j]) && dist(right[j], rx, y) <= max_distance) ++hits[j];
      }
    }
    if (2 * known < n) continue;
    ++r.evaluated;
    if (2 * *std::max_element(hits.begin(), hits.end()) >= known) ++r.repeated;
  }
  return r;
}

TEST(LineRepeatability, GridAgreesWithBruteForceOnRandomSegments) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> ux(-10, 170), uy(-10, 130), ul(2, 60), ua(-std::numbers::pi, std::numbers::pi);
  Image<GrayF> disparity(160, 120);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) disparity(x, y) = (x / 20 + y / 30) % 5 == 0 ? kUnknown : static_cast<float>(x % 7);
  auto random_set = [&](int n) {
    std::vector<LineSegment> v;
    for (int i = 0; i < n; ++i) {
      const double x = ux(rng), y = uy(rng), l = ul(rng), a = ua(rng);
      v.push_back(seg(x, y, x + l * std::cos(a), y + l * std::sin(a)));
    }
    return v;
  };
  int repeated = 0, evaluated = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const auto left = random_set(60);
    auto right = random_set(200);
    // Put some true matches in so that repeated is not always zero.
    for (int i = 0; i < 30; ++i) right.push_back(rotated(shifted({left[static_cast<std::size_t>(i)]}, 3)[0], 0.05));
    for (const bool directed : {true, false}) {
      for (const double max_distance : {1.0, 2.5}) {
        const LineRepeatability fast =
            evaluate_line_repeatability(left, right, disparity, {max_distance, 10 * kDeg, directed});
        const LineRepeatability slow = brute_force(left, right, disparity, max_distance, 10 * kDeg, directed);
        EXPECT_EQ(fast.evaluated, slow.evaluated) << "trial " << trial;
        EXPECT_EQ(fast.repeated, slow.repeated) << "trial " << trial;
        repeated += fast.repeated;
        evaluated += fast.evaluated;
      }
    }
  }
  // The comparison means something only if both outcomes occur.
  EXPECT_GT(repeated, 0);
  EXPECT_LT(repeated, evaluated);
}

}  // namespace
}  // namespace keystone
