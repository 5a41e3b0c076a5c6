// Wall-clock timing for the per-stage figures every command reports.
#pragma once

#include <chrono>

namespace keystone {

// Thread safety: one object per thread (lap_ms() moves its start).
class Stopwatch {
 public:
  Stopwatch() : start_(Clock::now()) {}
  // Milliseconds since construction or the previous lap.
  double lap_ms() {
    const auto now = Clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - start_).count();
    start_ = now;
    return ms;
  }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_;
};

}  // namespace keystone
