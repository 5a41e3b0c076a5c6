#include <gtest/gtest.h>

#include <string>

#include "faces/resize.hpp"
#include "keystone/faces.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

using test_support::throws_input_error;

// One stage, one stump on an 8 x 8 window: passes where the left half is darker
// than the right half by more than a tenth of the normalised contrast.
HaarCascade edge_cascade() {
  const std::string xml =
      "<opencv_storage><cascade><stageType>BOOST</stageType><featureType>HAAR</featureType>"
      "<height>8</height><width>8</width><featureParams><maxCatCount>0</maxCatCount></featureParams>"
      "<stages><_><stageThreshold>0.5</stageThreshold><weakClassifiers>"
      "<_><internalNodes>0 -1 0 0.1</internalNodes><leafValues>0. 1.</leafValues></_>"
      "</weakClassifiers></_></stages><features>"
      "<_><rects><_>0 0 8 8 -1.</_><_>4 0 4 8 2.</_></rects></_></features></cascade></opencv_storage>";
  return parse_haar_cascade(xml, "edge");
}

// Dark on the left of column `edge`, bright from it on.
Image<Gray8> step_image(int width, int height, int edge) {
  Image<Gray8> image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) image(x, y) = x < edge ? 40 : 200;
  }
  return image;
}

FaceDetectParams one_scale_raw() {
  FaceDetectParams p;
  p.min_neighbors = 0;
  p.max_size = {8, 8};
  return p;
}

TEST(FaceDetect, FlatImagesHaveNoDetectionsBecauseOfTheVarianceRule) {
  FaceDetector detector(edge_cascade());
  EXPECT_TRUE(detector.detect(Image<Gray8>(40, 30, 128), one_scale_raw()).empty());
}

TEST(FaceDetect, RawHitsLieOnTheTwoPixelGridAroundTheEdge) {
  FaceDetector detector(edge_cascade());
  const std::vector<Rect> hits = detector.detect(step_image(40, 20, 20), one_scale_raw());
  ASSERT_FALSE(hits.empty());
  for (const Rect& r : hits) {
    EXPECT_EQ(r.width, 8);
    EXPECT_EQ(r.height, 8);
    EXPECT_EQ(r.x % 2, 0);
    EXPECT_EQ(r.y % 2, 0);
    // The window must straddle the edge with more bright than dark: its variance
    // rule and feature both need the edge inside.
    EXPECT_GT(r.x + 8, 20);
    EXPECT_LT(r.x, 20);
  }
}

TEST(FaceDetect, WindowsLargerThanTheImageFindNothing) {
  FaceDetector detector(edge_cascade());
  EXPECT_TRUE(detector.detect(step_image(7, 20, 3)).empty());
}

TEST(FaceDetect, GroupingKeepsWellSupportedClustersOnly) {
  FaceDetector detector(edge_cascade());
  FaceDetectParams grouped;
  const std::vector<Rect> raw = detector.detect(step_image(64, 64, 32), [] {
    FaceDetectParams p;
    p.min_neighbors = 0;
    return p;
  }());
  EXPECT_EQ(detector.detect(step_image(64, 64, 32), grouped), group_rectangles(raw, 3));
}

TEST(FaceDetect, ParametersAreValidated) {
  FaceDetector detector(edge_cascade());
  const Image<Gray8> image = step_image(20, 20, 10);
  FaceDetectParams p;
  p.scale_factor = 1.0;
  EXPECT_TRUE(throws_input_error([&] { detector.detect(image, p); }, "scale factor"));
  p = {};
  p.min_neighbors = -1;
  EXPECT_TRUE(throws_input_error([&] { detector.detect(image, p); }, "min neighbours"));
  p = {};
  p.min_size = {-1, 5};
  EXPECT_TRUE(throws_input_error([&] { detector.detect(image, p); }, "sizes"));
}

TEST(FaceDetect, HandBuiltCascadesAreValidated) {
  HaarCascade c = edge_cascade();
  c.nodes[0].feature = 3;
  EXPECT_TRUE(throws_input_error([&] { FaceDetector d(c); }, "refers to feature 3"));
}

TEST(FaceGroup, AveragesSimilarBoxesAndDropsWeakClusters) {
  const std::vector<Rect> rects = {{10, 10, 20, 20}, {11, 10, 20, 20}, {10, 12, 21, 21}, {12, 11, 20, 20},
                                   {100, 100, 20, 20}};
  const std::vector<Rect> groups = group_rectangles(rects, 3);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0], (Rect{11, 11, 20, 20}));  // 43/4, 43/4, 81/4, 81/4 rounded
  EXPECT_EQ(group_rectangles(rects, 0), rects);
  EXPECT_TRUE(group_rectangles(rects, 4).empty());
}

TEST(FaceGroup, DropsASmallBoxInsideABetterSupportedOne) {
  std::vector<Rect> rects;
  for (int i = 0; i < 6; ++i) rects.push_back({0, 0, 100, 100});
  for (int i = 0; i < 4; ++i) rects.push_back({40, 40, 20, 20});
  const std::vector<Rect> groups = group_rectangles(rects, 2);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0], (Rect{0, 0, 100, 100}));
}

TEST(FaceResize, SameSizeCopiesAndHalvingAveragesWithRounding) {
  Image<Gray8> src(4, 2);
  const Gray8 values[] = {0, 1, 10, 20, 3, 4, 30, 41};
  for (int i = 0; i < 8; ++i) src(i % 4, i / 4) = values[i];
  faces::ResizeScratch scratch;
  Image<Gray8> same(4, 2);
  faces::resize_linear_exact(src, same, scratch);
  EXPECT_EQ(std::vector<Gray8>(same.data(), same.data() + 8), std::vector<Gray8>(values, values + 8));
  Image<Gray8> half(2, 1);
  faces::resize_linear_exact(src, half, scratch);
  EXPECT_EQ(half(0, 0), (0 + 1 + 3 + 4 + 2) / 4);
  EXPECT_EQ(half(1, 0), (10 + 20 + 30 + 41 + 2) / 4);
}

TEST(FaceResize, ConstantImagesStayConstantAtAnyScale) {
  const Image<Gray8> src(13, 7, 77);
  faces::ResizeScratch scratch;
  for (const auto& [w, h] : {std::pair{5, 3}, std::pair{40, 21}, std::pair{1, 1}, std::pair{13, 8}}) {
    Image<Gray8> dst(w, h);
    faces::resize_linear_exact(src, dst, scratch);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) EXPECT_EQ(dst(x, y), 77);
    }
  }
}

}  // namespace
}  // namespace keystone
