#include <algorithm>
#include <cmath>

#include "keystone/error.hpp"
#include "keystone/integral.hpp"
#include "keystone/preprocess.hpp"

namespace keystone {

void LightingParams::validate() const {
  require(radius >= 1 && radius <= 4096, "lighting normalisation: radius must be in 1..4096");
  require(offset > 0 && offset <= 255, "lighting normalisation: offset must be in (0, 255]");
}

Image<Rgb8> normalize_lighting(ImageView<const Rgb8> image, const LightingParams& params) {
  params.validate();
  // The level a surface of average brightness for its surroundings comes out at.
  constexpr float kLevel = 128;
  const int w = image.width(), h = image.height(), r = params.radius;
  const IntegralSum sums = integral_sum(to_gray(image));
  Image<Rgb8> out(w, h);
  for (int y = 0; y < h; ++y) {
    // The box, clipped to the image.
    const int y0 = std::max(0, y - r), y1 = std::min(h, y + r + 1);
    const Rgb8* in = image.row(y);
    Rgb8* o = out.row(y);
    for (int x = 0; x < w; ++x) {
      const int x0 = std::max(0, x - r), x1 = std::min(w, x + r + 1);
      const auto area = static_cast<float>((x1 - x0) * (y1 - y0));
      const float mean = static_cast<float>(sums.box({x0, y0, x1 - x0, y1 - y0})) / area;
      const float scale = kLevel / (mean + static_cast<float>(params.offset));
      const auto level = [scale](std::uint8_t v) {
        return static_cast<std::uint8_t>(std::min(255.0f, std::round(static_cast<float>(v) * scale)));
      };
      o[x] = {level(in[x].r), level(in[x].g), level(in[x].b)};
    }
  }
  return out;
}

}  // namespace keystone
