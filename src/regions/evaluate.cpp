#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

#include "keystone/error.hpp"
#include "keystone/evaluate.hpp"
#include "keystone/statistics.hpp"

namespace keystone {

namespace {

// Inside (or on) a hull that turns counter-clockwise on screen: no edge has the
// point on its outer side.
bool inside(const std::vector<Point2>& hull, double x, double y) {
  const std::size_t n = hull.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Point2 a = hull[i], b = hull[(i + 1) % n];
    if ((b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x) > 1e-9) return false;
  }
  return true;
}

}  // namespace

double median_disparity_in_hull(const std::vector<Point2>& hull, ImageView<const GrayF> ground_truth) {
  if (hull.size() < 3) return std::numeric_limits<double>::infinity();
  double x0 = hull[0].x, x1 = x0, y0 = hull[0].y, y1 = y0;
  for (const Point2& p : hull) x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
  std::vector<float> values;
  for (int y = std::max(0, static_cast<int>(std::ceil(y0))); y <= std::min(ground_truth.height() - 1, static_cast<int>(y1)); ++y) {
    for (int x = std::max(0, static_cast<int>(std::ceil(x0))); x <= std::min(ground_truth.width() - 1, static_cast<int>(x1)); ++x) {
      const float d = ground_truth(x, y);
      if (std::isfinite(d) && inside(hull, x, y)) values.push_back(d);
    }
  }
  if (values.empty()) return std::numeric_limits<double>::infinity();
  return upper_median(std::span<float>(values));
}

RegionMatchAccuracy evaluate_region_matches(const RegionStereoResult& result, ImageView<const GrayF> ground_truth,
                                            double tolerance) {
  require(ground_truth.width() == result.width && ground_truth.height() == result.height,
          "evaluation: ground truth and images differ in size");
  RegionMatchAccuracy acc;
  const Segmentation& seg = result.left[static_cast<std::size_t>(result.best_segmentation)];
  for (const RegionMatch& m : result.best_matches()) {
    ++acc.matches;
    const double truth = median_disparity_in_hull(seg.regions[static_cast<std::size_t>(m.left)].hull, ground_truth);
    if (!std::isfinite(truth)) continue;
    ++acc.evaluated;
    if (std::abs(m.disparity - truth) <= tolerance) ++acc.correct;
  }
  return acc;
}

}  // namespace keystone
