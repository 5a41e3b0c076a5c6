#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "keystone/calibration.hpp"
#include "keystone/dataset.hpp"
#include "keystone/error.hpp"
#include "keystone/face_distance.hpp"
#include "keystone/face_scene.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

namespace fs = std::filesystem;
using test_support::throws_input_error;

// A smooth random texture: sums of sines at incommensurate frequencies, so a
// shifted copy can be sampled exactly at any subpixel offset.
double texture_at(double x, double y) {
  return 128 + 40 * std::sin(0.31 * x + 0.17 * y) + 30 * std::sin(0.53 * x - 0.29 * y + 1.0) +
         20 * std::sin(0.11 * x + 0.47 * y + 2.0) + 15 * std::sin(0.83 * x + 0.05 * y + 0.5);
}

// The left view of a scene whose right view sees everything `disparity` px further
// left and `dy` rows lower.
std::pair<Image<Gray8>, Image<Gray8>> shifted_pair(double disparity, double dy, int width = 200, int height = 80) {
  Image<Gray8> left(width, height), right(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      left(x, y) = static_cast<Gray8>(std::lround(texture_at(x, y)));
      right(x, y) = static_cast<Gray8>(std::lround(texture_at(x + disparity, y - dy)));
    }
  }
  return {std::move(left), std::move(right)};
}

TEST(FaceDistance, FindsASubpixelShift) {
  for (const double disparity : {12.0, 12.3, 27.7, 40.5}) {
    const auto [left, right] = shifted_pair(disparity, 0);
    const PatchMatch m = match_patch(left, right, Rect{100, 20, 40, 40});
    ASSERT_TRUE(m.found);
    EXPECT_NEAR(m.disparity, disparity, 0.1);
    EXPECT_EQ(m.dy, 0);
    EXPECT_GT(m.score, 0.95);
  }
}

TEST(FaceDistance, UniqueTextureMatchesWithHighConfidence) {
  // Random pixels: nothing but the true shift correlates.
  std::mt19937 rng(7);
  Image<Gray8> left(200, 60), right(200, 60);
  for (int y = 0; y < 60; ++y) {
    for (int x = 0; x < 200; ++x) left(x, y) = static_cast<Gray8>(rng() % 256);
  }
  for (int y = 0; y < 60; ++y) {
    for (int x = 0; x < 200; ++x) right(x, y) = x + 17 < 200 ? left(x + 17, y) : 0;
  }
  const PatchMatch m = match_patch(left, right, Rect{100, 15, 30, 30});
  ASSERT_TRUE(m.found);
  EXPECT_NEAR(m.disparity, 17, 0.05);  // the parabola through uneven neighbours moves a little
  EXPECT_GT(m.score, 0.99);
  EXPECT_GT(m.confidence, 0.7);
}

TEST(FaceDistance, SearchesTheVerticalBand) {
  const auto [left, right] = shifted_pair(20, 2);
  const PatchMatch m = match_patch(left, right, Rect{100, 20, 40, 40});
  ASSERT_TRUE(m.found);
  EXPECT_EQ(m.dy, 2);
  EXPECT_NEAR(m.disparity, 20, 0.1);
  FaceDistanceParams narrow;
  narrow.vertical_tolerance = 0;
  EXPECT_LT(match_patch(left, right, Rect{100, 20, 40, 40}, narrow).score, m.score);
}

TEST(FaceDistance, RepeatedTextureHasLowConfidence) {
  // Vertical stripes of period 8: every 8 px of disparity matches as well.
  Image<Gray8> left(200, 60), right(200, 60);
  for (int y = 0; y < 60; ++y) {
    for (int x = 0; x < 200; ++x) {
      left(x, y) = static_cast<Gray8>(128 + 100 * std::sin(2 * M_PI * x / 8.0));
      right(x, y) = static_cast<Gray8>(128 + 100 * std::sin(2 * M_PI * (x + 10) / 8.0));
    }
  }
  const PatchMatch m = match_patch(left, right, Rect{120, 10, 30, 30});
  ASSERT_TRUE(m.found);
  EXPECT_GT(m.second_score, 0.9);
  EXPECT_LT(m.confidence, 0.3);
}

TEST(FaceDistance, FlatPatchesAndBadInputsAreRefused) {
  const Image<Gray8> flat(100, 50, 90);
  EXPECT_FALSE(match_patch(flat, flat, Rect{50, 10, 20, 20}).found);
  EXPECT_TRUE(throws_input_error([&] { (void)match_patch(flat, Image<Gray8>(99, 50), Rect{50, 10, 20, 20}); }, "differ in size"));
  EXPECT_TRUE(throws_input_error([&] { (void)match_patch(flat, flat, Rect{90, 10, 20, 20}); }, "not inside the left image"));
  FaceDistanceParams p;
  p.patch_fraction = 0;
  EXPECT_TRUE(throws_input_error([&] { p.validate(); }, "patch fraction"));
  p = {};
  p.vertical_tolerance = -1;
  EXPECT_TRUE(throws_input_error([&] { p.validate(); }, "vertical tolerance"));
}

TEST(FaceDistance, PatchIsTheCentreOfTheBox) {
  EXPECT_EQ(face_patch(Rect{10, 20, 100, 50}, 0.6), (Rect{30, 30, 60, 30}));
  EXPECT_EQ(face_patch(Rect{10, 20, 4, 4}, 0.5), (Rect{10, 20, 3, 3}));
  EXPECT_EQ(face_patch(Rect{10, 20, 2, 2}, 0.5), (Rect{10, 20, 2, 2}));
}

