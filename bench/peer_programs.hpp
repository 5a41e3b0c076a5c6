// What the peer programs (bench/line_peers, bench/stereo_peers) share: the calling
// thread's CPU time, so that other work on a shared machine does not count (valid
// because the peers run with cv::setNumThreads(1) and Keystone on the calling
// thread), median times, and command-line errors handled as the keystone command does.
#pragma once

#include <time.h>

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <vector>

#include <CLI/CLI.hpp>

#include "keystone/statistics.hpp"

namespace keystone::bench {

inline double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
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
  return keystone::median(std::move(times));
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
