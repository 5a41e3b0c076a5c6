// Cascade XML, both OpenCV formats. A cascade that parses has passed validate(), so
// the detector must run it safely: each one is also run over a small image.
#include "fuzz_support.hpp"
#include "keystone/cascade.hpp"
#include "keystone/faces.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return keystone::fuzz::parse_or_refuse([&] {
    keystone::FaceDetector detector(keystone::parse_haar_cascade(keystone::fuzz::as_text(data, size), "fuzz"));
    keystone::Image<keystone::Gray8> image(48, 40);
    for (int y = 0; y < image.height(); ++y) {
      for (int x = 0; x < image.width(); ++x) image(x, y) = static_cast<keystone::Gray8>((x * 37 + y * 11) % 256);
    }
    keystone::FaceDetectParams params;
    params.min_neighbors = 0;  // every raw hit, so that every stage is reached
    detector.detect(image.view(), params);
  });
}
