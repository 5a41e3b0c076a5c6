// keystone_stereo_peers: Keystone's line stereo against OpenCV's StereoBM and
// StereoSGBM, on the same scenes, in the same run.
//
//   build/bin/keystone_stereo_peers [--data ROOT] [--layouts v2,2001,...] [--kitti-step 10]
//                                   [--repeat 3] [--json out.json] [--plot out.svg]
//                                   [--shake] [--shake-json out.json] [--shake-plot out.svg]
//
// Every Middlebury scene under ROOT/middlebury (ROOT: --data, else $KEYSTONE_DATA,
// else ../shared/data), all layouts by default, and every --kitti-step'th frame of
// the KITTI raw drive. All methods get the same gray pixels (keystone::to_gray) and
// the same disparity range: the scene's largest ground-truth disparity rounded up to
// a multiple of 16 (128 on KITTI). Scored with keystone::evaluate_disparity on the
// scene's evaluated mask (non-occluded pixels with known ground truth): density,
// bad-1/2/4 and MAE over the estimated pixels, pooled over all scenes' pixels. KITTI
// raw has no disparity ground truth here: only coverage (share of all pixels with a
// disparity) and time are reported for it. Times are the median of --repeat rounds in
// thread CPU time, single thread (cv::setNumThreads(1)), without file input: in each
// round each method runs twice in a row and its second run is timed, the methods
// taking turns round by round. Each method is set up once per scene (the peers'
// objects made, not timed) and timed producing its own output (OpenCV's fixed-point
// map, converted to floats untimed), with freed memory kept by the process
// (keep_freed_memory() in peer_programs.hpp).
//
// --shake: the right image shifted down by 1, 2 and 3 px and rotated by 0.5 degrees
// about its centre (cv::warpAffine, bilinear, borders replicated); the bad-2 and
// density of every method under each, against the unperturbed pair (Middlebury only).
//
// Methods: keystone::line_stereo(LineStereoParams{}, range); cv::StereoBM (block 15,
// preFilterCap 31, textureThreshold 10, uniquenessRatio 15, speckle window 100 range
// 32, disp12MaxDiff 1, as OpenCV's stereo_match sample); cv::StereoSGBM (block 5,
// P1 = 8 * 25, P2 = 32 * 25, uniquenessRatio 10, speckle 100 / 32, disp12MaxDiff 1,
// MODE_SGBM). Exit codes: 0 done, 2 bad input (one line on stderr), 1 internal error.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "keystone/dataset.hpp"
#include "keystone/error.hpp"
#include "keystone/evaluate.hpp"
#include "keystone/image.hpp"
#include "keystone/io.hpp"
#include "keystone/line_stereo.hpp"
#include "peer_programs.hpp"
#include "svg_plot.hpp"

namespace fs = std::filesystem;
using namespace keystone;
using keystone::bench::as_mat;

