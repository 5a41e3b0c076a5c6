// Stage 4: region growing on synthetic images of flat-coloured shapes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <vector>

#include "keystone/error.hpp"
#include "keystone/image.hpp"
#include "keystone/regions.hpp"

namespace keystone {
namespace {

constexpr int kW = 60, kH = 40;
constexpr Rgb8 kBackground{20, 20, 20};

void paint_rect(Image<Rgb8>& img, Rect r, Rgb8 c) {
  for (int y = r.y; y < r.y + r.height; ++y) {
    for (int x = r.x; x < r.x + r.width; ++x) img(x, y) = c;
  }
}

// Three rectangles of different sizes and colours on a flat background.
constexpr Rect kA{5, 4, 10, 8};     // 80 px
constexpr Rect kB{30, 20, 20, 15};  // 300 px
constexpr Rect kC{20, 30, 5, 7};    // 35 px
constexpr Rgb8 kColorA{200, 40, 40}, kColorB{40, 200, 40}, kColorC{40, 40, 200};

Image<Rgb8> three_rectangles() {
  Image<Rgb8> img(kW, kH, kBackground);
  paint_rect(img, kA, kColorA);
  paint_rect(img, kB, kColorB);
  paint_rect(img, kC, kColorC);
  return img;
}

// Built once: GCC 12 at -O3 reports a false -Wdangling-pointer when the default
// member initialiser of color_thresholds is inlined into some loops.
const RegionGrowingParams& keep_everything() {
  static const RegionGrowingParams params = [] {
    RegionGrowingParams p;
    p.min_area = 1;
    p.max_area_fraction = 1.0;
    return p;
  }();
  return params;
}

const Image<Gray8> kNoBarrier(kW, kH, 0);

// The region holding pixel (x, y), or a failure.
const Region* region_at(const Segmentation& seg, int x, int y) {
  const std::int32_t label = seg.labels(x, y);
  if (label < 0 || static_cast<std::size_t>(label) >= seg.regions.size()) {
    ADD_FAILURE() << "pixel " << x << "," << y << " has label " << label;
    return nullptr;
  }
  return &seg.regions[static_cast<std::size_t>(label)];
}

// Compares a region against the statistics of the pixels for which `in` holds.
void expect_region_is(const Segmentation& seg, const Region& r, std::int32_t label,
                      const std::function<bool(int, int)>& in, Rgb8 color) {
  int area = 0;
  double sx = 0, sy = 0;
  int x0 = kW, x1 = -1, y0 = kH, y1 = -1;
  for (int y = 0; y < seg.labels.height(); ++y) {
    for (int x = 0; x < seg.labels.width(); ++x) {
      if (!in(x, y)) continue;
      EXPECT_EQ(seg.labels(x, y), label) << "pixel " << x << "," << y;
      ++area, sx += x, sy += y;
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  }
  ASSERT_GT(area, 0);
  EXPECT_EQ(r.area, area);
  EXPECT_NEAR(r.centroid.x, sx / area, 1e-9);
  EXPECT_NEAR(r.centroid.y, sy / area, 1e-9);
  EXPECT_EQ(r.bounds, (Rect{x0, y0, x1 - x0 + 1, y1 - y0 + 1}));
  EXPECT_NEAR(r.mean_color[0], color.r, 1e-9);
  EXPECT_NEAR(r.mean_color[1], color.g, 1e-9);
  EXPECT_NEAR(r.mean_color[2], color.b, 1e-9);
  // One row extent per row, top to bottom, spanning the outermost pixels.
  ASSERT_EQ(r.rows.size(), static_cast<std::size_t>(y1 - y0 + 1));
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const RowExtent& row = r.rows[i];
    EXPECT_EQ(row.y, y0 + static_cast<int>(i));
    int lo = kW, hi = -1;
    for (int x = 0; x < seg.labels.width(); ++x) {
      if (in(x, row.y)) lo = std::min(lo, x), hi = std::max(hi, x);
    }
    EXPECT_EQ(row.x0, lo) << "row " << row.y;
    EXPECT_EQ(row.x1, hi) << "row " << row.y;
  }
}

auto inside(Rect r) {
  return [r](int x, int y) { return x >= r.x && x < r.x + r.width && y >= r.y && y < r.y + r.height; };
}

// Every label is -1 or a region index, and each region's area is its label count.
void expect_consistent_labels(const Segmentation& seg) {
  std::vector<int> counts(seg.regions.size(), 0);
  for (int y = 0; y < seg.labels.height(); ++y) {
    for (int x = 0; x < seg.labels.width(); ++x) {
      const std::int32_t l = seg.labels(x, y);
      ASSERT_GE(l, -1) << x << "," << y;
      ASSERT_LT(l, static_cast<std::int32_t>(seg.regions.size())) << x << "," << y;
      if (l >= 0) ++counts[static_cast<std::size_t>(l)];
    }
  }
  for (std::size_t i = 0; i < counts.size(); ++i) EXPECT_EQ(counts[i], seg.regions[i].area) << "region " << i;
}

TEST(RegionGrowing, FindsEachRectangleAsOneRegionWithTheRightStatistics) {
  const Image<Rgb8> img = three_rectangles();
  const Segmentation seg = grow_segmentation(img, kNoBarrier, 8, keep_everything());
  EXPECT_EQ(seg.color_threshold, 8);
  expect_consistent_labels(seg);
  // Seeds in scan order: the background at (0, 0) first, then A (row 4), B (row
  // 20), C (row 30).
  EXPECT_EQ(seg.labels(0, 0), 0);
  const std::int32_t a = seg.labels(kA.x, kA.y), b = seg.labels(kB.x, kB.y), c = seg.labels(kC.x, kC.y);
  EXPECT_GT(a, 0);
  EXPECT_LT(a, b);
  EXPECT_LT(b, c);
  ASSERT_TRUE(region_at(seg, kA.x, kA.y) && region_at(seg, kB.x, kB.y) && region_at(seg, kC.x, kC.y));
  expect_region_is(seg, *region_at(seg, kA.x, kA.y), a, inside(kA), kColorA);
  expect_region_is(seg, *region_at(seg, kB.x, kB.y), b, inside(kB), kColorB);
  expect_region_is(seg, *region_at(seg, kC.x, kC.y), c, inside(kC), kColorC);
  // Spelled out for A: 10 x 8 pixels at (5, 4): centroid (9.5, 7.5).
  const Region& ra = *region_at(seg, kA.x, kA.y);
  EXPECT_EQ(ra.area, 80);
  EXPECT_DOUBLE_EQ(ra.centroid.x, 9.5);
  EXPECT_DOUBLE_EQ(ra.centroid.y, 7.5);
  EXPECT_EQ(ra.bounds, kA);
}

TEST(RegionGrowing, BackgroundAroundShapesIsOneRegion) {
  {
    // 3 x 3, background (20, 20, 20), a vertical 1 x 2 shape at x = 1, y = 1..2.
    Image<Rgb8> img(3, 3, kBackground);
    img(1, 1) = img(1, 2) = {200, 200, 200};
    const Segmentation seg = grow_segmentation(img, Image<Gray8>(3, 3, 0), 8, keep_everything());
    EXPECT_EQ(seg.regions.size(), 2u);
    EXPECT_EQ(seg.labels(2, 2), seg.labels(0, 0)) << "(2, 2) is 4-connected to (0, 0) through (2, 1) and (2, 0)";
    EXPECT_EQ(region_at(seg, 0, 0)->area, 7);
  }
  const Image<Rgb8> img = three_rectangles();
  const Segmentation seg = grow_segmentation(img, kNoBarrier, 8, keep_everything());
  ASSERT_EQ(seg.regions.size(), 4u);  // background + 3
  auto bg = [](int x, int y) { return !inside(kA)(x, y) && !inside(kB)(x, y) && !inside(kC)(x, y); };
  expect_region_is(seg, seg.regions[0], 0, bg, kBackground);  // holes and all: every row spans the image
}

TEST(RegionGrowing, NonConvexRegionsGetOuterRowExtents) {
  // A disc and a ring: the row extents are the outermost pixels of each row.
  Image<Rgb8> img(kW, kH, kBackground);
  auto disc = [](int x, int y) { return (x - 15) * (x - 15) + (y - 20) * (y - 20) <= 100; };
  auto ring = [](int x, int y) {
    const int d = (x - 44) * (x - 44) + (y - 19) * (y - 19);
    return d <= 144 && d > 49;
  };
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      if (disc(x, y)) img(x, y) = {250, 250, 0};
      if (ring(x, y)) img(x, y) = {0, 250, 250};
    }
  }
  const Segmentation seg = grow_segmentation(img, kNoBarrier, 8, keep_everything());
  const Region* d = region_at(seg, 15, 20);
  const Region* r = region_at(seg, 44, 19 - 10);
  ASSERT_TRUE(d && r);
  expect_region_is(seg, *d, seg.labels(15, 20), disc, {250, 250, 0});
  expect_region_is(seg, *r, seg.labels(44, 9), ring, {0, 250, 250});
  EXPECT_NE(seg.labels(44, 19), seg.labels(44, 9)) << "the ring's hole is not part of the ring";
  expect_consistent_labels(seg);
}

