// The keystone command's subcommands. Each registers itself on the app and runs
// from its callback; errors propagate as exceptions to main(), which maps them to
// exit codes (0 ok, 2 bad input or usage, 1 internal error).
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>

#include "keystone/lines.hpp"
#include "keystone/regions.hpp"

namespace keystone::cli {

void add_regions_command(CLI::App& app);
void add_demo_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_lines_command(CLI::App& app);

// Region pipeline options shared by regions, demo and eval.
struct RegionOptions {
  std::string preset = "paper";
  std::string matcher = "signature";
  double max_disparity = 128;
  double max_dy = 4;
  bool no_color_correction = false;
  std::vector<int> thresholds;
  int min_area = 0;
  int edge_threshold = 0;
  int blur_radius = -1;
  // Constraint overrides (negative = the preset's value).
  double max_signature_rms = -1;
  double max_pixel_difference = -1;
  double max_score_ratio = -1;
  double max_color_distance = -1;
  double max_dy_deviation = -1;

  void add_to(CLI::App& cmd);
  RegionStereoParams params() const;
};

// Refuses an output path whose folder does not exist or is not writable, so that a
// command fails before doing its work rather than after.
void check_output_path(const std::filesystem::path& path);
// Creates an output folder (and its parents) or explains why it cannot.
void prepare_output_folder(const std::filesystem::path& dir);

// Writes the regions command's outputs: JSON, overlays and sparse disparity.
struct RegionOutputs {
  std::filesystem::path json, overlay_dir, disparity;
};
// The segments drawn over the image, each in its own colour.
Image<Rgb8> draw_line_overlay(ImageView<const Gray8> image, const std::vector<LineSegment>& segments);

void write_region_outputs(const RegionStereoResult& result, ImageView<const Rgb8> left, ImageView<const Rgb8> right,
                          const RegionOutputs& outputs);

}  // namespace keystone::cli
