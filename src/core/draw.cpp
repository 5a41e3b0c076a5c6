#include "keystone/draw.hpp"

#include <algorithm>
#include <cmath>

namespace keystone {

Rgb8 label_color(int i) {
  const double hue = std::fmod(0.618033988749895 * i, 1.0) * 6.0;
  const int sector = static_cast<int>(hue);
  const double f = hue - sector;
  const auto up = static_cast<std::uint8_t>(255 * f), down = static_cast<std::uint8_t>(255 * (1 - f));
  switch (sector) {
    case 0: return {255, up, 0};
    case 1: return {down, 255, 0};
    case 2: return {0, 255, up};
    case 3: return {0, down, 255};
    case 4: return {up, 0, 255};
    default: return {255, 0, down};
  }
}

Rgb8 disparity_color(double disparity, double max_disparity) {
  const double t = std::clamp(disparity / max_disparity, 0.0, 1.0);
  return {static_cast<std::uint8_t>(255 * t), static_cast<std::uint8_t>(255 * (1 - std::abs(2 * t - 1))),
          static_cast<std::uint8_t>(255 * (1 - t))};
}

void draw_line(ImageView<Rgb8> image, double x0, double y0, double x1, double y1, Rgb8 color) {
  const double steps = std::ceil(std::max(std::abs(x1 - x0), std::abs(y1 - y0)));
  if (!std::isfinite(steps) || steps > 1e6) return;
  const int n = std::max(1, static_cast<int>(steps));
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    const int x = static_cast<int>(std::lround(x0 + t * (x1 - x0)));
    const int y = static_cast<int>(std::lround(y0 + t * (y1 - y0)));
    if (image.contains(x, y)) image(x, y) = color;
  }
}

void draw_polygon(ImageView<Rgb8> image, const std::vector<double>& xy, Rgb8 color) {
  const std::size_t n = xy.size() / 2;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + 1) % n;
    draw_line(image, xy[2 * i], xy[2 * i + 1], xy[2 * j], xy[2 * j + 1], color);
  }
}

void draw_cross(ImageView<Rgb8> image, double x, double y, int half_size, Rgb8 color) {
  draw_line(image, x - half_size, y, x + half_size, y, color);
  draw_line(image, x, y - half_size, x, y + half_size, color);
}

void draw_rect(ImageView<Rgb8> image, Rect r, Rgb8 color) {
  const double x0 = r.x, y0 = r.y, x1 = r.x + r.width - 1, y1 = r.y + r.height - 1;
  draw_polygon(image, {x0, y0, x1, y0, x1, y1, x0, y1}, color);
}

Image<Rgb8> side_by_side(ImageView<const Rgb8> a, ImageView<const Rgb8> b) {
  Image<Rgb8> out(a.width() + b.width(), std::max(a.height(), b.height()));
  for (int y = 0; y < a.height(); ++y) std::copy(a.row(y), a.row(y) + a.width(), out.row(y));
  for (int y = 0; y < b.height(); ++y) std::copy(b.row(y), b.row(y) + b.width(), out.row(y) + a.width());
  return out;
}

Rgb8 blend(Rgb8 base, Rgb8 color, double alpha) {
  auto mix = [alpha](std::uint8_t p, std::uint8_t q) {
    return static_cast<std::uint8_t>(std::lround((1 - alpha) * p + alpha * q));
  };
  return {mix(base.r, color.r), mix(base.g, color.g), mix(base.b, color.b)};
}

}  // namespace keystone
