// Stage 2: repeated separable box blur with replicated borders.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <vector>

#include "keystone/error.hpp"
#include "keystone/image.hpp"
#include "keystone/preprocess.hpp"

namespace keystone {
namespace {

Image<Gray8> random_gray(int w, int h, std::uint32_t seed) {
  Image<Gray8> img(w, h);
  std::mt19937 rng(seed);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) img(x, y) = static_cast<Gray8>(rng() & 0xFF);
  }
  return img;
}

Image<Rgb8> random_rgb(int w, int h, std::uint32_t seed) {
  Image<Rgb8> img(w, h);
  std::mt19937 rng(seed);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::uint32_t v = rng();
      img(x, y) = {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8), static_cast<std::uint8_t>(v >> 16)};
    }
  }
  return img;
}

double mean(const Image<Gray8>& img) {
  double s = 0;
  for (int y = 0; y < img.height(); ++y) {
    for (int x = 0; x < img.width(); ++x) s += img(x, y);
  }
  return s / (static_cast<double>(img.width()) * img.height());
}

// A deliberately naive reference: every pass is a horizontal then a vertical box of
// 2r+1 taps, each rounded to nearest, borders clamped. No running sums.
Image<Gray8> reference_blur(const Image<Gray8>& src, int r, int passes) {
  const int w = src.width(), h = src.height(), n = 2 * r + 1;
  Image<Gray8> cur = src;
  for (int p = 0; p < passes; ++p) {
    Image<Gray8> tmp(w, h);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        int s = 0;
        for (int d = -r; d <= r; ++d) s += cur(std::clamp(x + d, 0, w - 1), y);
        tmp(x, y) = static_cast<Gray8>((s + n / 2) / n);
      }
    }
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        int s = 0;
        for (int d = -r; d <= r; ++d) s += tmp(x, std::clamp(y + d, 0, h - 1));
        cur(x, y) = static_cast<Gray8>((s + n / 2) / n);
      }
    }
  }
  return cur;
}

TEST(BoxBlur, ConstantImageIsUnchanged) {
  for (int radius : {1, 2, 5, 20}) {
    for (int passes : {1, 2, 3, 4}) {
      const Image<Rgb8> img(37, 23, Rgb8{17, 130, 254});
      const Image<Rgb8> out = box_blur(img, {radius, passes});
      ASSERT_EQ(out.width(), 37);
      ASSERT_EQ(out.height(), 23);
      for (int y = 0; y < 23; ++y) {
        for (int x = 0; x < 37; ++x) ASSERT_EQ(out(x, y), (Rgb8{17, 130, 254})) << radius << "/" << passes;
      }
    }
  }
}

TEST(BoxBlur, RadiusZeroIsTheIdentity) {
  const Image<Rgb8> rgb = random_rgb(31, 17, 11u);
  const Image<Gray8> gray = random_gray(31, 17, 12u);
  for (int passes : {1, 3}) {
    const Image<Rgb8> out = box_blur(rgb, {0, passes});
    const Image<Gray8> gout = box_blur(gray, {0, passes});
    for (int y = 0; y < 17; ++y) {
      for (int x = 0; x < 31; ++x) {
        ASSERT_EQ(out(x, y), rgb(x, y));
        ASSERT_EQ(gout(x, y), gray(x, y));
      }
    }
  }
}

TEST(BoxBlur, MeanIsApproximatelyPreserved) {
  const Image<Gray8> img = random_gray(96, 64, 21u);
  const double before = mean(img);
  for (auto [radius, passes] : {std::pair{1, 1}, {2, 2}, {3, 3}, {6, 2}}) {
    const Image<Gray8> out = box_blur(img, {radius, passes});
    EXPECT_NEAR(mean(out), before, 1.0) << radius << "/" << passes;
  }
}

TEST(BoxBlur, BlurReducesVariationOfNoise) {
  // Not a tautology of the mean test: a blur must actually average neighbours.
  const Image<Gray8> img = random_gray(96, 64, 22u);
  const Image<Gray8> out = box_blur(img, {2, 2});
  int lo = 255, hi = 0;
  for (int y = 8; y < 56; ++y) {
    for (int x = 8; x < 88; ++x) lo = std::min<int>(lo, out(x, y)), hi = std::max<int>(hi, out(x, y));
  }
  // Uniform noise on 0..255 averaged over a 9x9 triangle kernel stays well inside.
  EXPECT_GT(lo, 60);
  EXPECT_LT(hi, 195);
}

