// The JSON documents the commands write. Field names are an interface: scripts
// outside the project rely on them.
#pragma once

#include <nlohmann/json.hpp>

#include "keystone/lines.hpp"
#include "keystone/regions.hpp"

namespace keystone {

// {"width","height","left_regions","right_regions","segmentation","matches":[{"left":
// {"centroid","area","hull"},"right":{...},"disparity","dy","score"}],"timing_ms":{...}}
nlohmann::json regions_report(const RegionStereoResult& result);

// {"width","height","segments":[[x1,y1,x2,y2],...],"strength":[...],"timing_ms":{...,"total"}}
nlohmann::json lines_report(const LineExtraction& lines, int width, int height);

}  // namespace keystone
