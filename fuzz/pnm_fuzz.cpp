// The Netpbm decoder alone: P2, P3, P5, P6, comments, maxval up to 65535.
#include "fuzz_support.hpp"
#include "io/codecs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  if (!keystone::detail::is_pnm(bytes)) return 0;
  return keystone::fuzz::parse_or_refuse([&] { keystone::detail::decode_pnm(bytes, "fuzz"); });
}
