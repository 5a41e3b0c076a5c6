#include <algorithm>
#include <cstdint>
#include <vector>

#include "keystone/error.hpp"
#include "keystone/regions.hpp"

namespace keystone {

void RegionGrowingParams::validate() const {
  require(!color_thresholds.empty(), "region growing: at least one colour threshold is needed");
  for (int t : color_thresholds) require(t >= 0 && t <= 255, "region growing: colour thresholds must be in 0..255");
  for (int t : normalized_thresholds) {
    require(t >= 0 && t <= 255, "region growing: normalised segmentations' colour thresholds must be in 0..255");
  }
  require(min_area >= 1, "region growing: min_area must be at least 1");
  require(max_area_fraction > 0 && max_area_fraction <= 1, "region growing: max_area_fraction must be in (0, 1]");
}

namespace {

constexpr std::int32_t kUnvisited = -2;
constexpr std::int32_t kNoRegion = -1;

// A colour packed as r | g << 8 | b << 16: one load per pixel.
using PackedColor = std::uint32_t;

PackedColor pack(Rgb8 c) {
  return PackedColor{c.r} | PackedColor{c.g} << 8 | PackedColor{c.b} << 16;
}

// The membership test of a growing region. Running sums stay integers so the test
// |c * n - sum| <= t * n needs no division; it is kept as 0 <= c * n - low <= 2 t n
// with low = sum - t * n per channel, one unsigned comparison per channel.
class ColorTest {
 public:
  explicit ColorTest(int threshold) : threshold_(threshold) {}

  bool accepts(PackedColor c) const {
    // All three channels tested, without short circuits: in texture the outcome
    // is a coin toss, and a branch per channel mispredicts (10 % of the stage).
    return (int{fits(c & 0xff, low_[0])} & int{fits(c >> 8 & 0xff, low_[1])} & int{fits(c >> 16, low_[2])}) != 0;
  }
  void add(PackedColor c) {
    low_[0] += std::int64_t{c & 0xff} - threshold_;
    low_[1] += std::int64_t{c >> 8 & 0xff} - threshold_;
    low_[2] += std::int64_t{c >> 16} - threshold_;
    ++count_;
    range_ += 2 * threshold_;
  }
  std::int64_t count() const { return count_; }
  std::int64_t sum(std::size_t channel) const { return low_[channel] + threshold_ * count_; }

 private:
  bool fits(PackedColor channel, std::int64_t low) const {
    return static_cast<std::uint64_t>(std::int64_t{channel} * count_ - low) <= static_cast<std::uint64_t>(range_);
  }

