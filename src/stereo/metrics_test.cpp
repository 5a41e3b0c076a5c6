#include <gtest/gtest.h>

#include <limits>

#include "keystone/error.hpp"
#include "keystone/evaluate.hpp"

namespace keystone {
namespace {

constexpr float kUnknown = std::numeric_limits<float>::infinity();

TEST(DisparityMetrics, CountsDensityAndErrorsOverTheMask) {
  // Ground truth 10 everywhere; the mask leaves out the last column.
  Image<GrayF> truth(4, 2, 10.0f), estimate(4, 2, kUnknown);
  Image<Gray8> mask(4, 2, 255);
  mask(3, 0) = mask(3, 1) = 0;
  estimate(0, 0) = 10.0f;   // exact
  estimate(1, 0) = 11.5f;   // bad-1
  estimate(2, 0) = 7.0f;    // bad-1, bad-2
  estimate(0, 1) = 15.0f;   // bad-1, bad-2, bad-4
  estimate(3, 1) = 99.0f;   // outside the mask: ignored
  const DisparityMetrics m = evaluate_disparity(estimate, truth, mask);
  EXPECT_EQ(m.evaluated, 6);
  EXPECT_EQ(m.estimated, 4);
  EXPECT_DOUBLE_EQ(m.density, 4.0 / 6.0);
  EXPECT_DOUBLE_EQ(m.bad1, 3.0 / 4.0);
  EXPECT_DOUBLE_EQ(m.bad2, 2.0 / 4.0);
  EXPECT_DOUBLE_EQ(m.bad4, 1.0 / 4.0);
  EXPECT_DOUBLE_EQ(m.mae, (0 + 1.5 + 3 + 5) / 4.0);
}

TEST(DisparityMetrics, UnknownGroundTruthIsNotEvaluated) {
  Image<GrayF> truth(2, 1, kUnknown), estimate(2, 1, 3.0f);
  Image<Gray8> mask(2, 1, 255);
  truth(0, 0) = 3.0f;
  const DisparityMetrics m = evaluate_disparity(estimate, truth, mask);
  EXPECT_EQ(m.evaluated, 1);
  EXPECT_DOUBLE_EQ(m.density, 1.0);
  EXPECT_DOUBLE_EQ(m.bad1, 0.0);
}

TEST(DisparityMetrics, EmptyEstimateHasZeroDensityAndNoErrors) {
  const Image<GrayF> truth(3, 3, 5.0f), estimate(3, 3, kUnknown);
  const Image<Gray8> mask(3, 3, 255);
  const DisparityMetrics m = evaluate_disparity(estimate, truth, mask);
  EXPECT_EQ(m.estimated, 0);
  EXPECT_DOUBLE_EQ(m.density, 0.0);
  EXPECT_DOUBLE_EQ(m.mae, 0.0);
}

TEST(DisparityMetrics, RefusesMapsOfDifferentSizes) {
  EXPECT_THROW(evaluate_disparity(Image<GrayF>(3, 3), Image<GrayF>(3, 2), Image<Gray8>(3, 3)), InputError);
}

}  // namespace
}  // namespace keystone
