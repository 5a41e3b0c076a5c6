// keystone_line_peers: line-segment repeatability of keystone::extract_lines, OpenCV's
// LSD and OpenCV contrib's FLD against Middlebury ground truth, and their speed.
//
//   build/bin/keystone_line_peers [--data ROOT] [--layouts v2,2005-2006-third,2014-quarter]
//                                 [--json out.json] [--max-distance 1] [--max-angle 10]
//                                 [--min-length 0] [--speed RUNS]
//
// For every scene found under ROOT/middlebury (ROOT: --data, else $KEYSTONE_DATA, else
// ../shared/data) each detector runs, with its defaults, on the left and right gray
// images (keystone::to_gray of the RGB pair; OpenCV gets the very same pixels), and
// the left segments are looked for in the right set with
// keystone::evaluate_line_repeatability(), undirected (directions modulo 180 degrees,
// since LSD and FLD do not orient segments by polarity as Keystone does), so that all
// three are judged alike. Printed: per scene, the left segment count and the
// repeatability of each detector, then the means over scenes (and the pooled
// repeated / evaluated over all scenes). --min-length L evaluates only left segments at
// least L px long (the right sets are kept whole), to compare the detectors on
// segments of like length (their own minimum lengths differ: Keystone 10, FLD 10,
// LSD none). --speed RUNS also times the three on every left view resized to 640x480,
// the benchmark's size (the gray view, cv::resize: INTER_AREA where it shrinks, as
// the benchmark's image does, INTER_LINEAR where it grows, since INTER_AREA would
// enlarge it by repeating pixels into stairs; most views of v2 and 2005-2006 grow):
// thread CPU time, median of RUNS rounds in which each detector runs twice in a row
// and its second run is timed, the three taking turns round by round, each producing
// its own output (LSD's and FLD's converted untimed), with freed memory kept by the
// process (keep_freed_memory() in peer_programs.hpp); then each peer's time over
// Keystone's per scene and the median of those ratios over the scenes. Exit codes:
// 0 done, 2 bad input (missing data root, no scenes, unreadable file, bad option;
// one line on stderr), 1 internal error.
//
// Detectors: keystone::extract_lines(LineParams{}); cv::createLineSegmentDetector(
// cv::LSD_REFINE_STD); cv::ximgproc::createFastLineDetector() (length_threshold 10,
// distance_threshold 1.414, Canny 50/50, aperture 3, no merge). cv::setNumThreads(1).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/fast_line_detector.hpp>

#include "keystone/dataset.hpp"
#include "keystone/error.hpp"
#include "keystone/image.hpp"
#include "keystone/io.hpp"
#include "keystone/line_evaluate.hpp"
#include "keystone/lines.hpp"
#include "peer_programs.hpp"

namespace fs = std::filesystem;
using keystone::Gray8;
using keystone::Image;
using keystone::LineSegment;
using keystone::bench::as_mat;
using keystone::bench::at_benchmark_size;

namespace {

constexpr const char* kDetectors[] = {"keystone", "lsd", "fld"};
constexpr int kDetectorCount = 3;

std::vector<LineSegment> from_cv(const std::vector<cv::Vec4f>& lines) {
  std::vector<LineSegment> out;
  out.reserve(lines.size());
  for (const cv::Vec4f& l : lines) {
    LineSegment s;
    s.p1 = {l[0], l[1]};
    s.p2 = {l[2], l[3]};
    s.angle = std::atan2(s.p2.y - s.p1.y, s.p2.x - s.p1.x);
    s.length = std::hypot(s.p2.x - s.p1.x, s.p2.y - s.p1.y);
    out.push_back(s);
  }
  return out;
}

class Detectors {
 public:
  Detectors()
      : lsd_(cv::createLineSegmentDetector(cv::LSD_REFINE_STD)), fld_(cv::ximgproc::createFastLineDetector()) {}

  // The detector's own output (the part timed), kept until the next detect().
  void detect(int detector, const Image<Gray8>& gray) {
    if (detector == 0) {
      segments_ = keystone::extract_lines(gray).segments;
    } else if (detector == 1) {
      lsd_->detect(as_mat(gray), lines_);
    } else {
      fld_->detect(as_mat(gray), lines_);
    }
  }

  std::vector<LineSegment> run(int detector, const Image<Gray8>& gray) {
    detect(detector, gray);
    return detector == 0 ? segments_ : from_cv(lines_);
  }

