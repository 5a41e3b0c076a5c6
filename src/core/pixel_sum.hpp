// The sum of a run of 8-bit pixels, as the line stereo's shake estimate takes it
// for every row of both views.
#pragma once

#include <cstdint>

#include "keystone/image.hpp"

#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace keystone {

// The sum of the n pixels from p.
inline std::uint64_t pixel_sum(const Gray8* p, int n) {
  std::uint64_t sum = 0;
  int x = 0;
#if defined(__SSE2__)
  // Sixteen pixels an instruction, their absolute differences from zero summed into
  // two 64-bit lanes: about a third of the instructions of widening them to add.
  const __m128i zero = _mm_setzero_si128();
  __m128i lanes = zero;
  for (; n - x >= 16; x += 16) {
    lanes = _mm_add_epi64(lanes, _mm_sad_epu8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + x)), zero));
  }
  std::uint64_t halves[2];
  _mm_storeu_si128(reinterpret_cast<__m128i*>(halves), lanes);
  sum = halves[0] + halves[1];
#endif
  for (; x < n; ++x) sum += p[x];
  return sum;
}

}  // namespace keystone
