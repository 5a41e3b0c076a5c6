#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "keystone/cascade_train.hpp"
#include "keystone/error.hpp"
#include "keystone/timing.hpp"

namespace keystone::cli {

namespace {

namespace fs = std::filesystem;

// Everything that decides the trained stages. A resumed run must match it, except
// for the number of stages (a run may be continued to more) and the thread count.
nlohmann::json training_settings(const CascadeTrainParams& p, const std::vector<std::string>& positives,
                                 const std::vector<std::string>& roots, const std::string& negatives) {
  return {{"positives", positives},
          {"roots", roots},
          {"negatives", negatives},
          {"window", {p.window_width, p.window_height}},
          {"features", p.feature_set == HaarFeatureSet::basic  ? "basic"
                       : p.feature_set == HaarFeatureSet::core ? "core"
                                                               : "all"},
          {"boost", p.boost == BoostType::gentle ? "gentle" : "discrete"},
          {"min_hit_rate", p.min_hit_rate},
          {"max_false_alarm", p.max_false_alarm},
          {"max_weak_per_stage", p.max_weak_per_stage},
          {"negatives_per_stage", p.negatives_per_stage},
          {"features_per_stage", p.features_per_stage},
          {"samples_per_box", p.samples_per_box},
          {"max_shift", p.max_shift},
          {"max_scale", p.max_scale},
          {"seed", p.seed}};
}

}  // namespace

void add_train_cascade_command(CLI::App& app) {
  struct Args {
    std::vector<std::string> positives, roots;
    std::string negatives, out, features = "basic", boost = "gentle";
    int window = 24;
    CascadeTrainParams params;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "train-cascade", "Train a boosted Haar cascade (OpenCV XML) from annotated faces and images without faces");
  cmd->add_option("--positives", args->positives,
                  "annotations (dlib XML or MIT+CMU box list); repeat for several files")
      ->required();
  cmd->add_option("--root", args->roots,
                  "folder the paths of the matching --positives file are relative to (default: that file's folder)");
  cmd->add_option("--negatives", args->negatives, "folder or glob of images without faces")->required();
  cmd->add_option("--out", args->out,
                  "output folder: cascade.xml after every stage, settings.json; a rerun continues from it")
      ->required();
  cmd->add_option("--stages", args->params.stages, "stages to train")->capture_default_str();
  cmd->add_option("--window", args->window, "window side, px (e.g. 24 or 20)")->capture_default_str();
  cmd->add_option("--features", args->features, "feature set: basic, core, or all (adds the 45-degree features)")
      ->check(CLI::IsMember({"basic", "core", "all"}))
      ->capture_default_str();
  cmd->add_option("--boost", args->boost, "gentle or discrete AdaBoost")
      ->check(CLI::IsMember({"gentle", "discrete"}))
      ->capture_default_str();
  cmd->add_option("--min-hit-rate", args->params.min_hit_rate, "per stage")->capture_default_str();
  cmd->add_option("--max-false-alarm", args->params.max_false_alarm, "per stage")->capture_default_str();
  cmd->add_option("--max-weak", args->params.max_weak_per_stage, "weak classifiers per stage at most")
      ->capture_default_str();
  cmd->add_option("--negatives-per-stage", args->params.negatives_per_stage, "negative windows mined per stage")
      ->capture_default_str();
  cmd->add_option("--features-per-stage", args->params.features_per_stage,
                  "random subset of the feature set searched per stage (0 = all)")
      ->capture_default_str();
  cmd->add_option("--samples-per-box", args->params.samples_per_box,
                  "positives per box: itself, its mirror, then shifted and scaled copies")
      ->capture_default_str();
  cmd->add_option("--seed", args->params.seed, "random seed")->capture_default_str();
  cmd->add_option("--threads", args->params.threads, "threads")->capture_default_str();
  cmd->callback([args] {
    CascadeTrainParams& p = args->params;
    p.window_width = p.window_height = args->window;
    p.feature_set = args->features == "all" ? HaarFeatureSet::all
                    : args->features == "core" ? HaarFeatureSet::core
                                               : HaarFeatureSet::basic;
    p.boost = args->boost == "discrete" ? BoostType::discrete : BoostType::gentle;
    p.validate();
    require(args->roots.empty() || args->roots.size() == args->positives.size(),
            "give one --root per --positives file, or none");
    // Every input is read before anything is written, so that a bad one leaves no
    // settings.json (nor an empty --out folder) behind.
    Stopwatch watch;
    std::vector<AnnotatedImage> annotated;
    for (std::size_t i = 0; i < args->positives.size(); ++i) {
      const auto images = read_face_annotations(args->positives[i], args->roots.empty() ? "" : args->roots[i]);
      annotated.insert(annotated.end(), images.begin(), images.end());
    }
    const std::vector<Image<Gray8>> positives = positive_windows(annotated, p);
    NegativeMiner negatives(sequence_frames(args->negatives));
    const fs::path out(args->out);
    prepare_output_folder(out);
    const fs::path cascade_path = out / "cascade.xml", settings_path = out / "settings.json";

    const nlohmann::json settings = training_settings(p, args->positives, args->roots, args->negatives);
    HaarCascade cascade;
    if (fs::exists(cascade_path)) {
      const std::vector<std::uint8_t> saved = read_file(settings_path);
      require(nlohmann::json::parse(saved.begin(), saved.end(), nullptr, false) == settings,
              out.string() + ": holds a cascade trained with other settings (" + settings_path.string() +
                  "); use another --out folder");
      cascade = load_haar_cascade(cascade_path);
      print_to_stdout("resuming after stage " + std::to_string(cascade.stages.size()) + " of " +
                      cascade_path.string() + "\n");
    } else {
      write_text_atomically(settings_path, settings.dump(2) + "\n");
    }
    if (static_cast<int>(cascade.stages.size()) >= p.stages) {
      print_to_stdout(cascade_path.string() + " already has " + std::to_string(cascade.stages.size()) + " stages\n");
      return;
    }

    std::size_t boxes = 0;
    for (const AnnotatedImage& a : annotated) boxes += a.boxes.size();
    print_to_stdout(std::to_string(positives.size()) + " positive windows from " + std::to_string(boxes) + " boxes, " +
                    std::to_string(haar_features(p.window_width, p.window_height, p.feature_set).size()) +
                    " features in the set\n");
    const HaarCascade trained = train_cascade(std::move(cascade), positives, negatives, p,
                                              [&](const HaarCascade& c, const StageReport& r) {
      write_text_atomically(cascade_path, cascade_to_xml(c, p));
      char line[320];
      std::snprintf(line, sizeof line,
                    "stage %d/%d: %d weak classifiers, hit rate %.4f, false alarm %.4f on %d positives and %d "
                    "negatives (the cascade before it accepted %.3g of the windows tried), %.1f s\n",
                    r.stage + 1, p.stages, r.weak_classifiers, r.hit_rate, r.false_alarm, r.positives, r.negatives,
                    r.negative_acceptance, r.seconds);
      print_to_stdout(line);
    });
    if (static_cast<int>(trained.stages.size()) < p.stages)
      print_to_stdout("stopped after stage " + std::to_string(trained.stages.size()) +
                      ": too few negative windows pass the cascade\n");
    char done[160];
    std::snprintf(done, sizeof done, "%s: %zu stages, %.1f s\n", cascade_path.c_str(), trained.stages.size(),
                  watch.lap_ms() / 1000);
    print_to_stdout(done);
  });
}

}  // namespace keystone::cli
