#include <iostream>
#include <memory>
#include <optional>

#include "commands.hpp"
#include "keystone/evaluate.hpp"
#include "keystone/draw.hpp"
#include "keystone/error.hpp"
#include "keystone/io.hpp"
#include "keystone/lines.hpp"
#include "keystone/report.hpp"

namespace keystone::cli {

namespace fs = std::filesystem;

namespace {
const fs::path kOpenCvData = "/usr/share/doc/opencv-doc/examples/data";
}

void add_demo_command(CLI::App& app) {
  struct Args {
    std::string left = (kOpenCvData / "aloeL.jpg").string();
    std::string right = (kOpenCvData / "aloeR.jpg").string();
    std::string ground_truth = (kOpenCvData / "aloeGT.png").string();
    std::string out = "out/demo";
    RegionOptions options;
  };
  auto args = std::make_shared<Args>();
  args->options.preset = "robot";
  CLI::App* cmd = app.add_subcommand("demo", "Run every capability on a real stereo pair and write the results to a folder");
  cmd->add_option("--left", args->left, "left image")->capture_default_str();
  cmd->add_option("--right", args->right, "right image")->capture_default_str();
  CLI::Option* ground_truth_given = cmd->add_option("--ground-truth", args->ground_truth,
                  "left disparity ground truth (8-bit PNG, value = disparity; skipped when missing)")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "output folder")->capture_default_str();
  args->options.add_to(*cmd);
  cmd->callback([args, ground_truth_given] {
    const RegionStereoParams params = args->options.params();
    const Image<Rgb8> left = read_rgb8(args->left);
    const Image<Rgb8> right = read_rgb8(args->right);
    // The default ground truth may be missing (opencv-doc without it); one named
    // on the command line must exist.
    std::optional<Image<GrayF>> truth;
    if (ground_truth_given->count() > 0 || fs::exists(args->ground_truth)) {
      const Image<Gray8> raw = read_gray8(args->ground_truth);
      require(raw.width() == left.width() && raw.height() == left.height(),
              args->ground_truth + ": ground truth and left image differ in size");
      truth.emplace(raw.width(), raw.height());
      for (std::size_t i = 0; i < truth->size(); ++i) {
        truth->data()[i] = raw.data()[i] == 0 ? std::numeric_limits<float>::infinity() : raw.data()[i];
      }
    }
    const fs::path out = args->out;
    prepare_output_folder(out / "regions");
    const RegionStereoResult result = region_stereo(left, right, params);
    const Image<Gray8> gray = to_gray(left);
    const LineExtraction lines = extract_lines(gray);

    std::vector<OutputFile> files =
        region_outputs(result, left, right, {out / "regions.json", out / "regions", out / "regions_disparity.pfm"});
    files.push_back(text_file(out / "lines.json", lines_report(lines, gray.width(), gray.height()).dump() + "\n"));
    files.push_back({out / "lines.png", encode_png(draw_line_overlay(gray, lines.segments))});
    write_files_atomically(files);

    std::cout << "keystone demo: " << args->left << " + " << args->right << " (" << left.width() << "x"
              << left.height() << ")\n";
    std::cout << "  regions (" << args->options.preset << " preset): " << result.best_matches().size()
              << " matches in segmentation " << result.best_segmentation << ", " << result.timing.total << " ms\n";
    if (truth) {
      const RegionMatchAccuracy acc = evaluate_region_matches(result, *truth);
      std::cout << "  accuracy against " << args->ground_truth << ": " << acc.correct << " of " << acc.evaluated
                << " matches within 2 px (" << 100.0 * acc.fraction() << "%)\n";
    }
    std::cout << "  lines: " << lines.segments.size() << " segments in the left image, " << lines.timing.total
              << " ms\n";
    std::cout << "  outputs in " << fs::absolute(out).lexically_normal().string()
              << "/: regions.json, regions_disparity.pfm, regions/{segments,hulls,matches}.png, lines.json, lines.png\n";
  });
}

}  // namespace keystone::cli
