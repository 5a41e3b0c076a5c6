// Tests on the shared Middlebury data; each skips with a message when the data is
// not there (KEYSTONE_DATA, default ../shared/data).
#include "keystone/dataset.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "keystone/error.hpp"
#include "keystone/evaluate.hpp"
#include "keystone/io.hpp"
#include "keystone/regions.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

std::filesystem::path middlebury() { return data_root() / "middlebury"; }

#define SKIP_WITHOUT_DATA()                                                                           \
  if (!std::filesystem::is_directory(middlebury())) {                                                  \
    GTEST_SKIP() << "shared data not found at " << middlebury() << " (set KEYSTONE_DATA)"; \
  }

const SceneRef& scene(const std::vector<SceneRef>& scenes, const std::string& name) {
  for (const SceneRef& s : scenes) {
    if (s.name == name) return s;
  }
  throw InputError("no scene " + name);
}

// Found by the bad-input matrix (tests/bad_input_test.cpp): a mask smaller than the
// images was read out of bounds.
TEST(Dataset, RefusesAMaskOfAnotherSize) {
  const test_support::TempDir root;
  const std::filesystem::path folder = root / "2014-quarter" / "Box";
  std::filesystem::create_directories(folder);
  write_png(folder / "im0.png", Image<Gray8>(16, 12, 90));
  write_png(folder / "im1.png", Image<Gray8>(16, 12, 90));
  write_pfm(folder / "disp0GT.pfm", Image<GrayF>(16, 12, 3.0f));
  write_png(folder / "mask0nocc.png", Image<Gray8>(8, 12, 255));
  const std::vector<SceneRef> scenes = find_middlebury_scenes(root.path(), {"2014-quarter"});
  ASSERT_EQ(scenes.size(), 1u);
  EXPECT_TRUE(test_support::throws_input_error([&] { load_scene(scenes[0]); }, "mask and image differ in size"));
}

TEST(Dataset, FindsEveryLayout) {
  SKIP_WITHOUT_DATA();
  for (const auto layout : kMiddleburyLayouts) {
    const auto scenes = find_middlebury_scenes(middlebury(), {std::string(layout)});
    EXPECT_FALSE(scenes.empty()) << layout;
    for (const SceneRef& s : scenes) EXPECT_EQ(s.layout, layout);
  }
}

TEST(Dataset, LoadsGroundTruthOfEachLayout) {
  SKIP_WITHOUT_DATA();
  const auto scenes = find_middlebury_scenes(middlebury());
  // One scene per layout, with its documented disparity range.
  const std::vector<std::pair<std::string, double>> cases = {{"v2/tsukuba", 15},
                                                             {"2001/sawtooth", 20},
                                                             {"2003/Teddy", 64},
                                                             {"2005-2006-third/Art", 80},
                                                             {"2014-quarter/Adirondack", 80}};
  for (const auto& [name, max_disparity] : cases) {
    const StereoScene s = load_scene(scene(scenes, name));
    ASSERT_EQ(s.disparity.width(), s.left.width()) << name;
    std::size_t known = 0, evaluated = 0;
    for (std::size_t i = 0; i < s.disparity.size(); ++i) {
      const float d = s.disparity.data()[i];
      if (std::isfinite(d)) {
        ++known;
        EXPECT_GE(d, 0.0f) << name;
        EXPECT_LE(d, max_disparity) << name;
      }
      evaluated += s.evaluated.data()[i] != 0;
    }
    EXPECT_GT(known, s.disparity.size() / 2) << name;
    EXPECT_GT(evaluated, s.disparity.size() / 3) << name;
    EXPECT_LE(evaluated, known) << name;
  }
}

TEST(Dataset, RegionStereoOnTsukubaMeetsItsAccuracy) {
  SKIP_WITHOUT_DATA();
  const StereoScene s = load_scene(scene(find_middlebury_scenes(middlebury(), {"v2"}), "v2/tsukuba"));
  const RegionStereoResult result = region_stereo(s.left, s.right, RegionStereoParams::robot());
  const RegionMatchAccuracy acc = evaluate_region_matches(result, s.disparity);
  EXPECT_GE(acc.matches, 30);
  EXPECT_GE(acc.fraction(), 0.85);
}

TEST(Dataset, ColorCorrectionRepairsMotorcycleExposure) {
  SKIP_WITHOUT_DATA();
  const StereoScene s =
      load_scene(scene(find_middlebury_scenes(middlebury(), {"2014-quarter"}), "2014-quarter/MotorcycleE"));
  const Image<Rgb8> corrected = apply_color_correction(s.right, estimate_color_correction(s.left, s.right));
  const double before = photometric_error(s.left, s.right, s.disparity, s.evaluated);
  const double after = photometric_error(s.left, corrected, s.disparity, s.evaluated);
  EXPECT_LT(after, 0.5 * before);
}

}  // namespace
}  // namespace keystone
