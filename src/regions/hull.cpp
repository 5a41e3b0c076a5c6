#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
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

// The scan of Graham's algorithm over points sorted by angle around the first one
// (the pivot): a point that makes no counter-clockwise turn with the two before it
// is dropped. Shared by graham_scan() and the integer corner hull below.
template <typename P>
void scan_sorted(const std::vector<P>& sorted, std::vector<P>& hull) {
  hull.clear();
  for (const P& p : sorted) {
    while (hull.size() >= 2 && turn(hull[hull.size() - 2], hull.back(), p) >= 0) hull.pop_back();
    hull.push_back(p);
  }
}

// A pixel corner as its offset from the region's pivot corner. Corners sit on one
// half-integer lattice, so the offsets are integers and every turn and distance of
// the scan is exact: the same signs the double arithmetic of graham_scan() gives,
// since it is exact on these values too, at integer cost.
struct CornerOffset {
  std::int32_t x, y;
};

std::int64_t turn(CornerOffset a, CornerOffset b, CornerOffset c) {
  return std::int64_t{b.x - a.x} * (c.y - a.y) - std::int64_t{b.y - a.y} * (c.x - a.x);
}

// The angular order of graham_scan() around the pivot at offset (0, 0): a
// counter-clockwise turn first, the nearer point on ties.
struct AngularOrder {
  bool operator()(CornerOffset a, CornerOffset b) const {
    const std::int64_t t = std::int64_t{a.x} * b.y - std::int64_t{a.y} * b.x;
    if (t != 0) return t < 0;
    return std::int64_t{a.x} * a.x + std::int64_t{a.y} * a.y < std::int64_t{b.x} * b.x + std::int64_t{b.y} * b.y;
  }
};

// Graham's scan over the corner candidates of a region (see collect()), reusing
// its buffers from region to region.
class CornerHull {
 public:
  // The hull of the region's pixels, exactly as graham_scan() returns it for the
  // corners of every row: both are its strictly convex vertices, counter-clockwise
  // from the pivot, and collect() drops only points that are none.
  void build(const std::vector<RowExtent>& rows, std::vector<Point2>& hull) {
    collect(rows);
    // The points are distinct and within half a turn of the pivot, so the order is
    // total and any sort gives the one graham_scan() sorts into.
    // collect() lists them along the region's outline, counter-clockwise, which
    // is the angular order wherever the outline is convex: an insertion sort has
    // little left to do. A deeply concave outline could make it quadratic, so past
    // a few moves per point the rest is left to std::sort.
    const std::size_t budget = 4 * points_.size();
    std::size_t moves = 0;
    for (auto i = points_.begin() + 2; i < points_.end(); ++i) {
      const CornerOffset p = *i;
      auto j = i;
      for (; j - 1 > points_.begin() && AngularOrder{}(p, *(j - 1)); --j) *j = *(j - 1);
      *j = p;
      moves += static_cast<std::size_t>(i - j);
      if (moves > budget) {
        std::sort(points_.begin() + 1, points_.end(), AngularOrder{});
        break;
      }
    }
    scan_sorted(points_, scan_);
    // The pivot sits on half-integers and the offsets are small integers: the
    // corners come back exactly.
    const Point2 pivot{rows.front().x0 - 0.5, rows.front().y - 0.5};
    hull.resize(scan_.size());
    for (std::size_t i = 0; i < scan_.size(); ++i) {
      hull[i] = {pivot.x + static_cast<double>(scan_[i].x), pivot.y + static_cast<double>(scan_[i].y)};
    }
  }

 private:
  // The hull of the region's area is the hull of the outer corners of each row's
  // end pixels. Where two rows meet, only the outermost corner on each side of the
  // shared line can be a hull vertex: two candidates per line, not four. Line i
  // lies i pixels below the top-most line, whose left corner is the pivot
  // (top-most, then left-most) and no candidate.
  //
  // Of the left corners, one that some corner above and some corner below match or
  // pass on the left lies in the triangle of those two and its line's right
  // corner, so it is no vertex: only corners strictly left of all above or of all
  // below remain. Likewise on the right.
  void collect(const std::vector<RowExtent>& rows) {
    const std::size_t lines = rows.size() + 1;
    const int origin = rows.front().x0;
    left_.resize(lines), right_.resize(lines), bound_.resize(lines);
    for (std::size_t i = 0; i < lines; ++i) {
      const RowExtent& above = rows[i == 0 ? 0 : i - 1];
      const RowExtent& below = rows[i == rows.size() ? i - 1 : i];
      left_[i] = std::min(above.x0, below.x0) - origin;
      right_[i] = std::max(above.x1, below.x1) + 1 - origin;
    }
    // Every candidate is written, and kept by advancing past it: no branch to
    // mispredict on which survive.
    points_.resize(2 * lines);
    CornerOffset* const out = points_.data();
    out[0] = {0, 0};  // the pivot
    std::size_t kept = 1;
    // Left side top to bottom, then right side bottom to top.
    int beyond = std::numeric_limits<int>::max();
    for (std::size_t i = lines; i-- > 1;) bound_[i] = beyond, beyond = std::min(beyond, left_[i]);
    beyond = left_[0];
    for (std::size_t i = 1; i < lines; ++i) {
      out[kept] = {left_[i], static_cast<std::int32_t>(i)};
      // Branch-free on purpose: bitwise or of the two tests as integers (clang warns on bools).
      kept += static_cast<std::size_t>(int{left_[i] < beyond} | int{left_[i] < bound_[i]});
      beyond = std::min(beyond, left_[i]);
    }
    beyond = std::numeric_limits<int>::min();
    for (std::size_t i = 0; i < lines; ++i) bound_[i] = beyond, beyond = std::max(beyond, right_[i]);
    beyond = std::numeric_limits<int>::min();
    for (std::size_t i = lines; i-- > 0;) {
      out[kept] = {right_[i], static_cast<std::int32_t>(i)};
      kept += static_cast<std::size_t>(int{right_[i] > beyond} | int{right_[i] > bound_[i]});
      beyond = std::max(beyond, right_[i]);
    }
    points_.resize(kept);
  }

  std::vector<std::int32_t> left_, right_;  // corner offsets per line
  std::vector<std::int32_t> bound_;         // the extreme offset on the far side of each line
  std::vector<CornerOffset> points_;        // the pivot, then the candidates
  std::vector<CornerOffset> scan_;          // the scan's stack
};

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
  scan_sorted(points, hull);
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
  auto prev = [n](std::size_t i) { return i == 0 ? n - 1 : i - 1; };  // no division in the walk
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
  CornerHull corner_hull;
  for (Region& r : segmentation.regions) {
    corner_hull.build(r.rows, r.hull);
    r.signature = hull_signature(r.hull, r.centroid);
  }
}

}  // namespace keystone
