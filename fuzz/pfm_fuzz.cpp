// The PFM decoder alone: header fields, byte order, bottom-up rows, NaN and infinity.
#include <cmath>
#include <limits>

#include "fuzz_support.hpp"
#include "io/codecs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  if (!keystone::detail::is_pfm(bytes)) return 0;
  return keystone::fuzz::parse_or_refuse([&] {
    const keystone::Image<keystone::GrayF> image = keystone::detail::decode_pfm(bytes, "fuzz");
    // NaN is read as unknown (+inf) and -inf refused: neither ever reaches the caller.
    for (std::size_t i = 0; i < image.size(); ++i) {
      const float v = image.data()[i];
      keystone::fuzz::check(!std::isnan(v) && v != -std::numeric_limits<float>::infinity());
    }
  });
}
