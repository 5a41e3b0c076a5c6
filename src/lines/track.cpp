#include <algorithm>
#include <cmath>

#include "keystone/error.hpp"
#include "keystone/integral.hpp"
#include "keystone/line_track.hpp"

namespace keystone {

void LineTrackParams::validate() const {
  lines.validate();
  require(max_distance_across > 0 && max_distance_along > 0, "line tracking: the motion limits must be positive");
  require(max_turn > 0 && max_turn < std::numbers::pi / 2, "line tracking: max_turn must be in (0, pi/2)");
  require(side_box >= 1 && side_offset >= 0 && max_side_difference > 0,
          "line tracking: side_box >= 1, side_offset >= 0 and max_side_difference > 0 are needed");
  require(min_length_ratio > 0 && min_length_ratio <= 1, "line tracking: min_length_ratio must be in (0, 1]");
}

LineTracker::LineTracker(const LineTrackParams& params) : params_(params) { params_.validate(); }

// The side boxes are summed on the extraction's own integral image where the
// tracker extracts the segments itself.
std::vector<TrackedSegment> LineTracker::track(ImageView<const Gray8> frame) {
  const std::vector<LineSegment> segments = extract_lines(frame, params_.lines, extraction_sums_).segments;
  require_frame_size(frame);
  return pair_with_previous(segments, extraction_sums_);
}

std::vector<TrackedSegment> LineTracker::track(ImageView<const Gray8> frame, const std::vector<LineSegment>& segments) {
  require_frame_size(frame);
  return pair_with_previous(segments, integral_sum(frame));
}

void LineTracker::require_frame_size(ImageView<const Gray8> frame) {
  if (!previous_.empty()) {
    require(frame.width() == width_ && frame.height() == height_, "line tracking: the frames differ in size");
  }
  width_ = frame.width(), height_ = frame.height();
}

std::vector<TrackedSegment> LineTracker::pair_with_previous(const std::vector<LineSegment>& segments,
                                                            const IntegralSum& sums) {
  const int half = params_.side_box / 2;
  // Mean of the box centred on (x, y), clamped to the image.
  const auto box_mean = [&](double x, double y) {
    const int cx = std::clamp(static_cast<int>(std::lround(x)), 0, width_ - 1);
    const int cy = std::clamp(static_cast<int>(std::lround(y)), 0, height_ - 1);
    const int x0 = std::max(0, cx - half), y0 = std::max(0, cy - half);
    const int x1 = std::min(width_, cx + half + 1), y1 = std::min(height_, cy + half + 1);
    const Rect r{x0, y0, x1 - x0, y1 - y0};
    return static_cast<float>(sums.box(r)) / static_cast<float>(r.width * r.height);
  };
  std::vector<Described> current;
  current.reserve(segments.size());
  for (const LineSegment& s : segments) {
    const double mx = 0.5 * (s.p1.x + s.p2.x), my = 0.5 * (s.p1.y + s.p2.y);
    // With y down, the right normal of direction (ux, uy) is (-uy, ux).
    const double nx = -std::sin(s.angle) * params_.side_offset, ny = std::cos(s.angle) * params_.side_offset;
    current.push_back({{s, -1, 1}, box_mean(mx - nx, my - ny), box_mean(mx + nx, my + ny), 0, 0});
  }

  // Every admissible pair with its cost: the distances across and along the
  // previous line from where the track's last motion predicts it, scaled to their
  // limits, plus the side differences scaled to theirs. Previous segments are
  // binned by predicted midpoint in cells as large as the reach.
  const double reach = std::hypot(params_.max_distance_across, params_.max_distance_along);
  const int columns = static_cast<int>(width_ / reach) + 1, rows = static_cast<int>(height_ / reach) + 1;
  const auto cell_of = [&](double x, double y) {
    return std::pair{std::clamp(static_cast<int>(x / reach), 0, columns - 1),
                     std::clamp(static_cast<int>(y / reach), 0, rows - 1)};
  };
  std::vector<std::vector<std::size_t>> cells(static_cast<std::size_t>(columns * rows));
  const auto predicted = [&](const Described& d) {
    const LineSegment& p = d.tracked.segment;
    return Point2{0.5 * (p.p1.x + p.p2.x) + d.vx, 0.5 * (p.p1.y + p.p2.y) + d.vy};
  };
  for (std::size_t j = 0; j < previous_.size(); ++j) {
    const Point2 c = predicted(previous_[j]);
    const auto [cx, cy] = cell_of(c.x, c.y);
    cells[static_cast<std::size_t>(cy * columns + cx)].push_back(j);
  }
  struct Pair {
    double cost;
    std::size_t now, before;
  };
  std::vector<Pair> pairs;
  const double cos_turn = std::cos(params_.max_turn);
  std::vector<std::size_t> nearby;
  for (std::size_t i = 0; i < current.size(); ++i) {
    const LineSegment& s = current[i].tracked.segment;
    const double mx = 0.5 * (s.p1.x + s.p2.x), my = 0.5 * (s.p1.y + s.p2.y);
    nearby.clear();
    const auto [cx, cy] = cell_of(mx, my);
    for (int y = std::max(0, cy - 1); y <= std::min(rows - 1, cy + 1); ++y) {
      for (int x = std::max(0, cx - 1); x <= std::min(columns - 1, cx + 1); ++x) {
        const std::vector<std::size_t>& cell = cells[static_cast<std::size_t>(y * columns + x)];
        nearby.insert(nearby.end(), cell.begin(), cell.end());
      }
    }
    for (const std::size_t j : nearby) {
      const LineSegment& p = previous_[j].tracked.segment;
      if (std::cos(s.angle - p.angle) < cos_turn) continue;
      if (std::min(s.length, p.length) < params_.min_length_ratio * std::max(s.length, p.length)) continue;
      const double ux = std::cos(p.angle), uy = std::sin(p.angle);
      const Point2 expected = predicted(previous_[j]);
      const double dx = mx - expected.x, dy = my - expected.y;
      const double across = std::abs(-dx * uy + dy * ux), along = std::abs(dx * ux + dy * uy);
      if (across > params_.max_distance_across || along > params_.max_distance_along) continue;
      const double da = std::abs(current[i].side_a - previous_[j].side_a);
      const double db = std::abs(current[i].side_b - previous_[j].side_b);
      if (da > params_.max_side_difference || db > params_.max_side_difference) continue;
      pairs.push_back({across / params_.max_distance_across + along / params_.max_distance_along +
                           (da + db) / params_.max_side_difference,
                       i, j});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.cost != b.cost ? a.cost < b.cost : (a.now != b.now ? a.now < b.now : a.before < b.before);
  });
  std::vector<bool> taken(previous_.size(), false);
  for (const Pair& p : pairs) {
    TrackedSegment& t = current[p.now].tracked;
    if (t.track >= 0 || taken[p.before]) continue;
    taken[p.before] = true;
    t.track = previous_[p.before].tracked.track;
    t.age = previous_[p.before].tracked.age + 1;
    const LineSegment& a = t.segment;
    const LineSegment& b = previous_[p.before].tracked.segment;
    current[p.now].vx = 0.5 * (a.p1.x + a.p2.x - b.p1.x - b.p2.x);
    current[p.now].vy = 0.5 * (a.p1.y + a.p2.y - b.p1.y - b.p2.y);
  }
  std::vector<TrackedSegment> out;
  out.reserve(current.size());
  for (Described& d : current) {
    if (d.tracked.track < 0) d.tracked.track = next_track_++;
    out.push_back(d.tracked);
  }
  previous_ = std::move(current);
  return out;
}

}  // namespace keystone
