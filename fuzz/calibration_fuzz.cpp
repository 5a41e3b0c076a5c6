// Calibration files: Middlebury calib.txt, KITTI calib_cam_to_cam.txt, OpenCV YAML
// and XML, recognised by content.
#include <cmath>

#include "fuzz_support.hpp"
#include "keystone/calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return keystone::fuzz::parse_or_refuse([&] {
    const keystone::StereoCalibration c = keystone::parse_calibration(keystone::fuzz::as_text(data, size), "fuzz");
    keystone::fuzz::check(c.fx > 0 && c.fy > 0 && c.baseline_m > 0 && std::isfinite(c.fx * c.baseline_m));
    // Rescaling is what commands do next with a calibration that has a size.
    if (c.width > 0) c.for_image_size(c.width / 2 + 1, c.height / 2 + 1, "fuzz");
  });
}