TEST(RegionGrowing, BarrierPixelsBelongToNoRegion) {
  const Image<Rgb8> img = three_rectangles();
  // A vertical barrier through A at x = 9, and one isolated barrier pixel inside B.
  Image<Gray8> barrier(kW, kH, 0);
  for (int y = 0; y < kH; ++y) barrier(9, y) = 255;
  barrier(40, 27) = 1;  // any non-zero value is a barrier
  const Segmentation seg = grow_segmentation(img, barrier, 8, keep_everything());
  expect_consistent_labels(seg);
  for (int y = 0; y < kH; ++y) EXPECT_EQ(seg.labels(9, y), -1) << y;
  EXPECT_EQ(seg.labels(40, 27), -1);
  // A is cut in two: x = 5..8 (32 px) and x = 10..14 (40 px), never joined.
  const Region* left = region_at(seg, 5, 4);
  const Region* right = region_at(seg, 10, 4);
  ASSERT_TRUE(left && right);
  EXPECT_NE(seg.labels(5, 4), seg.labels(10, 4));
  EXPECT_EQ(left->area, 32);
  EXPECT_EQ(left->bounds, (Rect{5, 4, 4, 8}));
  EXPECT_EQ(right->area, 40);
  EXPECT_EQ(right->bounds, (Rect{10, 4, 5, 8}));
  // B goes round its barrier pixel, which the row extent still spans.
  const Region* b = region_at(seg, 30, 20);
  ASSERT_TRUE(b);
  EXPECT_EQ(b->area, 299);
  const RowExtent& row = b->rows[27 - 20];
  EXPECT_EQ(row.y, 27);
  EXPECT_EQ(row.x0, 30);
  EXPECT_EQ(row.x1, 49);
}

