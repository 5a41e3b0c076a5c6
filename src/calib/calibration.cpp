// StereoCalibration itself, the format dispatch and the number parsing the readers share.
#include <charconv>
#include <cmath>
#include <limits>

#include "calib/parse.hpp"
#include "keystone/calibration.hpp"
#include "keystone/error.hpp"
#include "keystone/io.hpp"

namespace keystone {

namespace calib {

void fail(const std::string& name, const std::string& what) { throw InputError(name + ": " + what); }

std::string_view trim(std::string_view s) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

double parse_number(std::string_view token, const std::string& name, const std::string& what) {
  std::string_view digits = token;
  if (!digits.empty() && digits[0] == '+') digits.remove_prefix(1);
  double value = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size() || !std::isfinite(value))
    fail(name, what + ": expected a finite number, found \"" + std::string(token) + "\"");
  return value;
}

std::vector<double> parse_numbers(std::string_view text, const std::string& name, const std::string& what,
                                  std::string_view separators) {
  const auto is_separator = [&](char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || separators.find(c) != std::string_view::npos;
  };
  std::vector<double> values;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && is_separator(text[i])) ++i;
    std::size_t j = i;
    while (j < text.size() && !is_separator(text[j])) ++j;
    if (j > i) values.push_back(parse_number(text.substr(i, j - i), name, what));
    i = j;
  }
  return values;
}

int parse_image_side(double value, const std::string& name, const std::string& what) {
  // The same bound as the image readers': no side above 2^20.
  if (!(value >= 1 && value <= (1 << 20)) || value != std::floor(value))
    fail(name, what + ": expected a whole number of pixels from 1 to 2^20");
  return static_cast<int>(value);
}

}  // namespace calib

double StereoCalibration::disparity_to_depth(double disparity) const {
  const double shifted = disparity + doffs;
  if (!(shifted > 0)) return std::numeric_limits<double>::infinity();
  return fx * baseline_m / shifted;
}

double StereoCalibration::depth_to_disparity(double depth_m) const { return fx * baseline_m / depth_m - doffs; }

StereoCalibration StereoCalibration::for_image_size(int image_width, int image_height, const std::string& name) const {
  if (width == 0 || (width == image_width && height == image_height)) return *this;
  const double sx = static_cast<double>(image_width) / width, sy = static_cast<double>(image_height) / height;
  require(std::abs(sx / sy - 1) <= 0.01,
          name + ": the calibration is for " + std::to_string(width) + "x" + std::to_string(height) +
              " images, these are " + std::to_string(image_width) + "x" + std::to_string(image_height) +
              ": not a resized copy (different aspect ratio)");
  StereoCalibration scaled = *this;
  // Pixel centres sit at integers, so a resize maps x to (x + 0.5) * s - 0.5.
  scaled.fx = fx * sx;
  scaled.cx = (cx + 0.5) * sx - 0.5;
  scaled.doffs = doffs * sx;
  scaled.fy = fy * sy;
  scaled.cy = (cy + 0.5) * sy - 0.5;
  scaled.width = image_width;
  scaled.height = image_height;
  scaled.validate(name);  // scaling up may overflow what was finite
  return scaled;
}

void StereoCalibration::validate(const std::string& name) const {
  for (const double v : {fx, fy, cx, cy, baseline_m, doffs})
    require(std::isfinite(v), name + ": calibration values must be finite");
  require(fx > 0 && fy > 0, name + ": the focal length must be positive");
  require(baseline_m > 0, name + ": the baseline must be positive (the right camera right of the left one)");
  // Depth is fx * baseline / disparity: the product must be a number too.
  require(std::isfinite(fx * baseline_m) && std::isfinite(fy * baseline_m),
          name + ": the focal length times the baseline is too large");
  require(width >= 0 && height >= 0 && (width == 0) == (height == 0), name + ": the image size is incomplete");
}

namespace {

bool has_line_starting(std::string_view text, std::string_view prefix) {
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    if (calib::trim(text.substr(start, end - start)).starts_with(prefix)) return true;
    start = end + 1;
  }
  return false;
}

}  // namespace

StereoCalibration parse_calibration(std::string_view text, const std::string& name) {
  const std::string_view body = calib::trim(text);
  require(!body.empty(), name + ": empty calibration file");
  if (body.starts_with("<")) return parse_opencv_xml_calibration(text, name);
  if (body.starts_with("%YAML")) return parse_opencv_yaml_calibration(text, name);
  if (has_line_starting(text, "cam0=")) return parse_middlebury_calibration(text, name);
  if (has_line_starting(text, "P_rect_00:")) return parse_kitti_calibration(text, name);
  calib::fail(name,
              "unknown calibration format: expected Middlebury calib.txt (cam0=...), KITTI calib_cam_to_cam.txt "
              "(P_rect_00: ...) or OpenCV YAML / XML (%YAML:1.0 or <opencv_storage>)");
}

StereoCalibration read_calibration(const std::filesystem::path& path) {
  const std::vector<std::uint8_t> bytes = read_file(path);
  return parse_calibration(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path.string());
}

}  // namespace keystone
