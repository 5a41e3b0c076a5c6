// Haar-cascade detection: Keystone's FaceDetector against OpenCV's
// cv::CascadeClassifier::detectMultiScale on the same image, cascade and parameters
// (scale factor 1.1, 3 neighbours, min size 20 x 20), both single-threaded.
//
// The image is ../shared/data/faces/cmu-mit/test/people.png (696 x 510, several
// faces) through KEYSTONE_DATA, or OpenCV's messi5.jpg (opencv-doc) when the shared
// data is absent; KEYSTONE_BENCH_FACES substitutes another. Counters: ns per pixel
// and the number of boxes (equal on both sides).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/objdetect.hpp>
#include <string>

#include "keystone/dataset.hpp"
#include "keystone/faces.hpp"
#include "keystone/io.hpp"

namespace {

namespace fs = std::filesystem;
using namespace keystone;

const fs::path kCascades = "/usr/share/opencv4/haarcascades";

fs::path bench_image_path() {
  if (const char* p = std::getenv("KEYSTONE_BENCH_FACES")) return p;
  const fs::path shared = data_root() / "faces/cmu-mit/test/people.png";
  if (fs::exists(shared)) return shared;
  return "/usr/share/doc/opencv-doc/examples/data/messi5.jpg";
}

const Image<Gray8>& bench_image() {
  static const Image<Gray8> image = read_gray8(bench_image_path());
  return image;
}

FaceDetectParams bench_params() {
  FaceDetectParams p;
  p.min_size = {20, 20};
  return p;
}

void report(benchmark::State& state, std::size_t boxes) {
  const Image<Gray8>& image = bench_image();
  // Giga-pixels per second, inverted: nanoseconds per pixel.
  state.counters["ns_per_pixel"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * image.width() * image.height() * 1e-9,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["boxes"] = static_cast<double>(boxes);
}

void BM_FacesKeystone(benchmark::State& state, const char* cascade) {
  const Image<Gray8>& image = bench_image();
  FaceDetector detector(load_haar_cascade(kCascades / cascade));
  const FaceDetectParams params = bench_params();
  std::size_t boxes = 0;
  for (auto _ : state) {
    const std::vector<Rect> found = detector.detect(image, params);
    boxes = found.size();
    benchmark::DoNotOptimize(found.data());
  }
  report(state, boxes);
}

void BM_FacesOpenCV(benchmark::State& state, const char* cascade) {
  cv::setNumThreads(1);
  const Image<Gray8>& image = bench_image();
  const cv::Mat mat(image.height(), image.width(), CV_8U, const_cast<Gray8*>(image.data()));
  cv::CascadeClassifier classifier((kCascades / cascade).string());
  const FaceDetectParams p = bench_params();
  std::vector<cv::Rect> found;
  for (auto _ : state) {
    classifier.detectMultiScale(mat, found, p.scale_factor, p.min_neighbors, 0, cv::Size(p.min_size.width, p.min_size.height));
    benchmark::DoNotOptimize(found.data());
  }
  report(state, found.size());
}

BENCHMARK_CAPTURE(BM_FacesKeystone, default, "haarcascade_frontalface_default.xml")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FacesOpenCV, default, "haarcascade_frontalface_default.xml")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FacesKeystone, alt, "haarcascade_frontalface_alt.xml")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FacesOpenCV, alt, "haarcascade_frontalface_alt.xml")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FacesKeystone, alt2_trees, "haarcascade_frontalface_alt2.xml")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FacesOpenCV, alt2_trees, "haarcascade_frontalface_alt2.xml")->Unit(benchmark::kMillisecond);

}  // namespace
