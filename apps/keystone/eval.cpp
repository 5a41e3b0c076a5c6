#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "keystone/dataset.hpp"
#include "keystone/error.hpp"
#include "keystone/evaluate.hpp"
#include "keystone/io.hpp"
#include "keystone/report.hpp"

namespace keystone::cli {

namespace fs = std::filesystem;

namespace {

struct Variant {
  std::string preset, matcher;
};

nlohmann::json evaluate_regions(const std::vector<SceneRef>& scenes, const std::vector<Variant>& variants,
                                 const RegionOptions& base) {
  nlohmann::json report = {{"method", "regions"}, {"tolerance_px", 2.0}, {"variants", nlohmann::json::array()}};
  std::vector<StereoScene> loaded;
  for (const SceneRef& ref : scenes) loaded.push_back(load_scene(ref));
  for (const Variant& v : variants) {
    RegionOptions options = base;
    options.preset = v.preset;
    options.matcher = v.matcher;
    const RegionStereoParams params = options.params();
    nlohmann::json rows = nlohmann::json::array();
    int matches = 0, evaluated = 0, correct = 0, fewest = std::numeric_limits<int>::max();
    double time_ms = 0;
    std::printf("%-8s %-9s %-34s %7s %9s %8s %9s %8s %6s\n", "preset", "matcher", "scene", "matches", "within2", "fraction",
                "ms", "density", "bad2");
    for (const StereoScene& s : loaded) {
      const RegionStereoResult result = region_stereo(s.left, s.right, params);
      const RegionMatchAccuracy acc = evaluate_region_matches(result, s.disparity);
      const DisparityMetrics dense = evaluate_disparity(sparse_disparity(result), s.disparity, s.evaluated);
      rows.push_back({{"scene", s.ref.name},
                      {"width", s.left.width()},
                      {"height", s.left.height()},
                      {"matches", acc.matches},
                      {"evaluated", acc.evaluated},
                      {"correct", acc.correct},
                      {"fraction", acc.fraction()},
                      {"segmentation", result.best_segmentation},
                      {"density", dense.density},
                      {"bad1", dense.bad1},
                      {"bad2", dense.bad2},
                      {"bad4", dense.bad4},
                      {"mae", dense.mae},
                      {"total_ms", result.timing.total},
                      {"matching_ms", result.timing.matching}});
      std::printf("%-8s %-9s %-34s %7d %9d %7.1f%% %9.2f %7.1f%% %5.1f%%\n", v.preset.c_str(), v.matcher.c_str(),
                  s.ref.name.c_str(), acc.matches, acc.correct, 100 * acc.fraction(), result.timing.total,
                  100 * dense.density, 100 * dense.bad2);
      matches += acc.matches, evaluated += acc.evaluated, correct += acc.correct;
      fewest = std::min(fewest, acc.matches);
      time_ms += result.timing.total;
    }
    const double fraction = evaluated > 0 ? static_cast<double>(correct) / evaluated : 0.0;
    std::printf("%-8s %-9s %-34s %7d %9d %7.1f%% %9.2f  (fewest matches in a pair: %d)\n\n", v.preset.c_str(),
                v.matcher.c_str(), "ALL", matches, correct, 100 * fraction, time_ms, loaded.empty() ? 0 : fewest);
    report["variants"].push_back({{"preset", v.preset},
                                  {"matcher", v.matcher},
                                  {"scenes", std::move(rows)},
                                  {"overall",
                                   {{"matches", matches},
                                    {"evaluated", evaluated},
                                    {"correct", correct},
                                    {"fraction", fraction},
                                    {"fewest_matches", loaded.empty() ? 0 : fewest},
                                    {"total_ms", time_ms}}}});
  }
  return report;
}

// Stage 1's effect: photometric agreement of the pair before and after colour
// correction, and the fitted map.
nlohmann::json evaluate_color(const std::vector<SceneRef>& scenes, const RegionOptions& base) {
  const ColorCorrectionParams params = base.params().color;
  nlohmann::json rows = nlohmann::json::array();
  std::printf("%-34s %10s %10s   gain r/g/b, offset r/g/b\n", "scene", "MAE before", "MAE after");
  for (const SceneRef& ref : scenes) {
    const StereoScene s = load_scene(ref);
    const ColorCorrection c = estimate_color_correction(s.left, s.right, params);
    const Image<Rgb8> corrected = apply_color_correction(s.right, c);
    const double before = photometric_error(s.left, s.right, s.disparity, s.evaluated);
    const double after = photometric_error(s.left, corrected, s.disparity, s.evaluated);
    nlohmann::json map = nlohmann::json::array();
    for (const ChannelMap& m : c.channels) map.push_back({{"gain", m.gain}, {"offset", m.offset}});
    rows.push_back({{"scene", ref.name}, {"mae_before", before}, {"mae_after", after}, {"correction", map}});
    std::printf("%-34s %10.2f %10.2f   %.3f/%.3f/%.3f, %.1f/%.1f/%.1f\n", ref.name.c_str(), before, after,
                c.channels[0].gain, c.channels[1].gain, c.channels[2].gain, c.channels[0].offset, c.channels[1].offset,
                c.channels[2].offset);
  }
  return {{"method", "color"}, {"metric", "mean absolute r,g,b difference at ground-truth correspondences, levels"},
          {"scenes", std::move(rows)}};
}

}  // namespace

void add_eval_command(CLI::App& app) {
  struct Args {
    std::string method = "regions";
    std::string data;
    std::vector<std::string> layouts = {"v2", "2005-2006-third", "2014-quarter"};
    std::vector<std::string> scenes;
    std::string json;
    std::string presets = "both";
    std::string matchers = "signature";
    RegionOptions options;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("eval", "Measure a method against ground truth on the Middlebury data sets");
  cmd->add_option("--method", args->method,
                  "regions: match accuracy of the region pipeline; color: photometric effect of colour correction")
      ->check(CLI::IsMember({"regions", "color"}))
      ->capture_default_str();
  cmd->add_option("--data", args->data, "data root holding middlebury/ (default: $KEYSTONE_DATA or ../shared/data)");
  cmd->add_option("--layouts", args->layouts, "Middlebury layouts: v2 2001 2003 2005-2006-third 2014-quarter")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--scenes", args->scenes, "only these scenes (names as <layout>/<scene>)")->delimiter(',');
  cmd->add_option("--json", args->json, "write the results table as JSON here");
  cmd->add_option("--presets", args->presets, "paper, robot or both")->check(CLI::IsMember({"paper", "robot", "both"}))
      ->capture_default_str();
  cmd->add_option("--matchers", args->matchers, "signature, pixels or both")
      ->check(CLI::IsMember({"signature", "pixels", "both"}))
      ->capture_default_str();
  args->options.add_to(*cmd);
  cmd->callback([args] {
    if (!args->json.empty()) check_output_path(args->json);
    const fs::path root = (args->data.empty() ? data_root() : fs::path(args->data)) / "middlebury";
    std::vector<SceneRef> scenes = find_middlebury_scenes(root, args->layouts);
    for (const std::string& name : args->scenes) {
      require(std::any_of(scenes.begin(), scenes.end(), [&](const SceneRef& s) { return s.name == name; }),
              "eval: no scene '" + name + "' under " + root.string());
    }
    if (!args->scenes.empty()) {
      std::erase_if(scenes, [&](const SceneRef& s) {
        return std::find(args->scenes.begin(), args->scenes.end(), s.name) == args->scenes.end();
      });
    }
    require(!scenes.empty(), root.string() + ": no scenes found for the chosen layouts");
    if (args->method == "color") {
      const nlohmann::json report = evaluate_color(scenes, args->options);
      if (!args->json.empty()) write_text_atomically(args->json, report.dump(2) + "\n");
      return;
    }
    std::vector<Variant> variants;
    for (const char* preset : {"paper", "robot"}) {
      if (args->presets != "both" && args->presets != preset) continue;
      for (const char* matcher : {"signature", "pixels"}) {
        if (args->matchers != "both" && args->matchers != matcher) continue;
        variants.push_back({preset, matcher});
      }
    }
    const nlohmann::json report = evaluate_regions(scenes, variants, args->options);
    if (!args->json.empty()) write_text_atomically(args->json, report.dump(2) + "\n");
  });
}

}  // namespace keystone::cli
