#include <gtest/gtest.h>

#include "keystone/face_evaluate.hpp"

namespace keystone {
namespace {

TEST(FaceEvaluate, IntersectionOverUnion) {
  EXPECT_DOUBLE_EQ(intersection_over_union({0, 0, 10, 10}, {0, 0, 10, 10}), 1.0);
  EXPECT_DOUBLE_EQ(intersection_over_union({0, 0, 10, 10}, {5, 0, 10, 10}), 50.0 / 150.0);
  EXPECT_DOUBLE_EQ(intersection_over_union({0, 0, 10, 10}, {10, 0, 10, 10}), 0.0);
}

TEST(FaceEvaluate, MatchRuleAcceptsLargerBoxesAroundTheFace) {
  const Rect face{100, 100, 40, 40};
  EXPECT_TRUE(detection_matches({102, 98, 40, 42}, face));  // IoU >= 0.5
  // An OpenCV-style box 1.5 times the tight annotation: IoU 0.44, centre inside.
  EXPECT_TRUE(detection_matches({90, 90, 60, 60}, face));
  EXPECT_FALSE(detection_matches({70, 70, 100, 100}, face));  // 2.5 times larger
  EXPECT_FALSE(detection_matches({130, 130, 40, 40}, face));  // centre outside
  EXPECT_FALSE(detection_matches({110, 110, 15, 15}, face));  // under half the side
}

TEST(FaceEvaluate, MatchesOneToOneGreedily) {
  const std::vector<Rect> faces = {{0, 0, 20, 20}, {100, 0, 20, 20}};
  // Two detections on the first face: the better one matches, the other is false.
  const ImageScore s = score_detections({{2, 0, 20, 20}, {0, 0, 20, 20}, {300, 300, 20, 20}}, faces);
  EXPECT_EQ(s.faces, 2);
  EXPECT_EQ(s.detections, 3);
  EXPECT_EQ(s.true_positives, 1);
  EXPECT_EQ(s.false_positives, 2);
}

TEST(FaceEvaluate, DetectionsOnIgnoredBoxesAreNotCounted) {
  const ImageScore s = score_detections({{0, 0, 20, 20}, {50, 50, 20, 20}}, {}, {{50, 50, 20, 20}});
  EXPECT_EQ(s.faces, 0);
  EXPECT_EQ(s.false_positives, 1);
}

}  // namespace
}  // namespace keystone
