#include <algorithm>
#include <cmath>

#include "keystone/error.hpp"
#include "keystone/preprocess.hpp"

namespace keystone {

void ColorCorrectionParams::validate() const {
  require(quantile_count >= 2, "colour correction: quantile_count must be at least 2");
  require(low_quantile >= 0.0 && low_quantile < high_quantile && high_quantile <= 1.0,
          "colour correction: need 0 <= low_quantile < high_quantile <= 1");
  require(max_gain >= 1.0, "colour correction: max_gain must be at least 1");
  require(min_level_difference >= 0.0, "colour correction: min_level_difference must be non-negative");
  require(margin_fraction >= 0.0 && margin_fraction < 0.5, "colour correction: margin_fraction must be in [0, 0.5)");
}

namespace {

using Histogram = std::array<std::array<std::uint32_t, 256>, 3>;

Histogram histograms(ImageView<const Rgb8> image) {
  Histogram h{};
  for (int y = 0; y < image.height(); ++y) {
    const Rgb8* row = image.row(y);
    for (int x = 0; x < image.width(); ++x) {
      ++h[0][row[x].r];
      ++h[1][row[x].g];
      ++h[2][row[x].b];
    }
  }
  return h;
}

// The level below which the fraction q of the samples lies, interpolated inside bins.
double quantile(const std::array<std::uint32_t, 256>& hist, double total, double q) {
  const double target = q * total;
  double below = 0;
  for (int v = 0; v < 256; ++v) {
    const double next = below + hist[static_cast<std::size_t>(v)];
    if (next >= target && hist[static_cast<std::size_t>(v)] > 0) {
      return v + (target - below) / hist[static_cast<std::size_t>(v)] - 0.5;
    }
    below = next;
  }
  return 255.0;
}

// The 8-bit level nearest to a mapped one.
std::uint8_t nearest_level(double level) {
  return static_cast<std::uint8_t>(std::clamp(std::lround(level), 0L, 255L));
}

ColorCorrection::LevelMap identity_levels() {
  ColorCorrection::LevelMap levels{};
  for (std::size_t v = 0; v < levels.size(); ++v) levels[v] = static_cast<std::uint8_t>(v);
  return levels;
}

// Histogram specification: right level v covers the quantiles from the share of the
// right pixels below it to the share up to it, and its middle goes to the left level
// at that quantile (as quantile() places it). The quantiles rise with v, so one pass
// over each histogram finds them all.
ColorCorrection::LevelMap matched_levels(const std::array<std::uint32_t, 256>& right, double right_total,
                                         const std::array<std::uint32_t, 256>& left, double left_total) {
  ColorCorrection::LevelMap levels{};
  double right_below = 0, left_below = 0;
  std::size_t l = 0;
  for (std::size_t v = 0; v < 256; ++v) {
    const double target = (right_below + right[v] / 2.0) / right_total * left_total;
    right_below += right[v];
    while (l < 256 && (left_below + left[l] < target || left[l] == 0)) left_below += left[l++];
    const double level = l < 256 ? static_cast<double>(l) + (target - left_below) / left[l] - 0.5 : 255.0;
    levels[v] = nearest_level(level);
  }
  return levels;
}

}  // namespace

ColorCorrection estimate_color_correction(ImageView<const Rgb8> left, ImageView<const Rgb8> right,
                                          const ColorCorrectionParams& params) {
  params.validate();
  require(!left.empty() && !right.empty(), "colour correction: empty image");
  // The left camera's left margin and the right camera's right margin show what
  // the other camera does not see; only the shared part of the view is compared.
  const int margin = static_cast<int>(params.margin_fraction * std::min(left.width(), right.width()));
  const ImageView<const Rgb8> shared_left = left.sub({margin, 0, left.width() - margin, left.height()});
  const ImageView<const Rgb8> shared_right = right.sub({0, 0, right.width() - margin, right.height()});
  const Histogram hl = histograms(shared_left);
  const Histogram hr = histograms(shared_right);
  const double nl = static_cast<double>(shared_left.width()) * shared_left.height();
  const double nr = static_cast<double>(shared_right.width()) * shared_right.height();
  ColorCorrection result;
  for (std::size_t c = 0; c < 3; ++c) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, level_difference = 0;
    int n = 0;
    for (int i = 0; i < params.quantile_count; ++i) {
      const double q = params.low_quantile +
                       (params.high_quantile - params.low_quantile) * i / (params.quantile_count - 1);
      const double xr = quantile(hr[c], nr, q);
      const double yl = quantile(hl[c], nl, q);
      if (xr < 0.5 || xr > 254.5 || yl < 0.5 || yl > 254.5) continue;  // clipped
      sx += xr, sy += yl, sxx += xr * xr, sxy += xr * yl;
      level_difference += std::abs(yl - xr);
      ++n;
    }
    ChannelMap map;
    const double var = n * sxx - sx * sx;
    const bool views_agree = n == 0 || level_difference / n <= params.min_level_difference;
    if (views_agree) {
      // The cameras already agree: any fit would only model differences in content.
    } else if (n >= 2 && var > 1e-9) {
      map.gain = std::clamp((n * sxy - sx * sy) / var, 1.0 / params.max_gain, params.max_gain);
      map.offset = (sy - map.gain * sx) / n;
    } else {
      map.offset = (sy - sx) / n;  // a flat channel: only the offset is observable
    }
    result.channels[c] = map;
    if (params.model == ColorCorrectionParams::Model::histogram) {
      if (!result.levels) result.levels.emplace();
      (*result.levels)[c] = views_agree ? identity_levels() : matched_levels(hr[c], nr, hl[c], nl);
    }
  }
  return result;
}

Image<Rgb8> apply_color_correction(ImageView<const Rgb8> image, const ColorCorrection& correction) {
  std::array<ColorCorrection::LevelMap, 3> lut{};
  if (correction.levels) {
    lut = *correction.levels;
  } else {
    for (std::size_t c = 0; c < 3; ++c) {
      for (int v = 0; v < 256; ++v) {
        const ChannelMap& map = correction.channels[c];
        lut[c][static_cast<std::size_t>(v)] = nearest_level(map.gain * v + map.offset);
      }
    }
  }
  Image<Rgb8> out(image.width(), image.height());
  for (int y = 0; y < image.height(); ++y) {
    const Rgb8* src = image.row(y);
    Rgb8* dst = out.row(y);
    for (int x = 0; x < image.width(); ++x) dst[x] = {lut[0][src[x].r], lut[1][src[x].g], lut[2][src[x].b]};
  }
  return out;
}

}  // namespace keystone
