#include <gtest/gtest.h>

#include <filesystem>

#include "faces/train_test_problem.hpp"
#include "faces/train_window.hpp"
#include "keystone/cascade_train.hpp"
#include "keystone/face_evaluate.hpp"
#include "keystone/faces.hpp"
#include "keystone/io.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

using test_support::throws_input_error;

void expect_equal_cascades(const HaarCascade& a, const HaarCascade& b) {
  ASSERT_EQ(a.window_width, b.window_width);
  ASSERT_EQ(a.window_height, b.window_height);
  ASSERT_EQ(a.stages.size(), b.stages.size());
  for (std::size_t s = 0; s < a.stages.size(); ++s) {
    EXPECT_EQ(a.stages[s].threshold, b.stages[s].threshold) << "stage " << s;
    EXPECT_EQ(a.stages[s].first_tree, b.stages[s].first_tree);
    EXPECT_EQ(a.stages[s].tree_count, b.stages[s].tree_count);
  }
  ASSERT_EQ(a.trees.size(), b.trees.size());
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  EXPECT_EQ(a.leaves, b.leaves);
  for (std::size_t n = 0; n < a.nodes.size(); ++n) {
    EXPECT_EQ(a.nodes[n].threshold, b.nodes[n].threshold);
    EXPECT_EQ(a.nodes[n].left, b.nodes[n].left);
    EXPECT_EQ(a.nodes[n].right, b.nodes[n].right);
    // Features compared by content: the writer renumbers them in order of use.
    const HaarFeature& fa = a.features[static_cast<std::size_t>(a.nodes[n].feature)];
    const HaarFeature& fb = b.features[static_cast<std::size_t>(b.nodes[n].feature)];
    EXPECT_EQ(fa.tilted, fb.tilted);
    ASSERT_EQ(fa.rect_count, fb.rect_count);
    for (int k = 0; k < fa.rect_count; ++k) {
      const HaarRect &ra = fa.rects[static_cast<std::size_t>(k)], &rb = fb.rects[static_cast<std::size_t>(k)];
      EXPECT_EQ(ra.x, rb.x);
      EXPECT_EQ(ra.y, rb.y);
      EXPECT_EQ(ra.width, rb.width);
      EXPECT_EQ(ra.height, rb.height);
      EXPECT_EQ(ra.weight, rb.weight);
    }
  }
}

TEST(CascadeTrain, FeatureSetsMatchOpenCVTraincascade) {
  // 162336 is the classic count of Viola-Jones' five prototypes at 24 x 24.
  EXPECT_EQ(haar_features(24, 24, HaarFeatureSet::basic).size(), 162336u);
  const auto core = haar_features(20, 20, HaarFeatureSet::core), all = haar_features(20, 20, HaarFeatureSet::all);
  EXPECT_GT(all.size(), core.size());
  // Every feature lies inside the window (validate checks each rectangle).
  HaarCascade c;
  c.window_width = c.window_height = 20;
  c.features = all;
  c.stages = {{0.f, 0, 1}};
  c.trees = {{0, 1, 0}};
  c.nodes = {{0, 0.f, 0, -1}};
  c.leaves = {-1.f, 1.f};
  EXPECT_NO_THROW(c.validate());
  int tilted = 0;
  for (const HaarFeature& f : all) tilted += f.tilted;
  EXPECT_EQ(static_cast<std::size_t>(tilted), all.size() - core.size());
}

