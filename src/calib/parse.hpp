// Helpers shared by the calibration readers: one-line errors naming the file, and
// strict number parsing (a value is a number or the file is refused).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace keystone::calib {

[[noreturn]] void fail(const std::string& name, const std::string& what);

// `what` names the value in the error message, e.g. "cam0" or "P_rect_01".
double parse_number(std::string_view token, const std::string& name, const std::string& what);
// Whitespace-separated numbers; `separators` are further characters treated as spaces.
std::vector<double> parse_numbers(std::string_view text, const std::string& name, const std::string& what,
                                  std::string_view separators = {});
// A positive whole number of pixels, given as any number (KITTI writes 1.242000e+03).
int parse_image_side(double value, const std::string& name, const std::string& what);

std::string_view trim(std::string_view s);

}  // namespace keystone::calib
