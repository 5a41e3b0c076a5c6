// Face annotations: dlib imglab XML and MIT+CMU box lists, recognised by content.
#include <cstdlib>

#include "fuzz_support.hpp"
#include "keystone/annotations.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return keystone::fuzz::parse_or_refuse([&] {
    for (const keystone::AnnotatedImage& image :
         keystone::parse_face_annotations(keystone::fuzz::as_text(data, size), "fuzz", "root")) {
      // Boxes lie within the image limits, so that sums of their coordinates fit in an int.
      constexpr int kLimit = 1 << 20;
      for (const auto* boxes : {&image.boxes, &image.ignored}) {
        for (const keystone::Rect& box : *boxes) {
          keystone::fuzz::check(box.width > 0 && box.height > 0 && box.width <= kLimit && box.height <= kLimit &&
                                std::abs(box.x) <= kLimit && std::abs(box.y) <= kLimit);
        }
      }
    }
  });
}
