#include "keystone/image.hpp"

#include "keystone/error.hpp"

namespace keystone {

Image<Gray8> to_gray(ImageView<const Rgb8> rgb) {
  Image<Gray8> gray(rgb.width(), rgb.height());
  for (int y = 0; y < rgb.height(); ++y) {
    const Rgb8* src = rgb.row(y);
    Gray8* dst = gray.row(y);
    for (int x = 0; x < rgb.width(); ++x) dst[x] = luma(src[x]);
  }
  return gray;
}

Image<Rgb8> to_rgb(ImageView<const Gray8> gray) {
  Image<Rgb8> rgb(gray.width(), gray.height());
  for (int y = 0; y < gray.height(); ++y) {
    const Gray8* src = gray.row(y);
    Rgb8* dst = rgb.row(y);
    for (int x = 0; x < gray.width(); ++x) dst[x] = {src[x], src[x], src[x]};
  }
  return rgb;
}

namespace {

// Channel access that lets one pooling loop serve gray and RGB pixels.
template <typename T>
constexpr int channels() {
  return std::is_same_v<T, Rgb8> ? 3 : 1;
}
template <typename T>
double channel(const T& p, int c) {
  if constexpr (std::is_same_v<T, Rgb8>) return c == 0 ? p.r : c == 1 ? p.g : p.b;
  else return static_cast<double>(p);
}
template <typename T>
void set_channel(T& p, int c, double v) {
  if constexpr (std::is_same_v<T, Rgb8>) {
    auto q = static_cast<std::uint8_t>(v + 0.5);
    (c == 0 ? p.r : c == 1 ? p.g : p.b) = q;
  } else if constexpr (std::is_floating_point_v<T>) {
    p = static_cast<T>(v);
  } else {
    p = static_cast<T>(v + 0.5);
  }
}

}  // namespace

template <typename T>
Image<T> downsample(ImageView<const T> image, int factor) {
  require(factor >= 1, "downsample: factor must be at least 1");
  Image<T> out(image.width() / factor, image.height() / factor);
  const double inv = 1.0 / (factor * factor);
  for (int y = 0; y < out.height(); ++y) {
    for (int x = 0; x < out.width(); ++x) {
      for (int c = 0; c < channels<T>(); ++c) {
        double sum = 0;
        for (int dy = 0; dy < factor; ++dy) {
          const T* src = image.row(y * factor + dy) + x * factor;
          for (int dx = 0; dx < factor; ++dx) sum += channel(src[dx], c);
        }
        set_channel(out(x, y), c, sum * inv);
      }
    }
  }
  return out;
}

template Image<Gray8> downsample(ImageView<const Gray8>, int);
template Image<Rgb8> downsample(ImageView<const Rgb8>, int);
template Image<Gray16> downsample(ImageView<const Gray16>, int);
template Image<GrayF> downsample(ImageView<const GrayF>, int);

}  // namespace keystone
