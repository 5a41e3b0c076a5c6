// KITTI odometry pose text (eval-odometry --estimate): 12 numbers a line.
#include "fuzz_support.hpp"
#include "keystone/odometry.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return keystone::fuzz::parse_or_refuse([&] {
    const keystone::Trajectory poses = keystone::parse_kitti_pose_text(keystone::fuzz::as_text(data, size), "fuzz");
    for (const keystone::Pose3& pose : poses) keystone::fuzz::check(pose.matrix().allFinite());
  });
}
