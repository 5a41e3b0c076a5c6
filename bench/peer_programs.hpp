// What the peer programs (bench/line_peers, bench/stereo_peers, bench/ab) share:
// OpenCV views of Keystone's images, the views resized to the line benchmarks'
// 640x480, scenes' disparity ranges, the calling thread's CPU time, so that other
// work on a shared machine does not count (valid because the peers run with
// cv::setNumThreads(1) and Keystone on the calling thread), median times of methods
// that take turns, freed memory kept by the process while they do, and command-line
// errors handled as the keystone command does.
#pragma once

#include <malloc.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <functional>
#include <limits>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "keystone/image.hpp"
#include "keystone/statistics.hpp"

namespace keystone::bench {

// A view of the same pixels, no copy.
inline cv::Mat as_mat(const Image<Gray8>& gray) {
  return cv::Mat(gray.height(), gray.width(), CV_8UC1, const_cast<Gray8*>(gray.data()),
                 static_cast<std::size_t>(gray.width()));
}

// A view resized to the line benchmarks' 640x480, as the benchmark's image is:
// INTER_AREA where it shrinks, INTER_LINEAR where it grows, since INTER_AREA would
// enlarge it by repeating pixels into stairs (most views of v2 and 2005-2006 grow).
inline Image<Gray8> at_benchmark_size(const Image<Gray8>& gray) {
  Image<Gray8> out(640, 480, 0);
  cv::Mat resized(out.height(), out.width(), CV_8UC1, out.data(), static_cast<std::size_t>(out.width()));
  const bool shrinks = gray.width() >= out.width() && gray.height() >= out.height();
  cv::resize(as_mat(gray), resized, resized.size(), 0, 0, shrinks ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out;
}

// Memory freed stays with the process (glibc: no trimming, nothing below 32 MB mapped
// apart), as in a robot's loop once its heap has grown to what a frame needs:
// otherwise one method's frees decide the next run's page faults, and the times of
// the same build moved by a fifth with the order of the methods. Called first thing
// in main().
inline void keep_freed_memory() {
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
}

inline double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

// The disparity range a scene is searched over: its largest ground-truth disparity
// (+inf unknown), rounded up to a multiple of 16, StereoBM's step; at least 16.
inline double scene_disparity_range(const Image<GrayF>& truth) {
  float largest = 1;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (std::isfinite(truth.data()[i])) largest = std::max(largest, truth.data()[i]);
  }
  return 16 * std::ceil(largest / 16);
}

// Times every one of `runs` in `repeat` rounds (at least one) and returns each one's
// median thread CPU time, ms. In each round each runs twice in a row, and the second
// run is timed: so each is timed in its steady state, as when it runs frame after
// frame (its buffers allocated, its data in cache, not another's), and, taking turns
// round by round, they meet the same spells of load on a shared machine, which
// would otherwise slow only the one that happened to be running.
inline std::vector<double> interleaved_median_cpu_ms(int repeat, const std::vector<std::function<void()>>& runs) {
  std::vector<std::vector<double>> times(runs.size());
  for (int round = 0; round < std::max(repeat, 1); ++round) {
    for (std::size_t k = 0; k < runs.size(); ++k) {
      runs[k]();
      const double start = thread_cpu_ms();
      runs[k]();
      times[k].push_back(thread_cpu_ms() - start);
    }
  }
  std::vector<double> medians;
  for (std::vector<double>& t : times) medians.push_back(keystone::median(std::move(t)));
  return medians;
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
