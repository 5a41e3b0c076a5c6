// Stage 1: colour correction. Every input is built here: a "scene" of well-spread
// levels seen by the left camera as is, and by the right camera through a known
// per-channel map and a few pixels of disparity.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>

#include "keystone/error.hpp"
#include "keystone/image.hpp"
#include "keystone/preprocess.hpp"

namespace keystone {
namespace {

constexpr int kWidth = 160;
constexpr int kHeight = 120;

// A scene wider than the images so that both views can be cut from it. Each channel
// is independent and roughly uniform over [lo, hi]; the mt19937 sequence is fixed by
// the standard, and no distribution object (implementation-defined) is used.
struct Scene {
  int width = 0, height = 0;
  std::vector<std::array<int, 3>> levels;
  const std::array<int, 3>& at(int x, int y) const { return levels[static_cast<std::size_t>(y * width + x)]; }
};

Scene make_scene(int width, int height, int lo, int hi, std::uint32_t seed) {
  Scene s{width, height, {}};
  std::mt19937 rng(seed);
  s.levels.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  const auto span = static_cast<std::uint32_t>(hi - lo + 1);
  for (auto& px : s.levels) {
    for (int& v : px) v = lo + static_cast<int>(rng() % span);
  }
  return s;
}

std::uint8_t clip(double v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L)); }

// The left view: the scene cut at column `shift`, levels as they are.
Image<Rgb8> left_view(const Scene& s, int shift) {
  Image<Rgb8> img(kWidth, kHeight);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const auto& p = s.at(x + shift, y);
      img(x, y) = {clip(p[0]), clip(p[1]), clip(p[2])};
    }
  }
  return img;
}

// The right view: the scene cut at column 0 (so the left view is shifted by `shift`
// pixels of disparity), each channel through right = (scene - offset) / gain, i.e.
// left = gain * right + offset, clipped to 0..255 like a real sensor.
Image<Rgb8> right_view(const Scene& s, const std::array<ChannelMap, 3>& truth) {
  Image<Rgb8> img(kWidth, kHeight);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const auto& p = s.at(x, y);
      std::array<std::uint8_t, 3> v{};
      for (std::size_t c = 0; c < 3; ++c) v[c] = clip((p[c] - truth[c].offset) / truth[c].gain);
      img(x, y) = {v[0], v[1], v[2]};
    }
  }
  return img;
}

// The mean level error of a corrected right view against the scene at the same
// columns, in its worst channel.
double worst_mean_error(const Image<Rgb8>& corrected, const Scene& scene) {
  double worst = 0;
  for (std::size_t c = 0; c < 3; ++c) {
    double sum = 0;
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const Rgb8 p = corrected(x, y);
        const int got = c == 0 ? p.r : c == 1 ? p.g : p.b;
        sum += std::abs(got - scene.at(x, y)[c]);
      }
    }
    worst = std::max(worst, sum / (kWidth * kHeight));
  }
  return worst;
}

TEST(ColorCorrection, RecoversKnownGainAndOffsetDespiteDisparity) {
  const int shift = 4;
  const Scene scene = make_scene(kWidth + shift, kHeight, 20, 235, 1234u);
  // left = gain * right + offset, per channel r, g, b.
  const std::array<ChannelMap, 3> truth{{{1.25, -10.0}, {0.8, 30.0}, {1.1, 5.0}}};
  const Image<Rgb8> left = left_view(scene, shift);
  const Image<Rgb8> right = right_view(scene, truth);

  const ColorCorrection cc = estimate_color_correction(left, right);
  for (std::size_t c = 0; c < 3; ++c) {
    SCOPED_TRACE(c);
    EXPECT_NEAR(cc.channels[c].gain, truth[c].gain, 0.02 * truth[c].gain);
    EXPECT_NEAR(cc.channels[c].offset, truth[c].offset, 2.5);
  }

  // Applying the estimate brings the right image's levels back to the scene's.
  EXPECT_LT(worst_mean_error(apply_color_correction(right, cc), scene), 1.5);
}

TEST(ColorCorrection, IdenticalImagesGiveTheIdentity) {
  const Scene scene = make_scene(kWidth, kHeight, 0, 255, 99u);
  const Image<Rgb8> img = left_view(scene, 0);
  const ColorCorrection cc = estimate_color_correction(img, img);
  for (std::size_t c = 0; c < 3; ++c) {
    EXPECT_NEAR(cc.channels[c].gain, 1.0, 1e-9) << "channel " << c;
    EXPECT_NEAR(cc.channels[c].offset, 0.0, 1e-7) << "channel " << c;
  }
  const Image<Rgb8> same = apply_color_correction(img, cc);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) ASSERT_EQ(same(x, y), img(x, y)) << x << "," << y;
  }
}

