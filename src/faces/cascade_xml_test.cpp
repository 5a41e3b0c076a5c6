#include <gtest/gtest.h>

#include <cstdlib>
#include <random>
#include <string>
#include <utility>

#include "keystone/cascade.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

using test_support::throws_input_error;

// A 4 x 4 current-format cascade: two stages, a stump and a two-node tree.
std::string current_format(const std::string& features = "<_><rects><_>0 0 2 4 -1.</_><_>2 0 2 4 1.</_></rects></_>"
                                                         "<_><rects><_>2 0 2 2 -1.</_><_>2 0 1 1 2.</_></rects><tilted>1</tilted></_>",
                           const std::string& second_nodes = "1 -1 1 0.5 0 -2 0 -0.25",
                           const std::string& feature_type = "HAAR") {
  return "<?xml version=\"1.0\"?><opencv_storage><cascade type_id=\"opencv-cascade-classifier\">"
         "<stageType>BOOST</stageType><featureType>" + feature_type + "</featureType><height>4</height><width>4</width>"
         "<featureParams><maxCatCount>0</maxCatCount></featureParams><stages>"
         "<_><stageThreshold>-1.5</stageThreshold><weakClassifiers>"
         "<_><internalNodes>0 -1 0 2.5e-01</internalNodes><leafValues>-1. 1.</leafValues></_></weakClassifiers></_>"
         "<_><stageThreshold>0.5</stageThreshold><weakClassifiers>"
         "<_><internalNodes>" + second_nodes + "</internalNodes><leafValues>0.1 0.2 0.3</leafValues></_>"
         "</weakClassifiers></_></stages><features>" + features + "</features></cascade></opencv_storage>";
}

TEST(FaceCascade, ReadsTheCurrentFormat) {
  const HaarCascade c = parse_haar_cascade(current_format(), "test");
  EXPECT_EQ(c.window_width, 4);
  EXPECT_EQ(c.window_height, 4);
  ASSERT_EQ(c.stages.size(), 2u);
  EXPECT_EQ(c.stages[0].threshold, -1.5f - 1e-5f);  // OpenCV's margin
  EXPECT_EQ(c.stages[1].first_tree, 1);
  ASSERT_EQ(c.trees.size(), 2u);
  EXPECT_EQ(c.trees[1].node_count, 2);
  EXPECT_EQ(c.trees[1].first_leaf, 2);
  ASSERT_EQ(c.nodes.size(), 3u);
  EXPECT_EQ(c.nodes[1].left, 1);
  EXPECT_EQ(c.nodes[1].right, -1);
  EXPECT_EQ(c.nodes[2].right, -2);
  EXPECT_FLOAT_EQ(c.nodes[0].threshold, 0.25f);
  ASSERT_EQ(c.features.size(), 2u);
  EXPECT_EQ(c.features[0].rect_count, 2);
  EXPECT_FALSE(c.features[0].tilted);
  EXPECT_TRUE(c.features[1].tilted);
  EXPECT_EQ(c.features[1].rects[1].weight, 2.f);
  EXPECT_FALSE(c.stumps_only());
  EXPECT_TRUE(c.has_tilted_features());
}

TEST(FaceCascade, ReadsTheOldFormatAsOpenCvConvertsIt) {
  const std::string xml =
      "<opencv_storage><plate type_id=\"opencv-haar-classifier\"><size>6 3</size><stages><_><trees>"
      "<_><_><feature><rects><_>0 0 6 3 -1.</_><_>2 0 2 3 3.</_><_>0 0 1 1 1e-9</_></rects><tilted>0</tilted></feature>"
      "<threshold>0.1</threshold><left_val>-0.5</left_val><right_node>1</right_node></_>"
      "<_><feature><rects><_>2 0 1 1 -1.</_><_>2 0 1 1 2.</_></rects><tilted>1</tilted></feature>"
      "<threshold>-0.2</threshold><left_val>0.25</left_val><right_val>0.75</right_val></_></_>"
      "</trees><stage_threshold>0.3</stage_threshold><parent>-1</parent><next>-1</next></_></stages></plate>"
      "</opencv_storage>";
  const HaarCascade c = parse_haar_cascade(xml, "old");
  EXPECT_EQ(c.window_width, 6);
  EXPECT_EQ(c.window_height, 3);
  ASSERT_EQ(c.nodes.size(), 2u);
  EXPECT_EQ(c.nodes[0].left, 0);   // leaf 0
  EXPECT_EQ(c.nodes[0].right, 1);  // node 1
  EXPECT_EQ(c.nodes[1].left, -1);
  EXPECT_EQ(c.nodes[1].right, -2);
  EXPECT_EQ(c.leaves, (std::vector<float>{-0.5f, 0.25f, 0.75f}));
  EXPECT_EQ(c.features[0].rect_count, 2);  // the negligible third rectangle is dropped
  EXPECT_TRUE(c.features[1].tilted);
}

