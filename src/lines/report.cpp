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

}  // namespace keystone
