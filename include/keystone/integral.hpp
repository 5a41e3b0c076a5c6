// Integral images (summed-area tables): any box sum in four look-ups.
//
// The table has one extra row and column of zeros: at(x, y) is the sum of all
// pixels strictly above and left of (x, y), so box(r) = at(x1, y1) - at(x0, y1)
// - at(x1, y0) + at(x0, y0). Plain sums of 8-bit images use 32-bit unsigned
// accumulators: the table itself may wrap around for images above 16.8 million
// pixels, but every box sum below 2^32 is still exact, because unsigned
// arithmetic is modular. Squared sums use 64 bits.
#pragma once

#include <cstdint>
#include <type_traits>
#include <utility>

#include "keystone/image.hpp"

namespace keystone {

// Row y + 1 of a table of plain sums (out, width + 1 values) from image row y (src)
// and table row y (above): out[0] = 0, out[x + 1] = above[x + 1] + src[0..x].
// Vectorised where the CPU allows; the line extraction builds its table with it.
void integral_sum_row(const Gray8* src, const std::uint32_t* above, std::uint32_t* out, int width);

// Thread safety: the const members may be shared between threads; release() and
// assigning a new table (extract_lines() refilling it) may not run beside them.
template <typename Acc>
class IntegralImage {
 public:
  IntegralImage() = default;
  // Sum of the pixel values, or of their squares when squared is true.
  template <typename T>
  explicit IntegralImage(ImageView<const T> image, bool squared = false)
      : table_(image.width() + 1, image.height() + 1, Acc{0}) {
    // Plain sums of 8-bit pixels take the vectorised row.
    if constexpr (std::is_same_v<T, Gray8> && std::is_same_v<Acc, std::uint32_t>) {
      if (!squared) {
        for (int y = 0; y < image.height(); ++y) {
          integral_sum_row(image.row(y), table_.row(y), table_.row(y + 1), image.width());
        }
        return;
      }
    }
    for (int y = 0; y < image.height(); ++y) {
      const T* src = image.row(y);
      const Acc* above = table_.row(y);
      Acc* out = table_.row(y + 1);
      Acc row_sum = 0;
      for (int x = 0; x < image.width(); ++x) {
        const Acc v = static_cast<Acc>(src[x]);
        row_sum += squared ? v * v : v;
        out[x + 1] = above[x + 1] + row_sum;
      }
    }
  }

  // Adopts a table already summed, laid out as above (one extra row and column of
  // zeros first): stage 1 of extract_lines() hands its table over this way.
  explicit IntegralImage(Image<Acc> table) : table_(std::move(table)) {}

  int width() const { return table_.width() - 1; }   // of the source image
  int height() const { return table_.height() - 1; }
  Acc at(int x, int y) const { return table_(x, y); }
  // Sum over the pixels of r, which must lie inside the source image.
  Acc box(Rect r) const {
    const int x1 = r.x + r.width, y1 = r.y + r.height;
    return table_(x1, y1) - table_(r.x, y1) - table_(x1, r.y) + table_(r.x, r.y);
  }
  const Image<Acc>& table() const { return table_; }
  // Hands the table's storage over, leaving this empty: for refilling it in place.
  Image<Acc> release() { return std::exchange(table_, Image<Acc>()); }

 private:
  Image<Acc> table_;
};

using IntegralSum = IntegralImage<std::uint32_t>;
using IntegralSquaredSum = IntegralImage<std::uint64_t>;

inline IntegralSum integral_sum(ImageView<const Gray8> image) { return IntegralSum(image, false); }
inline IntegralSquaredSum integral_squared_sum(ImageView<const Gray8> image) { return IntegralSquaredSum(image, true); }

}  // namespace keystone
