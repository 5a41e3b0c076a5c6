// The matrix tables of OpenCV FileStorage files (YAML and XML), and the YAML matrix
// syntax ROS camera_info and EuRoC sensor.yaml files share with them. Internal to
// the calibration readers.
#pragma once

#include <yaml-cpp/yaml.h>

#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace keystone::calib {

struct Matrix {
  int rows = 0, cols = 0;
  std::vector<double> values;  // row-major
  double at(int r, int c) const { return values[static_cast<std::size_t>(r * cols + c)]; }
};
using Storage = std::map<std::string, Matrix>;

// The calibration keys of an OpenCV FileStorage document, YAML (`%YAML:1.0`) or XML
// (`<opencv_storage>`), recognised by its first character.
Storage read_opencv_storage(std::string_view text, const std::string& name);

// A YAML document, or an InputError naming the line where it is malformed.
YAML::Node load_yaml(std::string_view text, const std::string& name);
// A matrix given as {rows, cols, [dt,] data: [...]} (dt, when given, a one-channel
// OpenCV type), as a sequence (one row) or as one number.
Matrix yaml_matrix(const YAML::Node& node, const std::string& name, const std::string& key);
double yaml_number(const YAML::Node& node, const std::string& name, const std::string& what);
std::vector<double> yaml_numbers(const YAML::Node& sequence, const std::string& name, const std::string& what);

// The matrix under key, or nullptr.
const Matrix* lookup(const Storage& storage, const std::string& key);
// *m, refused unless it exists and is rows x cols.
const Matrix& shaped(const Matrix* m, int rows, int cols, const std::string& name, const std::string& key);

}  // namespace keystone::calib
