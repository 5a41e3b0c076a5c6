// The occupancy grid on disparity maps made in code: a wall ahead of the camera.
#include <gtest/gtest.h>

#include <cmath>

#include "keystone/error.hpp"
#include "keystone/odometry.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

StereoCalibration camera() { return test_support::ideal_calibration(200, 80, 60, 0.5); }

// A 160 x 120 view of a wall 10.1 m ahead: every pixel above the horizon sees it at
// the same depth; below, a flat road 1.65 m down.
Image<GrayF> wall_and_road() {
  const StereoCalibration c = camera();
  Image<GrayF> disparity(160, 120, INFINITY);
  for (int v = 0; v < 120; ++v) {
    for (int u = 0; u < 160; ++u) {
      const double road_depth = v > c.cy ? 1.65 * c.fy / (v - c.cy) : INFINITY;
      const double depth = std::min(10.1, road_depth);
      disparity(u, v) = static_cast<float>(c.depth_to_disparity(depth));
    }
  }
  return disparity;
}

TEST(OccupancyGrid, AWallIsOccupiedAndTheRoadBeforeItFree) {
  OccupancyGrid grid;
  grid.add(wall_and_road(), camera(), Pose3::Identity());
  EXPECT_GT(grid.log_odds(0.1, 10.1), 0.5);   // the wall
  EXPECT_LT(grid.log_odds(0.1, 5.0), -0.1);    // the road before it
  EXPECT_EQ(grid.log_odds(0.1, 20.0), 0.0);    // behind the wall: never seen
  EXPECT_EQ(grid.log_odds(30.0, 5.0), 0.0);    // outside the view
  // Seen again from a camera moved 4 m forward: the wall stays where it is.
  Pose3 forward = Pose3::Identity();
  forward.translation() = Eigen::Vector3d(0, 0, 4);
  const double before = grid.log_odds(0.1, 14.1);
  grid.add(wall_and_road(), camera(), forward);
  EXPECT_GT(grid.log_odds(0.1, 14.1), before);
  const Image<Rgb8> image = grid.render({Pose3::Identity(), forward});
  EXPECT_GT(image.width(), 10);
  EXPECT_GT(image.height(), 14.0 / 0.2);
}

TEST(OccupancyGrid, RefusesBadParametersAndOversizedMaps) {
  OccupancyParams p;
  p.resolution_m = 0;
  EXPECT_THROW(OccupancyGrid{p}, InputError);
  p = {};
  p.min_obstacle_m = 3;
  EXPECT_THROW(OccupancyGrid{p}, InputError);
  p = {};
  p.max_cells = 10;
  OccupancyGrid grid(p);
  grid.add(wall_and_road(), camera(), Pose3::Identity());
  EXPECT_THROW(grid.render({}), InputError);
  EXPECT_EQ(OccupancyGrid{}.render({}).width(), 1);
}

}  // namespace
}  // namespace keystone