TEST(FaceCascade, RefusesMalformedAndInconsistentFilesWithOneLine) {
  const std::string good = current_format();
  const struct {
    std::string xml, mention;
  } cases[] = {
      {"", "malformed XML"},
      {good.substr(0, good.size() / 2), "malformed XML"},
      {"<opencv_storage></opencv_storage>", "empty"},
      {"<other/>", "no <opencv_storage>"},
      {current_format("<_><rects><_>0 0 2 4 -1.</_></rects></_>"), "refers to feature 1 of 1"},
      {current_format("<_><rects><_>3 0 2 4 -1.</_></rects></_><_><rects><_>0 0 1 1 1.</_></rects></_>"), "outside"},
      {current_format("<_><rects><_>0 0 1 1 1.</_></rects></_><_><rects><_>0 0 2 2 1.</_></rects><tilted>1</tilted></_>"),
       "tilted rectangle outside"},
      {current_format("<_><rects><_>0 0 1 1 x</_></rects></_><_><rects><_>0 0 1 1 1.</_></rects></_>"), "rectangle weight"},
      {current_format("<_><rects><_>0 0 1 1 1.</_><_>0 0 1 1 1.</_><_>0 0 1 1 1.</_><_>0 0 1 1 1.</_></rects></_>"),
       "1 to 3 rectangles"},
      {current_format(), ""},
      {current_format(std::string(), "1 -1 1 0.5 0 -2 0"), "groups of 4"},
      {current_format(std::string("<_><rects><_>0 0 1 1 1.</_></rects></_><_><rects><_>0 0 1 1 1.</_></rects></_>"),
                      "2 -1 1 0.5 0 -2 0 -0.25"),
       "child index 2"},
      {current_format(std::string("<_><rects><_>0 0 1 1 1.</_></rects></_><_><rects><_>0 0 1 1 1.</_></rects></_>"),
                      "1 -1 1 0.5 0 -3 0 -0.25"),
       "child index -3"},
      // UBSan findings in the fuzz build: coordinates whose sums overflow int, a child index without a negation.
      {current_format("<_><rects><_>2147483000 0 2000 4 -1.</_></rects></_><_><rects><_>0 0 1 1 1.</_></rects></_>"),
       "outside"},
      {current_format("<_><rects><_>0 0 1 1 1.</_></rects></_>"
                      "<_><rects><_>2 2147483647 1 2 1.</_></rects><tilted>1</tilted></_>"),
       "tilted rectangle outside"},
      {current_format(std::string("<_><rects><_>0 0 1 1 1.</_></rects></_><_><rects><_>0 0 1 1 1.</_></rects></_>"),
                      "1 -1 1 0.5 0 -2147483648 0 -0.25"),
       "child index -2147483648"},
      {current_format(std::string("<_><rects><_>0 0 1 1 1.</_></rects></_>"), "1 -1 0 0.5 0 -2 0 -0.25", "LBP"),
       "LBP cascades are not supported"},
      {current_format(std::string("<_><rects><_>0 0 1 1 1.</_></rects></_>"), "1 -1 0 0.5 0 -2 0 -0.25", "EDGES"),
       "unknown feature type"},
  };
  for (const auto& c : cases) {
    if (c.mention.empty()) continue;  // the unmodified cascade, for reference
    EXPECT_TRUE(throws_input_error([&] { parse_haar_cascade(c.xml, "bad.xml"); }, c.mention)) << c.xml;
    try {
      parse_haar_cascade(c.xml, "bad.xml");
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind("bad.xml: ", 0), 0u) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  }
}

TEST(FaceCascade, MissingFileIsAnInputError) {
  EXPECT_TRUE(throws_input_error([] { load_haar_cascade("/nonexistent/cascade.xml"); }, "/nonexistent/cascade.xml"));
}

// The rotated table against its definition, on every entry of small random images.
TEST(FaceTiltedIntegral, MatchesTheDefinition) {
  std::mt19937 rng(7);
  for (const auto& [w, h] : {std::pair{1, 1}, std::pair{1, 6}, std::pair{6, 1}, std::pair{2, 3}, std::pair{11, 8}}) {
    Image<Gray8> image(w, h);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) image(x, y) = static_cast<Gray8>(rng() & 255);
    }
    const Image<std::uint32_t> table = tilted_integral(image);
    ASSERT_EQ(table.width(), w + 1);
    ASSERT_EQ(table.height(), h + 1);
    for (int Y = 0; Y <= h; ++Y) {
      for (int X = 0; X <= w; ++X) {
        std::uint32_t expected = 0;
        for (int y = 0; y < Y; ++y) {
          for (int x = 0; x < w; ++x) {
            if (std::abs(x - X + 1) <= Y - 1 - y) expected += image(x, y);
          }
        }
        ASSERT_EQ(table(X, Y), expected) << w << "x" << h << " at " << X << "," << Y;
      }
    }
  }
}

}  // namespace
}  // namespace keystone
