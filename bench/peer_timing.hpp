// Timing shared by the peer programs (bench/line_peers, bench/stereo_peers): the
// calling thread's CPU time, so that other work on a shared machine does not count,
// and its median over repeated runs.
#pragma once

#include <time.h>

#include <algorithm>
#include <cstddef>
#include <vector>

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
  const auto middle = times.begin() + static_cast<std::ptrdiff_t>(times.size() / 2);
  std::nth_element(times.begin(), middle, times.end());
  return *middle;
}

}  // namespace keystone::bench
