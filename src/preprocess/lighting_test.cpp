// Lighting normalisation: smooth shading divided out, hues and textures kept.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "keystone/error.hpp"
#include "keystone/image.hpp"
#include "keystone/preprocess.hpp"

namespace keystone {
namespace {

// A checkerboard of 8 px squares, levels 60 and 120 (channel weights 1, 0.8, 0.5),
// lit by `light(x)`.
template <typename Light>
Image<Rgb8> lit_checkerboard(Light light) {
  Image<Rgb8> image(200, 120);
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      const double reflectance = ((x / 8 + y / 8) % 2 == 0) ? 60 : 120;
      const double v = reflectance * light(x);
      image(x, y) = {static_cast<std::uint8_t>(std::lround(v)), static_cast<std::uint8_t>(std::lround(0.8 * v)),
                     static_cast<std::uint8_t>(std::lround(0.5 * v))};
    }
  }
  return image;
}

TEST(NormalizeLighting, DividesOutASmoothChangeOfLight) {
  const Image<Rgb8> even = lit_checkerboard([](int) { return 1.0; });
  const Image<Rgb8> ramp = lit_checkerboard([](int x) { return 0.6 + 0.8 * x / 199.0; });  // 0.6 to 1.4
  const Image<Rgb8> a = normalize_lighting(even), b = normalize_lighting(ramp);
  double before = 0, after = 0;
  int n = 0;
  // Away from the borders, where the box is cut and the mean follows the light less.
  for (int y = 30; y < 90; ++y) {
    for (int x = 30; x < 170; ++x) {
      before += std::abs(even(x, y).r - ramp(x, y).r);
      after += std::abs(a(x, y).r - b(x, y).r);
      ++n;
    }
  }
  EXPECT_GT(before / n, 10);  // the light changes the levels by a tenth or more
  EXPECT_LT(after / n, 3);    // and no longer once normalised
}

TEST(NormalizeLighting, KeepsHueAndContrast) {
  const Image<Rgb8> out = normalize_lighting(lit_checkerboard([](int) { return 1.0; }));
  const Rgb8 dark = out(108, 60), bright = out(100, 60);  // squares of 60 and 120
  EXPECT_NEAR(static_cast<double>(bright.r) / dark.r, 2.0, 0.05);
  EXPECT_NEAR(static_cast<double>(dark.g) / dark.r, 0.8, 0.05);
  EXPECT_NEAR(static_cast<double>(dark.b) / dark.r, 0.5, 0.05);
  // The local mean of this board lies between its two levels: they end either side of 128.
  EXPECT_LT(dark.r, 128);
  EXPECT_GT(bright.r, 128);
}

TEST(NormalizeLighting, UniformImageGoesToTheLevelOverMeanPlusOffset) {
  LightingParams params;
  params.radius = 3;
  params.offset = 8;
  const Image<Rgb8> out = normalize_lighting(Image<Rgb8>(20, 10, Rgb8{40, 40, 40}), params);
  for (int y = 0; y < out.height(); ++y) {
    for (int x = 0; x < out.width(); ++x) EXPECT_EQ(out(x, y).g, std::lround(40.0 * 128 / 48)) << x << "," << y;
  }
  // Black stays black; nothing divides by zero.
  EXPECT_EQ(normalize_lighting(Image<Rgb8>(5, 5, Rgb8{0, 0, 0}))(2, 2).r, 0);
}

TEST(NormalizeLighting, RefusesBadParameters) {
  const Image<Rgb8> image(8, 8, Rgb8{10, 20, 30});
  LightingParams p;
  p.radius = 0;
  EXPECT_THROW(normalize_lighting(image, p), InputError);
  p.radius = 65;
  EXPECT_THROW(normalize_lighting(image, p), InputError);
  p = {};
  p.offset = 0;
  EXPECT_THROW(normalize_lighting(image, p), InputError);
}

}  // namespace
}  // namespace keystone
