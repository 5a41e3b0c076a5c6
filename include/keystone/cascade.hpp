// Haar cascades (Viola-Jones with Lienhart's tilted features) as OpenCV stores them.
//
// Both XML formats load: the current one (`opencv-cascade-classifier`: stages of
// weak classifiers with internalNodes / leafValues, a shared feature list) and the
// old one (`opencv-haar-classifier`: stages of trees whose nodes carry their own
// feature, left_val / right_val or left_node / right_node). The old format is read
// the way OpenCV 4 converts it: its stages form one chain (parent / next ignored).
// LBP and HOG cascades and categorical (maxCatCount > 0) trees are refused. Every
// problem with a file is an InputError of one line naming the file and the cause.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "keystone/image.hpp"

namespace keystone {

// A weighted rectangle of a Haar feature, in window pixels. A tilted rectangle is
// rotated by 45 degrees about its top corner (x, y): it spans x - height .. x + width
// and y .. y + width + height.
struct HaarRect {
  int x = 0, y = 0, width = 0, height = 0;
  float weight = 0;
};

struct HaarFeature {
  std::array<HaarRect, 3> rects{};  // the rectangles after rect_count have weight 0
  int rect_count = 0;
  bool tilted = false;
};

// A decision node: the feature value (variance-normalised) below threshold goes
// left. A child index > 0 is another node of the same tree; an index <= 0 is the
// tree's leaf number -index.
struct HaarNode {
  int feature = 0;
  float threshold = 0;
  int left = 0, right = 0;
};

// A weak classifier: node_count nodes from first_node, node_count + 1 leaves from
// first_leaf.
struct HaarTree {
  int first_node = 0, node_count = 0, first_leaf = 0;
};

// A window passes a stage when the sum of its trees' leaves is not below
// threshold. The threshold is the file's value minus 1e-5 in float, as OpenCV uses it.
struct HaarStage {
  float threshold = 0;
  int first_tree = 0, tree_count = 0;
};

// Thread safety: a plain value, const after loading: one cascade may be read by any
// number of threads (each FaceDetector takes its own copy).
struct HaarCascade {
  int window_width = 0, window_height = 0;
  std::vector<HaarStage> stages;
  std::vector<HaarTree> trees;
  std::vector<HaarNode> nodes;
  std::vector<float> leaves;
  std::vector<HaarFeature> features;

  // Every weak classifier is a single node. OpenCV then reads a stump's leaves as
  // (below, not below) whatever its child indices say.
  bool stumps_only() const;
  bool has_tilted_features() const;
  // Throws InputError unless the cascade can be evaluated safely: stages, trees,
  // leaves and features consistent, every rectangle inside the window, every tree
  // walk ending at a leaf.
  void validate() const;
};

// Parses a cascade XML document; name (usually the path) prefixes error messages.
HaarCascade parse_haar_cascade(std::string_view xml, const std::string& name);
HaarCascade load_haar_cascade(const std::filesystem::path& path);

// The rotated summed-area table of an image, (width + 1) x (height + 1), as OpenCV's
// cv::integral computes it: at(X, Y) is the sum of the pixels (x, y) with y < Y and
// |x - X + 1| <= Y - 1 - y, the triangle whose apex is pixel (X - 1, Y - 1).
// 32-bit sums wrap around like OpenCV's, so differences of four entries stay exact.
Image<std::uint32_t> tilted_integral(ImageView<const Gray8> image);

}  // namespace keystone
