// The floats nearest a double from one side. A float compared against such a bound
// gives what it would give compared against the double itself: x >= smallest float
// not below v exactly when x >= v, and x <= largest float not above v exactly when
// x <= v, so a loop over floats can take a double threshold without widening.
#pragma once

#include <cmath>
#include <limits>

namespace keystone {

inline float smallest_float_not_below(double v) {
  const auto f = static_cast<float>(v);
  return static_cast<double>(f) < v ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}

inline float largest_float_not_above(double v) {
  const auto f = static_cast<float>(v);
  return static_cast<double>(f) > v ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
}

}  // namespace keystone
