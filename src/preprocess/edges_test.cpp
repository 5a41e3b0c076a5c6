// Stage 3: Sobel edge strength, barriers and non-maximum suppression.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "keystone/error.hpp"
#include "keystone/image.hpp"
#include "keystone/preprocess.hpp"

namespace keystone {
namespace {

constexpr int kW = 20, kH = 12;

// Columns 0..step-1 have colour `a`, columns step.. have colour `b`.
Image<Rgb8> vertical_step(Rgb8 a, Rgb8 b, int step = kW / 2) {
  Image<Rgb8> img(kW, kH);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) img(x, y) = x < step ? a : b;
  }
  return img;
}

// Rows 0..step-1 have colour `a`, rows step.. have colour `b`.
Image<Rgb8> horizontal_step(Rgb8 a, Rgb8 b, int step = kH / 2) {
  Image<Rgb8> img(kW, kH);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) img(x, y) = y < step ? a : b;
  }
  return img;
}

std::vector<int> barrier_columns(const EdgeMap& e, int y) {
  std::vector<int> xs;
  for (int x = 0; x < e.barrier.width(); ++x) {
    if (e.barrier(x, y) != 0) xs.push_back(x);
  }
  return xs;
}

TEST(Edges, VerticalStepGivesFourHAtTheStepAndZeroOnFlatAreas) {
  for (int h : {1, 24, 100, 200}) {
    SCOPED_TRACE(h);
    const auto lo = static_cast<std::uint8_t>(20), hi = static_cast<std::uint8_t>(20 + h);
    const EdgeMap e = detect_edges(vertical_step({lo, lo, lo}, {hi, hi, hi}));
    ASSERT_EQ(e.strength.width(), kW);
    ASSERT_EQ(e.strength.height(), kH);
    for (int y = 0; y < kH; ++y) {  // the border rows too: replication keeps gy = 0
      for (int x = 0; x < kW; ++x) {
        const int expected = (x == kW / 2 - 1 || x == kW / 2) ? 4 * h : 0;
        ASSERT_EQ(e.strength(x, y), expected) << x << "," << y;
      }
    }
  }
}

TEST(Edges, HorizontalStepGivesFourHAcrossTheRows) {
  const EdgeMap e = detect_edges(horizontal_step({200, 200, 200}, {150, 150, 150}));
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const int expected = (y == kH / 2 - 1 || y == kH / 2) ? 200 : 0;
      ASSERT_EQ(e.strength(x, y), expected) << x << "," << y;
    }
  }
}

TEST(Edges, StrengthIsTheLargestChannelNotTheSum) {
  // Red steps by 10, green by 30 (downwards), blue is flat: strength = 4 * 30.
  const EdgeMap e = detect_edges(vertical_step({100, 100, 50}, {110, 70, 50}));
  EXPECT_EQ(e.strength(kW / 2, 3), 120);
  EXPECT_EQ(e.strength(kW / 2 - 1, 3), 120);
  EXPECT_EQ(e.strength(2, 3), 0);
}

TEST(Edges, BarrierIsSetAtOrAboveTheThresholdOnly) {
  const int h = 24;  // strength 96 at the step
  const Image<Rgb8> img = vertical_step({60, 60, 60}, {84, 84, 84});
  for (int threshold : {1, 50, 4 * h - 1, 4 * h, 4 * h + 1, 500}) {
    SCOPED_TRACE(threshold);
    const EdgeMap e = detect_edges(img, {threshold, false});
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        const bool expected = e.strength(x, y) >= threshold;
        ASSERT_EQ(e.barrier(x, y), expected ? 255 : 0) << x << "," << y;
      }
    }
    EXPECT_EQ(barrier_columns(e, 4).size(), threshold <= 4 * h ? 2u : 0u);
  }
}

TEST(Edges, FlatImageHasNoBarrier) {
  const EdgeMap e = detect_edges(Image<Rgb8>(kW, kH, Rgb8{0, 255, 128}), {1, true});
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      ASSERT_EQ(e.strength(x, y), 0);
      ASSERT_EQ(e.barrier(x, y), 0);
    }
  }
}

TEST(Edges, NonMaximumSuppressionThinsAnIdealStepToOnePixel) {
  const Image<Rgb8> img = vertical_step({40, 40, 40}, {160, 160, 160});
  const EdgeMap wide = detect_edges(img, {96, false});
  const EdgeMap thin = detect_edges(img, {96, true});
  for (int y = 0; y < kH; ++y) {
    EXPECT_EQ(barrier_columns(wide, y), (std::vector<int>{kW / 2 - 1, kW / 2})) << y;
    const std::vector<int> xs = barrier_columns(thin, y);
    ASSERT_EQ(xs.size(), 1u) << "row " << y;
    EXPECT_TRUE(xs[0] == kW / 2 - 1 || xs[0] == kW / 2) << xs[0];
  }
  // Suppression changes the barrier only, not the strength.
  for (int x = 0; x < kW; ++x) EXPECT_EQ(thin.strength(x, 5), wide.strength(x, 5)) << x;
}

TEST(Edges, NonMaximumSuppressionLeavesOnePixelAcrossABlurredStep) {
  // A blurred vertical step: a smooth ramp several pixels wide whose strength exceeds
  // the threshold over several columns; suppression keeps one per row, at the step.
  const Image<Rgb8> step = vertical_step({30, 30, 30}, {180, 180, 180});
  const Image<Rgb8> blurred = box_blur(step, {2, 2});
  const EdgeMap wide = detect_edges(blurred, {40, false});
  const EdgeMap thin = detect_edges(blurred, {40, true});
  for (int y = 0; y < kH; ++y) {
    EXPECT_GE(barrier_columns(wide, y).size(), 3u) << "row " << y << ": the blurred barrier should be wide";
    const std::vector<int> xs = barrier_columns(thin, y);
    ASSERT_EQ(xs.size(), 1u) << "row " << y;
    EXPECT_TRUE(xs[0] == kW / 2 - 1 || xs[0] == kW / 2) << xs[0];
    // The survivor is the strongest pixel of its row.
    for (int x = 0; x < kW; ++x) EXPECT_LE(thin.strength(x, y), thin.strength(xs[0], y));
  }
}

TEST(Edges, NonMaximumSuppressionOnABlurredHorizontalStep) {
  const Image<Rgb8> step = horizontal_step({200, 10, 10}, {20, 10, 10});
  const Image<Rgb8> blurred = box_blur(step, {2, 2});
  const EdgeMap thin = detect_edges(blurred, {40, true});
  for (int x = 0; x < kW; ++x) {
    int count = 0, where = -1;
    for (int y = 0; y < kH; ++y) {
      if (thin.barrier(x, y) != 0) ++count, where = y;
    }
    ASSERT_EQ(count, 1) << "column " << x;
    EXPECT_TRUE(where == kH / 2 - 1 || where == kH / 2) << where;
  }
}

TEST(Edges, ValidateRefusesBadThresholds) {
  EXPECT_NO_THROW(EdgeParams{}.validate());
  EXPECT_NO_THROW((EdgeParams{1, false}.validate()));
  EXPECT_NO_THROW((EdgeParams{2040, true}.validate()));
  EXPECT_THROW((EdgeParams{0, false}.validate()), InputError);
  EXPECT_THROW((EdgeParams{2041, false}.validate()), InputError);
  EXPECT_THROW(detect_edges(Image<Rgb8>(4, 4), {-5, false}), InputError);
}

}  // namespace
}  // namespace keystone
