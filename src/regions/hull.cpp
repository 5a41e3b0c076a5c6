#include <algorithm>
#include <cmath>
#include <numbers>

#include "keystone/regions.hpp"

namespace keystone {

namespace {

// > 0 when a -> b -> c turns counter-clockwise on screen (y down), i.e. clockwise
// in the usual y-up convention; the sign convention only has to be consistent.
double turn(Point2 a, Point2 b, Point2 c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }

double squared_distance(Point2 a, Point2 b) { return (a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y); }

struct RayTable {
  std::array<double, kSignatureSize> cos{}, sin{};
  RayTable() {
    for (int k = 0; k < kSignatureSize; ++k) {
      const double a = 2.0 * std::numbers::pi * k / kSignatureSize;
      cos[static_cast<std::size_t>(k)] = std::cos(a);
      sin[static_cast<std::size_t>(k)] = std::sin(a);
    }
  }
};
const RayTable kRays;

}  // namespace

std::vector<Point2> graham_scan(std::vector<Point2> points) {
  std::sort(points.begin(), points.end(), [](Point2 a, Point2 b) { return a.y < b.y || (a.y == b.y && a.x < b.x); });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  // The pivot (top-most, then left-most) comes first; the rest are ordered by the
  // angle they make with it, nearer first on ties, so collinear points drop out below.
  const Point2 pivot = points.front();
  std::sort(points.begin() + 1, points.end(), [&](Point2 a, Point2 b) {
    const double t = turn(pivot, a, b);
    if (t != 0) return t < 0;
    return squared_distance(pivot, a) < squared_distance(pivot, b);
  });
  std::vector<Point2> hull;
  hull.reserve(points.size());
  for (const Point2& p : points) {
    while (hull.size() >= 2 && turn(hull[hull.size() - 2], hull.back(), p) >= 0) hull.pop_back();
    hull.push_back(p);
  }
  return hull;
}

Signature hull_signature(const std::vector<Point2>& hull, Point2 center) {
  Signature sig{};
  const std::size_t n = hull.size();
  if (n == 0) return sig;
  for (int k = 0; k < kSignatureSize; ++k) {
    const double dx = kRays.cos[static_cast<std::size_t>(k)], dy = kRays.sin[static_cast<std::size_t>(k)];
    // The ray center + t * (dx, dy) leaves a convex polygon through exactly one
    // edge (two at a vertex, at the same t); take the farthest hit for robustness.
    double best = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Point2 a = hull[i], b = hull[(i + 1) % n];
      const double ex = b.x - a.x, ey = b.y - a.y;
      const double denom = dx * ey - dy * ex;
      if (std::abs(denom) < 1e-12) continue;
      const double ax = a.x - center.x, ay = a.y - center.y;
      const double t = (ax * ey - ay * ex) / denom;
      const double u = (ax * dy - ay * dx) / denom;
      if (t > best && u >= -1e-9 && u <= 1 + 1e-9) best = t;
    }
    sig[static_cast<std::size_t>(k)] = static_cast<float>(best);
  }
  return sig;
}

void simplify_regions(Segmentation& segmentation) {
  std::vector<Point2> corners;
  for (Region& r : segmentation.regions) {
    // The outer corners of each row's end pixels: the hull of the region's area.
    corners.clear();
    for (const RowExtent& row : r.rows) {
      const double top = row.y - 0.5, bottom = row.y + 0.5, left = row.x0 - 0.5, right = row.x1 + 0.5;
      corners.insert(corners.end(), {{left, top}, {left, bottom}, {right, top}, {right, bottom}});
    }
    r.hull = graham_scan(corners);
    r.signature = hull_signature(r.hull, r.centroid);
  }
}

}  // namespace keystone