namespace {

constexpr float kUnknown = std::numeric_limits<float>::infinity();
constexpr double kKittiRange = 128;

Image<Gray8> from_mat(const cv::Mat& m) {
  Image<Gray8> out(m.cols, m.rows);
  for (int y = 0; y < m.rows; ++y) std::copy_n(m.ptr<Gray8>(y), m.cols, out.row(y));
  return out;
}

// OpenCV's fixed-point disparities (16 steps a pixel, negative = invalid) in the
// Middlebury convention.
Image<GrayF> from_fixed_point(const cv::Mat& d) {
  Image<GrayF> out(d.cols, d.rows, kUnknown);
  for (int y = 0; y < d.rows; ++y) {
    const short* row = d.ptr<short>(y);
    for (int x = 0; x < d.cols; ++x) {
      if (row[x] >= 0) out(x, y) = row[x] / 16.0f;
    }
  }
  return out;
}

// A method set up for one disparity range, as a robot sets it up once for its
// cameras and then runs it frame after frame: `run` computes the method's own output
// from a pair (the part timed), `disparity` turns the last run's output into a map in
// the Middlebury convention (not timed: OpenCV's fixed-point map is what a user of it
// gets). The peers' objects, with the buffers they keep from one compute() to the
// next, are made here.
struct Prepared {
  std::function<void(const Image<Gray8>&, const Image<Gray8>&)> run;
  std::function<Image<GrayF>()> disparity;
};
using Method = std::function<Prepared(double range)>;

struct NamedMethod {
  const char* name;
  Method prepare;
};

// An OpenCV matcher's Prepared: compute() into a map kept between runs.
template <typename Matcher>
Prepared opencv_method(cv::Ptr<Matcher> matcher) {
  const auto map = std::make_shared<cv::Mat>();
  return {[matcher, map](const Image<Gray8>& l, const Image<Gray8>& r) { matcher->compute(as_mat(l), as_mat(r), *map); },
          [map] { return from_fixed_point(*map); }};
}

std::vector<NamedMethod> methods() {
  return {
      {"keystone-lines",
       [](double range) {
         LineStereoParams p;
         p.max_disparity = range;
         const auto result = std::make_shared<LineStereoResult>();
         return Prepared{[p, result](const Image<Gray8>& l, const Image<Gray8>& r) { line_stereo(l, r, p, *result); },
                         [result] { return result->disparity; }};
       }},
      {"opencv-bm",
       [](double range) {
         const cv::Ptr<cv::StereoBM> bm = cv::StereoBM::create(static_cast<int>(range), 15);
         bm->setPreFilterCap(31);
         bm->setTextureThreshold(10);
         bm->setUniquenessRatio(15);
         bm->setSpeckleWindowSize(100);
         bm->setSpeckleRange(32);
         bm->setDisp12MaxDiff(1);
         return opencv_method(bm);
       }},
      {"opencv-sgbm",
       [](double range) {
         return opencv_method(
             cv::StereoSGBM::create(0, static_cast<int>(range), 5, 8 * 25, 32 * 25, 1, 0, 10, 100, 32));
       }},
  };
}

struct Timed {
  Image<GrayF> disparity;
  double ms = 0;  // median thread CPU time
};

// Every method set up for the pair's range and timed on it, the methods taking
// turns (keystone::bench::interleaved_median_cpu_ms: in each of `repeat` rounds each
// runs twice and the second run is timed, so that all are timed in their steady
// state, the peers' first compute() allocating their buffers).
std::vector<Timed> run_timed(const std::vector<NamedMethod>& all, const Image<Gray8>& l, const Image<Gray8>& r,
                             double range, int repeat) {
  std::vector<Prepared> prepared;
  std::vector<std::function<void()>> runs;
  for (const NamedMethod& m : all) prepared.push_back(m.prepare(range));
  for (const Prepared& p : prepared) runs.emplace_back([&p, &l, &r] { p.run(l, r); });
  const std::vector<double> ms = keystone::bench::interleaved_median_cpu_ms(repeat, runs);
  std::vector<Timed> out;
  for (std::size_t k = 0; k < all.size(); ++k) out.push_back({prepared[k].disparity(), ms[k]});
  return out;
}

double coverage(const Image<GrayF>& d) {
  std::size_t known = 0;
  for (std::size_t i = 0; i < d.size(); ++i) known += std::isfinite(d.data()[i]) ? 1 : 0;
  return d.size() > 0 ? static_cast<double>(known) / d.size() : 0.0;
}

nlohmann::json metrics_json(const DisparityMetrics& m) {
  return {{"evaluated", m.evaluated}, {"estimated", m.estimated}, {"density", m.density}, {"bad1", m.bad1},
          {"bad2", m.bad2},           {"bad4", m.bad4},           {"mae", m.mae}};
}

std::vector<fs::path> kitti_frames(const fs::path& drive, int step) {
  std::vector<fs::path> frames;
  const fs::path left = drive / "image_00" / "data";
  std::error_code ec;
  if (step <= 0 || !fs::is_directory(left, ec)) return frames;
  for (const auto& e : fs::directory_iterator(left)) {
    if (e.path().extension() == ".png") frames.push_back(e.path());
  }
  std::sort(frames.begin(), frames.end());
  std::vector<fs::path> chosen;
  for (std::size_t i = 0; i < frames.size(); i += static_cast<std::size_t>(step)) chosen.push_back(frames[i]);
  return chosen;
}

struct Args {
  std::string data, json, plot, shake_json, shake_plot;
  std::vector<std::string> layouts{kMiddleburyLayouts.begin(), kMiddleburyLayouts.end()};
  int kitti_step = 10, repeat = 3;
  bool shake = false;
};

struct LoadedScene {
  std::string name;
  Image<Gray8> left, right;
  Image<GrayF> truth;
  Image<Gray8> evaluated;
  double range = 0;
};

void write_text(const std::string& path, const std::string& text) {
  if (!path.empty()) write_text_atomically(path, text);
}

void compare(const Args& args, const std::vector<LoadedScene>& scenes, const std::vector<fs::path>& kitti) {
  const std::vector<NamedMethod> all = methods();
  nlohmann::json report = {{"scenes", nlohmann::json::array()}, {"kitti", nlohmann::json::array()}};
  std::vector<DisparityMetricsPool> pools(all.size());
  std::vector<std::vector<double>> ratios(all.size());  // time / StereoBM's, per scene
  std::vector<double> total_ms(all.size(), 0.0);
  std::printf("%-34s %-15s %8s %6s %6s %6s %6s %8s\n", "scene", "method", "density", "bad1", "bad2", "bad4", "mae",
              "ms");
  for (const LoadedScene& s : scenes) {
    nlohmann::json row = {{"scene", s.name}, {"max_disparity", s.range}};
    std::vector<double> ms(all.size());
    const std::vector<Timed> timed = run_timed(all, s.left, s.right, s.range, args.repeat);
    for (std::size_t k = 0; k < all.size(); ++k) {
      const Timed& t = timed[k];
      const DisparityMetrics m = evaluate_disparity(t.disparity, s.truth, s.evaluated);
      pools[k].add(m);
      ms[k] = t.ms;
      total_ms[k] += t.ms;
      row[all[k].name] = metrics_json(m);
      row[all[k].name]["ms"] = t.ms;
      std::printf("%-34s %-15s %7.1f%% %5.1f%% %5.1f%% %5.1f%% %6.2f %8.2f\n", s.name.c_str(), all[k].name,
                  100 * m.density, 100 * m.bad1, 100 * m.bad2, 100 * m.bad4, m.mae, t.ms);
    }
    for (std::size_t k = 0; k < all.size(); ++k) ratios[k].push_back(ms[k] / ms[1]);
    report["scenes"].push_back(row);
  }
  for (const fs::path& frame : kitti) {
    const fs::path right = frame.parent_path().parent_path().parent_path() / "image_01" / "data" / frame.filename();
    const Image<Gray8> l = read_gray8(frame), r = read_gray8(right);
    nlohmann::json row = {{"frame", frame.filename().string()}, {"max_disparity", kKittiRange}};
    const std::vector<Timed> timed = run_timed(all, l, r, kKittiRange, args.repeat);
    for (std::size_t k = 0; k < all.size(); ++k) {
      const Timed& t = timed[k];
      row[all[k].name] = {{"coverage", coverage(t.disparity)}, {"ms", t.ms}};
      std::printf("%-34s %-15s coverage %5.1f%% %8.2f ms\n", ("kitti/" + frame.filename().string()).c_str(),
                  all[k].name, 100 * coverage(t.disparity), t.ms);
    }
    report["kitti"].push_back(row);
  }
  std::printf("\n%-15s %8s %6s %6s %6s %6s %10s %14s\n", "pooled", "density", "bad1", "bad2", "bad4", "mae",
              "total ms", "time / BM (median)");
  nlohmann::json overall = nlohmann::json::object();
  for (std::size_t k = 0; k < all.size(); ++k) {
    const DisparityMetrics p = pools[k].pooled();
    const double median_ratio = keystone::median(ratios[k]);
    std::printf("%-15s %7.1f%% %5.1f%% %5.1f%% %5.1f%% %6.2f %10.1f %14.3f\n", all[k].name, 100 * p.density,
                100 * p.bad1, 100 * p.bad2, 100 * p.bad4, p.mae, total_ms[k], median_ratio);
    overall[all[k].name] = metrics_json(p);
    overall[all[k].name]["total_ms"] = total_ms[k];
    overall[all[k].name]["median_time_ratio_to_bm"] = median_ratio;
  }
  report["overall"] = overall;
  write_text(args.json, report.dump(2) + "\n");
  if (!args.plot.empty()) {
    std::vector<std::string> groups;
    for (const LoadedScene& s : scenes) groups.push_back(s.name);
    peers::BarPanel bad2{"bad-2 (% of estimated pixels)", groups, {}}, density{"density (% of evaluated pixels)", groups, {}},
        time{"time (ms, thread CPU, median)", groups, {}};
    for (const NamedMethod& m : all) {
      peers::BarSeries b{m.name, {}}, d{m.name, {}}, t{m.name, {}};
      for (const auto& row : report["scenes"]) {
        b.values.push_back(100 * row[m.name]["bad2"].get<double>());
        d.values.push_back(100 * row[m.name]["density"].get<double>());
        t.values.push_back(row[m.name]["ms"].get<double>());
      }
      bad2.series.push_back(b), density.series.push_back(d), time.series.push_back(t);
    }
    write_text(args.plot, peers::bar_chart_svg({bad2, density, time}));
  }
}

// The right image moved as a shaking camera would move it.
struct Perturbation {
  std::string name;
  double shift = 0, degrees = 0;
};

Image<Gray8> perturbed(const Image<Gray8>& right, const Perturbation& p) {
  if (p.shift == 0 && p.degrees == 0) return right;
  cv::Mat transform = cv::getRotationMatrix2D(cv::Point2f((right.width() - 1) / 2.0f, (right.height() - 1) / 2.0f),
                                              p.degrees, 1.0);
  transform.at<double>(1, 2) += p.shift;
  cv::Mat out;
  cv::warpAffine(as_mat(right), out, transform, cv::Size(right.width(), right.height()), cv::INTER_LINEAR,
                 cv::BORDER_REPLICATE);
  return from_mat(out);
}

void shake(const Args& args, const std::vector<LoadedScene>& scenes) {
  const std::vector<NamedMethod> all = methods();
  const std::vector<Perturbation> perturbations = {
      {"none", 0, 0}, {"shift 1 px", 1, 0}, {"shift 2 px", 2, 0}, {"shift 3 px", 3, 0}, {"rotate 0.5 deg", 0, 0.5}};
  nlohmann::json report = nlohmann::json::array();
  std::vector<std::vector<double>> bad2(all.size()), density(all.size());
  std::printf("%-16s %-15s %8s %6s %10s\n", "perturbation", "method", "density", "bad2", "bad2 rise");
  for (const Perturbation& p : perturbations) {
    nlohmann::json row = {{"perturbation", p.name}, {"shift_px", p.shift}, {"rotation_deg", p.degrees}};
    for (std::size_t k = 0; k < all.size(); ++k) {
      DisparityMetricsPool pool;
      for (const LoadedScene& s : scenes) {
        const Prepared prepared = all[k].prepare(s.range);
        prepared.run(s.left, perturbed(s.right, p));
        const Image<GrayF> d = prepared.disparity();
        pool.add(evaluate_disparity(d, s.truth, s.evaluated));
      }
      const DisparityMetrics pooled = pool.pooled();
      bad2[k].push_back(100 * pooled.bad2);
      density[k].push_back(100 * pooled.density);
      row[all[k].name] = metrics_json(pooled);
      row[all[k].name]["bad2_rise_points"] = bad2[k].back() - bad2[k].front();
      std::printf("%-16s %-15s %7.1f%% %5.1f%% %+9.1f\n", p.name.c_str(), all[k].name, density[k].back(),
                  bad2[k].back(), bad2[k].back() - bad2[k].front());
    }
    report.push_back(row);
  }
  write_text(args.shake_json, report.dump(2) + "\n");
  if (!args.shake_plot.empty()) {
    std::vector<std::string> groups;
    for (const Perturbation& p : perturbations) groups.push_back(p.name);
    peers::BarPanel b{"bad-2 under shake (% of estimated pixels, pooled)", groups, {}};
    peers::BarPanel d{"density under shake (% of evaluated pixels)", groups, {}};
    for (std::size_t k = 0; k < all.size(); ++k) {
      b.series.push_back({all[k].name, bad2[k]});
      d.series.push_back({all[k].name, density[k]});
    }
    write_text(args.shake_plot, peers::bar_chart_svg({b, d}));
  }
}

}  // namespace

