// The JSON documents the commands write. Field names are an interface: scripts
// outside the project rely on them.
#pragma once

#include <nlohmann/json.hpp>

#include "keystone/regions.hpp"

namespace keystone {

// {"width","height","left_regions","right_regions","segmentation","matches":[{"left":
// {"centroid","area","hull"},"right":{...},"disparity","dy","score"}],"timing_ms":{...}}
nlohmann::json regions_report(const RegionStereoResult& result);

}  // namespace keystone
