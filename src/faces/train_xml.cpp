// Writing a cascade in OpenCV's current XML format, as opencv_traincascade does.
#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "keystone/cascade_train.hpp"

namespace keystone {

namespace {

// The reader's stage threshold adjustment (cascade_xml.cpp, OpenCV's THRESHOLD_EPS).
constexpr float kStageThresholdEps = 1e-5f;

// The shortest text that reads back as the same float, with a decimal point so
// that OpenCV's FileStorage reads it as a real number.
std::string real(float value) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  std::string text(buffer, end);
  if (text.find_first_of(".en") == std::string::npos) text += '.';
  return text;
}

// The file value v with float(v) - 1e-5f == threshold: a float near threshold + 1e-5.
float file_threshold(float threshold) {
  float v = threshold + kStageThresholdEps;
  for (int k = 0; k < 64 && v - kStageThresholdEps != threshold; ++k) {
    v = std::nextafter(v, v - kStageThresholdEps < threshold ? INFINITY : -INFINITY);
  }
  if (v - kStageThresholdEps != threshold)
    throw std::logic_error("stage threshold " + real(threshold) + " cannot be written exactly");
  return v;
}

const char* mode_name(HaarFeatureSet set) {
  switch (set) {
    case HaarFeatureSet::basic: return "BASIC";
    case HaarFeatureSet::core: return "CORE";
    case HaarFeatureSet::all: return "ALL";
  }
  return "BASIC";
}

}  // namespace

std::string cascade_to_xml(const HaarCascade& cascade, const CascadeTrainParams& params) {
  cascade.validate();
  // Features in order of first use, renumbered.
  std::vector<int> new_index(cascade.features.size(), -1);
  std::vector<int> used;
  for (const HaarNode& node : cascade.nodes) {
    int& index = new_index[static_cast<std::size_t>(node.feature)];
    if (index < 0) {
      index = static_cast<int>(used.size());
      used.push_back(node.feature);
    }
  }
  int max_depth = 1;
  for (const HaarTree& t : cascade.trees) max_depth = std::max(max_depth, t.node_count);

  std::ostringstream x;
  x << "<?xml version=\"1.0\"?>\n<opencv_storage>\n<cascade type_id=\"opencv-cascade-classifier\">\n"
    << "  <stageType>BOOST</stageType>\n  <featureType>HAAR</featureType>\n"
    << "  <height>" << cascade.window_height << "</height>\n"
    << "  <width>" << cascade.window_width << "</width>\n"
    << "  <stageParams>\n    <boostType>" << (params.boost == BoostType::gentle ? "GAB" : "DAB") << "</boostType>\n"
    << "    <minHitRate>" << real(static_cast<float>(params.min_hit_rate)) << "</minHitRate>\n"
    << "    <maxFalseAlarm>" << real(static_cast<float>(params.max_false_alarm)) << "</maxFalseAlarm>\n"
    << "    <weightTrimRate>1.</weightTrimRate>\n"
    << "    <maxDepth>" << max_depth << "</maxDepth>\n"
    << "    <maxWeakCount>" << params.max_weak_per_stage << "</maxWeakCount></stageParams>\n"
    << "  <featureParams>\n    <maxCatCount>0</maxCatCount>\n    <featSize>1</featSize>\n"
    << "    <mode>" << mode_name(params.feature_set) << "</mode></featureParams>\n"
    << "  <stageNum>" << cascade.stages.size() << "</stageNum>\n  <stages>\n";
  for (std::size_t s = 0; s < cascade.stages.size(); ++s) {
    const HaarStage& stage = cascade.stages[s];
    x << "    <!-- stage " << s << " -->\n    <_>\n"
      << "      <maxWeakCount>" << stage.tree_count << "</maxWeakCount>\n"
      << "      <stageThreshold>" << real(file_threshold(stage.threshold)) << "</stageThreshold>\n"
      << "      <weakClassifiers>\n";
    for (int t = stage.first_tree; t < stage.first_tree + stage.tree_count; ++t) {
      const HaarTree& tree = cascade.trees[static_cast<std::size_t>(t)];
      x << "        <_>\n          <internalNodes>\n           ";
      for (int n = 0; n < tree.node_count; ++n) {
        const HaarNode& node = cascade.nodes[static_cast<std::size_t>(tree.first_node + n)];
        x << ' ' << node.left << ' ' << node.right << ' ' << new_index[static_cast<std::size_t>(node.feature)] << ' '
          << real(node.threshold);
      }
      x << "</internalNodes>\n          <leafValues>\n           ";
      for (int l = 0; l <= tree.node_count; ++l) x << ' ' << real(cascade.leaves[static_cast<std::size_t>(tree.first_leaf + l)]);
      x << "</leafValues></_>\n";
    }
    x << "      </weakClassifiers></_>\n";
  }
  x << "  </stages>\n  <features>\n";
  for (int f : used) {
    const HaarFeature& feature = cascade.features[static_cast<std::size_t>(f)];
    x << "    <_>\n      <rects>\n";
    for (int k = 0; k < feature.rect_count; ++k) {
      const HaarRect& r = feature.rects[static_cast<std::size_t>(k)];
      x << "        <_>\n          " << r.x << ' ' << r.y << ' ' << r.width << ' ' << r.height << ' ' << real(r.weight)
        << "</_>\n";
    }
    x << "      </rects>\n      <tilted>" << (feature.tilted ? 1 : 0) << "</tilted></_>\n";
  }
  x << "  </features>\n</cascade>\n</opencv_storage>\n";
  return x.str();
}

}  // namespace keystone
