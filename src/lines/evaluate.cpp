#include "keystone/line_evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "keystone/error.hpp"

namespace keystone {

namespace {

constexpr double kCell = 8.0;  // grid cell size, pixels

// A segment prepared for distance and direction tests.
struct Prepared {
  Point2 a;
  double dx = 0, dy = 0;  // p2 - p1
  double len2 = 0;        // squared length
  double ux = 1, uy = 0;  // unit direction p1 -> p2 ((1, 0) for a point)
};

Prepared prepare(const LineSegment& s) {
  Prepared p;
  p.a = s.p1;
  p.dx = s.p2.x - s.p1.x;
  p.dy = s.p2.y - s.p1.y;
  p.len2 = p.dx * p.dx + p.dy * p.dy;
  if (p.len2 > 0) {
    const double len = std::sqrt(p.len2);
    p.ux = p.dx / len;
    p.uy = p.dy / len;
  }
  return p;
}

// Squared distance from (x, y) to the closed segment.
double distance2(const Prepared& s, double x, double y) {
  const double rx = x - s.a.x, ry = y - s.a.y;
  double t = s.len2 > 0 ? (rx * s.dx + ry * s.dy) / s.len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const double ex = rx - t * s.dx, ey = ry - t * s.dy;
  return ex * ex + ey * ey;
}

// The right segments bucketed into square cells (compressed rows: the segments of
// cell c are index[start[c] .. start[c + 1])). Cell coordinates are clamped to the
// grid, in look-ups and in insertion alike, so points and segments just outside
// the image are still found.
class SegmentGrid {
 public:
  SegmentGrid(const std::vector<Prepared>& segments, int width, int height, double reach) {
    x0_ = -kCell;  // one cell of margin on every side
    y0_ = -kCell;
    nx_ = std::max(1, static_cast<int>(std::ceil((width + 2 * kCell) / kCell)));
    ny_ = std::max(1, static_cast<int>(std::ceil((height + 2 * kCell) / kCell)));
    const std::size_t cells = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
    start_.assign(cells + 1, 0);
    std::vector<int> last(cells, -1);
    // Every point within reach of a segment is within reach + kCell / 4 (in x and in
    // y) of one of its samples taken every kCell / 2 or less.
    const double r = reach + kCell / 4 + 1e-9;
    auto for_cells = [&](int j, const Prepared& s, auto&& visit) {
      const double len = std::sqrt(s.len2);
      const int m = static_cast<int>(std::ceil(len / (kCell / 2))) + 1;
      for (int k = 0; k < m; ++k) {
        const double t = m > 1 ? static_cast<double>(k) / (m - 1) : 0.0;
        const double x = s.a.x + t * s.dx, y = s.a.y + t * s.dy;
        const int cx0 = cell_x(x - r), cx1 = cell_x(x + r), cy0 = cell_y(y - r), cy1 = cell_y(y + r);
        for (int cy = cy0; cy <= cy1; ++cy) {
          for (int cx = cx0; cx <= cx1; ++cx) {
            const std::size_t c = static_cast<std::size_t>(cy) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(cx);
            if (last[c] == j) continue;
            last[c] = j;
            visit(c);
          }
        }
      }
    };
    for (std::size_t j = 0; j < segments.size(); ++j) {
      for_cells(static_cast<int>(j), segments[j], [&](std::size_t c) { ++start_[c + 1]; });
    }
    for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
    index_.resize(start_[cells]);
    std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
    std::fill(last.begin(), last.end(), -1);
    for (std::size_t j = 0; j < segments.size(); ++j) {
      for_cells(static_cast<int>(j), segments[j], [&](std::size_t c) { index_[fill[c]++] = static_cast<int>(j); });
    }
  }

  // The segments that may lie within reach of (x, y).
  std::pair<const int*, const int*> near(double x, double y) const {
    const std::size_t c =
        static_cast<std::size_t>(cell_y(y)) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(cell_x(x));
    return {index_.data() + start_[c], index_.data() + start_[c + 1]};
  }

 private:
  int cell_x(double x) const { return clamp_cell((x - x0_) / kCell, nx_); }
  int cell_y(double y) const { return clamp_cell((y - y0_) / kCell, ny_); }
  static int clamp_cell(double v, int n) {
    if (!(v > 0)) return 0;  // also NaN
    if (v >= n) return n - 1;
    return std::min(n - 1, static_cast<int>(v));
  }

  double x0_ = 0, y0_ = 0;
  int nx_ = 1, ny_ = 1;
  std::vector<std::size_t> start_;
  std::vector<int> index_;
};

}  // namespace

void LineRepeatabilityParams::validate() const {
  require(std::isfinite(max_distance) && max_distance >= 0, "line repeatability: max_distance must be >= 0");
  require(max_angle >= 0 && max_angle <= std::numbers::pi, "line repeatability: max_angle must be in [0, pi]");
}

LineRepeatability evaluate_line_repeatability(const std::vector<LineSegment>& left,
                                              const std::vector<LineSegment>& right,
                                              ImageView<const GrayF> left_disparity,
                                              const LineRepeatabilityParams& params) {
  params.validate();
  LineRepeatability result;
  result.segments = static_cast<int>(left.size());
  if (left.empty() || left_disparity.empty()) return result;

  std::vector<Prepared> targets;
  targets.reserve(right.size());
  for (const LineSegment& s : right) targets.push_back(prepare(s));
  const int width = left_disparity.width(), height = left_disparity.height();
  const SegmentGrid grid(targets, width, height, params.max_distance);

  const double min_cos = std::cos(params.max_angle) - 1e-12;
  const double max_d2 = params.max_distance * params.max_distance + 1e-12;
  std::vector<int> hits(targets.size(), 0);
  std::vector<int> touched;

  for (const LineSegment& segment : left) {
    const Prepared s = prepare(segment);
    const double len = std::sqrt(s.len2);
    const int n = std::max(1, static_cast<int>(std::ceil(len))) + 1;
    int known = 0, best = 0;
    for (int k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) / (n - 1);
      const double x = s.a.x + t * s.dx, y = s.a.y + t * s.dy;
      const double ix = std::round(x), iy = std::round(y);
      if (!(ix >= 0 && iy >= 0 && ix < width && iy < height)) continue;
      const double d = left_disparity.row(static_cast<int>(iy))[static_cast<int>(ix)];
      if (!std::isfinite(d)) continue;
      const double rx = x - d;
      if (!(rx >= -0.5 && rx <= width - 0.5)) continue;
      ++known;
      const auto [begin, end] = grid.near(rx, y);
      for (const int* it = begin; it != end; ++it) {
        const Prepared& r = targets[static_cast<std::size_t>(*it)];
        const double dot = s.ux * r.ux + s.uy * r.uy;
        if ((params.directed ? dot : std::abs(dot)) < min_cos) continue;
        if (distance2(r, rx, y) > max_d2) continue;
        int& h = hits[static_cast<std::size_t>(*it)];
        if (h == 0) touched.push_back(*it);
        best = std::max(best, ++h);
      }
    }
    for (const int j : touched) hits[static_cast<std::size_t>(j)] = 0;
    touched.clear();
    if (2 * known < n) continue;
    ++result.evaluated;
    if (2 * best >= known) ++result.repeated;
  }
  return result;
}

double line_repeatability(const std::vector<LineSegment>& left, const std::vector<LineSegment>& right,
                          ImageView<const GrayF> left_disparity, double max_distance, double max_angle,
                          bool directed) {
  return evaluate_line_repeatability(left, right, left_disparity, {max_distance, max_angle, directed}).fraction();
}

}  // namespace keystone
