#include <vector>

#include "keystone/error.hpp"
#include "keystone/preprocess.hpp"

namespace keystone {

void BlurParams::validate() const {
  require(radius >= 0 && radius <= 64, "blur: radius must be in 0..64");
  require(passes >= 1 && passes <= 4, "blur: passes must be in 1..4");
}

namespace {

// One box pass over interleaved 8-bit samples with C channels, borders replicated.
// Horizontal: running sum along each row. Vertical: a row of column sums slid down
// the image, which the compiler vectorises across the row.
template <int C>
void box_pass(const std::uint8_t* src, std::uint8_t* dst, int width, int height, int r,
              std::vector<std::uint32_t>& sums, std::vector<std::uint8_t>& tmp) {
  const int n = 2 * r + 1;
  const std::uint32_t half = static_cast<std::uint32_t>(n) / 2;
  const std::size_t row_len = static_cast<std::size_t>(width) * C;
  tmp.resize(row_len * static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* in = src + y * row_len;
    std::uint8_t* out = tmp.data() + y * row_len;
    for (int c = 0; c < C; ++c) {
      auto at = [&](int x) -> std::uint32_t { return in[std::clamp(x, 0, width - 1) * C + c]; };
      std::uint32_t sum = 0;
      for (int x = -r; x <= r; ++x) sum += at(x);
      for (int x = 0; x < width; ++x) {
        out[x * C + c] = static_cast<std::uint8_t>((sum + half) / static_cast<std::uint32_t>(n));
        sum += at(x + r + 1) - at(x - r);
      }
    }
  }
  sums.assign(row_len, 0);
  auto row = [&](int y) { return tmp.data() + static_cast<std::size_t>(std::clamp(y, 0, height - 1)) * row_len; };
  for (int y = -r; y <= r; ++y) {
    const std::uint8_t* in = row(y);
    for (std::size_t i = 0; i < row_len; ++i) sums[i] += in[i];
  }
  for (int y = 0; y < height; ++y) {
    std::uint8_t* out = dst + y * row_len;
    for (std::size_t i = 0; i < row_len; ++i) out[i] = static_cast<std::uint8_t>((sums[i] + half) / static_cast<std::uint32_t>(n));
    const std::uint8_t* add = row(y + r + 1);
    const std::uint8_t* sub = row(y - r);
    for (std::size_t i = 0; i < row_len; ++i) sums[i] += static_cast<std::uint32_t>(add[i]) - sub[i];
  }
}

template <typename T, int C>
Image<T> blur(ImageView<const T> image, const BlurParams& params) {
  params.validate();
  Image<T> out(image);
  if (params.radius == 0 || out.empty()) return out;
  std::vector<std::uint32_t> sums;
  std::vector<std::uint8_t> tmp;
  auto* data = reinterpret_cast<std::uint8_t*>(out.data());
  for (int p = 0; p < params.passes; ++p) box_pass<C>(data, data, out.width(), out.height(), params.radius, sums, tmp);
  return out;
}

}  // namespace

Image<Rgb8> box_blur(ImageView<const Rgb8> image, const BlurParams& params) { return blur<Rgb8, 3>(image, params); }
Image<Gray8> box_blur(ImageView<const Gray8> image, const BlurParams& params) { return blur<Gray8, 1>(image, params); }

}  // namespace keystone