// A one-pixel barrier ring just outside each rectangle, as edge detection draws.
Image<Gray8> rings_around(std::initializer_list<Rect> rects) {
  Image<Gray8> barrier(kW, kH, 0);
  for (const Rect& r : rects) {
    for (int y = r.y - 1; y <= r.y + r.height; ++y) {
      for (int x = r.x - 1; x <= r.x + r.width; ++x) {
        if (!inside(r)(x, y) && barrier.contains(x, y)) barrier(x, y) = 255;
      }
    }
  }
  return barrier;
}

TEST(RegionGrowing, MinAreaAndMaxAreaFractionDropRegions) {
  const Image<Rgb8> img = three_rectangles();
  const Image<Gray8> rings = rings_around({kA, kB, kC});  // shapes outlined as in the pipeline
  // min_area 40 drops C (35 px); max fraction 0.2 drops the background.
  {
    RegionGrowingParams p;
    p.min_area = 40;
    p.max_area_fraction = 0.2;
    const Segmentation seg = grow_segmentation(img, rings, 8, p);
    expect_consistent_labels(seg);
    ASSERT_EQ(seg.regions.size(), 2u);
    EXPECT_EQ(seg.regions[0].area, 80);
    EXPECT_EQ(seg.regions[1].area, 300);
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        if (inside(kA)(x, y)) {
          EXPECT_EQ(seg.labels(x, y), 0);
        } else if (inside(kB)(x, y)) {
          EXPECT_EQ(seg.labels(x, y), 1);
        } else {
          EXPECT_EQ(seg.labels(x, y), -1) << "dropped pixel " << x << "," << y;  // C and background
        }
      }
    }
  }
  // The limits are inclusive: area == min_area is kept, one more drops it.
  RegionGrowingParams p = keep_everything();
  p.min_area = 35;
  EXPECT_EQ(grow_segmentation(img, rings, 8, p).regions.size(), 4u);
  p.min_area = 36;
  const Segmentation no_c = grow_segmentation(img, rings, 8, p);
  EXPECT_EQ(no_c.regions.size(), 3u);
  EXPECT_EQ(no_c.labels(kC.x + 2, kC.y + 3), -1);
  // B covers 300 / 2400 = 0.125 of the image.
  p = keep_everything();
  p.max_area_fraction = 0.125;
  const Segmentation with_b = grow_segmentation(img, rings, 8, p);
  EXPECT_GE(with_b.labels(kB.x, kB.y), 0);
  EXPECT_EQ(with_b.regions.size(), 3u);  // background (0.83) dropped
  p.max_area_fraction = 0.12;
  const Segmentation no_b = grow_segmentation(img, rings, 8, p);
  expect_consistent_labels(no_b);
  EXPECT_EQ(no_b.regions.size(), 2u);
  for (int y = kB.y; y < kB.y + kB.height; ++y) {
    for (int x = kB.x; x < kB.x + kB.width; ++x) ASSERT_EQ(no_b.labels(x, y), -1) << x << "," << y;
  }
  EXPECT_GE(no_b.labels(kA.x, kA.y), 0);
  EXPECT_GE(no_b.labels(kC.x, kC.y), 0);
}