 private:
  cv::Ptr<cv::LineSegmentDetector> lsd_;
  cv::Ptr<cv::ximgproc::FastLineDetector> fld_;
  std::vector<LineSegment> segments_;
  std::vector<cv::Vec4f> lines_;
};

struct Cell {
  int left_segments = 0, right_segments = 0;
  keystone::LineRepeatability r;
};

int run(const std::string& data, const std::vector<std::string>& layouts, const std::string& json_path,
        double max_distance, double max_angle_deg, double min_length, int speed_runs) {
  const fs::path root = (data.empty() ? keystone::data_root() : fs::path(data)) / "middlebury";
  keystone::require(min_length >= 0, "--min-length must be >= 0");
  keystone::require(fs::is_directory(root), root.string() + ": no such data folder (set --data or $KEYSTONE_DATA)");
  const std::vector<keystone::SceneRef> scenes = keystone::find_middlebury_scenes(root, layouts);
  keystone::require(!scenes.empty(), root.string() + ": no scenes found for the chosen layouts");
  if (!json_path.empty()) {
    const fs::path parent = fs::path(json_path).parent_path();
    keystone::require(parent.empty() || fs::is_directory(parent), json_path + ": no such folder");
  }
  const keystone::LineRepeatabilityParams params{max_distance, max_angle_deg * std::numbers::pi / 180, false};
  params.validate();

  cv::setNumThreads(1);
  Detectors detectors;
  std::printf("line repeatability: left segments found again in the right image at the ground-truth disparity\n"
              "(within %.2g px, %.3g deg modulo 180; segments with ground truth on >= half their samples)\n",
              max_distance, max_angle_deg);
  if (min_length > 0) std::printf("left segments shorter than %.3g px left out (right sets whole)\n", min_length);
  std::printf("\n");
  std::printf("%-28s", "scene");
  for (const char* d : kDetectors) std::printf(" %13s %6s", (std::string(d) + " segs").c_str(), "rep");
  std::printf("\n");

  nlohmann::json rows = nlohmann::json::array();
  double sum_fraction[kDetectorCount] = {}, sum_segments[kDetectorCount] = {};
  int sum_repeated[kDetectorCount] = {}, sum_evaluated[kDetectorCount] = {};
  // Per scene, each detector's median time at 640x480 (with --speed).
  std::vector<std::array<double, kDetectorCount>> times;
  for (const keystone::SceneRef& ref : scenes) {
    const keystone::StereoScene scene = keystone::load_scene(ref);
    const Image<Gray8> left = keystone::to_gray(scene.left), right = keystone::to_gray(scene.right);
    nlohmann::json row = {{"scene", ref.name}, {"width", left.width()}, {"height", left.height()}};
    std::printf("%-28s", ref.name.c_str());
    for (int d = 0; d < kDetectorCount; ++d) {
      std::vector<LineSegment> l = detectors.run(d, left);
      const std::vector<LineSegment> r = detectors.run(d, right);
      std::erase_if(l, [&](const LineSegment& s) {
        return std::hypot(s.p2.x - s.p1.x, s.p2.y - s.p1.y) < min_length;
      });
      Cell c;
      c.left_segments = static_cast<int>(l.size());
      c.right_segments = static_cast<int>(r.size());
      c.r = keystone::evaluate_line_repeatability(l, r, scene.disparity, params);
      std::printf(" %13d %6.3f", c.left_segments, c.r.fraction());
      row[kDetectors[d]] = {{"left_segments", c.left_segments}, {"right_segments", c.right_segments},
                            {"evaluated", c.r.evaluated},       {"repeated", c.r.repeated},
                            {"repeatability", c.r.fraction()}};
      sum_fraction[d] += c.r.fraction();
      sum_segments[d] += c.left_segments;
      sum_repeated[d] += c.r.repeated;
      sum_evaluated[d] += c.r.evaluated;
    }
    if (speed_runs > 0) {
      const Image<Gray8> resized = at_benchmark_size(left);
      std::vector<std::function<void()>> runs;
      for (int d = 0; d < kDetectorCount; ++d) {
        runs.emplace_back([&detectors, &resized, d] { detectors.detect(d, resized); });
      }
      const std::vector<double> medians = keystone::bench::interleaved_median_cpu_ms(speed_runs, runs);
      std::array<double, kDetectorCount>& ms = times.emplace_back();
      for (int d = 0; d < kDetectorCount; ++d) {
        ms[static_cast<std::size_t>(d)] = medians[static_cast<std::size_t>(d)];
        row["ms_640x480"][kDetectors[d]] = medians[static_cast<std::size_t>(d)];
      }
    }
    std::printf("\n");
    std::fflush(stdout);
    rows.push_back(std::move(row));
  }

  const double n = static_cast<double>(scenes.size());
  nlohmann::json means = nlohmann::json::object();
  std::printf("%-28s", "mean over scenes");
  for (int d = 0; d < kDetectorCount; ++d) std::printf(" %13.0f %6.3f", sum_segments[d] / n, sum_fraction[d] / n);
  std::printf("\n%-28s", "pooled (repeated/evaluated)");
  for (int d = 0; d < kDetectorCount; ++d) {
    const double pooled = sum_evaluated[d] > 0 ? static_cast<double>(sum_repeated[d]) / sum_evaluated[d] : 0.0;
    std::printf(" %13s %6.3f", "", pooled);
    means[kDetectors[d]] = {{"left_segments", sum_segments[d] / n},
                            {"repeatability", sum_fraction[d] / n},
                            {"pooled_repeatability", pooled},
                            {"evaluated", sum_evaluated[d]},
                            {"repeated", sum_repeated[d]}};
  }
  std::printf("\n");

  nlohmann::json speed = nlohmann::json::object();
  if (speed_runs > 0) {
    std::printf("\nspeed at 640x480: thread CPU ms, median of %d rounds in turn; ratios: peer time / Keystone time\n",
                speed_runs);
    std::printf("%-28s %9s %9s %9s %9s %9s\n", "scene", "keystone", "lsd", "fld", "lsd/ks", "fld/ks");
    std::vector<double> lsd_ratios, fld_ratios;
    for (std::size_t i = 0; i < times.size(); ++i) {
      const std::array<double, kDetectorCount>& ms = times[i];
      lsd_ratios.push_back(ms[1] / ms[0]);
      fld_ratios.push_back(ms[2] / ms[0]);
      std::printf("%-28s %9.2f %9.2f %9.2f %9.2f %9.2f\n", scenes[i].name.c_str(), ms[0], ms[1], ms[2],
                  lsd_ratios.back(), fld_ratios.back());
    }
    const double lsd_median = keystone::median(lsd_ratios), fld_median = keystone::median(fld_ratios);
    speed = {{"runs", speed_runs},
             {"size", "640x480"},
             {"median_ratio_lsd", lsd_median},
             {"median_ratio_fld", fld_median}};
    std::printf("%-28s %9s %9s %9s %9.2f %9.2f\n", "median ratio over scenes", "", "", "", lsd_median, fld_median);
  }

  if (!json_path.empty()) {
    const nlohmann::json report = {
        {"metric", "line repeatability (keystone::evaluate_line_repeatability, undirected)"},
        {"max_distance_px", max_distance},
        {"max_angle_deg", max_angle_deg},
        {"directed", false},
        {"min_length_px", min_length},
        {"detectors",
         {{"keystone", "keystone::extract_lines, default LineParams"},
          {"lsd", "cv::createLineSegmentDetector(cv::LSD_REFINE_STD)"},
          {"fld", "cv::ximgproc::createFastLineDetector(), defaults"}}},
        {"opencv_version", CV_VERSION},
        {"scenes", std::move(rows)},
        {"mean", std::move(means)},
        {"speed", std::move(speed)}};
    keystone::write_text_atomically(json_path, report.dump(2) + "\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  keystone::bench::keep_freed_memory();
  CLI::App app{"Line-segment repeatability of Keystone, LSD and FLD on the Middlebury stereo data"};
  std::string data, json_path;
  std::vector<std::string> layouts = {"v2", "2005-2006-third", "2014-quarter"};
  double max_distance = 1.0, max_angle_deg = 10.0, min_length = 0.0;
  int speed_runs = 0;
  app.add_option("--data", data, "data root holding middlebury/ (default: $KEYSTONE_DATA or ../shared/data)");
  app.add_option("--layouts", layouts, "Middlebury layouts: v2 2001 2003 2005-2006-third 2014-quarter")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--json", json_path, "write the table as JSON here");
  app.add_option("--max-distance", max_distance, "pixels")->capture_default_str();
  app.add_option("--max-angle", max_angle_deg, "degrees, modulo 180")->capture_default_str();
  app.add_option("--min-length", min_length, "evaluate only left segments at least this long, px")
      ->capture_default_str();
  app.add_option("--speed", speed_runs, "also time the three at 640x480, median of this many rounds (0: no timing)")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  if (const int code = keystone::bench::parse_command_line(app, argc, argv, "keystone_line_peers"); code >= 0) {
    return code;
  }
  try {
    return run(data, layouts, json_path, max_distance, max_angle_deg, min_length, speed_runs);
  } catch (const keystone::InputError& e) {
    std::fprintf(stderr, "keystone_line_peers: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "keystone_line_peers: internal error: %s\n", e.what());
    return 1;
  }
}
