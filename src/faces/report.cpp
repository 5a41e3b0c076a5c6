#include "keystone/report.hpp"

namespace keystone {

namespace {

nlohmann::json box_json(Rect r) { return {r.x, r.y, r.width, r.height}; }

}  // namespace

nlohmann::json face_distance_report(const FaceDistance& face) {
  const bool found = face.match.found;
  return {{"box", box_json(face.box)},
          {"patch", box_json(face.patch)},
          {"disparity", found ? nlohmann::json(face.match.disparity) : nlohmann::json()},
          {"dy", found ? nlohmann::json(face.match.dy) : nlohmann::json()},
          {"distance_m", number_or_null(face.distance_m)},
          {"confidence", face.match.confidence},
          {"zncc", face.match.score},
          {"second_zncc", face.match.second_score}};
}

}  // namespace keystone
