// Medians, as the evaluations, the matcher's shake estimate, the live loop's
// progress lines and the benchmark programs take them.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

namespace keystone {

// The element at index size / 2 once sorted: the median of an odd count, the upper
// of the two middle values of an even one. A value of the data itself, and no
// arithmetic on it. Reorders `values`, which must not be empty.
template <typename T>
T upper_median(std::span<T> values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// The median: for an even count the mean of the two middle values; NaN for none.
inline double median(std::vector<double> values) {
  if (values.empty()) return NAN;
  const double upper = upper_median(std::span<double>(values));
  if (values.size() % 2 == 1) return upper;
  return (*std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2)) +
          upper) / 2;
}

}  // namespace keystone
