// The JSON documents the commands write. Field names are an interface: scripts
// outside the project rely on them.
#pragma once

#include <cmath>
#include <nlohmann/json.hpp>

#include "keystone/face_distance.hpp"
#include "keystone/line_stereo.hpp"
#include "keystone/lines.hpp"
#include "keystone/odometry.hpp"
#include "keystone/regions.hpp"

namespace keystone {

// {"width","height","left_regions","right_regions","segmentation","matches":[{"left":
// {"centroid","area","hull"},"right":{...},"disparity","dy","score"}],"timing_ms":{...}}
nlohmann::json regions_report(const RegionStereoResult& result);

// {"width","height","segments":[[x1,y1,x2,y2],...],"strength":[...],"timing_ms":{...,"total"}}
nlohmann::json lines_report(const LineExtraction& lines, int width, int height);

// {"width","height","method":"lines","dy","dy_slope","left_segments","right_segments","density",
//  "matches":[{"left":[x1,y1,x2,y2],"right":[x1,y1,x2,y2],"disparity":[d1,d2],"votes",
//  "cost","confidence"}],"timing_ms":{"lines","shake","matching","map","total"}}
// Each match gives the matched parts of both segments, top end first, and the
// disparity at those two ends (linear in between); dy is the vertical offset
// (left y - right y) at the image centre and dy_slope its change per px across;
// density is the share of pixels that got a disparity.
nlohmann::json line_stereo_report(const LineStereoResult& result);

// A number, or null when it is not finite (JSON has no infinity).
inline nlohmann::json number_or_null(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }

// {"box":[x,y,w,h],"patch":[x,y,w,h],"disparity","dy","distance_m","confidence",
//  "zncc","second_zncc"}; disparity, dy and distance_m are null when unmeasured.
nlohmann::json face_distance_report(const FaceDistance& face);

// {"pose":[12 numbers, camera-to-world 3x4 row-major],"features","correspondences",
//  "inliers","rms_px","bridged","timing_ms":{"stereo","tracking","motion","total"}}
nlohmann::json odometry_frame_report(const OdometryFrame& frame);

}  // namespace keystone