// Every pixel within Chebyshev distance passes * radius of a lone bright pixel is
// lit, and nothing beyond it. (For the cases below the faintest corner of the
// support is still at least 1 after rounding.)
TEST(BoxBlur, SingleBrightPixelSpreadsToExactlyTheExpectedSupport) {
  for (auto [radius, passes] : {std::pair{1, 1}, {2, 1}, {3, 1}, {5, 1}, {1, 2}}) {
    SCOPED_TRACE(testing::Message() << "radius " << radius << " passes " << passes);
    const int size = 31, c = 15, reach = radius * passes;
    Image<Gray8> img(size, size, 0);
    img(c, c) = 255;
    const Image<Gray8> out = box_blur(img, {radius, passes});
    int total = 0;
    for (int y = 0; y < size; ++y) {
      for (int x = 0; x < size; ++x) {
        const bool inside = std::abs(x - c) <= reach && std::abs(y - c) <= reach;
        EXPECT_EQ(out(x, y) > 0, inside) << "at " << x << "," << y << " value " << int(out(x, y));
        // Symmetric under mirroring and transposition.
        EXPECT_EQ(out(x, y), out(2 * c - x, y));
        EXPECT_EQ(out(x, y), out(x, 2 * c - y));
        EXPECT_EQ(out(x, y), out(y, x));
        total += out(x, y);
      }
    }
    // The peak is at the pixel and the mass stays close to 255.
    EXPECT_EQ(*std::max_element(out.data(), out.data() + out.size()), out(c, c));
    EXPECT_NEAR(total, 255, 255 * 0.25);
  }
  // Exact values for one box of radius 1: 255 / 3 = 85 across, 85 / 3 = 28 down.
  Image<Gray8> img(9, 9, 0);
  img(4, 4) = 255;
  const Image<Gray8> out = box_blur(img, {1, 1});
  EXPECT_EQ(out(4, 4), 28);
  EXPECT_EQ(out(3, 5), 28);
  EXPECT_EQ(out(2, 4), 0);
}

TEST(BoxBlur, SupportNeverExceedsPassesTimesRadius) {
  // With more passes the faint tails round to zero, but nothing may appear beyond the
  // reach of the kernel, and the peak stays at the bright pixel.
  for (auto [radius, passes] : {std::pair{2, 2}, {3, 3}, {1, 4}, {4, 2}}) {
    SCOPED_TRACE(testing::Message() << "radius " << radius << " passes " << passes);
    const int size = 41, c = 20, reach = radius * passes;
    Image<Gray8> img(size, size, 0);
    img(c, c) = 255;
    const Image<Gray8> out = box_blur(img, {radius, passes});
    for (int y = 0; y < size; ++y) {
      for (int x = 0; x < size; ++x) {
        if (std::abs(x - c) > reach || std::abs(y - c) > reach) {
          EXPECT_EQ(out(x, y), 0) << x << "," << y;
        }
      }
    }
    EXPECT_GT(out(c, c), 0);
    EXPECT_EQ(*std::max_element(out.data(), out.data() + out.size()), out(c, c));
  }
}

TEST(BoxBlur, MatchesANaiveReference) {
  for (auto [radius, passes] : {std::pair{1, 1}, {1, 3}, {2, 2}, {4, 1}, {7, 3}, {20, 2}, {64, 2}}) {
    SCOPED_TRACE(testing::Message() << "radius " << radius << " passes " << passes);
    // Narrow images too: the radius may exceed the image size.
    for (auto [w, h] : {std::pair{33, 21}, {5, 3}, {1, 9}}) {
      const Image<Gray8> img = random_gray(w, h, static_cast<std::uint32_t>(w * 100 + h));
      const Image<Gray8> out = box_blur(img, {radius, passes});
      const Image<Gray8> ref = reference_blur(img, radius, passes);
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          ASSERT_LE(std::abs(int(out(x, y)) - int(ref(x, y))), 1) << w << "x" << h << " at " << x << "," << y;
        }
      }
    }
  }
}

TEST(BoxBlur, SixteenBitSumsHoldTheLargestBox) {
  // The largest box, 129 taps of 255, sums to 32895: past a signed 16-bit range,
  // within an unsigned one. White stays white, and a white half stays a ramp
  // from black to white across the border.
  const Image<Gray8> white(300, 200, 255);
  const Image<Gray8> out = box_blur(white, {64, 4});
  for (int y = 0; y < 200; ++y) {
    for (int x = 0; x < 300; ++x) ASSERT_EQ(out(x, y), 255) << x << "," << y;
  }
  Image<Gray8> half(300, 200, 0);
  for (int y = 0; y < 200; ++y) {
    for (int x = 150; x < 300; ++x) half(x, y) = 255;
  }
  const Image<Gray8> ramp = box_blur(half, {64, 1});
  const Image<Gray8> ref = reference_blur(half, 64, 1);
  for (int x = 0; x < 300; ++x) {
    ASSERT_LE(std::abs(int(ramp(x, 100)) - int(ref(x, 100))), 1) << x;
    if (x > 0) {
      ASSERT_GE(ramp(x, 100), ramp(x - 1, 100)) << x;
    }
  }
  EXPECT_EQ(ramp(0, 100), 0);
  EXPECT_EQ(ramp(299, 100), 255);
}

