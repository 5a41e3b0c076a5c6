// Line-oriented text formats (calibration files, annotation lists) read line by line.
#pragma once

#include <cstddef>
#include <string_view>

namespace keystone {

// Calls visit(line, number) for each '\n'-separated line of text, numbered from 1;
// the last line needs no newline. Lines keep any '\r' for the caller to trim.
template <typename Visit>
void for_each_line(std::string_view text, Visit&& visit) {
  int number = 0;
  for (std::size_t start = 0; start < text.size();) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    visit(text.substr(start, end - start), ++number);
    start = end + 1;
  }
}

}  // namespace keystone
