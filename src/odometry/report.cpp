#include "keystone/report.hpp"

namespace keystone {

nlohmann::json odometry_frame_report(const OdometryFrame& frame) {
  nlohmann::json pose = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) pose.push_back(frame.pose.matrix()(r, c));
  }
  return {{"pose", std::move(pose)},
          {"features", frame.features},
          {"correspondences", frame.correspondences},
          {"inliers", frame.inliers},
          {"rms_px", frame.rms_px},
          {"bridged", frame.bridged},
          {"timing_ms",
           {{"stereo", frame.timing.stereo},
            {"tracking", frame.timing.tracking},
            {"motion", frame.timing.motion},
            {"total", frame.timing.total}}}};
}

}  // namespace keystone
