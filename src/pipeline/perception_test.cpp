#include <gtest/gtest.h>

#include <cmath>

#include "keystone/pipeline.hpp"
#include "regions/stereo_scene_test_util.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

using test::render;
using test::standard_shapes;
using test_support::throws_input_error;

StereoCalibration scene_calibration() { return test_support::ideal_calibration(200, 79.5, 59.5, 0.1, 160, 120); }

// The scene's shapes at twice the size, so that the regions, pooled by 2, see the
// shapes of the other tests.
Image<Rgb8> doubled(const Image<Rgb8>& image) {
  Image<Rgb8> big(image.width() * 2, image.height() * 2);
  for (int y = 0; y < big.height(); ++y) {
    for (int x = 0; x < big.width(); ++x) big(x, y) = image(x / 2, y / 2);
  }
  return big;
}

TEST(Perception, RegionsAndLinesOnEveryFrameWithTracksThatAge) {
  const Image<Rgb8> left = doubled(render(standard_shapes(), false)), right = doubled(render(standard_shapes(), true));
  PerceptionParams params;
  params.regions = params.lines = true;
  Perception perception(params, std::nullopt, scene_calibration());
  FramePerception frame;
  for (int i = 0; i < 3; ++i) frame = perception.process(left, right);
  ASSERT_TRUE(frame.regions.has_value());
  ASSERT_TRUE(frame.lines.has_value());
  EXPECT_FALSE(frame.faces.has_value());
  ASSERT_EQ(frame.tracks.size(), frame.lines->left.size());
  int old_tracks = 0;
  for (const TrackedSegment& t : frame.tracks) old_tracks += t.age == 3 ? 1 : 0;
  EXPECT_GT(old_tracks, 0) << "a still scene keeps its tracks";

  const nlohmann::json record = perception_record(frame, perception.calibration());
  EXPECT_EQ(record["width"], 320);
  ASSERT_FALSE(record["regions"]["matches"].empty());
  // The red rectangle: centroid (30, 17) and disparity 6 in the scene, twice that here.
  bool found_rectangle = false;
  for (const nlohmann::json& m : record["regions"]["matches"]) {
    const double x = m["centroid"][0], y = m["centroid"][1], d = m["disparity"];
    if (std::abs(x - 60.5) < 2 && std::abs(y - 34.5) < 2) {
      found_rectangle = true;
      EXPECT_NEAR(d, 12, 1);
      // Depth from the calibration, which describes 160 px wide views: f = 400 here.
      EXPECT_NEAR(m["depth_m"].get<double>(), 400 * 0.1 / d, 1e-9);
    }
  }
  EXPECT_TRUE(found_rectangle) << record["regions"].dump();
  ASSERT_FALSE(record["lines"]["matches"].empty());
  for (const char* key : {"gray", "regions", "lines", "tracking", "total"})
    EXPECT_TRUE(record["timing_ms"].contains(key)) << key;
  EXPECT_FALSE(record.contains("faces"));
}

// The second thread changes when the regions run, not what they find.
TEST(Perception, TwoThreadsFindWhatOneFinds) {
  const Image<Rgb8> left = doubled(render(standard_shapes(), false)), right = doubled(render(standard_shapes(), true));
  PerceptionParams params;
  params.regions = params.lines = true;
  const auto record = [&](int threads) {
    params.threads = threads;
    Perception perception(params, std::nullopt, scene_calibration());
    perception.process(left, right);
    nlohmann::json r = perception_record(perception.process(left, right), perception.calibration());
    r.erase("timing_ms");
    return r;
  };
  EXPECT_EQ(record(1), record(2));
}

// Gray frames skip the expansion to RGB and back, not any of the results.
TEST(Perception, GrayFramesFindWhatTheirColourExpansionFinds) {
  const Image<Gray8> left = to_gray(doubled(render(standard_shapes(), false)));
  const Image<Gray8> right = to_gray(doubled(render(standard_shapes(), true)));
  PerceptionParams params;
  params.regions = params.lines = true;
  const auto record = [&](const Photo& l, const Photo& r) {
    Perception perception(params, std::nullopt, scene_calibration());
    perception.process(l, r);
    nlohmann::json result = perception_record(perception.process(l, r), perception.calibration());
    result.erase("timing_ms");
    return result;
  };
  const nlohmann::json gray = record(Photo(left), Photo(right));
  EXPECT_FALSE(gray["regions"]["matches"].empty());
  EXPECT_FALSE(gray["lines"]["matches"].empty());
  EXPECT_EQ(gray, record(Photo(to_rgb(left)), Photo(to_rgb(right))));
  Perception perception(params, std::nullopt, scene_calibration());
  EXPECT_TRUE(throws_input_error([&] { perception.process(Photo(left), Photo(to_rgb(right))); }, "one view is gray"));
}

// Odometry rides on the line perception: a still scene gives a still camera.
TEST(Perception, OdometryFromTheLineTracks) {
  const Image<Rgb8> left = doubled(render(standard_shapes(), false)), right = doubled(render(standard_shapes(), true));
  PerceptionParams params;
  params.lines = params.odometry = true;
  Perception perception(params, std::nullopt, scene_calibration());
  FramePerception frame;
  for (int i = 0; i < 3; ++i) frame = perception.process(left, right);
  ASSERT_TRUE(frame.odometry.has_value());
  EXPECT_GT(frame.odometry->features, 0);
  EXPECT_LT(frame.odometry->pose.translation().norm(), 1e-3);
  const nlohmann::json record = perception_record(frame, perception.calibration());
  EXPECT_EQ(record["odometry"]["pose"].size(), 12u);
  EXPECT_TRUE(record["timing_ms"].contains("odometry"));

  EXPECT_TRUE(throws_input_error([&] { Perception(params, std::nullopt, std::nullopt); },
                                               "odometry: needs a calibration"));
  params.lines = false;
  EXPECT_TRUE(throws_input_error([&] { Perception(params, std::nullopt, scene_calibration()); },
                                               "odometry: needs the line perception"));
}

TEST(Perception, RefusesBadParametersAndViewsOfDifferentSizes) {
  PerceptionParams params;
  params.region_scale = 0;
  EXPECT_TRUE(throws_input_error([&] { Perception(params, std::nullopt, std::nullopt); },
                                               "region scale"));
  params.region_scale = 2;
  params.threads = 3;
  EXPECT_TRUE(throws_input_error([&] { Perception(params, std::nullopt, std::nullopt); }, "threads"));
  params.threads = 1;
  params.lines = true;
  Perception perception(params, std::nullopt, std::nullopt);
  EXPECT_TRUE(throws_input_error(
      [&] { perception.process(Image<Rgb8>(40, 30), Image<Rgb8>(41, 30)); }, "differ in size"));
}

}  // namespace
}  // namespace keystone
