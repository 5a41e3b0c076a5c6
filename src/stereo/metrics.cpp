// Metrics of disparity maps against ground truth, for every stereo method.
#include <algorithm>
#include <cmath>

#include "keystone/error.hpp"
#include "keystone/evaluate.hpp"

namespace keystone {

DisparityMetrics evaluate_disparity(ImageView<const GrayF> estimate, ImageView<const GrayF> ground_truth,
                                    ImageView<const Gray8> evaluated) {
  require(estimate.width() == ground_truth.width() && estimate.height() == ground_truth.height() &&
              evaluated.width() == ground_truth.width() && evaluated.height() == ground_truth.height(),
          "evaluation: disparity map, ground truth and mask differ in size");
  DisparityMetrics m;
  std::int64_t bad1 = 0, bad2 = 0, bad4 = 0;
  double error_sum = 0;
  for (int y = 0; y < estimate.height(); ++y) {
    for (int x = 0; x < estimate.width(); ++x) {
      const float truth = ground_truth(x, y);
      if (evaluated(x, y) == 0 || !std::isfinite(truth)) continue;
      ++m.evaluated;
      const float d = estimate(x, y);
      if (!std::isfinite(d)) continue;
      ++m.estimated;
      const double error = std::abs(static_cast<double>(d) - truth);
      error_sum += error;
      bad1 += error > 1, bad2 += error > 2, bad4 += error > 4;
    }
  }
  if (m.evaluated > 0) m.density = static_cast<double>(m.estimated) / static_cast<double>(m.evaluated);
  if (m.estimated > 0) {
    const auto n = static_cast<double>(m.estimated);
    m.bad1 = static_cast<double>(bad1) / n, m.bad2 = static_cast<double>(bad2) / n, m.bad4 = static_cast<double>(bad4) / n;
    m.mae = error_sum / n;
  }
  return m;
}

double photometric_error(ImageView<const Rgb8> left, ImageView<const Rgb8> right, ImageView<const GrayF> disparity,
                         ImageView<const Gray8> evaluated) {
  require(left.width() == right.width() && left.height() == right.height() && disparity.width() == left.width() &&
              disparity.height() == left.height() && evaluated.width() == left.width() &&
              evaluated.height() == left.height(),
          "evaluation: images, ground truth and mask differ in size");
  double total = 0;
  std::int64_t count = 0;
  for (int y = 0; y < left.height(); ++y) {
    for (int x = 0; x < left.width(); ++x) {
      const float d = disparity(x, y);
      if (evaluated(x, y) == 0 || !std::isfinite(d)) continue;
      const double xr = x - static_cast<double>(d);
      if (!(xr >= 0 && xr < right.width() - 1)) continue;  // also keeps the cast below defined
      const int x0 = static_cast<int>(xr);
      const double f = xr - x0;
      const Rgb8 a = right(x0, y), b = right(x0 + 1, y), l = left(x, y);
      total += std::abs(l.r - ((1 - f) * a.r + f * b.r)) + std::abs(l.g - ((1 - f) * a.g + f * b.g)) +
               std::abs(l.b - ((1 - f) * a.b + f * b.b));
      ++count;
    }
  }
  return count > 0 ? total / (3.0 * static_cast<double>(count)) : 0.0;
}

void DisparityMetricsPool::add(const DisparityMetrics& m) {
  sums_.evaluated += m.evaluated, sums_.estimated += m.estimated;
  const auto n = static_cast<double>(m.estimated);
  sums_.bad1 += m.bad1 * n, sums_.bad2 += m.bad2 * n, sums_.bad4 += m.bad4 * n, sums_.mae += m.mae * n;
}

DisparityMetrics DisparityMetricsPool::pooled() const {
  DisparityMetrics m = sums_;
  const auto n = static_cast<double>(std::max<std::int64_t>(m.estimated, 1));
  m.density = m.evaluated > 0 ? static_cast<double>(m.estimated) / static_cast<double>(m.evaluated) : 0.0;
  m.bad1 /= n, m.bad2 /= n, m.bad4 /= n, m.mae /= n;
  return m;
}

}  // namespace keystone
