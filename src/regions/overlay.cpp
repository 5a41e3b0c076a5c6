#include <cmath>
#include <numbers>
#include <optional>

#include "keystone/draw.hpp"
#include "keystone/error.hpp"
#include "keystone/regions.hpp"

namespace keystone {

namespace {

// The image faded towards gray so drawn colours stand out.
Image<Rgb8> faded(ImageView<const Rgb8> image) {
  Image<Rgb8> out(image);
  for (std::size_t i = 0; i < out.size(); ++i) out.data()[i] = blend(out.data()[i], {128, 128, 128}, 0.6);
  return out;
}

// Paints the pixels of the listed regions, region i in colors[i] (regions with no
// colour keep the background).
void paint_regions(ImageView<Rgb8> canvas, const Segmentation& seg, const std::vector<std::optional<Rgb8>>& colors,
                   int x_offset) {
  for (int y = 0; y < seg.labels.height(); ++y) {
    for (int x = 0; x < seg.labels.width(); ++x) {
      const std::int32_t label = seg.labels(x, y);
      if (label < 0) continue;
      if (const auto& c = colors[static_cast<std::size_t>(label)]) canvas(x + x_offset, y) = blend(canvas(x + x_offset, y), *c, 0.75);
    }
  }
}

void draw_hull(ImageView<Rgb8> canvas, const Region& r, int x_offset, Rgb8 color, bool signature_lines) {
  std::vector<double> xy;
  for (const Point2& p : r.hull) xy.insert(xy.end(), {p.x + x_offset, p.y});
  if (signature_lines) {
    for (int k = 0; k < kSignatureSize; ++k) {
      const double a = 2.0 * std::numbers::pi * k / kSignatureSize;
      const double d = r.signature[static_cast<std::size_t>(k)];
      draw_line(canvas, r.centroid.x + x_offset, r.centroid.y, r.centroid.x + x_offset + d * std::cos(a),
                r.centroid.y + d * std::sin(a), blend(color, {255, 255, 255}, 0.5));
    }
  }
  draw_polygon(canvas, xy, color);
}

}  // namespace

RegionOverlays draw_region_overlays(const RegionStereoResult& result, ImageView<const Rgb8> left,
                                    ImageView<const Rgb8> right) {
  require(left.width() == result.width && left.height() == result.height && right.width() == result.width &&
              right.height() == result.height,
          "overlays: the images are not the ones the result was computed on");
  const auto k = static_cast<std::size_t>(result.best_segmentation);
  const Segmentation& ls = result.left[k];
  const Segmentation& rs = result.right[k];
  const int offset = left.width();
  const Image<Rgb8> base = side_by_side(faded(left), faded(right));
  RegionOverlays out{base, base, base};

  auto all_colors = [](const Segmentation& s) {
    std::vector<std::optional<Rgb8>> colors(s.regions.size());
    for (std::size_t i = 0; i < colors.size(); ++i) colors[i] = label_color(static_cast<int>(i));
    return colors;
  };
  paint_regions(out.segments, ls, all_colors(ls), 0);
  paint_regions(out.segments, rs, all_colors(rs), offset);

  for (std::size_t i = 0; i < ls.regions.size(); ++i) draw_hull(out.hulls, ls.regions[i], 0, label_color(static_cast<int>(i)), true);
  for (std::size_t i = 0; i < rs.regions.size(); ++i) draw_hull(out.hulls, rs.regions[i], offset, label_color(static_cast<int>(i)), true);

  std::vector<std::optional<Rgb8>> left_colors(ls.regions.size()), right_colors(rs.regions.size());
  const auto& matches = result.best_matches();
  for (std::size_t m = 0; m < matches.size(); ++m) {
    const Rgb8 c = label_color(static_cast<int>(m));
    left_colors[static_cast<std::size_t>(matches[m].left)] = c;
    right_colors[static_cast<std::size_t>(matches[m].right)] = c;
  }
  paint_regions(out.matches, ls, left_colors, 0);
  paint_regions(out.matches, rs, right_colors, offset);
  for (std::size_t m = 0; m < matches.size(); ++m) {
    const Region& l = ls.regions[static_cast<std::size_t>(matches[m].left)];
    const Region& r = rs.regions[static_cast<std::size_t>(matches[m].right)];
    const Rgb8 c = label_color(static_cast<int>(m));
    draw_hull(out.matches, l, 0, c, false);
    draw_hull(out.matches, r, offset, c, false);
    draw_line(out.matches, l.centroid.x, l.centroid.y, r.centroid.x + offset, r.centroid.y, c);
  }
  return out;
}

}  // namespace keystone