// Two touching rectangles whose colours differ by `d` in the red channel only.
Image<Rgb8> two_touching(int d) {
  Image<Rgb8> img(kW, kH, kBackground);
  paint_rect(img, {10, 10, 12, 10}, {100, 150, 50});
  paint_rect(img, {22, 10, 8, 10}, {static_cast<std::uint8_t>(100 + d), 150, 50});
  return img;
}

TEST(RegionGrowing, ColourThresholdSeparatesOrMergesNeighbours) {
  for (int d : {1, 10, 30}) {
    SCOPED_TRACE(d);
    const Image<Rgb8> img = two_touching(d);
    const Segmentation apart = grow_segmentation(img, kNoBarrier, d - 1, keep_everything());
    expect_consistent_labels(apart);
    ASSERT_NE(apart.labels(15, 15), apart.labels(25, 15));
    EXPECT_EQ(region_at(apart, 15, 15)->area, 120);
    EXPECT_EQ(region_at(apart, 25, 15)->area, 80);
    EXPECT_NEAR(region_at(apart, 25, 15)->mean_color[0], 100 + d, 1e-9);

    const Segmentation merged = grow_segmentation(img, kNoBarrier, d, keep_everything());
    expect_consistent_labels(merged);
    ASSERT_EQ(merged.labels(15, 15), merged.labels(25, 15));
    const Region* m = region_at(merged, 15, 15);
    ASSERT_TRUE(m);
    EXPECT_EQ(m->area, 200);
    EXPECT_EQ(m->bounds, (Rect{10, 10, 20, 10}));
    EXPECT_NEAR(m->mean_color[0], (120.0 * 100 + 80.0 * (100 + d)) / 200, 1e-9);
    EXPECT_NEAR(m->centroid.x, 19.5, 1e-9);
    EXPECT_NEAR(m->centroid.y, 14.5, 1e-9);
  }
}

TEST(RegionGrowing, ThresholdZeroSplitsEveryLevel) {
  // A ramp of 8 columns per level: each level is its own region at threshold 0.
  Image<Rgb8> img(kW, kH);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) img(x, y) = {static_cast<std::uint8_t>(x / 8), 0, 0};
  }
  const Segmentation seg = grow_segmentation(img, kNoBarrier, 0, keep_everything());
  ASSERT_EQ(seg.regions.size(), static_cast<std::size_t>((kW + 7) / 8));
  for (std::size_t i = 0; i < seg.regions.size(); ++i) {
    EXPECT_EQ(seg.regions[i].bounds.x, static_cast<int>(8 * i));
    EXPECT_EQ(seg.regions[i].bounds.height, kH);
  }
}

