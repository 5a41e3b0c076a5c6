#include "keystone/report.hpp"

namespace keystone {

namespace {

nlohmann::json region_json(const Region& r) {
  nlohmann::json hull = nlohmann::json::array();
  for (const Point2& p : r.hull) hull.push_back({p.x, p.y});
  return {{"centroid", {r.centroid.x, r.centroid.y}}, {"area", r.area}, {"hull", std::move(hull)}};
}

}  // namespace

nlohmann::json regions_report(const RegionStereoResult& result) {
  const auto k = static_cast<std::size_t>(result.best_segmentation);
  const Segmentation& ls = result.left[k];
  const Segmentation& rs = result.right[k];
  nlohmann::json matches = nlohmann::json::array();
  for (const RegionMatch& m : result.best_matches()) {
    matches.push_back({{"left", region_json(ls.regions[static_cast<std::size_t>(m.left)])},
                       {"right", region_json(rs.regions[static_cast<std::size_t>(m.right)])},
                       {"disparity", m.disparity},
                       {"dy", m.dy},
                       {"score", m.score}});
  }
  nlohmann::json correction = nlohmann::json::array();
  for (const ChannelMap& c : result.correction.channels) correction.push_back({{"gain", c.gain}, {"offset", c.offset}});
  nlohmann::json thresholds = nlohmann::json::array(), normalized = nlohmann::json::array();
  for (const Segmentation& s : result.left) {
    thresholds.push_back(s.color_threshold);
    normalized.push_back(s.lighting_normalized);
  }
  const RegionStereoTiming& t = result.timing;
  return {{"width", result.width},
          {"height", result.height},
          {"left_regions", ls.regions.size()},
          {"right_regions", rs.regions.size()},
          {"segmentation", result.best_segmentation},
          {"segmentation_threshold", ls.color_threshold},
          {"segmentation_normalized", ls.lighting_normalized},
          {"segmentation_thresholds", std::move(thresholds)},
          {"segmentations_normalized", std::move(normalized)},
          {"segmentation_scores", result.segmentation_scores},
          {"color_correction", std::move(correction)},
          {"vertical_offset", result.vertical_offset()},
          {"matches", std::move(matches)},
          {"timing_ms",
           {{"color", t.color}, {"blur", t.blur}, {"edges", t.edges}, {"regions", t.regions}, {"hulls", t.hulls},
            {"matching", t.matching}, {"total", t.total}}}};
}

}  // namespace keystone
