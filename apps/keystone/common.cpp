#include <unistd.h>

#include <iostream>

#include "commands.hpp"
#include "keystone/draw.hpp"
#include "keystone/error.hpp"
#include "keystone/io.hpp"
#include "keystone/report.hpp"

namespace keystone::cli {

namespace fs = std::filesystem;

void RegionOptions::add_to(CLI::App& cmd) {
  cmd.add_option("--preset", preset, "paper: every region matched to its strongest partner (the paper's rule); "
                                     "robot: with disparity, vertical band, mutual-best, ratio, colour and area constraints")
      ->check(CLI::IsMember({"paper", "robot"}))
      ->capture_default_str();
  cmd.add_option("--matcher", matcher, "signature: 72-value hull signatures; pixels: pixel masks (the baseline)")
      ->check(CLI::IsMember({"signature", "pixels"}))
      ->capture_default_str();
  cmd.add_option("--max-disparity", max_disparity, "robot preset: largest disparity in pixels")->capture_default_str();
  cmd.add_option("--max-dy", max_dy, "robot preset: largest vertical offset between matched centroids, pixels")
      ->capture_default_str();
  cmd.add_flag("--no-color-correction", no_color_correction, "skip stage 1");
  cmd.add_option("--thresholds", thresholds, "colour thresholds, one segmentation each (default 6,10,16)")
      ->delimiter(',');
  cmd.add_option("--min-area", min_area, "smallest region kept, pixels (default 30)");
  cmd.add_option("--edge-threshold", edge_threshold, "edge strength that stops region growing (default 96)");
  cmd.add_option("--blur-radius", blur_radius, "box blur radius, 0 = off (default 1)");
  cmd.add_option("--max-signature-rms", max_signature_rms, "reject matches whose signatures differ by more (rms, px)");
  cmd.add_option("--max-pixel-difference", max_pixel_difference,
                 "pixel matcher: reject matches whose masks differ in more than this fraction of pixels");
  cmd.add_option("--max-ratio", max_score_ratio, "ratio test: best / second-best score at most this (1 = off)");
  cmd.add_option("--max-dy-deviation", max_dy_deviation,
                 "drop matches whose dy differs from the pair's median dy by more than this (px)");
  cmd.add_option("--max-color-distance", max_color_distance, "largest mean-colour difference of a match (levels)");
}

RegionStereoParams RegionOptions::params() const {
  RegionStereoParams p = preset == "robot" ? RegionStereoParams::robot(max_disparity, max_dy) : RegionStereoParams::paper();
  p.matcher = matcher == "pixels" ? RegionMatcher::pixels : RegionMatcher::signature;
  p.color_correction = !no_color_correction;
  if (!thresholds.empty()) p.growing.color_thresholds = thresholds;
  if (min_area > 0) p.growing.min_area = min_area;
  if (edge_threshold > 0) p.edges.threshold = edge_threshold;
  if (blur_radius >= 0) p.blur.radius = blur_radius;
  if (max_signature_rms >= 0) p.constraints.max_signature_rms = max_signature_rms;
  if (max_pixel_difference >= 0) p.constraints.max_pixel_difference = max_pixel_difference;
  if (max_score_ratio >= 0) p.constraints.max_score_ratio = max_score_ratio;
  if (max_dy_deviation >= 0) p.constraints.max_dy_deviation = max_dy_deviation;
  if (max_color_distance >= 0) p.constraints.max_color_distance = max_color_distance;
  p.validate();
  return p;
}

void check_output_path(const fs::path& path) {
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  require(!fs::is_directory(path), path.string() + ": is a folder; an output file name is needed");
  require(fs::is_directory(dir), path.string() + ": output folder " + dir.string() + " does not exist");
  require(access(dir.c_str(), W_OK) == 0, path.string() + ": output folder " + dir.string() + " is not writable");
}

void prepare_output_folder(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  require(!ec && fs::is_directory(dir), dir.string() + ": cannot create output folder" + (ec ? ": " + ec.message() : ""));
  require(access(dir.c_str(), W_OK) == 0, dir.string() + ": output folder is not writable");
}

Image<Rgb8> draw_line_overlay(ImageView<const Gray8> image, const std::vector<LineSegment>& segments) {
  Image<Rgb8> canvas = to_rgb(image);
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const LineSegment& s = segments[i];
    draw_line(canvas, s.p1.x, s.p1.y, s.p2.x, s.p2.y, label_color(static_cast<int>(i)));
  }
  return canvas;
}

void write_region_outputs(const RegionStereoResult& result, ImageView<const Rgb8> left, ImageView<const Rgb8> right,
                          const RegionOutputs& outputs) {
  if (!outputs.disparity.empty()) write_pfm(outputs.disparity, sparse_disparity(result));
  if (!outputs.overlay_dir.empty()) {
    const RegionOverlays overlays = draw_region_overlays(result, left, right);
    write_png(outputs.overlay_dir / "segments.png", overlays.segments);
    write_png(outputs.overlay_dir / "hulls.png", overlays.hulls);
    write_png(outputs.overlay_dir / "matches.png", overlays.matches);
  }
  const std::string json = regions_report(result).dump() + "\n";
  if (outputs.json.empty()) std::cout << json;
  else write_text_atomically(outputs.json, json);
}

}  // namespace keystone::cli
