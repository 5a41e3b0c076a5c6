// The summed-area tables of the Haar detector, produced one table row at a time so
// that the scan can store them in its own layout without a full-size temporary.
#pragma once

#include <cstdint>
#include <vector>

#include "keystone/image.hpp"

namespace keystone::faces {

// Calls emit(Y, sum, squares, tilted) for Y = 0 .. height, each a row of width + 1
// entries of the upright sum, squared-sum and (when with_tilted) rotated-sum tables
// defined in keystone/integral.hpp and keystone/cascade.hpp. All sums are taken
// modulo 2^32, as OpenCV's 32-bit tables are. The rows are valid during the call only.
template <typename Emit>
void integral_rows(ImageView<const Gray8> image, bool with_tilted, std::vector<std::uint32_t>& work, Emit&& emit) {
  const int w = image.width(), h = image.height();
  const std::size_t cols = static_cast<std::size_t>(w) + 1;
  work.assign(5 * cols, 0);
  std::uint32_t* sum = work.data();
  std::uint32_t* squares = sum + cols;
  // Rotated rows Y, Y - 1 and Y - 2 rotate through three buffers; row -1 is zero.
  std::uint32_t* tilted[3] = {squares + cols, squares + 2 * cols, squares + 3 * cols};
  emit(0, sum, squares, tilted[0]);
  for (int b = 0; b < h; ++b) {
    const Gray8* pixels = image.row(b);
    std::uint32_t run = 0, run_squares = 0;
    for (int x = 0; x < w; ++x) {
      const std::uint32_t v = pixels[x];
      run += v;
      run_squares += v * v;
      sum[x + 1] += run;
      squares[x + 1] += run_squares;
    }
    std::uint32_t* out = tilted[(b + 1) % 3];
    if (with_tilted) {
      // R(a, b), the triangle with apex pixel (a, b) widening upwards, is stored at
      // column a + 1 of table row b + 1 and follows from the two rows above:
      // R(a, b) = R(a-1, b-1) + R(a+1, b-1) - R(a, b-2) + I(a, b) + I(a, b-1).
      // Apexes beyond the sides reduce to ones inside: R(-1, b) = R(0, b-1) and
      // R(w, b) = R(w-1, b-1).
      const std::uint32_t* r1 = tilted[b % 3];        // R(., b - 1)
      const std::uint32_t* r2 = tilted[(b + 2) % 3];  // R(., b - 2), zero while b < 2
      const Gray8* above = b > 0 ? image.row(b - 1) : nullptr;
      for (int a = 0; a < w; ++a) {
        const std::uint32_t left = a > 0 ? r1[a] : r2[1];
        const std::uint32_t right = a + 1 < w ? r1[a + 2] : r2[a + 1];
        out[a + 1] = left + right - r2[a + 1] + pixels[a] + (above != nullptr ? above[a] : 0u);
      }
      out[0] = r1[1];  // R(-1, b)
    }
    emit(b + 1, sum, squares, out);
  }
}

}  // namespace keystone::faces