TEST(CascadeTrain, LearnsBrightSquaresAndTheDetectorFindsThem) {
  const CascadeTrainParams p = test_problem::params(HaarFeatureSet::basic);
  const HaarCascade cascade = test_problem::train(p, 3);
  ASSERT_EQ(cascade.stages.size(), 3u);
  // Positives pass, noise mostly does not.
  const faces::WindowCascade evaluator(cascade);
  int accepted_positives = 0, accepted_noise = 0;
  for (const Image<Gray8>& w : test_problem::positives(100, 99))
    accepted_positives += evaluator.accepts(faces::window_tables(w, false));
  for (const Image<Gray8>& image : test_problem::negative_images(4, 98))
    accepted_noise += evaluator.accepts(faces::window_tables(image.view().sub({40, 40, 12, 12}), false));
  EXPECT_GE(accepted_positives, 95);
  EXPECT_LE(accepted_noise, 1);

  FaceDetector detector(cascade);
  FaceDetectParams dp;
  dp.min_neighbors = 1;
  const std::vector<Rect> found = detector.detect(test_problem::scene(5), dp);
  // The objects are the windows around the squares, as the positives were cut.
  const ImageScore s = score_detections(found, {{17, 17, 12, 12}, {54, 44, 24, 24}});
  EXPECT_EQ(s.true_positives, 2) << testing::PrintToString(found);
  EXPECT_LE(s.false_positives, 1);
}

TEST(CascadeTrain, XmlRoundTripGivesTheSameCascade) {
  CascadeTrainParams p = test_problem::params(HaarFeatureSet::all);
  p.boost = BoostType::discrete;
  const HaarCascade cascade = test_problem::train(p, 2);
  expect_equal_cascades(parse_haar_cascade(cascade_to_xml(cascade, p), "round trip"), cascade);
}

TEST(CascadeTrain, XmlRoundTripOfOpenCVsTreeCascade) {
  const std::filesystem::path path = "/usr/share/opencv4/haarcascades/haarcascade_frontalface_alt2.xml";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  const HaarCascade cascade = load_haar_cascade(path);
  expect_equal_cascades(parse_haar_cascade(cascade_to_xml(cascade, {}), "round trip"), cascade);
}

TEST(CascadeTrain, ResumingGivesTheSameCascadeAsOneRun) {
  const CascadeTrainParams p = test_problem::params(HaarFeatureSet::core);
  const HaarCascade whole = test_problem::train(p, 2);
  const HaarCascade first = test_problem::train(p, 1);
  const HaarCascade resumed = test_problem::train(p, 2, parse_haar_cascade(cascade_to_xml(first, p), "saved"));
  EXPECT_EQ(cascade_to_xml(resumed, p), cascade_to_xml(whole, p));
}

TEST(CascadeTrain, PositivesAreAugmentedWithMirrorShiftAndScale) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "keystone_train_positives";
  std::filesystem::create_directories(dir);
  Image<Gray8> image(60, 40);
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 60; ++x) image(x, y) = static_cast<Gray8>(x * 4);
  }
  write_png(dir / "a.png", image);
  CascadeTrainParams p;
  p.window_width = p.window_height = 12;
  p.samples_per_box = 4;
  // The second box reaches outside the image and is skipped.
  const auto windows = positive_windows({{dir / "a.png", {{10, 10, 24, 24}, {50, 30, 24, 24}}, {}}}, p);
  ASSERT_EQ(windows.size(), 4u);
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 12; ++x) EXPECT_EQ(windows[1](x, y), windows[0](11 - x, y));
  }
  EXPECT_LT(windows[0](0, 0), windows[0](11, 0));  // the gradient rises to the right
  std::filesystem::remove_all(dir);
}

TEST(CascadeTrain, RefusesBadParameters) {
  CascadeTrainParams p;
  p.min_hit_rate = 1.5;
  EXPECT_TRUE(throws_input_error([&] { p.validate(); }, "min hit rate"));
  p = {};
  p.window_width = 4;
  EXPECT_TRUE(throws_input_error([&] { p.validate(); }, "window size"));
  NegativeMiner tiny(std::vector<Image<Gray8>>{Image<Gray8>(5, 5)});
  std::int64_t tries = 0;
  EXPECT_TRUE(throws_input_error([&] { tiny.mine(HaarCascade{}, 12, 12, 10, 1, 100, tries); }, "no negative image"));
}

}  // namespace
}  // namespace keystone
