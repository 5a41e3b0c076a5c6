// Keystone's line-segment extractor against OpenCV's LSD and FLD, single thread.
//
//   build/bin/keystone_bench --benchmark_filter=Lines --benchmark_repetitions=5
//                            --benchmark_report_aggregates_only=true
//
// Benchmarks, each at 320x240 and 640x480 (times in ms), all on the SAME gray image:
// the left view of the benchmark pair (bench_inputs.hpp), resized with INTER_AREA and
// converted with cv::cvtColor(RGB2GRAY) once, outside the timed loop:
//   BM_Lines/keystone/WxH   keystone::extract_lines(), default LineParams
//   BM_Lines/lsd/WxH        cv::createLineSegmentDetector(cv::LSD_REFINE_STD)->detect()
//   BM_Lines/fld/WxH        cv::ximgproc::createFastLineDetector()->detect(), defaults
// Each sets cv::setNumThreads(1); Keystone is single-threaded. The detector objects
// are created outside the loop. Counter "segments": segments found on that image;
// Keystone's also report each stage's mean wall time per call (LineTiming), in ms.
// Quality (repeatability against Middlebury ground truth): bench/line_peers.
//
// Registration only: bench/regions_bench.cpp owns main().

#include <cstddef>
#include <exception>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/fast_line_detector.hpp>

#include "bench_inputs.hpp"
#include "keystone/image.hpp"
#include "keystone/lines.hpp"

namespace {

using keystone::bench::size_label;
using keystone::bench::stereo_input;
using keystone::bench::StereoInput;

const StereoInput* gray_or_skip(benchmark::State& state, int width, int height) {
  const StereoInput& in = stereo_input(width, height);
  if (!in.ok()) {
    state.SkipWithError(in.error.c_str());
    return nullptr;
  }
  return &in;
}

keystone::ImageView<const keystone::Gray8> view_of(const cv::Mat& gray) {
  CV_Assert(gray.type() == CV_8UC1);
  return {gray.ptr<keystone::Gray8>(), gray.cols, gray.rows, static_cast<std::ptrdiff_t>(gray.step1())};
}

void bm_keystone(benchmark::State& state, int width, int height) {
  const StereoInput* in = gray_or_skip(state, width, height);
  if (in == nullptr) return;
  cv::setNumThreads(1);
  const auto image = view_of(in->left_gray);
  keystone::LineExtraction lines;
  try {
    lines = keystone::extract_lines(image);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  keystone::LineTiming stages;  // summed over the iterations
  for (auto _ : state) {
    lines = keystone::extract_lines(image);
    benchmark::DoNotOptimize(lines);
    stages.integral += lines.timing.integral, stages.gradients += lines.timing.gradients;
    stages.thinning += lines.timing.thinning, stages.segmentation += lines.timing.segmentation;
    stages.cleanup += lines.timing.cleanup;
  }
  state.counters["segments"] = static_cast<double>(lines.segments.size());
  const auto per_call = [](double ms) { return benchmark::Counter(ms, benchmark::Counter::kAvgIterations); };
  state.counters["integral_ms"] = per_call(stages.integral);
  state.counters["gradients_ms"] = per_call(stages.gradients);
  state.counters["thinning_ms"] = per_call(stages.thinning);
  state.counters["segmentation_ms"] = per_call(stages.segmentation);
  state.counters["cleanup_ms"] = per_call(stages.cleanup);
}

template <typename Detector>
void run_cv(benchmark::State& state, const cv::Mat& gray, Detector& detector) {
  std::vector<cv::Vec4f> lines;
  try {
    detector.detect(gray, lines);
  } catch (const cv::Exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  for (auto _ : state) {
    detector.detect(gray, lines);
    benchmark::DoNotOptimize(lines.data());
    benchmark::ClobberMemory();
  }
  state.counters["segments"] = static_cast<double>(lines.size());
}

void bm_lsd(benchmark::State& state, int width, int height) {
  const StereoInput* in = gray_or_skip(state, width, height);
  if (in == nullptr) return;
  cv::setNumThreads(1);
  const cv::Ptr<cv::LineSegmentDetector> lsd = cv::createLineSegmentDetector(cv::LSD_REFINE_STD);
  run_cv(state, in->left_gray, *lsd);
}

void bm_fld(benchmark::State& state, int width, int height) {
  const StereoInput* in = gray_or_skip(state, width, height);
  if (in == nullptr) return;
  cv::setNumThreads(1);
  const cv::Ptr<cv::ximgproc::FastLineDetector> fld = cv::ximgproc::createFastLineDetector();
  run_cv(state, in->left_gray, *fld);
}

// Static registration: runs before main() in regions_bench.cpp registers its own.
[[maybe_unused]] const bool kRegistered = [] {
  struct Size {
    int width, height;
  };
  const std::pair<const char*, void (*)(benchmark::State&, int, int)> detectors[] = {
      {"keystone", bm_keystone}, {"lsd", bm_lsd}, {"fld", bm_fld}};
  for (const auto& [name, fn] : detectors) {
    for (const Size s : {Size{320, 240}, Size{640, 480}}) {
      const std::string full = "BM_Lines/" + std::string(name) + "/" + size_label(s.width, s.height);
      benchmark::RegisterBenchmark(full.c_str(), [s, f = fn](benchmark::State& st) { f(st, s.width, s.height); })
          ->Unit(benchmark::kMillisecond);
    }
  }
  return true;
}();

}  // namespace