TEST(RegionGrowing, SeveralThresholdsGiveSeveralSegmentations) {
  const Image<Rgb8> img = two_touching(10);
  RegionGrowingParams p = keep_everything();
  p.color_thresholds = {4, 9, 10, 130};
  const std::vector<Segmentation> segs = grow_segmentations(img, kNoBarrier, p);
  ASSERT_EQ(segs.size(), 4u);
  const std::vector<std::size_t> expected_regions{3, 3, 2, 1};  // 130 also swallows the background
  for (std::size_t k = 0; k < segs.size(); ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(segs[k].color_threshold, p.color_thresholds[k]);
    ASSERT_EQ(segs[k].labels.width(), kW);
    ASSERT_EQ(segs[k].labels.height(), kH);
    // One region per pixel per segmentation: labels account for every area exactly,
    // and with no barrier and nothing dropped every pixel has a region.
    expect_consistent_labels(segs[k]);
    int total = 0;
    for (const Region& r : segs[k].regions) total += r.area;
    EXPECT_EQ(total, kW * kH);
    EXPECT_EQ(segs[k].regions.size(), expected_regions[k]);
  }
  // A pixel of the left rectangle belongs to a 120-px region in one segmentation and
  // to a 200-px region in another.
  EXPECT_EQ(region_at(segs[1], 12, 12)->area, 120);
  EXPECT_EQ(region_at(segs[2], 12, 12)->area, 200);
}

TEST(RegionGrowing, DiagonalTouchDoesNotJoinRegions) {
  Image<Rgb8> img(kW, kH, kBackground);
  paint_rect(img, {5, 5, 5, 5}, {200, 0, 0});
  paint_rect(img, {10, 10, 5, 5}, {200, 0, 0});  // touches the first only at a corner
  // A one-pixel checkerboard line: every pixel its own region.
  for (int i = 0; i < 6; ++i) img(30 + i, 20 + i) = {0, 0, 200};
  const Segmentation seg = grow_segmentation(img, kNoBarrier, 8, keep_everything());
  expect_consistent_labels(seg);
  ASSERT_NE(seg.labels(9, 9), seg.labels(10, 10));
  EXPECT_EQ(region_at(seg, 9, 9)->area, 25);
  EXPECT_EQ(region_at(seg, 10, 10)->area, 25);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(region_at(seg, 30 + i, 20 + i)->area, 1) << i;
    for (int j = 0; j < i; ++j) EXPECT_NE(seg.labels(30 + i, 20 + i), seg.labels(30 + j, 20 + j));
  }
  // The background still flows through the 4-connected gaps beside the corner.
  EXPECT_EQ(seg.labels(10, 9), seg.labels(9, 10));
  EXPECT_EQ(seg.labels(10, 9), seg.labels(0, 0));
}

TEST(RegionGrowing, ValidateAndSizeChecks) {
  EXPECT_NO_THROW(RegionGrowingParams{}.validate());
  auto with = [](auto change) {
    RegionGrowingParams p;
    change(p);
    return p;
  };
  EXPECT_THROW(with([](auto& p) { p.color_thresholds.clear(); }).validate(), InputError);
  EXPECT_THROW(with([](auto& p) { p.color_thresholds = {8, 256}; }).validate(), InputError);
  EXPECT_THROW(with([](auto& p) { p.color_thresholds = {-1}; }).validate(), InputError);
  EXPECT_THROW(with([](auto& p) { p.min_area = 0; }).validate(), InputError);
  EXPECT_THROW(with([](auto& p) { p.max_area_fraction = 0; }).validate(), InputError);
  EXPECT_THROW(with([](auto& p) { p.max_area_fraction = 1.5; }).validate(), InputError);
  EXPECT_NO_THROW(with([](auto& p) { p.color_thresholds = {0, 255}, p.max_area_fraction = 1; }).validate());

  const Image<Rgb8> img = three_rectangles();
  EXPECT_THROW(grow_segmentation(img, Image<Gray8>(kW - 1, kH, 0), 8), InputError);
  EXPECT_THROW(grow_segmentations(img, Image<Gray8>(kW, kH + 1, 0)), InputError);
  EXPECT_THROW(grow_segmentations(img, kNoBarrier, with([](auto& p) { p.min_area = -3; })), InputError);
}

}  // namespace
}  // namespace keystone
