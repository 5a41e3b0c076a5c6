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

constexpr std::int32_t kUnvisited = -2;
constexpr std::int32_t kNoRegion = -1;

// Region growing over a label buffer with a one-pixel frame of kNoRegion around the
// image, and barrier pixels marked kNoRegion up front: a neighbour needs no bounds
// check and no barrier look-up, only its label. Pixels are addressed by their
// index in the framed buffer.
class Grower {
 public:
  // Prepares the framed buffers once per image; start() then begins each segmentation.
  Grower(ImageView<const Rgb8> image, ImageView<const Gray8> barrier)
      : stride_(image.width() + 2), height_(image.height()),
        initial_(static_cast<std::size_t>(stride_) * static_cast<std::size_t>(image.height() + 2), kNoRegion),
        colors_(initial_.size()), row_x0_(static_cast<std::size_t>(image.height())),
        row_x1_(static_cast<std::size_t>(image.height())) {
    for (int y = 0; y < image.height(); ++y) {
      const Gray8* b = barrier.row(y);
      const Rgb8* c = image.row(y);
      const std::size_t base = index(0, y);
      for (int x = 0; x < image.width(); ++x) {
        initial_[base + static_cast<std::size_t>(x)] = b[x] != 0 ? kNoRegion : kUnvisited;
        colors_[base + static_cast<std::size_t>(x)] = c[x];
      }
    }
  }

  void start(int threshold) {
    threshold_ = threshold;
    labels_ = initial_;
  }

  std::size_t index(int x, int y) const {
    return static_cast<std::size_t>(y + 1) * static_cast<std::size_t>(stride_) + static_cast<std::size_t>(x + 1);
  }
  bool unvisited(int x, int y) const { return labels_[index(x, y)] == kUnvisited; }

  // Grows the region of the seed and returns its area. The stack holds pixels from
  // which growth continues; each one popped is widened into the longest run along
  // its row that the region accepts, and the rows above and below that run push
  // the first accepted pixel of each of their unvisited runs (scanline growing:
  // every pixel is tested a few times, all in memory order).
  int grow(int seed_x, int seed_y, std::int32_t label) {
    sum_[0] = sum_[1] = sum_[2] = 0;
    sum_x_ = sum_y_ = 0;
    count_ = 0;
    x_min_ = x_max_ = seed_x;
    y_min_ = y_max_ = seed_y;
    row_x0_[static_cast<std::size_t>(seed_y)] = row_x1_[static_cast<std::size_t>(seed_y)] = seed_x;
    stack_.push_back({seed_x, seed_y});
    while (!stack_.empty()) {
      const auto [x, y] = stack_.back();
      stack_.pop_back();
      const std::size_t p = index(x, y);
      if (labels_[p] != kUnvisited || !accepts(colors_[p])) continue;
      add(p, label);
      int x0 = x, x1 = x;
      for (std::size_t q = p - 1; labels_[q] == kUnvisited && accepts(colors_[q]); --q) add(q, label), --x0;
      for (std::size_t q = p + 1; labels_[q] == kUnvisited && accepts(colors_[q]); ++q) add(q, label), ++x1;
      add_run(y, x0, x1);
      if (y > 0) push_runs(y - 1, x0, x1);
      if (y + 1 < height_) push_runs(y + 1, x0, x1);
    }
    return count_;
  }

  // The region just grown.
  Region region() const {
    Region r;
    r.area = count_;
    r.centroid = {static_cast<double>(sum_x_) / count_, static_cast<double>(sum_y_) / count_};
    r.bounds = {x_min_, y_min_, x_max_ - x_min_ + 1, y_max_ - y_min_ + 1};
    for (std::size_t c = 0; c < 3; ++c) r.mean_color[c] = static_cast<double>(sum_[c]) / count_;
    r.rows.reserve(static_cast<std::size_t>(y_max_ - y_min_ + 1));
    for (int y = y_min_; y <= y_max_; ++y) {
      r.rows.push_back({y, row_x0_[static_cast<std::size_t>(y)], row_x1_[static_cast<std::size_t>(y)]});
    }
    return r;
  }

  // Marks the pixels of the region just grown as belonging to none.
  void erase(std::int32_t label) {
    for (int y = y_min_; y <= y_max_; ++y) {
      for (int x = row_x0_[static_cast<std::size_t>(y)]; x <= row_x1_[static_cast<std::size_t>(y)]; ++x) {
        std::int32_t& l = labels_[index(x, y)];
        if (l == label) l = kNoRegion;
      }
    }
  }

