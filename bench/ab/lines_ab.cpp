// lines_ab: the line extraction and the line stereo of this tree (A, keystone_lib)
// against those of another revision (B: its src/lines/extract.cpp and stereo.cpp
// compiled with their entry points renamed to *_b), in one program, taking turns
// on every input: a spell of load on a shared machine then slows both alike, and
// differences of a few percent show, which runs of two separate programs drown.
// Built and run by scripts/ab-lines, which says how.
//
//   lines_ab RUNS
//
// Inputs: the 25 Middlebury left views of the default layouts (under $KEYSTONE_DATA,
// else ../shared/data), resized to 640x480 for the extraction with default
// parameters, as keystone_line_peers times it; the 32 pairs of all layouts at their
// size for the line stereo, as keystone_stereo_peers times it. Per input the best of
// RUNS runs of each, summed; and whether A and B give the same segments and maps.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <vector>

#include "keystone/dataset.hpp"
#include "keystone/line_stereo.hpp"
#include "keystone/lines.hpp"
#include "keystone/preprocess.hpp"
#include "peer_programs.hpp"

namespace keystone {
// The other revision's entry points (scripts/ab-lines renames them).
LineExtraction extract_lines_b(ImageView<const Gray8> image, const LineParams& params);
void line_stereo_b(ImageView<const Gray8> left, ImageView<const Gray8> right, const LineStereoParams& params,
                   LineStereoResult& result);
}  // namespace keystone

using namespace keystone;
namespace fs = std::filesystem;

namespace {

constexpr std::uint64_t kFnvBasis = 1469598103934665603ull, kFnvPrime = 1099511628211ull;

void mix(std::uint64_t& h, const void* data, std::size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * kFnvPrime;
}

std::uint64_t hash_segments(const std::vector<LineSegment>& segments) {
  std::uint64_t h = kFnvBasis;
  for (const LineSegment& s : segments) {
    const double v[] = {s.p1.x, s.p1.y, s.p2.x, s.p2.y, s.strength};
    mix(h, v, sizeof v);
  }
  return h;
}

std::uint64_t hash_maps(const LineStereoResult& r) {
  std::uint64_t h = kFnvBasis;
  mix(h, r.disparity.data(), r.disparity.size() * sizeof(float));
  mix(h, r.confidence.data(), r.confidence.size() * sizeof(float));
  return h;
}

void compare_extraction(const fs::path& root, int runs) {
  double a = 0, b = 0, a_segmentation = 0, b_segmentation = 0;
  bool same = true;
  for (const SceneRef& ref : find_middlebury_scenes(root / "middlebury", {"v2", "2005-2006-third", "2014-quarter"})) {
    const Image<Gray8> view = keystone::bench::at_benchmark_size(to_gray(load_scene(ref).left));
    LineTiming best_a{1e9, 1e9, 1e9, 1e9, 1e9, 1e9}, best_b = best_a;
    for (int i = 0; i < runs; ++i) {
      const LineExtraction ea = extract_lines(view), eb = extract_lines_b(view, LineParams{});
      best_a.total = std::min(best_a.total, ea.timing.total);
      best_b.total = std::min(best_b.total, eb.timing.total);
      best_a.segmentation = std::min(best_a.segmentation, ea.timing.segmentation);
      best_b.segmentation = std::min(best_b.segmentation, eb.timing.segmentation);
      same = same && hash_segments(ea.segments) == hash_segments(eb.segments);
    }
    a += best_a.total, b += best_b.total;
    a_segmentation += best_a.segmentation, b_segmentation += best_b.segmentation;
  }
  std::printf("extraction, 25 views at 640x480: A %.2f ms, B %.2f ms, B/A %.3f (segmentation B/A %.3f), %s\n", a, b,
              b / a, b_segmentation / a_segmentation, same ? "same segments" : "segments differ");
}

// Each stage's best of the runs, and the best total, summed over the pairs.
struct StereoTimes {
  double lines = 0, matching = 0, map = 0, total = 0;
  void add_best(const std::vector<LineStereoTiming>& runs) {
    const auto best = [&](double LineStereoTiming::*stage) {
      double b = 1e9;
      for (const LineStereoTiming& t : runs) b = std::min(b, t.*stage);
      return b;
    };
    lines += best(&LineStereoTiming::lines), matching += best(&LineStereoTiming::matching);
    map += best(&LineStereoTiming::map), total += best(&LineStereoTiming::total);
  }
};

void compare_stereo(const fs::path& root, int runs) {
  StereoTimes a, b;
  bool same = true;
  LineStereoResult ra, rb;
  for (const SceneRef& ref : find_middlebury_scenes(root / "middlebury")) {
    const StereoScene scene = load_scene(ref);
    const Image<Gray8> left = to_gray(scene.left), right = to_gray(scene.right);
    LineStereoParams params;
    params.max_disparity = keystone::bench::scene_disparity_range(scene.disparity);
    std::vector<LineStereoTiming> runs_a, runs_b;
    for (int i = 0; i < runs; ++i) {
      line_stereo(left, right, params, ra);
      line_stereo_b(left, right, params, rb);
      runs_a.push_back(ra.timing), runs_b.push_back(rb.timing);
      same = same && hash_maps(ra) == hash_maps(rb);
    }
    a.add_best(runs_a), b.add_best(runs_b);
  }
  std::printf("line stereo, 32 pairs: A %.2f ms, B %.2f ms, B/A %.3f (lines %.3f, matching %.3f, map %.3f), %s\n",
              a.total, b.total, b.total / a.total, b.lines / a.lines, b.matching / a.matching, b.map / a.map,
              same ? "same maps" : "maps differ");
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
    const fs::path root = data_root();
    compare_extraction(root, runs);
    compare_stereo(root, runs);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lines_ab: %s\n", e.what());
    return 2;
  }
}
