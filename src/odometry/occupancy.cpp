// A log-odds occupancy grid of the ground plane from stereo depth and camera poses.
#include <algorithm>
#include <cmath>
#include <limits>

#include "keystone/draw.hpp"
#include "keystone/error.hpp"
#include "keystone/odometry.hpp"

namespace keystone {

namespace {

// Cells saturate here, so a cell seen often can still change its mind.
constexpr float kMaxLogOdds = 4.0f;

}  // namespace

void OccupancyParams::validate() const {
  require(resolution_m >= 0.01 && std::isfinite(resolution_m), "map: resolution must be at least 0.01 m");
  require(std::isfinite(camera_height_m), "map: camera height must be finite");
  require(min_obstacle_m < max_obstacle_m && std::isfinite(min_obstacle_m) && std::isfinite(max_obstacle_m),
          "map: need min obstacle height < max obstacle height");
  require(max_range_m > 0 && std::isfinite(max_range_m), "map: max range must be > 0 m");
  require(pixel_step >= 1, "map: pixel step must be >= 1");
  require(hit_log_odds > 0 && miss_log_odds < 0, "map: hits must add and misses subtract log-odds");
  require(max_cells >= 1, "map: max cells must be >= 1");
}

OccupancyGrid::OccupancyGrid(const OccupancyParams& params) : params_(params) { params_.validate(); }

OccupancyGrid::Cell OccupancyGrid::cell_of(double x_m, double z_m) const {
  return {static_cast<int>(std::floor(x_m / params_.resolution_m)),
          static_cast<int>(std::floor(z_m / params_.resolution_m))};
}

std::int64_t OccupancyGrid::key(Cell c) {
  return (static_cast<std::int64_t>(c.ix) << 32) ^ static_cast<std::uint32_t>(c.iz);
}

double OccupancyGrid::log_odds(double x_m, double z_m) const {
  const auto found = cells_.find(key(cell_of(x_m, z_m)));
  return found == cells_.end() ? 0.0 : found->second;
}

void OccupancyGrid::add(ImageView<const GrayF> disparity, const StereoCalibration& calibration, const Pose3& pose) {
  // Each cell changes once per frame, hit over free: dense parts of the image
  // would otherwise outvote the rest.
  std::unordered_map<std::int64_t, bool> seen;  // key -> hit
  const Eigen::Vector3d camera = pose.translation();
  const auto mark_free = [&](Cell c) { seen.emplace(key(c), false); };
  for (int v = 0; v < disparity.height(); v += params_.pixel_step) {
    for (int u = 0; u < disparity.width(); u += params_.pixel_step) {
      const double depth = calibration.disparity_to_depth(disparity(u, v));
      if (!std::isfinite(depth) || depth <= 0 || depth > params_.max_range_m) continue;
      const Eigen::Vector3d local((u - calibration.cx) * depth / calibration.fx,
                                  (v - calibration.cy) * depth / calibration.fy, depth);
      const Eigen::Vector3d world = pose * local;
      const double height = params_.camera_height_m - world.y();  // y points down
      if (height > params_.max_obstacle_m) continue;
      const Cell end = cell_of(world.x(), world.z());
      if (height < params_.min_obstacle_m) {
        mark_free(end);
        continue;
      }
      // The ray from the camera to the obstacle crossed free cells.
      const double run = std::hypot(world.x() - camera.x(), world.z() - camera.z());
      const int steps = static_cast<int>(std::ceil(2 * run / params_.resolution_m));
      for (int s = 0; s < steps; ++s) {
        const double f = static_cast<double>(s) / steps;
        const Cell c = cell_of(camera.x() + f * (world.x() - camera.x()), camera.z() + f * (world.z() - camera.z()));
        if (c.ix != end.ix || c.iz != end.iz) mark_free(c);
      }
      seen[key(end)] = true;
    }
  }
  for (const auto& [k, hit] : seen) {
    float& cell = cells_[k];
    cell = std::clamp(cell + static_cast<float>(hit ? params_.hit_log_odds : params_.miss_log_odds), -kMaxLogOdds,
                      kMaxLogOdds);
  }
}

Image<Rgb8> OccupancyGrid::render(const Trajectory& path) const {
  int min_ix = std::numeric_limits<int>::max(), max_ix = std::numeric_limits<int>::min();
  int min_iz = min_ix, max_iz = max_ix;
  const auto include = [&](int ix, int iz) {
    min_ix = std::min(min_ix, ix), max_ix = std::max(max_ix, ix);
    min_iz = std::min(min_iz, iz), max_iz = std::max(max_iz, iz);
  };
  for (const auto& [k, value] : cells_) include(static_cast<int>(k >> 32), static_cast<std::int32_t>(k & 0xffffffff));
  for (const Pose3& p : path) {
    const Cell c = cell_of(p.translation().x(), p.translation().z());
    include(c.ix, c.iz);
  }
  if (min_ix > max_ix) return Image<Rgb8>(1, 1, Rgb8{128, 128, 128});
  const std::int64_t width = std::int64_t{max_ix} - min_ix + 1, height = std::int64_t{max_iz} - min_iz + 1;
  require(width <= params_.max_cells && height <= params_.max_cells,
          "map: " + std::to_string(width) + " x " + std::to_string(height) + " cells exceed the limit of " +
              std::to_string(params_.max_cells) + " a side (choose a coarser resolution)");
  Image<Rgb8> image(static_cast<int>(width), static_cast<int>(height), Rgb8{128, 128, 128});
  for (const auto& [k, value] : cells_) {
    const int x = static_cast<int>(k >> 32) - min_ix;
    const int y = max_iz - static_cast<std::int32_t>(k & 0xffffffff);
    const double occupied = 1 / (1 + std::exp(-static_cast<double>(value)));
    const auto gray = static_cast<std::uint8_t>(std::lround(255 * (1 - occupied)));
    image(x, y) = Rgb8{gray, gray, gray};
  }
  // The path, through the cell centres.
  const auto pixel = [&](const Pose3& p) {
    return Eigen::Vector2d(p.translation().x() / params_.resolution_m - 0.5 - min_ix,
                           max_iz - (p.translation().z() / params_.resolution_m - 0.5));
  };
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector2d a = pixel(path[i - 1]), b = pixel(path[i]);
    draw_line(image, a.x(), a.y(), b.x(), b.y(), Rgb8{220, 30, 30});
  }
  return image;
}

}  // namespace keystone