  // Copies the labels without the frame.
  void export_labels(Image<std::int32_t>& out) const {
    for (int y = 0; y < out.height(); ++y) {
      const std::int32_t* src = labels_.data() + index(0, y);
      std::copy(src, src + out.width(), out.row(y));
    }
  }

 private:
  // Running sums stay integers so the membership test |c * n - sum| <= t * n
  // needs no division.
  bool accepts(Rgb8 c) const {
    const std::int64_t limit = static_cast<std::int64_t>(threshold_) * count_;
    return std::llabs(std::int64_t{c.r} * count_ - sum_[0]) <= limit &&
           std::llabs(std::int64_t{c.g} * count_ - sum_[1]) <= limit &&
           std::llabs(std::int64_t{c.b} * count_ - sum_[2]) <= limit;
  }


  void add(std::size_t p, std::int32_t label) {
    labels_[p] = label;
    const Rgb8 c = colors_[p];
    sum_[0] += c.r, sum_[1] += c.g, sum_[2] += c.b;
    ++count_;
  }

  // Books the run x0..x1 of row y, whose pixels add() has just taken.
  void add_run(int y, int x0, int x1) {
    const std::int64_t n = x1 - x0 + 1;
    sum_x_ += n * (x0 + x1) / 2;
    sum_y_ += n * y;
    auto& r0 = row_x0_[static_cast<std::size_t>(y)];
    auto& r1 = row_x1_[static_cast<std::size_t>(y)];
    if (y < y_min_ || y > y_max_) {  // 4-connected growth enters rows next to the bounds only
      r0 = x0, r1 = x1;
      y_min_ = std::min(y_min_, y), y_max_ = std::max(y_max_, y);
    } else {
      r0 = std::min(r0, x0), r1 = std::max(r1, x1);
    }
    x_min_ = std::min(x_min_, x0), x_max_ = std::max(x_max_, x1);
  }

  // Pushes the first pixel of each run of unvisited pixels of row y within x0..x1
  // that the region accepts now.
  void push_runs(int y, int x0, int x1) {
    const std::size_t base = index(0, y);
    bool in_run = false;
    for (int x = x0; x <= x1; ++x) {
      const std::size_t q = base + static_cast<std::size_t>(x);
      if (labels_[q] != kUnvisited || !accepts(colors_[q])) {
        in_run = false;
      } else if (!in_run) {
        stack_.push_back({x, y});
        in_run = true;
      }
    }
  }

  struct Pixel {
    int x, y;
  };
  int threshold_ = 0;
  int stride_;
  int height_;
  std::vector<std::int32_t> initial_, labels_;
  std::vector<Rgb8> colors_;
  std::vector<Pixel> stack_;
  std::vector<int> row_x0_, row_x1_;  // per image row, valid inside the current bounds
  std::int64_t sum_[3] = {0, 0, 0};
  std::int64_t sum_x_ = 0, sum_y_ = 0;
  int count_ = 0;
  int x_min_ = 0, x_max_ = 0, y_min_ = 0, y_max_ = 0;
};

}  // namespace

namespace {

Segmentation grow_one(Grower& grower, int w, int h, int color_threshold, const RegionGrowingParams& params) {
  Segmentation seg;
  seg.color_threshold = color_threshold;
  grower.start(color_threshold);
  const double max_area = params.max_area_fraction * w * h;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!grower.unvisited(x, y)) continue;
      const auto label = static_cast<std::int32_t>(seg.regions.size());
      const int area = grower.grow(x, y, label);
      if (area < params.min_area || area > max_area) {
        grower.erase(label);
      } else {
        seg.regions.push_back(grower.region());
      }
    }
  }
  seg.labels = Image<std::int32_t>(w, h);
  grower.export_labels(seg.labels);
  return seg;
}

}  // namespace

std::vector<Segmentation> grow_segmentations(ImageView<const Rgb8> image, ImageView<const Gray8> barrier,
                                             const RegionGrowingParams& params) {
  params.validate();
  require(image.width() == barrier.width() && image.height() == barrier.height(),
          "region growing: image and barrier map differ in size");
  Grower grower(image, barrier);
  std::vector<Segmentation> out;
  out.reserve(params.color_thresholds.size());
  for (int t : params.color_thresholds) out.push_back(grow_one(grower, image.width(), image.height(), t, params));
  return out;
}

Segmentation grow_segmentation(ImageView<const Rgb8> image, ImageView<const Gray8> barrier, int color_threshold,
                               const RegionGrowingParams& params) {
  RegionGrowingParams one = params;
  one.color_thresholds = {color_threshold};
  return std::move(grow_segmentations(image, barrier, one).front());
}

}  // namespace keystone
