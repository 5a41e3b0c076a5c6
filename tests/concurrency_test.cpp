// Keystone's detectors, matchers and extractors on several threads at once, each
// thread on its own images, against the same work done serially. scripts/test runs
// these tests under ThreadSanitizer (the tsan preset: ctest -R '^Concurrency\.'),
// which reports any data race even when the results happen to agree.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <filesystem>
#include <latch>
#include <random>
#include <thread>
#include <type_traits>
#include <vector>

#include "faces/train_test_problem.hpp"
#include "keystone/cascade.hpp"
#include "keystone/cascade_train.hpp"
#include "keystone/faces.hpp"
#include "keystone/io.hpp"
#include "keystone/line_stereo.hpp"
#include "keystone/line_track.hpp"
#include "keystone/lines.hpp"
#include "keystone/regions.hpp"

namespace keystone {
namespace {

namespace fs = std::filesystem;

constexpr int kThreads = 4;
constexpr int kInputs = 4;  // different images; each thread works through all of them

// Runs work(i) for every input i serially, then on kThreads threads released
// together, each starting at a different input, and expects every parallel result
// to equal the serial one. Results are compared with ==, so work() returns a plain
// value: boxes, or the numbers that describe what it found.
template <typename Work>
void expect_parallel_equals_serial(Work work) {
  using Result = std::invoke_result_t<Work&, int>;
  std::vector<Result> serial;
  for (int i = 0; i < kInputs; ++i) serial.push_back(work(i));
  // Empty results would agree whatever the threads did.
  EXPECT_TRUE(std::any_of(serial.begin(), serial.end(), [](const Result& r) { return !r.empty(); }));
  std::vector<std::vector<Result>> parallel(kThreads, std::vector<Result>(kInputs));
  std::latch start(kThreads);
  {
    std::vector<std::jthread> threads;
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&, t] {
        start.arrive_and_wait();
        for (int k = 0; k < kInputs; ++k) {
          const int i = (t + k) % kInputs;
          parallel[static_cast<std::size_t>(t)][static_cast<std::size_t>(i)] = work(i);
        }
      });
    }
  }
  for (int t = 0; t < kThreads; ++t) {
    for (int i = 0; i < kInputs; ++i) {
      EXPECT_EQ(parallel[static_cast<std::size_t>(t)][static_cast<std::size_t>(i)], serial[static_cast<std::size_t>(i)])
          << "thread " << t << ", input " << i;
    }
  }
}

// ---- Inputs: small rendered scenes, different for every input -------------------------

constexpr int kWidth = 96, kHeight = 72;

// Coloured rectangles on textured gray, shifted left by `shift` px (the right view).
Image<Rgb8> render_scene(int input, int shift) {
  std::mt19937 rng(static_cast<unsigned>(1000 + input));
  Image<Rgb8> image(kWidth, kHeight);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const auto v = static_cast<std::uint8_t>(110 + ((x + shift) * 3 + y * 5 + input * 17) % 23);
      image(x, y) = {v, v, v};
    }
  }
  for (int r = 0; r < 5; ++r) {
    const int w = 10 + static_cast<int>(rng() % 16), h = 10 + static_cast<int>(rng() % 16);
    const int x0 = 4 + static_cast<int>(rng() % (kWidth - w - 8)), y0 = 4 + static_cast<int>(rng() % (kHeight - h - 8));
    const Rgb8 color{static_cast<std::uint8_t>(rng() % 256), static_cast<std::uint8_t>(rng() % 256),
                     static_cast<std::uint8_t>(rng() % 256)};
    for (int y = y0; y < y0 + h; ++y) {
      for (int x = x0 - shift; x < x0 - shift + w; ++x) {
        if (image.contains(x, y)) image(x, y) = color;
      }
    }
  }
  return image;
}

Image<Gray8> gray_scene(int input, int shift = 0) { return to_gray(render_scene(input, shift).view()); }

// The numbers a line segment is made of, in order.
void append(std::vector<double>& out, const LineSegment& s) {
  out.insert(out.end(),
             {s.p1.x, s.p1.y, s.p2.x, s.p2.y, s.angle, s.length, s.strength, static_cast<double>(s.support)});
}

// Unknown disparities are +inf; NaN would never compare equal, so it must not occur.
std::vector<double> map_values(ImageView<const GrayF> map) {
  std::vector<double> out;
  for (int y = 0; y < map.height(); ++y) {
    for (int x = 0; x < map.width(); ++x) out.push_back(map(x, y));
  }
  return out;
}

const fs::path kCascade = "/usr/share/opencv4/haarcascades/haarcascade_frontalface_alt.xml";
const fs::path kPhotos = "/usr/share/doc/opencv-doc/examples/data";

// ---- The tests ------------------------------------------------------------------------

TEST(Concurrency, LineExtraction) {
  std::vector<Image<Gray8>> images;
  for (int i = 0; i < kInputs; ++i) images.push_back(gray_scene(i));
  expect_parallel_equals_serial([&](int i) {
    std::vector<double> found;
    for (const LineSegment& s : extract_lines(images[static_cast<std::size_t>(i)].view()).segments) append(found, s);
    return found;
  });
}

