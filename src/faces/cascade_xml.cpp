// Reading OpenCV cascade XML with tinyxml2. OpenCV's FileStorage writes a sequence
// either as <_> children or as whitespace-separated numbers in an element's text;
// both appear in cascade files, so both readers are here.
#include <tinyxml2.h>

#include <cfloat>
#include <charconv>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "keystone/cascade.hpp"
#include "keystone/error.hpp"
#include "keystone/io.hpp"

namespace keystone {

namespace {

using tinyxml2::XMLElement;

// OpenCV reads stage thresholds this much lower, so that a sum equal to the
// threshold within float rounding still passes.
constexpr float kStageThresholdEps = 1e-5f;
constexpr int kMaxWindowSide = 1000000;  // OpenCV's own limit

class Reader {
 public:
  explicit Reader(const std::string& name) : name_(name) {}

  [[noreturn]] void fail(const std::string& what) const { throw InputError(name_ + ": " + what); }

  const XMLElement& child(const XMLElement& parent, const char* tag) const {
    const XMLElement* e = parent.FirstChildElement(tag);
    if (e == nullptr) fail(std::string("<") + parent.Name() + "> has no <" + tag + ">");
    return *e;
  }

  // The <_> items of a sequence element.
  std::vector<const XMLElement*> items(const XMLElement& sequence) const {
    std::vector<const XMLElement*> out;
    for (const XMLElement* e = sequence.FirstChildElement(); e != nullptr; e = e->NextSiblingElement()) {
      if (std::string_view(e->Name()) != "_") fail(std::string("unexpected <") + e->Name() + "> in <" + sequence.Name() + ">");
      out.push_back(e);
    }
    return out;
  }

  std::vector<std::string_view> tokens(const XMLElement& e) const {
    std::vector<std::string_view> out;
    const char* text = e.GetText();
    if (text == nullptr) return out;
    std::string_view s(text);
    std::size_t i = 0;
    while (i < s.size()) {
      while (i < s.size() && is_space(s[i])) ++i;
      std::size_t j = i;
      while (j < s.size() && !is_space(s[j])) ++j;
      if (j > i) out.push_back(s.substr(i, j - i));
      i = j;
    }
    return out;
  }

  int to_int(std::string_view token, const char* what) const {
    int value = 0;
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (ec != std::errc() || end != token.data() + token.size())
      fail(std::string(what) + ": expected an integer, found \"" + std::string(token) + "\"");
    return value;
  }

  double to_double(std::string_view token, const char* what) const {
    if (!token.empty() && token[0] == '+') token.remove_prefix(1);
    double value = 0;
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (ec != std::errc() || end != token.data() + token.size() || !std::isfinite(value))
      fail(std::string(what) + ": expected a finite number, found \"" + std::string(token) + "\"");
    return value;
  }

  // The single number an element holds.
  double number(const XMLElement& e) const {
    const auto t = tokens(e);
    if (t.size() != 1) fail(std::string("<") + e.Name() + "> must hold one number");
    return to_double(t[0], e.Name());
  }
  int integer(const XMLElement& e) const {
    const auto t = tokens(e);
    if (t.size() != 1) fail(std::string("<") + e.Name() + "> must hold one integer");
    return to_int(t[0], e.Name());
  }
  std::string word(const XMLElement& e) const {
    const auto t = tokens(e);
    return t.size() == 1 ? std::string(t[0]) : std::string();
  }

  // One rectangle "x y w h weight" of a feature.
  HaarRect rect(const XMLElement& e) const {
    const auto t = tokens(e);
    if (t.size() != 5) fail("a feature rectangle must hold 5 numbers (x y width height weight)");
    HaarRect r;
    r.x = to_int(t[0], "rectangle x");
    r.y = to_int(t[1], "rectangle y");
    r.width = to_int(t[2], "rectangle width");
    r.height = to_int(t[3], "rectangle height");
    r.weight = static_cast<float>(to_double(t[4], "rectangle weight"));
    return r;
  }