// The rendered pair's face plane sits at its nominal disparity: matching the
// annotated box itself (no detector) recovers it.
// Two measured faces for the approach controller: camera fx 500, cx 319.5.
std::vector<FaceDistance> two_faces(double near_m, double far_m) {
  std::vector<FaceDistance> faces(2);
  faces[0].box = {400, 100, 60, 60}, faces[0].distance_m = far_m;
  faces[1].box = {100, 100, 40, 40}, faces[1].distance_m = near_m;
  for (FaceDistance& f : faces) f.match.found = true, f.match.confidence = 0.8;
  return faces;
}

StereoCalibration approach_camera() { return test_support::ideal_calibration(500, 319.5, 239.5, 0.1); }

TEST(Approach, FollowsTheNearestFaceProportionallyWithinLimits) {
  ApproachParams p;
  p.desired_distance_m = 1.0;
  const ApproachCommand c = approach(two_faces(1.4, 3.0), approach_camera(), p);
  EXPECT_EQ(c.target, 1);
  EXPECT_NEAR(c.distance_error_m, 0.4, 1e-12);
  EXPECT_NEAR(c.forward, p.forward_gain * 0.4, 1e-12);
  // Its centre (119.5) lies left of the axis: a positive (counter-clockwise) turn.
  EXPECT_NEAR(c.bearing_rad, std::atan2(119.5 - 319.5, 500.0), 1e-12);
  EXPECT_GT(c.turn, 0);
  EXPECT_LE(c.turn, p.max_turn);
  // Far away: the speed is clamped; too close: it backs off.
  EXPECT_DOUBLE_EQ(approach(two_faces(9.0, 12.0), approach_camera(), p).forward, p.max_forward);
  EXPECT_LT(approach(two_faces(0.6, 3.0), approach_camera(), p).forward, 0);
}

TEST(Approach, StandsStillWithoutAConfidentFace) {
  std::vector<FaceDistance> faces = two_faces(1.4, 3.0);
  for (FaceDistance& f : faces) f.match.confidence = 0.01;
  const ApproachCommand c = approach(faces, approach_camera());
  EXPECT_EQ(c.target, -1);
  EXPECT_EQ(c.forward, 0);
  EXPECT_EQ(c.turn, 0);
  ApproachParams bad;
  bad.desired_distance_m = 0;
  EXPECT_THROW(approach(faces, approach_camera(), bad), InputError);
}

TEST(FaceScene, RendersTheFaceAtItsDisparity) {
  FaceCrop crop;
  crop.image = Image<Gray8>(120, 120);
  for (int y = 0; y < 120; ++y) {
    for (int x = 0; x < 120; ++x) crop.image(x, y) = static_cast<Gray8>(std::lround(texture_at(x, y)));
  }
  crop.face = {30, 30, 60, 60};
  FaceSceneParams scene;
  scene.supersampling = 2;
  const FaceStereoPair pair = render_face_pair(crop, 1.5, scene);
  EXPECT_NEAR(pair.disparity, 700 * 0.12 / 1.5, 1e-9);
  EXPECT_EQ(pair.left.width(), 640);
  // The annotated box, 9 cm at 1.5 m with f = 700 px.
  EXPECT_NEAR(pair.face_box.width, 0.09 * 700 / 1.5, 1);
  const PatchMatch m = match_patch(pair.left, pair.right, face_patch(pair.face_box, 0.6));
  ASSERT_TRUE(m.found);
  EXPECT_NEAR(m.disparity, pair.disparity, 0.1);
  EXPECT_NEAR(pair.calibration.disparity_to_depth(m.disparity), 1.5, 0.01);

  FaceSceneParams bad = scene;
  bad.supersampling = 0;
  EXPECT_TRUE(throws_input_error([&] { (void)render_face_pair(crop, 1.5, bad); }, "supersampling"));
  EXPECT_TRUE(throws_input_error([&] { (void)render_face_pair(crop, 20, scene); }, "between the cameras and the background"));
}

// Issue 4's goal on the generator: real MIT+CMU faces rendered from 0.5 to 5 m, the
// median relative distance error at most 3 %. Three faces the frontal cascade finds
// at every depth (what is measured here is the distance, not the detector), coarser
// supersampling; the full sweep over every face is `keystone eval-face-distance`
// (docs/faces.md).
TEST(FaceDistance, MedianErrorOnRenderedFacesIsWithinThreePercent) {
  const fs::path boxes = data_root() / "faces" / "cmu-mit" / "boxes.txt";
  const fs::path cascade = "/usr/share/opencv4/haarcascades/haarcascade_frontalface_alt.xml";
  if (!fs::exists(boxes)) GTEST_SKIP() << boxes << " is missing (the shared data set)";
  if (!fs::exists(cascade)) GTEST_SKIP() << cascade << " is missing (Debian package opencv-data)";
  std::vector<FaceCrop> faces = load_face_crops(boxes, 60);
  std::erase_if(faces, [](const FaceCrop& f) {
    return f.source.find("cnn1260") == std::string::npos && f.source.find("cnn1714") == std::string::npos &&
           f.source.find("kaari1") == std::string::npos;
  });
  ASSERT_EQ(faces.size(), 3U);
  FaceDetector detector(load_haar_cascade(cascade));
  FaceSceneParams scene;
  scene.supersampling = 2;
  FaceDistanceParams params;
  params.detection.min_size = {20, 20};
  const FaceDistanceEvaluation e = evaluate_face_distance(detector, faces, {0.5, 1, 2, 3.5, 5}, scene, params);
  EXPECT_EQ(e.rendered, 15);
  EXPECT_GE(e.measured, 12);
  EXPECT_LE(e.median_relative_error, 0.03);
  for (const FaceDistanceTrial& t : e.trials) {
    if (t.measured) {
      EXPECT_LT(t.relative_error, 0.1) << t.source << " at " << t.depth_m << " m";
    }
  }
}

}  // namespace
}  // namespace keystone
