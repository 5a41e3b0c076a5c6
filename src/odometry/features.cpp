// Triangulated stereo line segments and their association over time by track id.
#include <cmath>
#include <unordered_map>

#include "keystone/error.hpp"
#include "keystone/odometry.hpp"

namespace keystone {

namespace {

// The infinite line through p and q as a x + b y + c = 0 with a unit normal (a, b).
Eigen::Vector3d line_through(Point2 p, Point2 q) {
  const Eigen::Vector2d normal = Eigen::Vector2d(q.y - p.y, p.x - q.x).normalized();
  return {normal.x(), normal.y(), -(normal.x() * p.x + normal.y() * p.y)};
}

Eigen::Vector3d triangulate(Point2 left, double depth, const StereoCalibration& c) {
  return {(left.x - c.cx) * depth / c.fx, (left.y - c.cy) * depth / c.fy, depth};
}

}  // namespace

std::vector<LineFeature> triangulate_line_features(const LineStereoResult& result,
                                                   const std::vector<TrackedSegment>& tracks,
                                                   const StereoCalibration& calibration, const OdometryParams& params) {
  require(tracks.size() == result.left.size(), "odometry: the tracks do not belong to the stereo result's segments");
  std::vector<LineFeature> features;
  features.reserve(result.matches.size());
  const auto depth_usable = [&](double z) { return std::isfinite(z) && z >= params.min_depth_m && z <= params.max_depth_m; };
  for (const LineMatch& m : result.matches) {
    const double top_depth = calibration.disparity_to_depth(m.disparity_top);
    const double bottom_depth = calibration.disparity_to_depth(m.disparity_bottom);
    if (!depth_usable(top_depth) || !depth_usable(bottom_depth)) continue;
    if (std::hypot(m.left_bottom.x - m.left_top.x, m.left_bottom.y - m.left_top.y) < params.min_segment_length) continue;
    const LineSegment& left = result.left[static_cast<std::size_t>(m.left)];
    const LineSegment& right = result.right[static_cast<std::size_t>(m.right)];
    // The right line in left-view rows: right y + (left y - right y).
    const auto in_left_rows = [&](Point2 p) { return Point2{p.x, p.y + result.offset.at(p.x)}; };
    features.push_back({tracks[static_cast<std::size_t>(m.left)].track,
                        triangulate(m.left_top, top_depth, calibration),
                        triangulate(m.left_bottom, bottom_depth, calibration), line_through(left.p1, left.p2),
                        line_through(in_left_rows(right.p1), in_left_rows(right.p2))});
  }
  return features;
}

std::vector<LineCorrespondence> associate_line_features(const std::vector<LineFeature>& previous,
                                                        const std::vector<LineFeature>& current) {
  std::unordered_map<int, const LineFeature*> by_track;
  for (const LineFeature& f : previous) by_track.emplace(f.track, &f);
  std::vector<LineCorrespondence> pairs;
  for (const LineFeature& f : current) {
    const auto found = by_track.find(f.track);
    if (found != by_track.end()) pairs.push_back({*found->second, f});
  }
  return pairs;
}

}  // namespace keystone
