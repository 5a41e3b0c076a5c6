// What the peer programs (bench/line_peers, bench/stereo_peers) share: the calling
// thread's CPU time, so that other work on a shared machine does not count (valid
// because the peers run with cv::setNumThreads(1) and Keystone on the calling
// thread), medians, and command-line errors handled as the keystone command does.
#pragma once

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <vector>

#include <CLI/CLI.hpp>

namespace keystone::bench {

inline double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

// The median, the mean of the two middle values for an even count; NaN for none.
inline double median(std::vector<double> values) {
  if (values.empty()) return NAN;
  const auto upper = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), upper, values.end());
  if (values.size() % 2 == 1) return *upper;
  return (*upper + *std::max_element(values.begin(), upper)) / 2;
}

// Runs `run` `repeat` times (at least once) and returns the median thread CPU time, ms.
template <typename Run>
double median_cpu_ms(int repeat, Run&& run) {
  std::vector<double> times;
  for (int k = 0; k < std::max(repeat, 1); ++k) {
    const double start = thread_cpu_ms();
    run();
    times.push_back(thread_cpu_ms() - start);
  }
  return median(std::move(times));
}

// Parses the command line: --help as CLI11 prints it (exit 0), any other error one
// line on stderr and exit code 2. Returns the code to exit with, or -1 to go on.
inline int parse_command_line(CLI::App& app, int argc, char** argv, const char* program) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s (see --help)\n", program, e.what());
    return 2;
  }
  return -1;
}

}  // namespace keystone::bench