int main(int argc, char** argv) {
  keystone::bench::keep_freed_memory();
  CLI::App app{"Keystone line stereo against OpenCV StereoBM and StereoSGBM"};
  Args args;
  app.add_option("--data", args.data, "data root (default: $KEYSTONE_DATA or ../shared/data)");
  app.add_option("--layouts", args.layouts, "Middlebury layouts")->delimiter(',')->capture_default_str();
  app.add_option("--kitti-step", args.kitti_step, "every n-th KITTI raw frame (0: none)")->capture_default_str();
  app.add_option("--repeat", args.repeat, "rounds per scene, each a run and a timed run of every method; median kept")
      ->check(CLI::Range(1, 99))
      ->capture_default_str();
  app.add_option("--json", args.json, "write the table as JSON here");
  app.add_option("--plot", args.plot, "write bad-2, density and time per scene as SVG here");
  app.add_flag("--shake", args.shake, "also run the shake experiment");
  app.add_option("--shake-json", args.shake_json, "write the shake table as JSON here");
  app.add_option("--shake-plot", args.shake_plot, "write the shake figure as SVG here");
  if (const int code = keystone::bench::parse_command_line(app, argc, argv, "keystone_stereo_peers"); code >= 0) {
    return code;
  }
  try {
    cv::setNumThreads(1);
    const fs::path root = args.data.empty() ? data_root() : fs::path(args.data);
    std::vector<LoadedScene> scenes;
    for (const SceneRef& ref : find_middlebury_scenes(root / "middlebury", args.layouts)) {
      StereoScene s = load_scene(ref);
      const double range = keystone::bench::scene_disparity_range(s.disparity);
      scenes.push_back({ref.name, to_gray(s.left), to_gray(s.right), std::move(s.disparity), std::move(s.evaluated),
                        range});
    }
    const std::vector<fs::path> kitti = kitti_frames(root / "kitti" / "raw-2011_09_26_drive_0001", args.kitti_step);
    require(!scenes.empty() || !kitti.empty(), root.string() + ": no Middlebury scenes and no KITTI frames found");
    compare(args, scenes, kitti);
    if (args.shake) shake(args, scenes);
  } catch (const InputError& e) {
    std::fprintf(stderr, "keystone_stereo_peers: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "keystone_stereo_peers: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