  HaarFeature feature(const XMLElement& e, bool drop_tiny_third_weight) const {
    HaarFeature f;
    const auto rects = items(child(e, "rects"));
    if (rects.empty() || rects.size() > f.rects.size()) fail("a Haar feature must have 1 to 3 rectangles");
    for (const XMLElement* r : rects) f.rects[static_cast<std::size_t>(f.rect_count++)] = rect(*r);
    // OpenCV's conversion of the old format drops a third rectangle of negligible weight.
    if (drop_tiny_third_weight && f.rect_count == 3 && std::fabs(f.rects[2].weight) < FLT_EPSILON) {
      f.rects[2] = HaarRect{};
      f.rect_count = 2;
    }
    if (const XMLElement* tilted = e.FirstChildElement("tilted")) f.tilted = integer(*tilted) != 0;
    return f;
  }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

  const std::string& name_;
};

float stage_threshold(double file_value) { return static_cast<float>(file_value) - kStageThresholdEps; }

void read_window(const Reader& in, int width, int height, HaarCascade& cascade) {
  if (width < 3 || height < 3 || width > kMaxWindowSide || height > kMaxWindowSide)
    in.fail("window size " + std::to_string(width) + "x" + std::to_string(height) + " is outside 3..1000000");
  cascade.window_width = width;
  cascade.window_height = height;
}

void read_current_format(const Reader& in, const XMLElement& root, HaarCascade& cascade) {
  const std::string stage_type = in.word(in.child(root, "stageType"));
  if (stage_type != "BOOST") in.fail("stage type \"" + stage_type + "\" is not supported (only BOOST)");
  const std::string feature_type = in.word(in.child(root, "featureType"));
  if (feature_type == "LBP" || feature_type == "HOG")
    in.fail(feature_type + " cascades are not supported: Keystone evaluates Haar features only");
  if (feature_type != "HAAR") in.fail("unknown feature type \"" + feature_type + "\"");
  read_window(in, in.integer(in.child(root, "width")), in.integer(in.child(root, "height")), cascade);
  const XMLElement& feature_params = in.child(root, "featureParams");
  if (const XMLElement* cats = feature_params.FirstChildElement("maxCatCount"); cats && in.integer(*cats) != 0)
    in.fail("categorical splits (maxCatCount > 0) are not supported for Haar features");

  for (const XMLElement* stage_element : in.items(in.child(root, "stages"))) {
    HaarStage stage;
    stage.threshold = stage_threshold(in.number(in.child(*stage_element, "stageThreshold")));
    stage.first_tree = static_cast<int>(cascade.trees.size());
    for (const XMLElement* weak : in.items(in.child(*stage_element, "weakClassifiers"))) {
      const auto node_tokens = in.tokens(in.child(*weak, "internalNodes"));
      const auto leaf_tokens = in.tokens(in.child(*weak, "leafValues"));
      if (node_tokens.empty() || node_tokens.size() % 4 != 0)
        in.fail("internalNodes must hold groups of 4 numbers (left right feature threshold)");
      HaarTree tree{static_cast<int>(cascade.nodes.size()), static_cast<int>(node_tokens.size() / 4),
                    static_cast<int>(cascade.leaves.size())};
      if (leaf_tokens.size() != static_cast<std::size_t>(tree.node_count) + 1)
        in.fail("a weak classifier with " + std::to_string(tree.node_count) + " nodes must have " +
                std::to_string(tree.node_count + 1) + " leafValues, not " + std::to_string(leaf_tokens.size()));
      for (std::size_t i = 0; i < node_tokens.size(); i += 4) {
        HaarNode node;
        node.left = in.to_int(node_tokens[i], "node left");
        node.right = in.to_int(node_tokens[i + 1], "node right");
        node.feature = in.to_int(node_tokens[i + 2], "node feature");
        node.threshold = static_cast<float>(in.to_double(node_tokens[i + 3], "node threshold"));
        cascade.nodes.push_back(node);
      }
      for (std::string_view t : leaf_tokens) cascade.leaves.push_back(static_cast<float>(in.to_double(t, "leaf value")));
      cascade.trees.push_back(tree);
    }
    stage.tree_count = static_cast<int>(cascade.trees.size()) - stage.first_tree;
    if (stage.tree_count == 0) in.fail("stage " + std::to_string(cascade.stages.size()) + " has no weak classifiers");
    cascade.stages.push_back(stage);
  }
  for (const XMLElement* f : in.items(in.child(root, "features"))) cascade.features.push_back(in.feature(*f, false));
}

void read_old_format(const Reader& in, const XMLElement& root, HaarCascade& cascade) {
  const auto size = in.tokens(in.child(root, "size"));
  if (size.size() != 2) in.fail("<size> must hold the window width and height");
  read_window(in, in.to_int(size[0], "window width"), in.to_int(size[1], "window height"), cascade);

  for (const XMLElement* stage_element : in.items(in.child(root, "stages"))) {
    HaarStage stage;
    stage.threshold = stage_threshold(in.number(in.child(*stage_element, "stage_threshold")));
    stage.first_tree = static_cast<int>(cascade.trees.size());
    for (const XMLElement* tree_element : in.items(in.child(*stage_element, "trees"))) {
      HaarTree tree{static_cast<int>(cascade.nodes.size()), 0, static_cast<int>(cascade.leaves.size())};
      int leaf_count = 0;
      // A child given as a value becomes the tree's next leaf (index -leaf), one given
      // as a node index stays an index.
      const auto child_index = [&](const XMLElement& node, const char* value_tag, const char* node_tag) {
        if (const XMLElement* value = node.FirstChildElement(value_tag)) {
          cascade.leaves.push_back(static_cast<float>(in.number(*value)));
          return -leaf_count++;
        }
        if (const XMLElement* index = node.FirstChildElement(node_tag)) return in.integer(*index);
        in.fail(std::string("a tree node has neither <") + value_tag + "> nor <" + node_tag + ">");
      };
      for (const XMLElement* node_element : in.items(*tree_element)) {
        HaarNode node;
        node.feature = static_cast<int>(cascade.features.size());
        cascade.features.push_back(in.feature(in.child(*node_element, "feature"), true));
        node.threshold = static_cast<float>(in.number(in.child(*node_element, "threshold")));
        node.left = child_index(*node_element, "left_val", "left_node");
        node.right = child_index(*node_element, "right_val", "right_node");
        cascade.nodes.push_back(node);
        ++tree.node_count;
      }
      if (tree.node_count == 0) in.fail("a tree has no nodes");
      if (leaf_count != tree.node_count + 1)
        in.fail("a tree with " + std::to_string(tree.node_count) + " nodes must have " +
                std::to_string(tree.node_count + 1) + " leaf values, not " + std::to_string(leaf_count));
      cascade.trees.push_back(tree);
    }
    stage.tree_count = static_cast<int>(cascade.trees.size()) - stage.first_tree;
    if (stage.tree_count == 0) in.fail("stage " + std::to_string(cascade.stages.size()) + " has no trees");
    cascade.stages.push_back(stage);
  }
}

}  // namespace

HaarCascade parse_haar_cascade(std::string_view xml, const std::string& name) {
  const Reader in(name);
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS)
    in.fail("malformed XML at line " + std::to_string(doc.ErrorLineNum()) + " (" + doc.ErrorName() + ")");
  const XMLElement* storage = doc.FirstChildElement("opencv_storage");
  if (storage == nullptr) in.fail("not an OpenCV cascade file (no <opencv_storage>)");
  const XMLElement* root = storage->FirstChildElement();
  if (root == nullptr) in.fail("<opencv_storage> is empty");

  HaarCascade cascade;
  const std::string_view type = root->Attribute("type_id") ? root->Attribute("type_id") : "";
  if (type == "opencv-haar-classifier" || (type.empty() && root->FirstChildElement("size") != nullptr))
    read_old_format(in, *root, cascade);
  else if (type == "opencv-cascade-classifier" || (type.empty() && root->FirstChildElement("stageType") != nullptr))
    read_current_format(in, *root, cascade);
  else
    in.fail("not a cascade classifier (type \"" + std::string(type) + "\")");
  try {
    cascade.validate();
  } catch (const InputError& e) {
    in.fail(e.what());
  }
  return cascade;
}

HaarCascade load_haar_cascade(const std::filesystem::path& path) {
  const std::vector<std::uint8_t> bytes = read_file(path);
  return parse_haar_cascade(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
                            path.string());
}

}  // namespace keystone
