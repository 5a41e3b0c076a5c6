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

TEST(DisparityMetricsPool, PoolsPixelsNotScenes) {
  // Scene a: 4 evaluated, 2 estimated, 1 of them bad-2; scene b: 2 evaluated, 2
  // estimated, none bad. Pooled: 4 of 6 estimated, 1 of 4 bad (not the mean of 1/2 and 0).
  DisparityMetrics a, b;
  a.evaluated = 4, a.estimated = 2, a.bad1 = a.bad2 = 0.5, a.bad4 = 0, a.mae = 2;
  b.evaluated = 2, b.estimated = 2, b.bad1 = b.bad2 = b.bad4 = 0, b.mae = 0.5;
  DisparityMetricsPool pool;
  EXPECT_EQ(pool.pooled().density, 0.0);
  pool.add(a);
  pool.add(b);
  const DisparityMetrics m = pool.pooled();
  EXPECT_EQ(m.evaluated, 6);
  EXPECT_EQ(m.estimated, 4);
  EXPECT_DOUBLE_EQ(m.density, 4.0 / 6.0);
  EXPECT_DOUBLE_EQ(m.bad2, 0.25);
  EXPECT_DOUBLE_EQ(m.bad4, 0.0);
  EXPECT_DOUBLE_EQ(m.mae, (2 * 2 + 2 * 0.5) / 4.0);
}

}  // namespace
}  // namespace keystone