  std::int64_t threshold_;
  std::int64_t count_ = 0;
  std::int64_t range_ = 0;  // 2 t n
  std::int64_t low_[3] = {0, 0, 0};
};

// Region growing over a label buffer with a one-pixel frame of kNoRegion around the
// image, and barrier pixels marked kNoRegion up front: a neighbour needs no bounds
// check and no barrier look-up, only its label. Pixels are addressed by their
// index in the framed buffer.
class Grower {
 public:
  // Prepares the framed buffers once per image; start() then begins each segmentation.
  Grower(ImageView<const Rgb8> image, ImageView<const Gray8> barrier)
      : stride_(image.width() + 2),
        initial_(static_cast<std::size_t>(stride_) * static_cast<std::size_t>(image.height() + 2), kNoRegion),
        colors_(initial_.size()), row_x0_(static_cast<std::size_t>(image.height())),
        row_x1_(static_cast<std::size_t>(image.height())) {
    for (int y = 0; y < image.height(); ++y) {
      const Gray8* b = barrier.row(y);
      const Rgb8* c = image.row(y);
      const std::size_t base = index(0, y);
      for (int x = 0; x < image.width(); ++x) {
        initial_[base + static_cast<std::size_t>(x)] = b[x] != 0 ? kNoRegion : kUnvisited;
        colors_[base + static_cast<std::size_t>(x)] = pack(c[x]);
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
  // The first unvisited pixel of row y at or after x, or the row's width if none.
  int next_seed(int x, int y) const {
    const std::int32_t* const row = labels_.data() + index(0, y);
    return static_cast<int>(std::find(row + x, row + stride_ - 2, kUnvisited) - row);
  }

  // Grows the region of the seed and returns its area. The stack holds pixels from
  // which growth continues; each one popped is widened into the longest run along
  // its row that the region accepts, and the rows above and below that run push
  // the first accepted pixel of each of their unvisited runs (scanline growing:
  // every pixel is tested a few times, all in memory order).
  //
  // The hot state lives in locals and the buffers behind plain pointers, so that
  // stores of labels do not force reloads of it.
  int grow(int seed_x, int seed_y, std::int32_t label) {
    std::int32_t* const labels = labels_.data();
    const PackedColor* const colors = colors_.data();
    int* const row_x0 = row_x0_.data();
    int* const row_x1 = row_x1_.data();
    ColorTest test(threshold_);
    std::int64_t sum_x = 0, sum_y = 0;
    int x_min = seed_x, x_max = seed_x, y_min = seed_y, y_max = seed_y;
    row_x0[seed_y] = row_x1[seed_y] = seed_x;
    // Both tests made, again without a branch between them.
    auto takes = [&](std::size_t q) { return (int{labels[q] == kUnvisited} & int{test.accepts(colors[q])}) != 0; };
    auto add = [&](std::size_t q) {
      labels[q] = label;
      test.add(colors[q]);
    };
    // The stack: a pixel is written on top anyway and kept by moving the top past
    // it, which spares a branch per pixel.
    std::size_t depth = 0;
    auto reserve = [&](std::size_t more) {
      if (stack_.size() < depth + more) stack_.resize(2 * (depth + more));
    };
    // Pushes the first pixel of each run in rows y - 1 and y + 1 within x0..x1 that
    // the region takes now: all of the row above, then all of the row below
    // (gathered aside meanwhile), the order a loop per row would give. One loop
    // for both rows, since every loop's end is a mispredicted branch. The frame
    // rows make the rows outside the image take nothing.
    auto push_runs = [&](int y, int x0, int x1) {
      const auto n = static_cast<std::size_t>(x1 - x0) + 1;
      reserve(2 * n);
      if (below_.size() < n) below_.resize(n);
      Pixel* const stack = stack_.data();
      Pixel* const below = below_.data();
      std::size_t below_count = 0;
      const std::size_t up = index(0, y - 1), down = index(0, y + 1);
      bool in_up = false, in_down = false;
      for (int x = x0; x <= x1; ++x) {
        const bool taken_up = takes(up + static_cast<std::size_t>(x));
        const bool taken_down = takes(down + static_cast<std::size_t>(x));
        stack[depth] = {x, y - 1};
        depth += static_cast<std::size_t>(taken_up & !in_up);
        below[below_count] = {x, y + 1};
        below_count += static_cast<std::size_t>(taken_down & !in_down);
        in_up = taken_up, in_down = taken_down;
      }
      std::copy(below, below + below_count, stack + depth);
      depth += below_count;
    };
    reserve(1);
    stack_[depth++] = {seed_x, seed_y};
    while (depth > 0) {
      const auto [x, y] = stack_[--depth];
      const std::size_t p = index(x, y);
      if (!takes(p)) continue;
      add(p);
      int x0 = x, x1 = x;
      for (std::size_t q = p - 1; takes(q); --q) add(q), --x0;
      for (std::size_t q = p + 1; takes(q); ++q) add(q), ++x1;
      // Book the run.
      const std::int64_t n = x1 - x0 + 1;
      sum_x += n * (x0 + x1) / 2;
      sum_y += n * y;
      if (y < y_min || y > y_max) {  // 4-connected growth enters rows next to the bounds only
        row_x0[y] = x0, row_x1[y] = x1;
        y_min = std::min(y_min, y), y_max = std::max(y_max, y);
      } else {
        row_x0[y] = std::min(row_x0[y], x0), row_x1[y] = std::max(row_x1[y], x1);
      }
      x_min = std::min(x_min, x0), x_max = std::max(x_max, x1);
      push_runs(y, x0, x1);
    }
    count_ = static_cast<int>(test.count());
    for (std::size_t c = 0; c < 3; ++c) sum_[c] = test.sum(c);
    sum_x_ = sum_x, sum_y_ = sum_y;
    x_min_ = x_min, x_max_ = x_max, y_min_ = y_min, y_max_ = y_max;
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
  struct Pixel {
    int x, y;
  };
  int threshold_ = 0;
  int stride_;
  std::vector<std::int32_t> initial_, labels_;
  std::vector<PackedColor> colors_;
  std::vector<Pixel> stack_, below_;
  std::vector<int> row_x0_, row_x1_;  // per image row, valid inside the current bounds
  // The region just grown.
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
    for (int x = grower.next_seed(0, y); x < w; x = grower.next_seed(x + 1, y)) {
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
