#include "faces/train_window.hpp"

#include <cmath>

namespace keystone::faces {

WindowTables window_tables(ImageView<const Gray8> window, bool with_tilted) {
  const int w = window.width(), h = window.height();
  const auto stride = static_cast<std::size_t>(w) + 1;
  WindowTables out;
  out.sum.assign(stride * static_cast<std::size_t>(h + 1), 0);
  for (int y = 0; y < h; ++y) {
    std::uint32_t run = 0;
    for (int x = 0; x < w; ++x) {
      run += window(x, y);
      out.sum[(y + 1) * stride + x + 1] = out.sum[y * stride + x + 1] + run;
    }
  }
  if (with_tilted) {
    const Image<std::uint32_t> rotated = tilted_integral(window);
    out.tilted.assign(rotated.data(), rotated.data() + rotated.size());
  }
  // The detector's normaliser: sums over the window less its 1-pixel border.
  std::int32_t inner_sum = 0;
  std::uint32_t inner_squares = 0;
  for (int y = 1; y < h - 1; ++y) {
    for (int x = 1; x < w - 1; ++x) {
      const std::uint32_t v = window(x, y);
      inner_sum += static_cast<std::int32_t>(v);
      inner_squares += v * v;
    }
  }
  const double area = static_cast<double>(w - 2) * (h - 2);
  const double spread = area * inner_squares - static_cast<double>(inner_sum) * inner_sum;
  if (spread > 0.) {
    out.norm = static_cast<float>(1. / std::sqrt(spread));
    out.usable = area * out.norm < 1e-1;
  }
  return out;
}

FlatFeature flatten_feature(const HaarFeature& feature, int window_width) {
  const int stride = window_width + 1;
  const auto at = [stride](int x, int y) { return static_cast<std::int32_t>(y * stride + x); };
  FlatFeature out;
  out.tilted = feature.tilted;
  for (int k = 0; k < 3; ++k) {
    const HaarRect& r = feature.rects[static_cast<std::size_t>(k)];
    std::int32_t* c = out.corner[k];
    if (feature.tilted) {
      c[0] = at(r.x, r.y);
      c[1] = at(r.x - r.height, r.y + r.height);
      c[2] = at(r.x + r.width, r.y + r.width);
      c[3] = at(r.x + r.width - r.height, r.y + r.width + r.height);
    } else {
      c[0] = at(r.x, r.y);
      c[1] = at(r.x + r.width, r.y);
      c[2] = at(r.x, r.y + r.height);
      c[3] = at(r.x + r.width, r.y + r.height);
    }
    out.weight[k] = k < feature.rect_count ? r.weight : 0.f;
  }
  return out;
}

float feature_value(const FlatFeature& f, const WindowTables& w) {
  const std::uint32_t* t = f.tilted ? w.tilted.data() : w.sum.data();
  const auto box = [&](int k) {
    const std::int32_t* c = f.corner[k];
    return static_cast<float>(static_cast<std::int32_t>(t[c[0]] - t[c[1]] - t[c[2]] + t[c[3]]));
  };
  float value = f.weight[0] * box(0) + f.weight[1] * box(1);
  if (f.weight[2] != 0.f) value += f.weight[2] * box(2);
  return value * w.norm;
}

WindowCascade::WindowCascade(const HaarCascade& cascade) : cascade_(cascade), stumps_(cascade.stumps_only()) {
  for (const HaarFeature& f : cascade.features) features_.push_back(flatten_feature(f, cascade.window_width));
}

double WindowCascade::stage_sum(int stage, const WindowTables& w) const {
  const HaarCascade& c = cascade_;
  const HaarStage& s = c.stages[static_cast<std::size_t>(stage)];
  double sum = 0;
  for (int t = s.first_tree; t < s.first_tree + s.tree_count; ++t) {
    const HaarTree& tree = c.trees[static_cast<std::size_t>(t)];
    int at = 0;
    do {
      const HaarNode& node = c.nodes[static_cast<std::size_t>(tree.first_node + at)];
      const bool below = feature_value(features_[static_cast<std::size_t>(node.feature)], w) < node.threshold;
      // A stump's leaves are (below, not below) whatever its child indices say.
      at = stumps_ ? (below ? 0 : -1) : (below ? node.left : node.right);
    } while (at > 0);
    sum += c.leaves[static_cast<std::size_t>(tree.first_leaf - at)];
  }
  return sum;
}

bool WindowCascade::accepts(const WindowTables& w) const {
  if (!w.usable) return false;
  for (int s = 0; s < static_cast<int>(cascade_.stages.size()); ++s) {
    if (stage_sum(s, w) < cascade_.stages[static_cast<std::size_t>(s)].threshold) return false;
  }
  return true;
}

}  // namespace keystone::faces
