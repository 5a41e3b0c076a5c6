// The image reader as commands use it: PNG, JPEG, PNM, PFM and 16-bit PNG
// disparity maps, recognised by content.
#include <variant>

#include "fuzz_support.hpp"
#include "keystone/io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return keystone::fuzz::parse_or_refuse([&] {
    const keystone::AnyImage image = keystone::decode_image({data, size}, "fuzz");
    std::visit(
        [](const auto& decoded) {
          const auto pixels = static_cast<std::int64_t>(decoded.width()) * decoded.height();
          keystone::fuzz::check(pixels > 0 && pixels <= keystone::kMaxImagePixels);
        },
        image);
  });
}
