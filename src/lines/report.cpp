#include <cmath>

#include "keystone/report.hpp"

namespace keystone {

nlohmann::json lines_report(const LineExtraction& lines, int width, int height) {
  nlohmann::json segments = nlohmann::json::array(), strength = nlohmann::json::array();
  for (const LineSegment& s : lines.segments) {
    segments.push_back({s.p1.x, s.p1.y, s.p2.x, s.p2.y});
    strength.push_back(s.strength);
  }
  const LineTiming& t = lines.timing;
  return {{"width", width},
          {"height", height},
          {"segments", std::move(segments)},
          {"strength", std::move(strength)},
          {"timing_ms",
           {{"integral", t.integral}, {"gradients", t.gradients}, {"thinning", t.thinning},
            {"segmentation", t.segmentation}, {"cleanup", t.cleanup}, {"total", t.total}}}};
}

nlohmann::json line_stereo_report(const LineStereoResult& result) {
  nlohmann::json matches = nlohmann::json::array();
  for (const LineMatch& m : result.matches) {
    matches.push_back({{"left", {m.left_top.x, m.left_top.y, m.left_bottom.x, m.left_bottom.y}},
                       {"right", {m.right_top.x, m.right_top.y, m.right_bottom.x, m.right_bottom.y}},
                       {"disparity", {m.disparity_top, m.disparity_bottom}},
                       {"votes", m.votes},
                       {"cost", m.cost},
                       {"confidence", m.confidence}});
  }
  std::size_t known = 0;
  for (std::size_t i = 0; i < result.disparity.size(); ++i) known += std::isfinite(result.disparity.data()[i]) ? 1 : 0;
  const LineStereoTiming& t = result.timing;
  return {{"width", result.disparity.width()},
          {"height", result.disparity.height()},
          {"method", "lines"},
          {"dy", result.offset.dy},
          {"dy_slope", result.offset.slope},
          {"left_segments", result.left.size()},
          {"right_segments", result.right.size()},
          {"density", result.disparity.size() > 0 ? static_cast<double>(known) / result.disparity.size() : 0.0},
          {"matches", std::move(matches)},
          {"timing_ms",
           {{"lines", t.lines}, {"shake", t.shake}, {"matching", t.matching}, {"map", t.map}, {"total", t.total}}}};
}

}  // namespace keystone
