#include <vector>

#include "keystone/error.hpp"
#include "keystone/preprocess.hpp"

namespace keystone {

void BlurParams::validate() const {
  require(radius >= 0 && radius <= 64, "blur: radius must be in 0..64");
  require(passes >= 1 && passes <= 4, "blur: passes must be in 1..4");
}

namespace {

// Divides a box sum of n samples by n with one multiply and shift (exact to
// within one level, and vectorisable, unlike integer division by a variable).
struct Reciprocal {
  std::uint32_t mul, round;
  static constexpr int kShift = 16;
  explicit Reciprocal(int n)
      : mul(static_cast<std::uint32_t>(((1u << kShift) + static_cast<unsigned>(n) / 2) / static_cast<unsigned>(n))),
        round(1u << (kShift - 1)) {}
  std::uint8_t operator()(std::uint32_t sum) const { return static_cast<std::uint8_t>((sum * mul + round) >> kShift); }
};

// One box pass in place over rows of `samples` interleaved 8-bit values with C
// channels, borders replicated. Vertical: a row of column sums slid down the image
// (vectorised across the row). Horizontal: a running sum per channel over a row
// padded with copies of its end pixels, so the inner loop has no branches.
template <int C>
void box_pass(std::uint8_t* data, int width, int height, int r, std::vector<std::uint32_t>& sums,
              std::vector<std::uint8_t>& tmp, std::vector<std::uint8_t>& padded) {
  const Reciprocal divide(2 * r + 1);
  const std::size_t len = static_cast<std::size_t>(width) * C;
  tmp.assign(data, data + len * static_cast<std::size_t>(height));
  auto row = [&](int y) { return tmp.data() + static_cast<std::size_t>(std::clamp(y, 0, height - 1)) * len; };
  sums.assign(len, 0);
  for (int y = -r; y <= r; ++y) {
    const std::uint8_t* in = row(y);
    for (std::size_t i = 0; i < len; ++i) sums[i] += in[i];
  }
  for (int y = 0; y < height; ++y) {
    std::uint8_t* out = data + static_cast<std::size_t>(y) * len;
    for (std::size_t i = 0; i < len; ++i) out[i] = divide(sums[i]);
    const std::uint8_t* add = row(y + r + 1);
    const std::uint8_t* sub = row(y - r);
    for (std::size_t i = 0; i < len; ++i) sums[i] += static_cast<std::uint32_t>(add[i]) - sub[i];
  }

  const std::size_t pad = static_cast<std::size_t>(r + 1) * C;
  padded.resize(len + 2 * pad);
  for (int y = 0; y < height; ++y) {
    std::uint8_t* line = data + static_cast<std::size_t>(y) * len;
    for (std::size_t i = 0; i < pad; ++i) {
      padded[i] = line[i % C];
      padded[pad + len + i] = line[len - C + i % C];
    }
    std::copy(line, line + len, padded.begin() + static_cast<std::ptrdiff_t>(pad));
    const std::uint8_t* in = padded.data() + pad;
    std::uint32_t s[C] = {};
    for (int d = -r; d <= r; ++d) {
      for (int c = 0; c < C; ++c) s[c] += in[d * C + c];
    }
    for (std::size_t i = 0; i < len; i += C) {
      for (int c = 0; c < C; ++c) {
        line[i + c] = divide(s[c]);
        s[c] += static_cast<std::uint32_t>(in[i + static_cast<std::size_t>((r + 1) * C + c)]) -
                in[static_cast<std::ptrdiff_t>(i) - r * C + c];
      }
    }
  }
}

template <typename T, int C>
Image<T> blur(ImageView<const T> image, const BlurParams& params) {
  params.validate();
  Image<T> out(image);
  if (params.radius == 0 || out.empty()) return out;
  std::vector<std::uint32_t> sums;
  std::vector<std::uint8_t> tmp, padded;
  auto* data = reinterpret_cast<std::uint8_t*>(out.data());
  for (int p = 0; p < params.passes; ++p) box_pass<C>(data, out.width(), out.height(), params.radius, sums, tmp, padded);
  return out;
}

}  // namespace

Image<Rgb8> box_blur(ImageView<const Rgb8> image, const BlurParams& params) { return blur<Rgb8, 3>(image, params); }
Image<Gray8> box_blur(ImageView<const Gray8> image, const BlurParams& params) { return blur<Gray8, 1>(image, params); }

}  // namespace keystone
