#include <cstdlib>
#include <vector>

#include "keystone/error.hpp"
#include "keystone/preprocess.hpp"

namespace keystone {

void EdgeParams::validate() const {
  require(threshold >= 1 && threshold <= 4 * 4 * 255, "edges: threshold must be in 1..4080");
}

namespace {

struct Gradient {
  int gx = 0, gy = 0;
};

// Sobel at (x, y) of one channel, columns xm/xp already clamped to the image.
inline Gradient sobel(const std::uint8_t* up, const std::uint8_t* mid, const std::uint8_t* down, int xm, int x, int xp) {
  const int gx = (up[xp] + 2 * mid[xp] + down[xp]) - (up[xm] + 2 * mid[xm] + down[xm]);
  const int gy = (down[xm] + 2 * down[x] + down[xp]) - (up[xm] + 2 * up[x] + up[xp]);
  return {gx, gy};
}

// Keeps a pixel only if it is no weaker than both neighbours across its gradient,
// quantised to 0, 45, 90 or 135 degrees.
bool is_local_maximum(const Image<std::uint16_t>& s, const Image<Gradient>& g, int x, int y) {
  const Gradient d = g(x, y);
  const int ax = std::abs(d.gx), ay = std::abs(d.gy);
  int dx = 0, dy = 0;
  // tan(22.5 deg) ~ 0.4142 ~ 53/128
  if (ay * 128 <= ax * 53) dx = 1;
  else if (ax * 128 <= ay * 53) dy = 1;
  else if ((d.gx > 0) == (d.gy > 0)) dx = 1, dy = 1;
  else dx = 1, dy = -1;
  const int v = s(x, y);
  auto at = [&](int xx, int yy) { return s.contains(xx, yy) ? s(xx, yy) : 0; };
  return v >= at(x + dx, y + dy) && v > at(x - dx, y - dy);
}

}  // namespace

EdgeMap detect_edges(ImageView<const Rgb8> image, const EdgeParams& params) {
  params.validate();
  const int w = image.width(), h = image.height();
  EdgeMap out{Image<std::uint16_t>(w, h), Image<Gray8>(w, h)};
  Image<Gradient> strongest(params.non_maximum_suppression ? w : 0, params.non_maximum_suppression ? h : 0);
  for (int y = 0; y < h; ++y) {
    const auto* up = reinterpret_cast<const std::uint8_t*>(image.row(std::max(y - 1, 0)));
    const auto* mid = reinterpret_cast<const std::uint8_t*>(image.row(y));
    const auto* down = reinterpret_cast<const std::uint8_t*>(image.row(std::min(y + 1, h - 1)));
    std::uint16_t* strength = out.strength.row(y);
    for (int x = 0; x < w; ++x) {
      const int xm = 3 * std::max(x - 1, 0), xc = 3 * x, xp = 3 * std::min(x + 1, w - 1);
      int best = -1;
      Gradient best_g;
      for (int c = 0; c < 3; ++c) {
        const Gradient g = sobel(up, mid, down, xm + c, xc + c, xp + c);
        const int m = std::abs(g.gx) + std::abs(g.gy);
        if (m > best) best = m, best_g = g;
      }
      strength[x] = static_cast<std::uint16_t>(best);
      if (params.non_maximum_suppression) strongest(x, y) = best_g;
    }
  }
  for (int y = 0; y < h; ++y) {
    const std::uint16_t* strength = out.strength.row(y);
    Gray8* barrier = out.barrier.row(y);
    for (int x = 0; x < w; ++x) {
      const bool edge = strength[x] >= params.threshold &&
                        (!params.non_maximum_suppression || is_local_maximum(out.strength, strongest, x, y));
      barrier[x] = edge ? 255 : 0;
    }
  }
  return out;
}

}  // namespace keystone
