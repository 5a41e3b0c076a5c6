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
// RUNS runs of each, summed, for the whole and for each stage apart; and whether A
// and B give the same segments and maps. Freed memory stays with the process, as in
// the peer programs (keep_freed_memory()).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <utility>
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

// Per input, each stage's best of the runs (a stage's best may come from another run
// than the total's), summed over the inputs.
template <typename Timing>
class BestTimes {
 public:
  explicit BestTimes(std::vector<double Timing::*> stages) : stages_(std::move(stages)), sums_(stages_.size(), 0) {}
  void add(const std::vector<Timing>& runs) {
    for (std::size_t k = 0; k < stages_.size(); ++k) {
      double best = 1e9;
      for (const Timing& t : runs) best = std::min(best, t.*stages_[k]);
      sums_[k] += best;
    }
  }
  double operator[](std::size_t k) const { return sums_[k]; }

 private:
  std::vector<double Timing::*> stages_;
  std::vector<double> sums_;
};

void compare_extraction(const fs::path& root, int runs) {
  const std::vector<double LineTiming::*> stages = {&LineTiming::total, &LineTiming::gradients, &LineTiming::thinning,
                                                    &LineTiming::segmentation, &LineTiming::cleanup};
  BestTimes<LineTiming> a(stages), b(stages);
  bool same = true;
  for (const SceneRef& ref : find_middlebury_scenes(root / "middlebury", {"v2", "2005-2006-third", "2014-quarter"})) {
    const Image<Gray8> view = keystone::bench::at_benchmark_size(to_gray(load_scene(ref).left));
    std::vector<LineTiming> runs_a, runs_b;
    for (int i = 0; i < runs; ++i) {
      const LineExtraction ea = extract_lines(view), eb = extract_lines_b(view, LineParams{});
      runs_a.push_back(ea.timing), runs_b.push_back(eb.timing);
      same = same && hash_segments(ea.segments) == hash_segments(eb.segments);
    }
    a.add(runs_a), b.add(runs_b);
  }
  std::printf(
      "extraction, 25 views at 640x480: A %.2f ms, B %.2f ms, B/A %.3f; B/A of A's ms: gradients %.3f of %.2f, "
      "thinning %.3f of %.2f, segmentation %.3f of %.2f, cleanup %.3f of %.2f; %s\n",
      a[0], b[0], b[0] / a[0], b[1] / a[1], a[1], b[2] / a[2], a[2], b[3] / a[3], a[3], b[4] / a[4], a[4],
      same ? "same segments" : "segments differ");
}

void compare_stereo(const fs::path& root, int runs) {
  const std::vector<double LineStereoTiming::*> stages = {&LineStereoTiming::total, &LineStereoTiming::lines,
                                                          &LineStereoTiming::matching, &LineStereoTiming::map};
  BestTimes<LineStereoTiming> a(stages), b(stages);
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
    a.add(runs_a), b.add(runs_b);
  }
  std::printf(
      "line stereo, 32 pairs: A %.2f ms, B %.2f ms, B/A %.3f; B/A of A's ms: lines %.3f of %.2f, matching %.3f of "
      "%.2f, map %.3f of %.2f; %s\n",
      a[0], b[0], b[0] / a[0], b[1] / a[1], a[1], b[2] / a[2], a[2], b[3] / a[3], a[3],
      same ? "same maps" : "maps differ");
}

}  // namespace

int main(int argc, char** argv) {
  keystone::bench::keep_freed_memory();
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
