// Medians: against a full sort, over every permutation of small inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <span>
#include <vector>

#include "keystone/statistics.hpp"

namespace keystone {
namespace {

TEST(Statistics, MediansOfEveryPermutationMatchASortedList) {
  for (std::size_t n = 1; n <= 7; ++n) {
    // Ties included: values 0, 0, 1, 2, ... for n >= 2.
    std::vector<double> values(n);
    std::iota(values.begin(), values.end(), -1.0);
    values[0] = 0;
    std::sort(values.begin(), values.end());
    const double upper = values[n / 2];
    const double mean_of_middles = n % 2 == 1 ? upper : (values[n / 2 - 1] + upper) / 2;
    do {
      std::vector<double> copy = values;
      EXPECT_EQ(upper_median(std::span<double>(copy)), upper);
      EXPECT_EQ(median(values), mean_of_middles);
    } while (std::next_permutation(values.begin(), values.end()));
  }
}

TEST(Statistics, UpperMedianWorksOnAnyOrderedType) {
  std::vector<float> floats{3.5f, -1.0f, 2.0f, 8.0f};
  EXPECT_EQ(upper_median(std::span<float>(floats)), 3.5f);
  std::vector<int> ints{5};
  EXPECT_EQ(upper_median(std::span<int>(ints)), 5);
}

TEST(Statistics, MedianOfNothingIsNaN) { EXPECT_TRUE(std::isnan(median({}))); }

}  // namespace
}  // namespace keystone
