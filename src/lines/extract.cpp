#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "keystone/error.hpp"
#include "keystone/integral.hpp"
#include "keystone/lines.hpp"
#include "keystone/timing.hpp"

namespace keystone {

void LineParams::validate() const {
  require(haar_scale >= 1 && haar_scale <= 16, "lines: haar_scale must be in 1..16");
  require(min_gradient > 0, "lines: min_gradient must be positive");
  require(angle_tolerance > 0 && angle_tolerance < std::numbers::pi / 2, "lines: angle_tolerance must be in (0, pi/2)");
  require(min_length >= 2, "lines: min_length must be at least 2");
  require(max_width > 0, "lines: max_width must be positive");
  require(merge_angle >= 0 && merge_angle < std::numbers::pi / 4, "lines: merge_angle must be in [0, pi/4)");
  require(merge_distance >= 0 && merge_gap >= 0, "lines: merge_distance and merge_gap must be non-negative");
}

namespace {

struct Gradients {
  Image<float> gx, gy, magnitude;  // gray levels: mean of one box minus mean of the other
};

// Stage 2: Haar features on the integral image. At scale s the horizontal feature
// is the box of s columns right of the pixel minus the box of s columns left of
// it, both 2s + 1 rows tall; the vertical one likewise. Pixels closer than s to
// the border get no gradient.
Gradients haar_gradients(const IntegralSum& sums, int s) {
  const int w = sums.width(), h = sums.height();
  Gradients g{Image<float>(w, h), Image<float>(w, h), Image<float>(w, h)};
  const float norm = 1.0f / static_cast<float>(s * (2 * s + 1));
  const Image<std::uint32_t>& t = sums.table();
  for (int y = s; y < h - s; ++y) {
    // Table rows bounding the boxes: above the window, the centre row, below it.
    const std::uint32_t* top = t.row(y - s);
    const std::uint32_t* centre_top = t.row(y);
    const std::uint32_t* centre_bottom = t.row(y + 1);
    const std::uint32_t* bottom = t.row(y + s + 1);
    float* gx = g.gx.row(y);
    float* gy = g.gy.row(y);
    float* m = g.magnitude.row(y);
    for (int x = s; x < w - s; ++x) {
      // Unsigned differences are exact modulo 2^32 and every box sum fits.
      const std::uint32_t right = bottom[x + s + 1] - bottom[x + 1] - top[x + s + 1] + top[x + 1];
      const std::uint32_t left = bottom[x] - bottom[x - s] - top[x] + top[x - s];
      const std::uint32_t below = bottom[x + s + 1] - bottom[x - s] - centre_bottom[x + s + 1] + centre_bottom[x - s];
      const std::uint32_t above = centre_top[x + s + 1] - centre_top[x - s] - top[x + s + 1] + top[x - s];
      const float dx = static_cast<float>(static_cast<std::int32_t>(right - left)) * norm;
      const float dy = static_cast<float>(static_cast<std::int32_t>(below - above)) * norm;
      gx[x] = dx;
      gy[x] = dy;
      m[x] = std::sqrt(dx * dx + dy * dy);
    }
  }
  return g;
}

// Stage 3: a pixel stays where its magnitude reaches min_gradient and peaks across
// the edge (the gradient direction quantised to 0, 45, 90 or 135 degrees; strict
// on one side so that a plateau two pixels wide keeps one).
Image<Gray8> thin(const Gradients& g, double min_gradient) {
  const int w = g.magnitude.width(), h = g.magnitude.height();
  Image<Gray8> ridge(w, h, 0);
  for (int y = 1; y + 1 < h; ++y) {
    for (int x = 1; x + 1 < w; ++x) {
      const float m = g.magnitude(x, y);
      if (m < min_gradient) continue;
      const float ax = std::abs(g.gx(x, y)), ay = std::abs(g.gy(x, y));
      int dx = 0, dy = 0;
      if (ay * 128 <= ax * 53) dx = 1;        // within 22.5 degrees of horizontal
      else if (ax * 128 <= ay * 53) dy = 1;   // within 22.5 degrees of vertical
      else if ((g.gx(x, y) > 0) == (g.gy(x, y) > 0)) dx = 1, dy = 1;
      else dx = 1, dy = -1;
      if (m >= g.magnitude(x + dx, y + dy) && m > g.magnitude(x - dx, y - dy)) ridge(x, y) = 255;
    }
  }
  return ridge;
}

struct Pixel {
  int x, y;
};

// A line-support region's fit: weighted centroid, principal direction and the
// spread of its pixels around the line.
struct Fit {
  LineSegment segment;
  double width = 0;
};

Fit fit_line(const std::vector<Pixel>& pixels, const Gradients& g) {
  double sw = 0, sx = 0, sy = 0, sgx = 0, sgy = 0;
  for (const Pixel& p : pixels) {
    const double m = g.magnitude(p.x, p.y);
    sw += m, sx += m * p.x, sy += m * p.y;
    sgx += g.gx(p.x, p.y), sgy += g.gy(p.x, p.y);
  }
  const double cx = sx / sw, cy = sy / sw;
  double cxx = 0, cxy = 0, cyy = 0;
  for (const Pixel& p : pixels) {
    const double m = g.magnitude(p.x, p.y), dx = p.x - cx, dy = p.y - cy;
    cxx += m * dx * dx, cxy += m * dx * dy, cyy += m * dy * dy;
  }
  // The principal axis of the weighted scatter is the line's direction.
  const double theta = 0.5 * std::atan2(2 * cxy, cxx - cyy);
  double ux = std::cos(theta), uy = std::sin(theta);
  // Orient it so that the brighter side (where the mean gradient points) is on the
  // right looking from p1 to p2; with y down the right normal of (ux, uy) is (-uy, ux).
  if (-uy * sgx + ux * sgy < 0) ux = -ux, uy = -uy;
  double t0 = 0, t1 = 0, spread = 0;
  bool first = true;
  for (const Pixel& p : pixels) {
    const double dx = p.x - cx, dy = p.y - cy;
    const double t = dx * ux + dy * uy, n = -dx * uy + dy * ux;
    spread += n * n;
    if (first || t < t0) t0 = t;
    if (first || t > t1) t1 = t;
    first = false;
  }
  Fit f;
  f.segment.p1 = {cx + t0 * ux, cy + t0 * uy};
  f.segment.p2 = {cx + t1 * ux, cy + t1 * uy};
  f.segment.angle = std::atan2(uy, ux);
  f.segment.length = t1 - t0;
  f.segment.strength = sw / static_cast<double>(pixels.size());
  f.segment.support = static_cast<int>(pixels.size());
  f.width = std::sqrt(spread / static_cast<double>(pixels.size()));
  return f;
}

// Stage 4: line-support regions grown from the strongest thinned pixels first, over
// 8-connected thinned pixels whose gradient orientation stays within the tolerance
// of the region's mean orientation. Orientations are compared as unit vectors
// (dot product against cos(tolerance)), which needs no trigonometry per pixel.
std::vector<LineSegment> segment(const Gradients& g, const Image<Gray8>& ridge, const LineParams& params) {
  const int w = ridge.width(), h = ridge.height();
  std::vector<Pixel> seeds;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (ridge(x, y) != 0) seeds.push_back({x, y});
    }
  }
  // Strongest first, by a counting sort on the magnitude in quarter levels; scan
  // order within a bin keeps the result independent of any sort's tie-breaking.
  float strongest = 0;
  for (const Pixel p : seeds) strongest = std::max(strongest, g.magnitude(p.x, p.y));
  const auto bin = [&](Pixel p) { return static_cast<std::size_t>((strongest - g.magnitude(p.x, p.y)) * 4); };
  std::vector<std::size_t> start(static_cast<std::size_t>(strongest * 4) + 2, 0);
  for (const Pixel p : seeds) ++start[bin(p) + 1];
  for (std::size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
  std::vector<Pixel> ordered(seeds.size());
  for (const Pixel p : seeds) ordered[start[bin(p)]++] = p;
  seeds.swap(ordered);
  const double min_cos = std::cos(params.angle_tolerance);
  // Unit gradient directions, computed once per thinned pixel.
  Image<float> ux(w, h, 0.0f), uy(w, h, 0.0f);
  for (const Pixel p : seeds) {
    const float m = g.magnitude(p.x, p.y);
    ux(p.x, p.y) = g.gx(p.x, p.y) / m;
    uy(p.x, p.y) = g.gy(p.x, p.y) / m;
  }
  Image<std::uint8_t> used(w, h, 0);
  std::vector<LineSegment> out;
  std::vector<Pixel> region, stack;
  for (const Pixel seed : seeds) {
    if (used(seed.x, seed.y) != 0) continue;
    region.clear();
    used(seed.x, seed.y) = 1;
    stack.push_back(seed);
    Point2 sum{0, 0};
    while (!stack.empty()) {
      const Pixel p = stack.back();
      stack.pop_back();
      region.push_back(p);
      sum.x += ux(p.x, p.y), sum.y += uy(p.x, p.y);
      // Compared against the mean direction times its length: no division per pixel.
      const double limit = min_cos * std::sqrt(sum.x * sum.x + sum.y * sum.y);
      // Thinned pixels keep a one-pixel margin (see thin()), so neighbours are inside.
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = p.x + dx, y = p.y + dy;
          if (ridge(x, y) == 0 || used(x, y) != 0) continue;
          if (ux(x, y) * sum.x + uy(x, y) * sum.y < limit) continue;
          used(x, y) = 1;
          stack.push_back({x, y});
        }
      }
    }
    if (static_cast<double>(region.size()) < params.min_length * 0.5) continue;
    const Fit f = fit_line(region, g);
    if (f.width <= params.max_width && f.segment.length >= params.min_length) out.push_back(f.segment);
  }
  return out;
}