TEST(Concurrency, LineStereo) {
  std::vector<Image<Gray8>> left, right;
  for (int i = 0; i < kInputs; ++i) {
    left.push_back(gray_scene(i));
    right.push_back(gray_scene(i, 3 + i));
  }
  LineStereoParams params;
  params.max_disparity = 12;
  expect_parallel_equals_serial([&](int i) {
    const auto k = static_cast<std::size_t>(i);
    const LineStereoResult result = line_stereo(left[k].view(), right[k].view(), params);
    std::vector<double> found = map_values(result.disparity.view());
    const std::vector<double> confidence = map_values(result.confidence.view());
    found.insert(found.end(), confidence.begin(), confidence.end());
    found.push_back(result.offset.dy);
    found.push_back(static_cast<double>(result.matches.size()));
    return found;
  });
}

TEST(Concurrency, RegionStereoPipeline) {
  std::vector<Image<Rgb8>> left, right;
  for (int i = 0; i < kInputs; ++i) {
    left.push_back(render_scene(i, 0));
    right.push_back(render_scene(i, 4 + i));
  }
  for (const RegionStereoParams& params : {RegionStereoParams::paper(), RegionStereoParams::robot(32, 4)}) {
    expect_parallel_equals_serial([&](int i) {
      const auto k = static_cast<std::size_t>(i);
      const RegionStereoResult result = region_stereo(left[k].view(), right[k].view(), params);
      std::vector<double> found = map_values(sparse_disparity(result).view());
      found.push_back(result.best_segmentation);
      found.insert(found.end(), result.segmentation_scores.begin(), result.segmentation_scores.end());
      return found;
    });
  }
}

// A LineTracker carries the previous frame: one tracker per thread, each over its own
// sequence (the scene sliding a pixel a frame).
TEST(Concurrency, LineTrackerPerThread) {
  expect_parallel_equals_serial([](int i) {
    LineTracker tracker;
    std::vector<double> found;
    for (int frame = 0; frame < 4; ++frame) {
      for (const TrackedSegment& t : tracker.track(gray_scene(i, frame).view())) {
        append(found, t.segment);
        found.insert(found.end(), {static_cast<double>(t.track), static_cast<double>(t.age)});
      }
    }
    return found;
  });
}

// Loading is a pure function of the file: four of Debian's cascades, both formats.
TEST(Concurrency, CascadeLoading) {
  const fs::path folder = kCascade.parent_path();
  const std::array<fs::path, kInputs> cascades = {kCascade, folder / "haarcascade_eye.xml",
                                                  folder / "haarcascade_licence_plate_rus_16stages.xml",
                                                  folder / "haarcascade_smile.xml"};
  for (const fs::path& f : cascades) {
    if (!fs::exists(f)) GTEST_SKIP() << f << " is missing (Debian package opencv-data)";
  }
  expect_parallel_equals_serial([&](int i) {
    const HaarCascade c = load_haar_cascade(cascades[static_cast<std::size_t>(i)]);
    std::vector<double> found(c.leaves.begin(), c.leaves.end());
    for (const HaarStage& s : c.stages)
      found.insert(found.end(), {s.threshold, double(s.first_tree), double(s.tree_count)});
    for (const HaarNode& n : c.nodes)
      found.insert(found.end(), {double(n.feature), n.threshold, double(n.left), double(n.right)});
    return found;
  });
}

// A FaceDetector keeps scratch buffers between calls: one detector per thread, all
// made from one cascade loaded once, on photographs with and without faces.
TEST(Concurrency, FaceDetectorPerThread) {
  if (!fs::exists(kCascade)) GTEST_SKIP() << kCascade << " is missing (Debian package opencv-data)";
  if (!fs::exists(kPhotos / "messi5.jpg")) GTEST_SKIP() << kPhotos << " is missing (Debian package opencv-doc)";
  const HaarCascade cascade = load_haar_cascade(kCascade);
  std::vector<Image<Gray8>> photos;
  for (const char* name : {"messi5.jpg", "baboon.jpg", "fruits.jpg", "HappyFish.jpg"})
    photos.push_back(read_gray8(kPhotos / name));
  FaceDetectParams params;
  params.min_neighbors = 0;  // every raw hit: many boxes to compare
  params.min_size = {24, 24};
  expect_parallel_equals_serial([&](int i) {
    FaceDetector detector(cascade);
    return detector.detect(photos[static_cast<std::size_t>(i)].view(), params);
  });
}

// The trainer's own worker threads: the same cascade whatever their number.
TEST(Concurrency, CascadeTrainingWorkers) {
  CascadeTrainParams params = test_problem::params(HaarFeatureSet::basic);
  params.features_per_stage = 2000;
  const HaarCascade one_thread = test_problem::train(params, 2);
  params.threads = kThreads;
  const HaarCascade many_threads = test_problem::train(params, 2);
  ASSERT_EQ(many_threads.stages.size(), one_thread.stages.size());
  EXPECT_EQ(many_threads.leaves, one_thread.leaves);
  ASSERT_EQ(many_threads.nodes.size(), one_thread.nodes.size());
  for (std::size_t n = 0; n < one_thread.nodes.size(); ++n) {
    EXPECT_EQ(many_threads.nodes[n].threshold, one_thread.nodes[n].threshold) << "node " << n;
    EXPECT_EQ(many_threads.nodes[n].feature, one_thread.nodes[n].feature) << "node " << n;
  }
}

}  // namespace
}  // namespace keystone
