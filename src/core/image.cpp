#include "keystone/image.hpp"

#include <cstdint>
#include <type_traits>
#include <vector>

#include "keystone/error.hpp"

namespace keystone {

std::string size_text(int width, int height) { return std::to_string(width) + "x" + std::to_string(height); }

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

// The channels of a pixel type as an array of scalars, so that one pooling loop
// serves gray and RGB pixels.
template <typename T>
struct Channels {
  using Scalar = T;
  static constexpr int count = 1;
};
template <>
struct Channels<Rgb8> {
  using Scalar = std::uint8_t;
  static constexpr int count = 3;
};

// Integer pixels are summed exactly in 64 bits and rounded half up; float pixels in double.
template <typename T>
using PoolSum = std::conditional_t<std::is_floating_point_v<T>, double, std::int64_t>;

template <typename Scalar, typename Sum>
Scalar pooled(Sum sum, Sum cells) {
  if constexpr (std::is_floating_point_v<Scalar>) return static_cast<Scalar>(sum / cells);
  else return static_cast<Scalar>((sum + cells / 2) / cells);
}

}  // namespace

template <typename T>
Image<T> downsample(ImageView<const T> image, int factor) {
  require(factor >= 1, "downsample: factor must be at least 1");
  using C = Channels<T>;
  using Scalar = typename C::Scalar;
  using Sum = PoolSum<Scalar>;
  Image<T> out(image.width() / factor, image.height() / factor);
  const auto values_per_row = static_cast<std::size_t>(out.width()) * C::count;
  std::vector<Sum> sums(values_per_row);
  const Sum cells = Sum(factor) * factor;
  for (int y = 0; y < out.height(); ++y) {
    std::fill(sums.begin(), sums.end(), Sum{0});
    for (int dy = 0; dy < factor; ++dy) {
      const auto* src = reinterpret_cast<const Scalar*>(image.row(y * factor + dy));
      for (std::size_t i = 0; i < values_per_row; i += C::count) {
        for (int dx = 0; dx < factor; ++dx) {
          for (int c = 0; c < C::count; ++c) sums[i + c] += src[c];
          src += C::count;
        }
      }
    }
    auto* dst = reinterpret_cast<Scalar*>(out.row(y));
    for (std::size_t i = 0; i < values_per_row; ++i) dst[i] = pooled<Scalar>(sums[i], cells);
  }
  return out;
}

template Image<Gray8> downsample(ImageView<const Gray8>, int);
template Image<Rgb8> downsample(ImageView<const Rgb8>, int);
template Image<Gray16> downsample(ImageView<const Gray16>, int);
template Image<GrayF> downsample(ImageView<const GrayF>, int);

int Photo::width() const {
  return std::visit([](const auto& image) { return image.width(); }, pixels_);
}

int Photo::height() const {
  return std::visit([](const auto& image) { return image.height(); }, pixels_);
}

Image<Gray8> Photo::to_gray() const {
  return is_gray() ? gray() : keystone::to_gray(rgb());
}

Image<Rgb8> Photo::to_rgb() const {
  return is_gray() ? keystone::to_rgb(gray()) : rgb();
}

void match_kinds(Photo& left, Photo& right) {
  if (left.is_gray() == right.is_gray()) return;
  Photo& gray = left.is_gray() ? left : right;
  gray = Photo(gray.to_rgb());
}

}  // namespace keystone