// Stage 5: merges collinear segments of the same polarity that overlap or nearly
// touch, until none is left to merge. The longer of two keeps its line and grows
// to span both. Only segments whose directions lie within merge_angle can merge,
// so each pass compares neighbours in a list sorted by direction.
std::vector<LineSegment> clean_up(std::vector<LineSegment> segments, const LineParams& params) {
  struct Oriented {
    LineSegment s;
    double ux, uy;  // unit direction
    bool alive;
    double distance(Point2 p) const { return std::abs(-(p.x - s.p1.x) * uy + (p.y - s.p1.y) * ux); }
    double along(Point2 p) const { return (p.x - s.p1.x) * ux + (p.y - s.p1.y) * uy; }
  };
  std::vector<Oriented> lines;
  for (const LineSegment& s : segments) lines.push_back({s, std::cos(s.angle), std::sin(s.angle), true});
  // Absorbs b into a when they are collinear, close and overlapping or nearly touching.
  auto absorb = [&](Oriented& a, const Oriented& b) {
    const double d = params.merge_distance;
    if (a.distance(b.s.p1) > d || a.distance(b.s.p2) > d || b.distance(a.s.p1) > d || b.distance(a.s.p2) > d) {
      return false;
    }
    const double b0 = a.along(b.s.p1), b1 = a.along(b.s.p2);
    const double gap = std::max(std::min(b0, b1) - a.s.length, -std::max(b0, b1));
    if (gap > params.merge_gap) return false;
    const double t0 = std::min({0.0, b0, b1}), t1 = std::max({a.s.length, b0, b1});
    const Point2 origin = a.s.p1;
    a.s.strength = (a.s.strength * a.s.support + b.s.strength * b.s.support) / (a.s.support + b.s.support);
    a.s.support += b.s.support;
    a.s.p1 = {origin.x + t0 * a.ux, origin.y + t0 * a.uy};
    a.s.p2 = {origin.x + t1 * a.ux, origin.y + t1 * a.uy};
    a.s.length = t1 - t0;
    return true;
  };
  bool merged = true;
  while (merged) {
    merged = false;
    std::erase_if(lines, [](const Oriented& l) { return !l.alive; });
    std::sort(lines.begin(), lines.end(), [](const Oriented& a, const Oriented& b) { return a.s.angle < b.s.angle; });
    const std::size_t n = lines.size();
    for (std::size_t i = 0; i < n; ++i) {
      // The following segments, wrapping past +pi, while their direction is close.
      for (std::size_t step = 1; step < n; ++step) {
        const std::size_t j = (i + step) % n;
        const double turn = lines[j].s.angle - lines[i].s.angle + (j < i ? 2 * std::numbers::pi : 0.0);
        if (turn > params.merge_angle) break;
        Oriented& a = lines[i].s.length >= lines[j].s.length ? lines[i] : lines[j];
        Oriented& b = &a == &lines[i] ? lines[j] : lines[i];
        if (!a.alive || !b.alive || !absorb(a, b)) continue;
        b.alive = false;
        merged = true;
      }
    }
  }
  segments.clear();
  for (const Oriented& l : lines) segments.push_back(l.s);
  return segments;
}

}  // namespace

LineExtraction extract_lines(ImageView<const Gray8> image, const LineParams& params) {
  params.validate();
  require(image.width() >= 2 * params.haar_scale + 3 && image.height() >= 2 * params.haar_scale + 3,
          "lines: image too small for the Haar scale");
  LineExtraction result;
  Stopwatch total, stage;
  const IntegralSum sums = integral_sum(image);
  result.timing.integral = stage.lap_ms();
  const Gradients g = haar_gradients(sums, params.haar_scale);
  result.timing.gradients = stage.lap_ms();
  const Image<Gray8> ridge = thin(g, params.min_gradient);
  result.timing.thinning = stage.lap_ms();
  std::vector<LineSegment> segments = segment(g, ridge, params);
  result.timing.segmentation = stage.lap_ms();
  result.segments = clean_up(std::move(segments), params);
  result.timing.cleanup = stage.lap_ms();
  result.timing.total = total.lap_ms();
  return result;
}

}  // namespace keystone
