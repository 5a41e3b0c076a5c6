// Calibrations of raw rigs (keystone/rig.hpp): one file of any format, or a pair of
// ROS camera_info or EuRoC sensor.yaml files. An input holding a line "%%" is such
// a pair, split there.
#include <cmath>

#include "fuzz_support.hpp"
#include "keystone/rig.hpp"

namespace {

// Every value a rig reports is finite: validate() has run on it.
void check_rig(const keystone::StereoRig& rig) {
  for (const double v : rig.left.matrix) keystone::fuzz::check(std::isfinite(v));
  for (const double v : rig.translation) keystone::fuzz::check(std::isfinite(v));
  keystone::fuzz::check(rig.left.width == rig.right.width && rig.left.width > 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = keystone::fuzz::as_text(data, size);
  const std::size_t split = text.find("\n%%\n");
  return keystone::fuzz::parse_or_refuse([&] {
    if (split == std::string_view::npos) {
      const keystone::CameraCalibration c = keystone::parse_camera_calibration(text, "fuzz");
      if (const auto* rig = std::get_if<keystone::StereoRig>(&c)) check_rig(*rig);
      return;
    }
    const std::string_view left = text.substr(0, split), right = text.substr(split + 4);
    try {
      check_rig(keystone::parse_ros_camera_info(left, right, "left", "right"));
    } catch (const keystone::InputError&) {
      check_rig(keystone::parse_euroc_sensors(left, right, "cam0", "cam1"));
    }
  });
}
