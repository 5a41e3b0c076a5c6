#include <algorithm>
#include <cmath>
#include <numbers>

#include "keystone/regions.hpp"

namespace keystone {

namespace {

// < 0 when a -> b -> c turns counter-clockwise on screen (y down); the scan keeps
// only such turns.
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
  if (points.empty()) return points;
  // The pivot (top-most, then left-most) comes first; the rest are ordered by the
  // angle they make with it, nearer first on ties, so that collinear points and
  // duplicates make no left turn and drop out of the scan below.
  std::iter_swap(points.begin(), std::min_element(points.begin(), points.end(), [](Point2 a, Point2 b) {
                   return a.y < b.y || (a.y == b.y && a.x < b.x);
                 }));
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
  // Duplicates of the pivot survive as a second point when nothing else does.
  if (hull.size() == 2 && hull[0] == hull[1]) hull.pop_back();
  return hull;
}

Signature hull_signature(const std::vector<Point2>& hull, Point2 center) {
  Signature sig{};
  const std::size_t n = hull.size();
  if (n < 3) return sig;
  // Rays turn with k towards +y, the hull runs the other way round, so the walk
  // takes the hull backwards. Each ray is tested against the edge ending at
  // vertex `next`; when the ray has passed that vertex the walk moves one edge on.
  // With the centre inside, every ray is met once in O(72 + n), without angles.
  auto rel = [&](std::size_t i) { return Point2{hull[i].x - center.x, hull[i].y - center.y}; };
  auto cross = [](double ax, double ay, double bx, double by) { return ax * by - ay * bx; };
  auto prev = [n](std::size_t i) { return (i + n - 1) % n; };
  // The starting edge holds the ray at 0 degrees (direction +x): its start is at or
  // before the ray and its end after it.
  std::size_t start = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Point2 a = rel(i), b = rel(prev(i));
    if (cross(a.x, a.y, 1, 0) >= 0 && cross(1, 0, b.x, b.y) > 0 && !(a.x < 0 && b.x < 0)) {
      start = i;
      break;
    }
  }
  std::size_t from = start, next = prev(start);
  std::size_t steps = 0;
  for (int k = 0; k < kSignatureSize; ++k) {
    const double dx = kRays.cos[static_cast<std::size_t>(k)], dy = kRays.sin[static_cast<std::size_t>(k)];
    for (Point2 b = rel(next); cross(dx, dy, b.x, b.y) <= 0 && steps < n; b = rel(next)) {
      from = next, next = prev(next), ++steps;
    }
    const Point2 a = rel(from), b = rel(next);
    const double ex = b.x - a.x, ey = b.y - a.y;
    const double denom = dx * ey - dy * ex;
    // The ray meets the edge's supporting line at distance t; denom is never 0 for
    // an interior centre, but a guard keeps degenerate input finite.
    const double t = std::abs(denom) > 1e-12 ? (a.x * ey - a.y * ex) / denom : std::hypot(a.x, a.y);
    sig[static_cast<std::size_t>(k)] = static_cast<float>(std::max(t, 0.0));
  }
  return sig;
}

void simplify_regions(Segmentation& segmentation) {
  std::vector<Point2> corners;
  for (Region& r : segmentation.regions) {
    // The hull of the region's area is the hull of the outer corners of each row's
    // end pixels. Where two rows meet, only the outermost corner on each side of
    // the shared line can be a hull vertex: two candidates per line, not four.
    corners.clear();
    const std::vector<RowExtent>& rows = r.rows;
    for (std::size_t i = 0; i <= rows.size(); ++i) {
      const RowExtent& above = rows[i == 0 ? 0 : i - 1];
      const RowExtent& below = rows[i == rows.size() ? i - 1 : i];
      const double y = (i == rows.size() ? above.y : below.y) - 0.5 + (i == rows.size() ? 1.0 : 0.0);
      corners.push_back({std::min(above.x0, below.x0) - 0.5, y});
      corners.push_back({std::max(above.x1, below.x1) + 0.5, y});
    }
    r.hull = graham_scan(corners);
    r.signature = hull_signature(r.hull, r.centroid);
  }
}

}  // namespace keystone
