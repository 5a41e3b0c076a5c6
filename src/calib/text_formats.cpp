// The two line-oriented formats: Middlebury 2014 `calib.txt` (key=value) and KITTI
// `calib_cam_to_cam.txt` (key: numbers).
#include <array>
#include <cmath>
#include <map>
#include <optional>

#include "calib/parse.hpp"
#include "core/text_lines.hpp"
#include "keystone/calibration.hpp"

namespace keystone {

namespace {

using calib::fail;

// The lines of a file as key -> value, split at the first `separator`. Lines
// without it are read over (KITTI's calib_time holds a colon, Middlebury has none
// such); a key given twice is refused, since which one is meant is unknowable.
std::map<std::string, std::string_view> key_values(std::string_view text, char separator, const std::string& name) {
  std::map<std::string, std::string_view> values;
  for_each_line(text, [&](std::string_view line, int line_number) {
    const std::size_t at = line.find(separator);
    if (at == std::string_view::npos) return;
    const std::string key(calib::trim(line.substr(0, at)));
    if (!values.emplace(key, calib::trim(line.substr(at + 1))).second)
      fail(name, "line " + std::to_string(line_number) + ": " + key + " is given twice");
  });
  return values;
}

std::optional<std::string_view> find(const std::map<std::string, std::string_view>& values, const std::string& key) {
  const auto it = values.find(key);
  if (it == values.end()) return std::nullopt;
  return it->second;
}

std::string_view need(const std::map<std::string, std::string_view>& values, const std::string& key,
                      const std::string& name, const std::string& format) {
  const auto value = find(values, key);
  if (!value) fail(name, "no " + key + " (a " + format + " needs it)");
  return *value;
}

// Middlebury's camera matrix `[f 0 cx; 0 f cy; 0 0 1]`, row-major.
std::array<double, 9> camera_matrix(std::string_view value, const std::string& name, const std::string& key) {
  const std::string expected = key + ": expected a camera matrix [f 0 cx; 0 f cy; 0 0 1]";
  if (!value.starts_with('[') || !value.ends_with(']')) fail(name, expected);
  const std::vector<double> v = calib::parse_numbers(value.substr(1, value.size() - 2), name, key, ";");
  if (v.size() != 9 || v[1] != 0 || v[3] != 0 || v[6] != 0 || v[7] != 0 || v[8] != 1) fail(name, expected);
  std::array<double, 9> m{};
  std::copy(v.begin(), v.end(), m.begin());
  return m;
}

double single_number(std::string_view value, const std::string& name, const std::string& key) {
  const std::vector<double> v = calib::parse_numbers(value, name, key);
  if (v.size() != 1) fail(name, key + ": expected one number");
  return v[0];
}

bool nearly_equal(double a, double b, double tolerance) { return std::abs(a - b) <= tolerance * std::max(1.0, std::abs(a)); }

}  // namespace

StereoCalibration parse_middlebury_calibration(std::string_view text, const std::string& name) {
  const std::string format = "Middlebury calib.txt";
  const auto values = key_values(text, '=', name);
  const std::array<double, 9> cam0 = camera_matrix(need(values, "cam0", name, format), name, "cam0");
  StereoCalibration c;
  c.fx = cam0[0];
  c.cx = cam0[2];
  c.fy = cam0[4];
  c.cy = cam0[5];
  // Middlebury gives the baseline in millimetres.
  c.baseline_m = single_number(need(values, "baseline", name, format), name, "baseline") / 1000;
  const auto cam1_value = find(values, "cam1");
  const auto doffs_value = find(values, "doffs");
  if (!cam1_value && !doffs_value) fail(name, "neither doffs nor cam1 (a Middlebury calib.txt needs one)");
  if (doffs_value) c.doffs = single_number(*doffs_value, name, "doffs");
  if (cam1_value) {
    const std::array<double, 9> cam1 = camera_matrix(*cam1_value, name, "cam1");
    if (!nearly_equal(cam1[0], c.fx, 1e-6) || !nearly_equal(cam1[4], c.fy, 1e-6) || !nearly_equal(cam1[5], c.cy, 1e-6))
      fail(name, "cam0 and cam1 differ in focal length or cy: not a rectified pair");
    const double principal_offset = cam1[2] - cam0[2];
    if (doffs_value && std::abs(principal_offset - c.doffs) > 0.01)
      fail(name, "doffs " + std::string(*doffs_value) + " disagrees with cam1's cx - cam0's cx = " +
                     std::to_string(principal_offset));
    c.doffs = principal_offset;
  }
  const auto width = find(values, "width"), height = find(values, "height");
  if (width.has_value() != height.has_value()) fail(name, "width and height must be given together");
  if (width) {
    c.width = calib::parse_image_side(single_number(*width, name, "width"), name, "width");
    c.height = calib::parse_image_side(single_number(*height, name, "height"), name, "height");
  }
  c.validate(name);
  return c;
}

StereoCalibration parse_kitti_calibration(std::string_view text, const std::string& name) {
  const std::string format = "KITTI calib_cam_to_cam.txt";
  const auto values = key_values(text, ':', name);
  const auto projection = [&](const std::string& key) {
    const std::vector<double> p = calib::parse_numbers(need(values, key, name, format), name, key);
    if (p.size() != 12) fail(name, key + ": expected 12 numbers (a 3 x 4 projection), found " + std::to_string(p.size()));
    if (p[8] != 0 || p[9] != 0 || p[10] != 1) fail(name, key + ": the last row must be 0 0 1 (a rectified projection)");
    if (!(p[0] > 0)) fail(name, key + ": the focal length must be positive");
    return p;
  };
  const std::vector<double> left = projection("P_rect_00"), right = projection("P_rect_01");
  // Row 2 of a rectified projection is [0 fy cy ty]: equal rows mean the two views
  // share their rows, which is what makes them a horizontal stereo pair.
  if (!nearly_equal(left[0], right[0], 1e-6) || !nearly_equal(left[5], right[5], 1e-6) ||
      !nearly_equal(left[6], right[6], 1e-6) || left[7] != right[7])
    fail(name, "P_rect_00 and P_rect_01 differ in focal length or rows: not a horizontally rectified pair");
  StereoCalibration c;
  c.fx = left[0];
  c.cx = left[2];
  c.fy = left[5];
  c.cy = left[6];
  // P[0][3] = -fx * (the camera's x in the rectified frame of camera 0).
  c.baseline_m = left[3] / left[0] - right[3] / right[0];
  c.doffs = right[2] - left[2];
  if (const auto size = find(values, "S_rect_00")) {
    const std::vector<double> s = calib::parse_numbers(*size, name, "S_rect_00");
    if (s.size() != 2) fail(name, "S_rect_00: expected width and height");
    c.width = calib::parse_image_side(s[0], name, "S_rect_00 width");
    c.height = calib::parse_image_side(s[1], name, "S_rect_00 height");
  }
  c.validate(name);
  return c;
}

}  // namespace keystone