TEST(BoxBlur, GrayAndRgbAgreeChannelWise) {
  const Image<Rgb8> rgb = random_rgb(45, 29, 31u);
  Image<Gray8> r(45, 29), g(45, 29), b(45, 29);
  for (int y = 0; y < 29; ++y) {
    for (int x = 0; x < 45; ++x) r(x, y) = rgb(x, y).r, g(x, y) = rgb(x, y).g, b(x, y) = rgb(x, y).b;
  }
  for (auto [radius, passes] : {std::pair{1, 2}, {3, 3}, {5, 1}}) {
    const BlurParams p{radius, passes};
    const Image<Rgb8> out = box_blur(rgb, p);
    const Image<Gray8> ro = box_blur(r, p), go = box_blur(g, p), bo = box_blur(b, p);
    for (int y = 0; y < 29; ++y) {
      for (int x = 0; x < 45; ++x) {
        ASSERT_EQ(out(x, y), (Rgb8{ro(x, y), go(x, y), bo(x, y)})) << radius << "/" << passes << " at " << x << "," << y;
      }
    }
  }
}

TEST(BoxBlur, BordersReplicateTheEdgePixel) {
  // One row: the vertical box sees the same row 2r+1 times and changes nothing.
  // Horizontally, out[0] = (90 + 90 + 0) / 3 with the edge pixel replicated.
  Image<Gray8> row(5, 1);
  const Gray8 values[5] = {90, 0, 0, 0, 30};
  for (int x = 0; x < 5; ++x) row(x, 0) = values[x];
  const Image<Gray8> out = box_blur(row, {1, 1});
  const Gray8 expected[5] = {60, 30, 0, 10, 20};
  for (int x = 0; x < 5; ++x) EXPECT_EQ(out(x, 0), expected[x]) << x;

  // A bright left column, radius 2: column 0 averages 200, 200, 200, 0, 0 (three
  // replicated copies) -> 120; column 1 -> 80; column 2 -> 40; then 0. Zero padding
  // would give 40 at column 0. Every row agrees (the vertical direction replicates).
  Image<Gray8> col(12, 7, 0);
  for (int y = 0; y < 7; ++y) col(0, y) = 200;
  const Image<Gray8> o2 = box_blur(col, {2, 1});
  for (int y = 0; y < 7; ++y) {
    EXPECT_EQ(o2(0, y), 120) << y;
    EXPECT_EQ(o2(1, y), 80) << y;
    EXPECT_EQ(o2(2, y), 40) << y;
    EXPECT_EQ(o2(3, y), 0) << y;
  }
}

TEST(BoxBlur, OnePassEqualsBlurOfReplicatePaddedImage) {
  const int w = 23, h = 14;
  const Image<Gray8> img = random_gray(w, h, 41u);
  for (int radius : {1, 3, 6}) {
    Image<Gray8> padded(w + 2 * radius, h + 2 * radius);
    for (int y = 0; y < padded.height(); ++y) {
      for (int x = 0; x < padded.width(); ++x) {
        padded(x, y) = img(std::clamp(x - radius, 0, w - 1), std::clamp(y - radius, 0, h - 1));
      }
    }
    const Image<Gray8> a = box_blur(img, {radius, 1});
    const Image<Gray8> b = box_blur(padded, {radius, 1});
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) ASSERT_EQ(a(x, y), b(x + radius, y + radius)) << radius << " at " << x << "," << y;
    }
  }
}

TEST(BoxBlur, StridedSubViewIsBlurredLikeACopy) {
  const Image<Rgb8> big = random_rgb(40, 30, 51u);
  const ImageView<const Rgb8> window = big.view().sub({7, 5, 20, 12});
  const Image<Rgb8> copy(window);
  const Image<Rgb8> a = box_blur(window, {2, 2});
  const Image<Rgb8> b = box_blur(copy, {2, 2});
  ASSERT_EQ(a.width(), 20);
  ASSERT_EQ(a.height(), 12);
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 20; ++x) ASSERT_EQ(a(x, y), b(x, y)) << x << "," << y;
  }
}

TEST(BoxBlur, EmptyImageGivesEmptyImage) {
  EXPECT_TRUE(box_blur(Image<Rgb8>(), {2, 2}).empty());
  EXPECT_TRUE(box_blur(Image<Gray8>(0, 4), {2, 2}).empty());
}

TEST(BoxBlur, ValidateRefusesBadParameters) {
  EXPECT_NO_THROW(BlurParams{}.validate());
  EXPECT_NO_THROW((BlurParams{0, 1}.validate()));
  EXPECT_NO_THROW((BlurParams{64, 4}.validate()));
  EXPECT_THROW((BlurParams{-1, 1}.validate()), InputError);
  EXPECT_THROW((BlurParams{65, 1}.validate()), InputError);
  EXPECT_THROW((BlurParams{1, 0}.validate()), InputError);
  EXPECT_THROW((BlurParams{1, 5}.validate()), InputError);
  const Image<Gray8> img(4, 4, 7);
  EXPECT_THROW(box_blur(img, {-2, 1}), InputError);
  EXPECT_THROW(box_blur(Image<Rgb8>(4, 4), {1, 9}), InputError);
}

}  // namespace
}  // namespace keystone