TEST(ColorCorrection, ClippedLevelsOfAnOverExposedRightImageAreIgnored) {
  // The right camera is over-exposed: right = 1.6 * scene - 20, so about a third of
  // every channel saturates at 255. The map back is left = 0.625 * right + 12.5.
  const Scene scene = make_scene(kWidth + 3, kHeight, 20, 240, 777u);
  const std::array<ChannelMap, 3> truth{{{0.625, 12.5}, {0.625, 12.5}, {0.625, 12.5}}};
  const Image<Rgb8> left = left_view(scene, 3);
  const Image<Rgb8> right = right_view(scene, truth);

  int saturated = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) saturated += right(x, y).g == 255;
  }
  ASSERT_GT(saturated, kWidth * kHeight / 4) << "the test image must really be over-exposed";

  const ColorCorrection cc = estimate_color_correction(left, right);
  for (std::size_t c = 0; c < 3; ++c) {
    SCOPED_TRACE(c);
    // Fitting the saturated quantiles too (a column of points at 255) would bend the
    // line; ignoring them recovers the true map.
    EXPECT_NEAR(cc.channels[c].gain, 0.625, 0.015);
    EXPECT_NEAR(cc.channels[c].offset, 12.5, 2.0);
  }
}

TEST(ColorCorrection, FlatChannelOnlyFitsTheOffset) {
  // Blue is constant in both views (100 left, 110 right): no gain is observable,
  // so the gain stays 1 and the offset takes the whole difference.
  Image<Rgb8> left(64, 48), right(64, 48);
  const Scene scene = make_scene(64, 48, 30, 220, 5u);
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      const auto& p = scene.at(x, y);
      left(x, y) = {clip(p[0]), clip(p[1]), 100};
      right(x, y) = {clip(p[0]), clip(p[1]), 110};
    }
  }
  const ColorCorrection cc = estimate_color_correction(left, right);
  EXPECT_NEAR(cc.channels[2].gain, 1.0, 1e-9);
  EXPECT_NEAR(cc.channels[2].offset, -10.0, 1e-7);
  EXPECT_NEAR(cc.channels[0].gain, 1.0, 1e-9);
  EXPECT_NEAR(cc.channels[0].offset, 0.0, 1e-7);
}

TEST(ColorCorrection, GainIsClampedToMaxGain) {
  // left = 8 * right: beyond the default max_gain of 4, so the fit is clamped.
  Image<Rgb8> left(64, 48), right(64, 48);
  std::mt19937 rng(3u);
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      const auto v = static_cast<std::uint8_t>(4 + rng() % 25);  // 4..28
      right(x, y) = {v, v, v};
      const auto l = static_cast<std::uint8_t>(8 * v);  // 32..224
      left(x, y) = {l, l, l};
    }
  }
  const ColorCorrection cc = estimate_color_correction(left, right);
  for (std::size_t c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(cc.channels[c].gain, 4.0) << "channel " << c;
  ColorCorrectionParams wide;
  wide.max_gain = 10.0;
  const ColorCorrection free = estimate_color_correction(left, right, wide);
  for (std::size_t c = 0; c < 3; ++c) EXPECT_NEAR(free.channels[c].gain, 8.0, 0.3) << "channel " << c;
}

TEST(ColorCorrection, ApplyUsesTheMapAndClips) {
  Image<Rgb8> img(3, 1);
  img(0, 0) = {0, 100, 250};
  img(1, 0) = {10, 200, 20};
  img(2, 0) = {255, 0, 128};
  ColorCorrection cc;
  cc.channels[0] = {2.0, 1.0};    // r -> 2r + 1
  cc.channels[1] = {1.0, -50.0};  // g -> g - 50
  cc.channels[2] = {0.5, 0.0};    // b -> b / 2 (rounded)
  const Image<Rgb8> out = apply_color_correction(img, cc);
  EXPECT_EQ(out(0, 0), (Rgb8{1, 50, 125}));
  EXPECT_EQ(out(1, 0), (Rgb8{21, 150, 10}));
  EXPECT_EQ(out(2, 0), (Rgb8{255, 0, 64}));
}

