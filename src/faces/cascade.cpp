#include <cstdint>
#include <string>

#include "keystone/cascade.hpp"
#include "keystone/error.hpp"

namespace keystone {

bool HaarCascade::stumps_only() const {
  for (const HaarTree& t : trees) {
    if (t.node_count != 1) return false;
  }
  return true;
}

bool HaarCascade::has_tilted_features() const {
  for (const HaarFeature& f : features) {
    if (f.tilted) return true;
  }
  return false;
}

void HaarCascade::validate() const {
  const int w = window_width, h = window_height;
  require(w >= 3 && h >= 3, "window size " + std::to_string(w) + "x" + std::to_string(h) + " is below 3x3");
  require(!stages.empty(), "the cascade has no stages");
  int next_tree = 0;
  for (const HaarStage& s : stages) {
    require(s.first_tree == next_tree && s.tree_count > 0, "stages must cover the trees in order, each at least one");
    next_tree += s.tree_count;
  }
  require(static_cast<std::size_t>(next_tree) == trees.size(), "stages must cover the trees in order, each at least one");
  for (std::size_t i = 0; i < features.size(); ++i) {
    const HaarFeature& f = features[i];
    require(f.rect_count >= 1 && f.rect_count <= 3, "feature " + std::to_string(i) + " must have 1 to 3 rectangles");
    for (int k = 0; k < f.rect_count; ++k) {
      const HaarRect& r = f.rects[static_cast<std::size_t>(k)];
      // In 64 bits: a file's coordinates may be anything up to INT_MAX, and their sums must not overflow.
      const std::int64_t x = r.x, y = r.y, rw = r.width, rh = r.height;
      const bool inside = rw >= 0 && rh >= 0 && x >= 0 && y >= 0 &&
                          (f.tilted ? x - rh >= 0 && x + rw <= w && y + rw + rh <= h : x + rw <= w && y + rh <= h);
      require(inside, "feature " + std::to_string(i) + " has a " + (f.tilted ? "tilted " : "") +
                          "rectangle outside the " + std::to_string(w) + "x" + std::to_string(h) + " window");
    }
  }
  const bool stumps = stumps_only();
  for (const HaarTree& tree : trees) {
    require(tree.node_count > 0 && tree.first_node >= 0 && tree.first_leaf >= 0 &&
                static_cast<std::size_t>(tree.first_node) + tree.node_count <= nodes.size() &&
                static_cast<std::size_t>(tree.first_leaf) + tree.node_count + 1 <= leaves.size(),
            "a tree's nodes or leaves lie outside the cascade's lists");
    for (int n = 0; n < tree.node_count; ++n) {
      const HaarNode& node = nodes[static_cast<std::size_t>(tree.first_node + n)];
      require(node.feature >= 0 && static_cast<std::size_t>(node.feature) < features.size(),
              "a node refers to feature " + std::to_string(node.feature) + " of " + std::to_string(features.size()));
      if (stumps) continue;  // OpenCV ignores a stump's child indices
      for (int next : {node.left, node.right}) {
        // Children after their parent: the walk from the root always ends at a leaf.
        // (next >= -node_count rather than -next <= node_count: INT_MIN has no negation.)
        const bool valid = next > 0 ? next > n && next < tree.node_count : next >= -tree.node_count;
        require(valid, "a tree node has child index " + std::to_string(next) + " (neither a later node nor a leaf)");
      }
    }
  }
}

}  // namespace keystone
