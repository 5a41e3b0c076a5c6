#include <cstdlib>
#include <vector>

#include "keystone/error.hpp"
#include "keystone/regions.hpp"

namespace keystone {

void RegionGrowingParams::validate() const {
  require(!color_thresholds.empty(), "region growing: at least one colour threshold is needed");
  for (int t : color_thresholds) require(t >= 0 && t <= 255, "region growing: colour thresholds must be in 0..255");
  require(min_area >= 1, "region growing: min_area must be at least 1");
  require(max_area_fraction > 0 && max_area_fraction <= 1, "region growing: max_area_fraction must be in (0, 1]");
}

namespace {

struct Pixel {
  int x, y;
};

// Running state of the region being grown. Colour sums stay integers so the
// membership test |c * n - sum| <= t * n needs no division.
struct Grower {
  ImageView<const Rgb8> image;
  ImageView<const Gray8> barrier;
  Image<std::int32_t>& labels;
  int threshold;
  std::vector<Pixel> stack;
  std::vector<int> row_x0, row_x1;  // per image row, valid inside the current bounds

  long long sum[3] = {0, 0, 0};
  long long sum_x = 0, sum_y = 0;
  int count = 0;
  int x_min = 0, x_max = 0, y_min = 0, y_max = 0;

  bool accepts(Rgb8 c) const {
    const long long limit = static_cast<long long>(threshold) * count;
    return std::llabs(static_cast<long long>(c.r) * count - sum[0]) <= limit &&
           std::llabs(static_cast<long long>(c.g) * count - sum[1]) <= limit &&
           std::llabs(static_cast<long long>(c.b) * count - sum[2]) <= limit;
  }

  void add(int x, int y, std::int32_t label) {
    labels(x, y) = label;
    const Rgb8 c = image(x, y);
    sum[0] += c.r, sum[1] += c.g, sum[2] += c.b;
    sum_x += x, sum_y += y;
    ++count;
    if (y < y_min || y > y_max) {
      row_x0[static_cast<std::size_t>(y)] = x, row_x1[static_cast<std::size_t>(y)] = x;
      y_min = std::min(y_min, y), y_max = std::max(y_max, y);
    } else {
      row_x0[static_cast<std::size_t>(y)] = std::min(row_x0[static_cast<std::size_t>(y)], x);
      row_x1[static_cast<std::size_t>(y)] = std::max(row_x1[static_cast<std::size_t>(y)], x);
    }
    x_min = std::min(x_min, x), x_max = std::max(x_max, x);
    stack.push_back({x, y});
  }

  void try_add(int x, int y, std::int32_t label) {
    if (labels(x, y) == kUnvisited && barrier(x, y) == 0 && accepts(image(x, y))) add(x, y, label);
  }

  // Grows the region of the seed; pixels are labelled when pushed, so none is pushed twice.
  Region grow(int seed_x, int seed_y, std::int32_t label) {
    sum[0] = sum[1] = sum[2] = 0;
    sum_x = sum_y = 0;
    count = 0;
    x_min = x_max = seed_x;
    y_min = y_max = seed_y;
    row_x0[static_cast<std::size_t>(seed_y)] = row_x1[static_cast<std::size_t>(seed_y)] = seed_x;
    add(seed_x, seed_y, label);
    const int w = image.width(), h = image.height();
    while (!stack.empty()) {
      const Pixel p = stack.back();
      stack.pop_back();
      if (p.x > 0) try_add(p.x - 1, p.y, label);
      if (p.x + 1 < w) try_add(p.x + 1, p.y, label);
      if (p.y > 0) try_add(p.x, p.y - 1, label);
      if (p.y + 1 < h) try_add(p.x, p.y + 1, label);
    }
    Region r;
    r.area = count;
    r.centroid = {static_cast<double>(sum_x) / count, static_cast<double>(sum_y) / count};
    r.bounds = {x_min, y_min, x_max - x_min + 1, y_max - y_min + 1};
    for (int c = 0; c < 3; ++c) r.mean_color[static_cast<std::size_t>(c)] = static_cast<double>(sum[c]) / count;
    r.rows.reserve(static_cast<std::size_t>(y_max - y_min + 1));
    for (int y = y_min; y <= y_max; ++y) r.rows.push_back({y, row_x0[static_cast<std::size_t>(y)], row_x1[static_cast<std::size_t>(y)]});
    return r;
  }

  static constexpr std::int32_t kUnvisited = -2;
};

// Marks a dropped region's pixels as belonging to no region.
void erase_region(Image<std::int32_t>& labels, const Region& r, std::int32_t label) {
  for (const RowExtent& row : r.rows) {
    std::int32_t* line = labels.row(row.y);
    for (int x = row.x0; x <= row.x1; ++x) {
      if (line[x] == label) line[x] = -1;
    }
  }
}

}  // namespace

Segmentation grow_segmentation(ImageView<const Rgb8> image, ImageView<const Gray8> barrier, int color_threshold,
                               const RegionGrowingParams& params) {
  params.validate();
  require(image.width() == barrier.width() && image.height() == barrier.height(),
          "region growing: image and barrier map differ in size");
  const int w = image.width(), h = image.height();
  Segmentation seg;
  seg.color_threshold = color_threshold;
  seg.labels = Image<std::int32_t>(w, h, Grower::kUnvisited);
  Grower grower{image, barrier, seg.labels, color_threshold, {}, std::vector<int>(static_cast<std::size_t>(h)),
                std::vector<int>(static_cast<std::size_t>(h))};
  const double max_area = params.max_area_fraction * w * h;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (seg.labels(x, y) != Grower::kUnvisited) continue;
      if (barrier(x, y) != 0) {
        seg.labels(x, y) = -1;
        continue;
      }
      const auto label = static_cast<std::int32_t>(seg.regions.size());
      Region r = grower.grow(x, y, label);
      if (r.area < params.min_area || r.area > max_area) {
        erase_region(seg.labels, r, label);
      } else {
        seg.regions.push_back(std::move(r));
      }
    }
  }
  return seg;
}

std::vector<Segmentation> grow_segmentations(ImageView<const Rgb8> image, ImageView<const Gray8> barrier,
                                             const RegionGrowingParams& params) {
  params.validate();
  std::vector<Segmentation> out;
  out.reserve(params.color_thresholds.size());
  for (int t : params.color_thresholds) out.push_back(grow_segmentation(image, barrier, t, params));
  return out;
}

}  // namespace keystone
