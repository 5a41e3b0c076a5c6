#include "keystone/integral.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace keystone {

void integral_sum_row(const Gray8* __restrict src, const std::uint32_t* __restrict above,
                      std::uint32_t* __restrict out, int w) {
  out[0] = 0;
  std::uint32_t row_sum = 0;
  int x = 0;
#if defined(__SSE2__)
  // The running sum four lanes at a time: each lane adds the lanes below it (two
  // shifted additions) and the sum so far, so the chain of additions along the
  // row, which the compiler does not vectorise, is a quarter as long. The line
  // extraction's stage 1 took 0.10-0.14 ms instead of 0.28-0.30 at 640x480.
  const __m128i zero = _mm_setzero_si128();
  __m128i carry = zero;  // the sum so far in every lane
  for (; x + 16 <= w; x += 16) {
    const __m128i bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + x));
    const __m128i low = _mm_unpacklo_epi8(bytes, zero), high = _mm_unpackhi_epi8(bytes, zero);
    const __m128i quads[4] = {_mm_unpacklo_epi16(low, zero), _mm_unpackhi_epi16(low, zero),
                              _mm_unpacklo_epi16(high, zero), _mm_unpackhi_epi16(high, zero)};
    for (int k = 0; k < 4; ++k) {
      __m128i v = _mm_add_epi32(quads[k], _mm_slli_si128(quads[k], 4));
      v = _mm_add_epi32(_mm_add_epi32(v, _mm_slli_si128(v, 8)), carry);
      carry = _mm_shuffle_epi32(v, 0xff);
      std::uint32_t* o = out + x + 1 + 4 * k;
      const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(above + x + 1 + 4 * k));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(o), _mm_add_epi32(v, a));
    }
  }
  row_sum = static_cast<std::uint32_t>(_mm_cvtsi128_si32(carry));
#endif
  for (; x < w; ++x) {
    row_sum += src[x];
    out[x + 1] = above[x + 1] + row_sum;
  }
}

}  // namespace keystone
