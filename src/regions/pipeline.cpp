#include <algorithm>
#include <limits>

#include "keystone/error.hpp"
#include "keystone/regions.hpp"
#include "keystone/timing.hpp"

namespace keystone {

RegionStereoParams RegionStereoParams::paper() { return {}; }

RegionStereoParams RegionStereoParams::robot(double max_disparity, double max_abs_dy) {
  RegionStereoParams p;
  p.constraints.min_disparity = 0;
  p.constraints.max_disparity = max_disparity;
  p.constraints.max_abs_dy = max_abs_dy;
  p.constraints.left_right_check = true;
  p.constraints.max_score_ratio = 0.8;
  p.constraints.max_color_distance = 24;
  p.constraints.max_area_ratio = 1.5;
  p.constraints.skip_border_regions = true;
  p.constraints.max_signature_rms = 1.0;
  p.constraints.max_pixel_difference = 0.2;
  p.constraints.max_dy_deviation = 1.0;
  p.growing.color_thresholds = {4, 7};
  p.growing.normalized_thresholds = {7};
  return p;
}

void RegionStereoParams::validate() const {
  color.validate();
  lighting.validate();
  blur.validate();
  edges.validate();
  growing.validate();
  constraints.validate();
}

RegionStereoResult region_stereo(ImageView<const Rgb8> left, ImageView<const Rgb8> right,
                                 const RegionStereoParams& params) {
  params.validate();
  require(!left.empty() && !right.empty(), "region stereo: empty image");
  require(left.width() >= kMinImageSide && left.height() >= kMinImageSide,
          "region stereo: images must be at least " + std::to_string(kMinImageSide) + "x" +
              std::to_string(kMinImageSide) + " pixels (got " + std::to_string(left.width()) + "x" +
              std::to_string(left.height()) + ")");
  require(left.width() == right.width() && left.height() == right.height(),
          "region stereo: left and right images differ in size (" + std::to_string(left.width()) + "x" +
              std::to_string(left.height()) + " vs " + std::to_string(right.width()) + "x" +
              std::to_string(right.height()) + ")");
  RegionStereoResult result;
  result.width = left.width();
  result.height = left.height();
  Stopwatch total, stage;

  Image<Rgb8> corrected;
  ImageView<const Rgb8> right_in = right;
  if (params.color_correction) {
    result.correction = estimate_color_correction(left, right, params.color);
    corrected = apply_color_correction(right, result.correction);
    right_in = corrected;
  }
  result.timing.color = stage.lap_ms();

  const Image<Rgb8> left_blur = box_blur(left, params.blur);
  const Image<Rgb8> right_blur = box_blur(right_in, params.blur);
  result.timing.blur = stage.lap_ms();

  const EdgeMap left_edges = detect_edges(left_blur, params.edges);
  const EdgeMap right_edges = detect_edges(right_blur, params.edges);
  result.timing.edges = stage.lap_ms();

  result.left = grow_segmentations(left_blur, left_edges.barrier, params.growing);
  result.right = grow_segmentations(right_blur, right_edges.barrier, params.growing);
  if (!params.growing.normalized_thresholds.empty()) {
    RegionGrowingParams normalized = params.growing;
    normalized.color_thresholds = params.growing.normalized_thresholds;
    const auto add = [&](ImageView<const Rgb8> blurred, ImageView<const Gray8> barrier, std::vector<Segmentation>& to) {
      for (Segmentation& s : grow_segmentations(normalize_lighting(blurred, params.lighting), barrier, normalized)) {
        s.lighting_normalized = true;
        to.push_back(std::move(s));
      }
    };
    add(left_blur, left_edges.barrier, result.left);
    add(right_blur, right_edges.barrier, result.right);
  }
  result.timing.regions = stage.lap_ms();

  // The pixel baseline works without simplification; its hulls are drawn and
  // reported, but computed after the clock stops.
  const bool signatures = params.matcher == RegionMatcher::signature;
  auto simplify_all = [&result] {
    for (auto& s : result.left) simplify_regions(s);
    for (auto& s : result.right) simplify_regions(s);
  };
  if (signatures) simplify_all();
  result.timing.hulls = stage.lap_ms();

  for (std::size_t k = 0; k < result.left.size(); ++k) {
    result.matches.push_back(match_regions(result.left[k], result.right[k], params.matcher, params.constraints));
    double quality = 0;
    for (const RegionMatch& m : result.matches.back().matches) quality += m.similarity;
    result.segmentation_scores.push_back(quality);
  }
  result.best_segmentation = static_cast<int>(
      std::max_element(result.segmentation_scores.begin(), result.segmentation_scores.end()) -
      result.segmentation_scores.begin());
  result.timing.matching = stage.lap_ms();
  result.timing.total = total.lap_ms();
  if (!signatures) simplify_all();
  return result;
}

Image<GrayF> sparse_disparity(const RegionStereoResult& result) {
  Image<GrayF> disparity(result.width, result.height, std::numeric_limits<float>::infinity());
  const Segmentation& seg = result.left[static_cast<std::size_t>(result.best_segmentation)];
  std::vector<float> by_region(seg.regions.size(), std::numeric_limits<float>::infinity());
  for (const RegionMatch& m : result.best_matches()) by_region[static_cast<std::size_t>(m.left)] = static_cast<float>(m.disparity);
  for (int y = 0; y < result.height; ++y) {
    for (int x = 0; x < result.width; ++x) {
      const std::int32_t label = seg.labels(x, y);
      if (label >= 0) disparity(x, y) = by_region[static_cast<std::size_t>(label)];
    }
  }
  return disparity;
}

}  // namespace keystone