// The right camera's response is a curve, right = 255 (scene / 255)^0.6, which no
// gain and offset can undo: the histogram model does, the line leaves several levels.
TEST(ColorCorrection, HistogramModelUndoesACurvedResponse) {
  const int shift = 4;
  const Scene scene = make_scene(kWidth + shift, kHeight, 10, 245, 4321u);
  const Image<Rgb8> left = left_view(scene, shift);
  Image<Rgb8> right(kWidth, kHeight);
  const auto respond = [](int level) { return clip(255 * std::pow(level / 255.0, 0.6)); };
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const auto& p = scene.at(x, y);
      right(x, y) = {respond(p[0]), respond(p[1]), respond(p[2])};
    }
  }
  const auto error_after = [&](ColorCorrectionParams::Model model) {
    ColorCorrectionParams params;
    params.model = model;
    return worst_mean_error(apply_color_correction(right, estimate_color_correction(left, right, params)), scene);
  };
  const double histogram = error_after(ColorCorrectionParams::Model::histogram);
  const double line = error_after(ColorCorrectionParams::Model::gain_offset);
  EXPECT_LT(histogram, 1.5);
  EXPECT_GT(line, 2 * histogram);
}

// Whatever the pair, the histogram model's levels never fall as the level rises (a
// map that did would swap the order of colours), and the line model has none.
TEST(ColorCorrection, HistogramLevelsNeverFall) {
  for (std::uint32_t seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE(seed);
    const Scene scene = make_scene(kWidth + 2, kHeight, static_cast<int>(seed * 7), 255 - static_cast<int>(seed * 9),
                                   seed);
    const double gain = 0.6 + 0.1 * seed;
    const std::array<ChannelMap, 3> truth{{{gain, 5.0 * seed}, {1 / gain, -3.0 * seed}, {1.0, 20.0}}};
    const Image<Rgb8> left = left_view(scene, 2), right = right_view(scene, truth);
    const ColorCorrection cc = estimate_color_correction(left, right);
    ASSERT_TRUE(cc.levels.has_value());
    for (const ColorCorrection::LevelMap& levels : *cc.levels) {
      EXPECT_TRUE(std::is_sorted(levels.begin(), levels.end()));
    }
    ColorCorrectionParams line;
    line.model = ColorCorrectionParams::Model::gain_offset;
    EXPECT_FALSE(estimate_color_correction(left, right, line).levels.has_value());
  }
}

TEST(ColorCorrection, ApplyUsesTheLevelsWhenThereAreSome) {
  Image<Rgb8> img(2, 1);
  img(0, 0) = {0, 100, 250};
  img(1, 0) = {10, 200, 20};
  ColorCorrection cc;
  cc.channels[0] = {2.0, 1.0};  // ignored: the levels decide
  std::array<ColorCorrection::LevelMap, 3> levels{};
  for (int v = 0; v < 256; ++v) {
    levels[0][static_cast<std::size_t>(v)] = static_cast<std::uint8_t>(255 - v);
    levels[1][static_cast<std::size_t>(v)] = static_cast<std::uint8_t>(v);
    levels[2][static_cast<std::size_t>(v)] = static_cast<std::uint8_t>(v / 2);
  }
  cc.levels = levels;
  const Image<Rgb8> out = apply_color_correction(img, cc);
  EXPECT_EQ(out(0, 0), (Rgb8{255, 100, 125}));
  EXPECT_EQ(out(1, 0), (Rgb8{245, 200, 10}));
}

TEST(ColorCorrection, ValidateRefusesBadParameters) {
  EXPECT_NO_THROW(ColorCorrectionParams{}.validate());
  auto with = [](auto change) {
    ColorCorrectionParams p;
    change(p);
    return p;
  };
  EXPECT_THROW(with([](auto& p) { p.quantile_count = 1; }).validate(), InputError);
  EXPECT_THROW(with([](auto& p) { p.low_quantile = -0.1; }).validate(), InputError);
  EXPECT_THROW(with([](auto& p) { p.high_quantile = 1.5; }).validate(), InputError);
  EXPECT_THROW(with([](auto& p) { p.low_quantile = 0.6, p.high_quantile = 0.4; }).validate(), InputError);
  EXPECT_THROW(with([](auto& p) { p.low_quantile = 0.5, p.high_quantile = 0.5; }).validate(), InputError);
  EXPECT_THROW(with([](auto& p) { p.max_gain = 0.5; }).validate(), InputError);
  EXPECT_NO_THROW(with([](auto& p) { p.quantile_count = 2, p.low_quantile = 0, p.high_quantile = 1; }).validate());

  // estimate_color_correction validates its parameters and refuses empty images.
  const Image<Rgb8> img(8, 8, Rgb8{50, 60, 70});
  EXPECT_THROW(estimate_color_correction(img, img, with([](auto& p) { p.quantile_count = 0; })), InputError);
  EXPECT_THROW(estimate_color_correction(Image<Rgb8>(), img), InputError);
  EXPECT_THROW(estimate_color_correction(img, Image<Rgb8>(0, 5)), InputError);
}

}  // namespace
}  // namespace keystone
