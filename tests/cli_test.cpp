// The keystone command, run as a user would: exit codes, the one-line error
// message, and the files a successful run writes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "keystone/calibration.hpp"
#include "keystone/dataset.hpp"
#include "keystone/face_scene.hpp"
#include "keystone/image.hpp"
#include "keystone/io.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

namespace fs = std::filesystem;
using test_support::looks_like_temporary;
using test_support::read_string;
using test_support::TempDir;
using test_support::write_bytes;
using test_support::write_string;

// Appends s to a shell command line, single-quoted. (Appending in place, rather
// than building strings with operator+, also sidesteps a GCC 12 -Wrestrict false
// positive at -O3.)
void append_quoted(std::string& command, const std::string& s) {
  command.push_back('\'');
  for (char c : s) {
    if (c == '\'') command.append("'\\''");
    else command.push_back(c);
  }
  command.push_back('\'');
}

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};

// Runs `keystone <args...>` with standard output and standard error captured in
// files of a folder of their own, so they never mix with the command's outputs.
CommandResult run_keystone(const std::vector<std::string>& args) {
  const TempDir capture;
  std::string command;
  append_quoted(command, KEYSTONE_BINARY);
  for (const std::string& a : args) {
    command.push_back(' ');
    append_quoted(command, a);
  }
  command.append(" > ");
  append_quoted(command, (capture / "stdout").string());
  command.append(" 2> ");
  append_quoted(command, (capture / "stderr").string());
  command.append(" < /dev/null");
  const int status = std::system(command.c_str());
  CommandResult run;
  run.exit_code = (status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
  run.out = read_string(capture / "stdout");
  run.err = read_string(capture / "stderr");
  return run;
}

// The contract for bad input: exit code 2 and exactly one line on standard error,
// starting with "keystone: ".
::testing::AssertionResult is_input_error(const CommandResult& run, const std::string& mention = "") {
  if (run.exit_code != 2) {
    return ::testing::AssertionFailure() << "exit code " << run.exit_code << " instead of 2; stderr: \"" << run.err << "\"";
  }
  if (run.err.rfind("keystone: ", 0) != 0) {
    return ::testing::AssertionFailure() << "stderr does not start with \"keystone: \": \"" << run.err << "\"";
  }
  if (std::count(run.err.begin(), run.err.end(), '\n') != 1 || run.err.back() != '\n') {
    return ::testing::AssertionFailure() << "stderr is not exactly one line: \"" << run.err << "\"";
  }
  if (!mention.empty() && run.err.find(mention) == std::string::npos) {
    return ::testing::AssertionFailure() << "stderr does not mention \"" << mention << "\": \"" << run.err << "\"";
  }
  return ::testing::AssertionSuccess();
}

// ---- A synthetic stereo pair -------------------------------------------------------

constexpr int kWidth = 160;
constexpr int kHeight = 120;
constexpr int kDisparity = 8;  // every rectangle is this much further left in the right view

struct ColouredRect {
  Rect rect;  // in the left view
  Rgb8 color;
};
const std::array<ColouredRect, 4> kScene = {{
    {{20, 20, 30, 25}, {220, 40, 40}},
    {{70, 30, 25, 40}, {40, 200, 60}},
    {{110, 70, 35, 20}, {50, 60, 220}},
    {{30, 75, 20, 30}, {230, 220, 50}},
}};

Image<Rgb8> render_view(int shift, int width = kWidth, int height = kHeight) {
  Image<Rgb8> image(width, height, Rgb8{128, 128, 128});
  for (const ColouredRect& c : kScene) {
    for (int y = c.rect.y; y < c.rect.y + c.rect.height; ++y) {
      for (int x = c.rect.x - shift; x < c.rect.x - shift + c.rect.width; ++x) {
        if (image.contains(x, y)) image(x, y) = c.color;
      }
    }
  }
  return image;
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    left_ = (dir_ / "left.png").string();
    right_ = (dir_ / "right.png").string();
    json_ = (dir_ / "out.json").string();
    write_png(left_, render_view(0));
    write_png(right_, render_view(kDisparity));
  }

  // Runs `keystone regions LEFT RIGHT --json OUT.json` and checks the bad-input
  // contract, including that OUT.json was not written.
  void expect_refused(const std::string& left, const std::string& right, const std::string& mention = "") {
    const CommandResult run = run_keystone({"regions", left, right, "--json", json_});
    EXPECT_TRUE(is_input_error(run, mention)) << "keystone regions " << left << " " << right;
    EXPECT_FALSE(fs::exists(json_));
    EXPECT_TRUE(run.out.empty()) << run.out;
    expect_no_temporaries(dir_.path());
  }

  static void expect_no_temporaries(const fs::path& dir) {
    for (const auto& e : fs::directory_iterator(dir)) {
      EXPECT_FALSE(looks_like_temporary(e.path().filename().string())) << e.path();
    }
  }

  std::string file(const std::string& name, const std::vector<std::uint8_t>& bytes) {
    const fs::path path = dir_ / name;
    write_bytes(path, bytes);
    return path.string();
  }

  TempDir dir_;
  std::string left_, right_, json_;
};

// ---- Bad input ----------------------------------------------------------------------

TEST_F(Cli, MissingFile) {
  const std::string missing = (dir_ / "no-such-image.png").string();
  expect_refused(missing, right_, missing);
  expect_refused(left_, missing, missing);
}

TEST_F(Cli, EmptyFile) {
  const std::string empty = file("empty.png", {});
  expect_refused(empty, right_, empty);
  expect_refused(left_, empty, empty);
}

TEST_F(Cli, CorruptFile) {
  std::mt19937 rng(2006);
  std::vector<std::uint8_t> bytes = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  for (int i = 0; i < 2000; ++i) bytes.push_back(static_cast<std::uint8_t>(rng()));
  const std::string corrupt = file("corrupt.png", bytes);
  expect_refused(corrupt, right_, corrupt);
}

TEST_F(Cli, TruncatedPng) {
  const auto png = test_support::read_bytes(left_);
  const std::string truncated = file("truncated.png", {png.begin(), png.begin() + static_cast<std::ptrdiff_t>(png.size() / 2)});
  expect_refused(left_, truncated, truncated);
}

TEST_F(Cli, ImagesOfDifferentSizes) {
  const std::string small = (dir_ / "small.png").string();
  write_png(small, render_view(kDisparity, 80, 60));
  expect_refused(left_, small);
}

// A 1x1 pair holds no region at all; it should be refused as bad input.
// DISABLED: today `keystone regions` accepts it (exit 0, empty matches, JSON
// written); the fix belongs in apps/ or src/regions. Run with
// --gtest_also_run_disabled_tests to see it fail.
TEST_F(Cli, OnePixelImages) {
  const std::string a = (dir_ / "a.png").string(), b = (dir_ / "b.png").string();
  write_png(a, Image<Rgb8>(1, 1, Rgb8{10, 20, 30}));
  write_png(b, Image<Rgb8>(1, 1, Rgb8{10, 20, 30}));
  expect_refused(a, b);
}

TEST_F(Cli, UnsupportedFormat) {
  const std::string text = (dir_ / "notes.png").string();
  write_string(text, "This is a text file, not an image.\n");
  expect_refused(text, right_, text);
}

TEST_F(Cli, MissingOutputFolder) {
  const std::string json = (dir_ / "no-such-folder" / "out.json").string();
  const CommandResult run = run_keystone({"regions", left_, right_, "--json", json});
  EXPECT_TRUE(is_input_error(run, (dir_ / "no-such-folder").string()));
  EXPECT_FALSE(fs::exists(dir_ / "no-such-folder"));

  const std::string pfm = (dir_ / "no-such-folder" / "d.pfm").string();
  const CommandResult run2 = run_keystone({"regions", left_, right_, "--json", json_, "--disparity", pfm});
  EXPECT_TRUE(is_input_error(run2, (dir_ / "no-such-folder").string()));
  EXPECT_FALSE(fs::exists(json_));
  EXPECT_FALSE(fs::exists(dir_ / "no-such-folder"));
}

TEST_F(Cli, UnknownOption) {
  const CommandResult run = run_keystone({"regions", left_, right_, "--json", json_, "--no-such-option"});
  EXPECT_TRUE(is_input_error(run, "--no-such-option"));
  EXPECT_FALSE(fs::exists(json_));
}

TEST_F(Cli, UsageErrors) {
  EXPECT_TRUE(is_input_error(run_keystone({})));
  EXPECT_TRUE(is_input_error(run_keystone({"regions"})));
  EXPECT_TRUE(is_input_error(run_keystone({"regions", left_})));
  EXPECT_TRUE(is_input_error(run_keystone({"regions", left_, right_, "--preset", "nonsense"})));
  EXPECT_TRUE(is_input_error(run_keystone({"--no-such-option"})));
}

// ---- Help -----------------------------------------------------------------------------

TEST(CliHelp, EveryCommandHasHelp) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--help"}, "regions"},
      {{"regions", "--help"}, "--json"},
      {{"demo", "--help"}, "--out"},
      {{"eval", "--help"}, "--data"},
      {{"stereo", "--help"}, "--max-dy"},
      {{"track", "--help"}, "SEQUENCE"},
      {{"calibrate", "--help"}, "--board"},
      {{"run", "--help"}, "--overlay-video"},
      {{"odometry", "--help"}, "--poses"},
      {{"eval-odometry", "--help"}, "--svg"},
  };
  for (const auto& [args, mention] : cases) {
    const CommandResult run = run_keystone(args);
    EXPECT_EQ(run.exit_code, 0) << args.front() << ": " << run.err;
    EXPECT_NE(run.out.find(mention), std::string::npos) << "help for " << args.front() << " lacks " << mention;
    EXPECT_TRUE(run.err.empty()) << run.err;
  }
}

// ---- A successful run -----------------------------------------------------------------------

void expect_point(const nlohmann::json& p, const char* what) {
  ASSERT_TRUE(p.is_array()) << what;
  ASSERT_EQ(p.size(), 2u) << what;
  EXPECT_TRUE(p[0].is_number() && p[1].is_number()) << what;
}

void expect_region(const nlohmann::json& r, const char* side) {
  ASSERT_TRUE(r.is_object()) << side;
  ASSERT_TRUE(r.contains("centroid")) << side;
  ASSERT_TRUE(r.contains("area")) << side;
  ASSERT_TRUE(r.contains("hull")) << side;
  expect_point(r["centroid"], "centroid");
  const double x = r["centroid"][0], y = r["centroid"][1];
  EXPECT_TRUE(x >= 0 && x < kWidth && y >= 0 && y < kHeight) << side << " centroid " << x << "," << y;
  ASSERT_TRUE(r["area"].is_number_integer()) << side;
  EXPECT_GT(r["area"].get<int>(), 0) << side;
  EXPECT_LE(r["area"].get<int>(), kWidth * kHeight) << side;
  ASSERT_TRUE(r["hull"].is_array()) << side;
  EXPECT_GE(r["hull"].size(), 3u) << side;
  for (const auto& p : r["hull"]) expect_point(p, "hull point");
}

TEST_F(Cli, RegionsWritesTheReport) {
  const CommandResult run = run_keystone({"regions", left_, right_, "--json", json_});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(run.err.empty()) << run.err;
  ASSERT_TRUE(fs::exists(json_));
  const nlohmann::json report = nlohmann::json::parse(read_string(json_));

  EXPECT_EQ(report.at("width"), kWidth);
  EXPECT_EQ(report.at("height"), kHeight);
  EXPECT_GE(report.at("left_regions").get<int>(), 1);
  EXPECT_GE(report.at("right_regions").get<int>(), 1);
  ASSERT_TRUE(report.at("segmentation").is_number_integer());
  EXPECT_GE(report.at("segmentation").get<int>(), 0);
  // One threshold and one normalisation flag per segmentation; the paper's rule grows
  // none on normalised views.
  ASSERT_EQ(report.at("segmentation_thresholds").size(), report.at("segmentations_normalized").size());
  for (const auto& normalized : report.at("segmentations_normalized")) EXPECT_FALSE(normalized.get<bool>());
  EXPECT_FALSE(report.at("segmentation_normalized").get<bool>());

  const nlohmann::json& matches = report.at("matches");
  ASSERT_TRUE(matches.is_array());
  // Four clean rectangles: at least three must be found and matched, all at the
  // disparity they were drawn with.
  EXPECT_GE(matches.size(), 3u);
  EXPECT_LE(matches.size(), static_cast<std::size_t>(report.at("left_regions").get<int>()));
  for (const nlohmann::json& m : matches) {
    ASSERT_TRUE(m.contains("left") && m.contains("right") && m.contains("disparity") && m.contains("dy") &&
                m.contains("score"))
        << m.dump();
    expect_region(m["left"], "left");
    expect_region(m["right"], "right");
    ASSERT_TRUE(m["disparity"].is_number() && m["dy"].is_number() && m["score"].is_number()) << m.dump();
    const double disparity = m["disparity"], dy = m["dy"];
    EXPECT_NEAR(disparity, kDisparity, 1.0) << m.dump();
    EXPECT_NEAR(dy, 0.0, 1.0) << m.dump();
    EXPECT_GE(m["score"].get<double>(), 0.0) << m.dump();
    // Disparity and dy are the centroid differences.
    EXPECT_NEAR(disparity, m["left"]["centroid"][0].get<double>() - m["right"]["centroid"][0].get<double>(), 1e-6);
    EXPECT_NEAR(dy, m["left"]["centroid"][1].get<double>() - m["right"]["centroid"][1].get<double>(), 1e-6);
  }

  const nlohmann::json& timing = report.at("timing_ms");
  double largest_stage = 0;
  for (const char* stage : {"color", "blur", "edges", "regions", "hulls", "matching", "total"}) {
    ASSERT_TRUE(timing.contains(stage)) << stage;
    ASSERT_TRUE(timing[stage].is_number()) << stage;
    EXPECT_GE(timing[stage].get<double>(), 0.0) << stage;
    if (std::string(stage) != "total") largest_stage = std::max(largest_stage, timing[stage].get<double>());
  }
  EXPECT_GE(timing["total"].get<double>(), largest_stage);
  expect_no_temporaries(dir_.path());
}

TEST_F(Cli, RegionsWritesJsonToStandardOutputWithoutJsonOption) {
  const CommandResult run = run_keystone({"regions", left_, right_});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json report = nlohmann::json::parse(run.out);
  EXPECT_EQ(report.at("width"), kWidth);
  EXPECT_TRUE(report.at("matches").is_array());
}

// The robot preset grows its last segmentation on the lighting-normalised views;
// the flags change which, or drop it, but not both at once.
TEST_F(Cli, RegionsRobotPresetReportsTheNormalisedSegmentation) {
  const auto normalized = [&](std::vector<std::string> args) {
    args.insert(args.begin(), {"regions", left_, right_, "--preset", "robot"});
    const CommandResult run = run_keystone(args);
    EXPECT_EQ(run.exit_code, 0) << run.err;
    const nlohmann::json report = nlohmann::json::parse(run.out);
    EXPECT_EQ(report.at("segmentation_thresholds").size(), report.at("segmentations_normalized").size());
    return std::make_pair(report.at("segmentation_thresholds").get<std::vector<int>>(),
                          report.at("segmentations_normalized").get<std::vector<bool>>());
  };
  EXPECT_EQ(normalized({}), std::make_pair(std::vector<int>{4, 7, 7}, std::vector<bool>{false, false, true}));
  EXPECT_EQ(normalized({"--normalized-thresholds", "5,9", "--lighting-radius", "10"}),
            std::make_pair(std::vector<int>{4, 7, 5, 9}, std::vector<bool>{false, false, true, true}));
  EXPECT_EQ(normalized({"--no-normalized-segmentations"}),
            std::make_pair(std::vector<int>{4, 7}, std::vector<bool>{false, false}));
  using Args = std::vector<std::string>;
  for (const Args& bad : {Args{"--no-normalized-segmentations", "--normalized-thresholds", "7"},
                          Args{"--lighting-radius", "0"}, Args{"--normalized-thresholds", "300"}}) {
    std::vector<std::string> args{"regions", left_, right_, "--preset", "robot"};
    args.insert(args.end(), bad.begin(), bad.end());
    const CommandResult run = run_keystone(args);
    EXPECT_EQ(run.exit_code, 2) << bad[0];
    EXPECT_FALSE(run.err.empty()) << bad[0];
  }
}

TEST_F(Cli, RegionsWritesTheDisparityMap) {
  const std::string pfm = (dir_ / "disparity.pfm").string();
  const CommandResult run = run_keystone({"regions", left_, right_, "--json", json_, "--disparity", pfm});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Image<GrayF> disparity = read_pfm(pfm);
  EXPECT_EQ(disparity.width(), kWidth);
  EXPECT_EQ(disparity.height(), kHeight);
  int known = 0;
  for (std::size_t i = 0; i < disparity.size(); ++i) {
    const float d = disparity.data()[i];
    if (std::isinf(d) && d > 0) continue;
    ++known;
    ASSERT_NEAR(d, kDisparity, 1.0) << "pixel " << i % kWidth << "," << i / kWidth;
  }
  EXPECT_GT(known, 0);
  // The middle of the first rectangle lies inside its matched region.
  const Rect r = kScene[0].rect;
  EXPECT_NEAR(disparity(r.x + r.width / 2, r.y + r.height / 2), kDisparity, 1.0);
  expect_no_temporaries(dir_.path());
}

TEST_F(Cli, RegionsWritesTheOverlays) {
  const fs::path overlays = dir_ / "overlays";  // created by the command
  const CommandResult run = run_keystone({"regions", left_, right_, "--json", json_, "--overlay", overlays.string()});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(fs::exists(json_));
  for (const char* name : {"segments.png", "hulls.png", "matches.png"}) {
    ASSERT_TRUE(fs::exists(overlays / name)) << name;
    const Image<Rgb8> image = read_rgb8(overlays / name);
    EXPECT_GE(image.width(), kWidth) << name;
    EXPECT_GE(image.height(), kHeight) << name;
  }
  expect_no_temporaries(overlays);
}

// `keystone faces` (alias `detect-faces`) on a synthetic image with Debian's
// frontal-face cascade: the JSON fields, the overlay, and one-line refusals.
TEST(CliFaces, WritesBoxesAndRefusesBadCascades) {
  const fs::path cascade = "/usr/share/opencv4/haarcascades/haarcascade_frontalface_alt.xml";
  if (!fs::exists(cascade)) GTEST_SKIP() << cascade << " is missing (Debian package opencv-data)";
  const TempDir dir;
  Image<Gray8> image(64, 48);
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) image(x, y) = static_cast<Gray8>((x * 7 + y * 13) % 251);
  }
  write_png(dir / "image.png", image);
  const std::string json = (dir / "faces.json").string(), overlay = (dir / "faces.png").string();
  const CommandResult run = run_keystone({"detect-faces", (dir / "image.png").string(), "--cascade", cascade.string(),
                                          "--json", json, "--overlay", overlay, "--min-size", "20"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json report = nlohmann::json::parse(read_string(json));
  EXPECT_EQ(report["width"], 64);
  EXPECT_EQ(report["height"], 48);
  EXPECT_TRUE(report["faces"].is_array());
  EXPECT_TRUE(report["timing_ms"]["total"].is_number());
  EXPECT_EQ(read_rgb8(overlay).width(), 64);

  write_string(dir / "bad.xml", "<opencv_storage><cascade><stageType>BOOST");
  EXPECT_TRUE(is_input_error(run_keystone({"faces", (dir / "image.png").string(), "--cascade", (dir / "bad.xml").string()}),
                             "malformed XML"));
  EXPECT_TRUE(is_input_error(run_keystone({"faces", (dir / "image.png").string(), "--cascade",
                                           "/usr/share/opencv4/lbpcascades/lbpcascade_frontalface.xml"}),
                             "LBP"));
  EXPECT_TRUE(is_input_error(
      run_keystone({"faces", (dir / "image.png").string(), "--cascade", cascade.string(), "--scale-factor", "1"}),
      "scale factor"));
  EXPECT_TRUE(is_input_error(run_keystone({"faces", (dir / "missing.png").string(), "--cascade", cascade.string()})));
}

// ---- Line stereo and tracking ------------------------------------------------------

TEST_F(Cli, StereoWritesTheMapAndTheMatchedSegments) {
  const std::string pfm = (dir_ / "lines.pfm").string();
  const CommandResult run = run_keystone({"stereo", left_, right_, "--method", "lines", "--disparity", pfm, "--json",
                                          json_, "--max-disparity", "16", "--max-dy", "2"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json report = nlohmann::json::parse(read_string(json_));
  EXPECT_EQ(report["method"], "lines");
  EXPECT_EQ(report["width"], kWidth);
  EXPECT_TRUE(report["dy"].is_number());
  EXPECT_TRUE(report["timing_ms"]["total"].is_number());
  ASSERT_FALSE(report["matches"].empty());
  for (const auto& m : report["matches"]) {
    ASSERT_EQ(m["left"].size(), 4u);
    ASSERT_EQ(m["right"].size(), 4u);
    // The rectangles' vertical sides are the only matchable edges; all lie at kDisparity.
    EXPECT_NEAR(m["disparity"][0].get<double>(), kDisparity, 1.0);
  }
  const Image<GrayF> map = read_pfm(pfm);
  EXPECT_EQ(map.width(), kWidth);
  EXPECT_EQ(map.height(), kHeight);
  int known = 0;
  for (std::size_t i = 0; i < map.size(); ++i) known += std::isfinite(map.data()[i]) ? 1 : 0;
  EXPECT_GT(known, 0);
}

TEST_F(Cli, StereoRefusesBadInputWithoutWritingAnything) {
  const std::string pfm = (dir_ / "lines.pfm").string();
  const std::string small = (dir_ / "small.png").string();
  write_png(small, render_view(0, kWidth - 1, kHeight));
  EXPECT_TRUE(is_input_error(run_keystone({"stereo", left_, small, "--disparity", pfm}), "differ in size"));
  EXPECT_TRUE(is_input_error(run_keystone({"stereo", left_, (dir_ / "none.png").string(), "--disparity", pfm})));
  EXPECT_TRUE(is_input_error(run_keystone({"stereo", left_, right_, "--method", "blocks", "--disparity", pfm})));
  EXPECT_TRUE(is_input_error(run_keystone({"stereo", left_, right_, "--max-disparity", "0", "--disparity", pfm})));
  EXPECT_FALSE(fs::exists(pfm));
  expect_no_temporaries(dir_.path());
}

TEST_F(Cli, TrackGivesStableIdsThroughASequence) {
  const TempDir frames;
  for (int k = 0; k < 4; ++k) write_png(frames / ("frame" + std::to_string(k) + ".png"), render_view(2 * k));
  const CommandResult run = run_keystone({"track", (frames.path() / "*.png").string(), "--json", json_});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json report = nlohmann::json::parse(read_string(json_));
  ASSERT_EQ(report["frames"].size(), 4u);
  const auto& first = report["frames"][0], last = report["frames"][3];
  ASSERT_FALSE(first["segments"].empty());
  EXPECT_EQ(first["segments"].size(), first["tracks"].size());
  // The scene only slides 2 px a frame: most of the last frame's segments are old tracks.
  int old = 0;
  for (const auto& age : last["ages"]) old += age.get<int>() == 4 ? 1 : 0;
  EXPECT_GE(old, static_cast<int>(last["ages"].size()) / 2);
  // The folder form gives the same frames.
  const CommandResult by_folder = run_keystone({"track", frames.path().string()});
  ASSERT_EQ(by_folder.exit_code, 0) << by_folder.err;
  EXPECT_EQ(nlohmann::json::parse(by_folder.out)["frames"].size(), 4u);
}

TEST_F(Cli, TrackRefusesAnEmptySequence) {
  EXPECT_TRUE(is_input_error(run_keystone({"track", (dir_ / "nothing-*.png").string(), "--json", json_}), "no frames"));
  EXPECT_FALSE(fs::exists(json_));
}

// `keystone face-distance` on a rendered pair (a MIT+CMU face 1.5 m away, f = 700 px,
// baseline 0.12 m) with an OpenCV YAML calibration, and its one-line refusals.
TEST(CliFaceDistance, MeasuresARenderedFaceAndRefusesBadCalibrations) {
  const fs::path boxes = data_root() / "faces" / "cmu-mit" / "boxes.txt";
  const fs::path cascade = "/usr/share/opencv4/haarcascades/haarcascade_frontalface_alt.xml";
  if (!fs::exists(boxes)) GTEST_SKIP() << boxes << " is missing (the shared data set)";
  if (!fs::exists(cascade)) GTEST_SKIP() << cascade << " is missing (Debian package opencv-data)";
  std::vector<FaceCrop> faces = load_face_crops(boxes, 60);
  std::erase_if(faces, [](const FaceCrop& f) { return f.source.find("cnn1260") == std::string::npos; });
  ASSERT_EQ(faces.size(), 1u);
  FaceSceneParams scene;
  scene.supersampling = 2;
  const FaceStereoPair pair = render_face_pair(faces[0], 1.5, scene);
  const TempDir dir;
  write_png(dir / "left.png", pair.left);
  write_png(dir / "right.png", pair.right);
  write_string(dir / "rig.yml",
               "%YAML:1.0\n---\nP1: !!opencv-matrix\n   rows: 3\n   cols: 4\n   dt: d\n"
               "   data: [ 700., 0., 319.5, 0., 0., 700., 239.5, 0., 0., 0., 1., 0. ]\n"
               "P2: !!opencv-matrix\n   rows: 3\n   cols: 4\n   dt: d\n"
               "   data: [ 700., 0., 319.5, -84., 0., 700., 239.5, 0., 0., 0., 1., 0. ]\n");
  const std::string json = (dir / "faces.json").string(), overlay = (dir / "faces.png").string();
  const std::vector<std::string> inputs = {"face-distance", (dir / "left.png").string(), (dir / "right.png").string(),
                                           "--cascade", cascade.string()};
  std::vector<std::string> args = inputs;
  args.insert(args.end(), {"--calib", (dir / "rig.yml").string(), "--json", json, "--overlay", overlay,
                           "--approach", "1.0"});
  const CommandResult run = run_keystone(args);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json report = nlohmann::json::parse(read_string(json));
  EXPECT_EQ(report["width"], 640);
  ASSERT_EQ(report["faces"].size(), 1u);
  const nlohmann::json& face = report["faces"][0];
  EXPECT_EQ(face["box"].size(), 4u);
  EXPECT_NEAR(face["disparity"].get<double>(), pair.disparity, 0.5);
  EXPECT_NEAR(face["distance_m"].get<double>(), 1.5, 0.045);
  EXPECT_GT(face["confidence"].get<double>(), 0.3);
  EXPECT_TRUE(report["timing_ms"]["total"].is_number());
  EXPECT_EQ(read_rgb8(overlay).width(), 2 * 640);
  // 1.5 m away with 1 m wanted: forwards, at most the default limit.
  const nlohmann::json& command = report["approach"];
  EXPECT_EQ(command["target"], 0);
  EXPECT_NEAR(command["distance_error_m"].get<double>(), 0.5, 0.05);
  EXPECT_GT(command["forward_m_s"].get<double>(), 0.0);
  EXPECT_LE(command["forward_m_s"].get<double>(), 0.5);
  EXPECT_TRUE(command["turn_rad_s"].is_number());

  write_string(dir / "bad.yml", "%YAML:1.0\n---\nM1: [1, 2\n");
  std::vector<std::string> bad = inputs;
  bad.insert(bad.end(), {"--calib", (dir / "bad.yml").string()});
  EXPECT_TRUE(is_input_error(run_keystone(bad), "malformed YAML"));
  std::vector<std::string> kitti_size = inputs;
  write_string(dir / "kitti.txt",
               "S_rect_00: 1.242000e+03 3.750000e+02\n"
               "P_rect_00: 7.2e+02 0 6.0e+02 0 0 7.2e+02 1.7e+02 0 0 0 1 0\n"
               "P_rect_01: 7.2e+02 0 6.0e+02 -3.8e+02 0 7.2e+02 1.7e+02 0 0 0 1 0\n");
  kitti_size.insert(kitti_size.end(), {"--calib", (dir / "kitti.txt").string()});
  EXPECT_TRUE(is_input_error(run_keystone(kitti_size), "not a resized copy"));
  EXPECT_TRUE(is_input_error(run_keystone(inputs), "--calib"));
}

// ---- Depth, point clouds and calibration -------------------------------------------

TEST_F(Cli, StereoWritesDepthAndAPointCloudFromTheCalibration) {
  // f = 400 px, baseline 0.1 m: the scene's disparity of 8 px is 5 m away.
  const std::string calib = (dir_ / "calib.txt").string();
  write_string(calib, "cam0=[400 0 80; 0 400 60; 0 0 1]\ncam1=[400 0 80; 0 400 60; 0 0 1]\nbaseline=100\n"
                      "width=160\nheight=120\n");
  const std::string pfm = (dir_ / "lines.pfm").string(), depth = (dir_ / "depth.pfm").string(),
                    cloud = (dir_ / "cloud.ply").string();
  const CommandResult run = run_keystone({"stereo", left_, right_, "--max-disparity", "16", "--max-dy", "2",
                                          "--disparity", pfm, "--calib", calib, "--depth", depth, "--cloud", cloud});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Image<GrayF> disparity = read_pfm(pfm), metres = read_pfm(depth);
  ASSERT_EQ(metres.width(), kWidth);
  int known = 0;
  for (std::size_t i = 0; i < metres.size(); ++i) {
    const float d = disparity.data()[i], z = metres.data()[i];
    EXPECT_EQ(std::isfinite(d), std::isfinite(z)) << "pixel " << i;
    if (!std::isfinite(d)) continue;
    ++known;
    EXPECT_NEAR(z, 400 * 0.1 / d, 1e-4);
  }
  ASSERT_GT(known, 0);
  // One vertex per known pixel.
  const std::string ply = read_string(cloud);
  EXPECT_EQ(ply.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_NE(ply.find("element vertex " + std::to_string(known) + "\n"), std::string::npos);
  EXPECT_EQ(ply.size(), ply.find("end_header\n") + 11 + 15 * static_cast<std::size_t>(known));

  // --depth needs --calib, and a calibration of other images is refused, writing nothing.
  const std::string other = (dir_ / "other.txt").string();
  write_string(other, "cam0=[400 0 80; 0 400 60; 0 0 1]\ndoffs=0\nbaseline=100\nwidth=160\nheight=160\n");
  const std::string depth2 = (dir_ / "depth2.pfm").string();
  EXPECT_TRUE(is_input_error(run_keystone({"stereo", left_, right_, "--depth", depth2}), "--calib"));
  EXPECT_TRUE(is_input_error(run_keystone({"stereo", left_, right_, "--calib", other, "--depth", depth2}),
                             "not a resized copy"));
  EXPECT_FALSE(fs::exists(depth2));
  expect_no_temporaries(dir_.path());
}

TEST(CliCalibrate, CalibratesTheOpencvDocPairsIntoAFileKeystoneReads) {
  const fs::path data = "/usr/share/doc/opencv-doc/examples/data";
  if (!fs::exists(data / "left01.jpg")) GTEST_SKIP() << data << " is missing (Debian package opencv-doc)";
  const TempDir dir;
  const std::string out = (dir / "calib.yml").string(), json = (dir / "calib.json").string();
  const CommandResult run =
      run_keystone({"calibrate", "--left", (data / "left[0-9]*.jpg").string(), "--right",
                    (data / "right[0-9]*.jpg").string(), "--board", "9x6", "--square", "0.025", "--out", out,
                    "--json", json});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.out.rfind("rms ", 0), 0u) << run.out;
  EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1);
  const nlohmann::json report = nlohmann::json::parse(read_string(json));
  EXPECT_GT(report["rms_px"].get<double>(), 0);
  EXPECT_LT(report["rms_px"].get<double>(), 1.0);
  EXPECT_EQ(report["image_size"], nlohmann::json({640, 480}));
  EXPECT_EQ(report["pairs_used"].size() + report["pairs_skipped"].size(), 13u);
  EXPECT_GE(report["pairs_used"].size(), 10u);
  // Keystone's reader takes the file back: the rectified pair at the board's scale.
  const std::string yaml = read_string(out);
  for (const char* key : {"M1:", "D1:", "M2:", "D2:", "R:", "T:", "R1:", "R2:", "P1:", "P2:", "Q:", "imageSize:"})
    EXPECT_NE(yaml.find(std::string("\n") + key), std::string::npos) << key;
  const StereoCalibration c = read_calibration(out);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_NEAR(c.fx, report["rectified"]["fx"].get<double>(), 1e-9);
  EXPECT_NEAR(c.baseline_m, report["rectified"]["baseline_m"].get<double>(), 1e-12);
  EXPECT_GT(c.fx, 300);
  EXPECT_LT(c.fx, 1000);
  EXPECT_EQ(c.doffs, 0);  // CALIB_ZERO_DISPARITY
  EXPECT_EQ(dir.entries(), (std::set<std::string>{"calib.yml", "calib.json"}));
}

TEST(CliCalibrate, SkipsAndListsPairsWithoutABoard) {
  const fs::path data = "/usr/share/doc/opencv-doc/examples/data";
  if (!fs::exists(data / "left01.jpg")) GTEST_SKIP() << data << " is missing (Debian package opencv-doc)";
  const TempDir left, right;
  for (const char* n : {"01", "02", "03"}) {
    fs::copy_file(data / ("left" + std::string(n) + ".jpg"), left / (std::string(n) + ".jpg"));
    fs::copy_file(data / ("right" + std::string(n) + ".jpg"), right / (std::string(n) + ".jpg"));
  }
  write_png(left / "04.png", Image<Gray8>(640, 480, 128));
  write_png(right / "04.png", Image<Gray8>(640, 480, 128));
  const TempDir dir;
  const std::string json = (dir / "calib.json").string();
  const CommandResult run = run_keystone({"calibrate", "--left", left.path().string(), "--right",
                                          right.path().string(), "--out", (dir / "calib.yml").string(),
                                          "--json", json});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("over 3 of 4 pairs; board not found in 04.png / 04.png"), std::string::npos) << run.out;
  const nlohmann::json report = nlohmann::json::parse(read_string(json));
  ASSERT_EQ(report["pairs_skipped"].size(), 1u);
  EXPECT_EQ(report["pairs_skipped"][0][0], (left / "04.png").string());
}

TEST(CliCalibrate, RefusesFewerThanThreeBoards) {
  const TempDir dir;
  for (int i = 0; i < 3; ++i) {
    write_png(dir / ("left" + std::to_string(i) + ".png"), render_view(0));
    write_png(dir / ("right" + std::to_string(i) + ".png"), render_view(kDisparity));
  }
  const std::string out = (dir / "calib.yml").string();
  EXPECT_TRUE(is_input_error(run_keystone({"calibrate", "--left", (dir / "left*.png").string(), "--right",
                                           (dir / "right*.png").string(), "--out", out}),
                             "found in both views of 0 of 3 pairs"));
  EXPECT_TRUE(is_input_error(run_keystone({"calibrate", "--left", (dir / "left*.png").string(), "--right",
                                           (dir / "right0.png").string(), "--out", out}),
                             "pair up"));
  EXPECT_TRUE(is_input_error(run_keystone({"calibrate", "--left", (dir / "left*.png").string(), "--right",
                                           (dir / "right*.png").string(), "--board", "9by6", "--out", out}),
                             "--board"));
  EXPECT_FALSE(fs::exists(out));
}


// ---- Odometry ---------------------------------------------------------------------

// A KITTI-layout drive of the rendered scene sliding 1 px a frame, with a Middlebury
// calibration (f = 400 px, baseline 0.1 m: the scene is 5 m away).
class CliOdometry : public Cli {
 protected:
  void SetUp() override {
    Cli::SetUp();
    drive_ = dir_ / "drive";
    fs::create_directories(drive_ / "image_00" / "data");
    fs::create_directories(drive_ / "image_01" / "data");
    for (int k = 0; k < 3; ++k) {
      const std::string name = "000000000" + std::to_string(k) + ".png";
      write_png(drive_ / "image_00" / "data" / name, render_view(k));
      write_png(drive_ / "image_01" / "data" / name, render_view(k + kDisparity));
    }
    calib_ = (dir_ / "calib.txt").string();
    write_string(calib_, "cam0=[400 0 80; 0 400 60; 0 0 1]\ncam1=[400 0 80; 0 400 60; 0 0 1]\nbaseline=100\n"
                         "width=160\nheight=120\n");
  }
  fs::path drive_;
  std::string calib_;
};

TEST_F(CliOdometry, WritesPosesOfEveryFrameTheTrajectoryAndTheMap) {
  const std::string poses = (dir_ / "poses.txt").string(), map = (dir_ / "map.png").string();
  const CommandResult run = run_keystone({"odometry", drive_.string(), "--calib", calib_, "--json", json_, "--poses",
                                          poses, "--map", map, "--map-resolution", "0.05"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json report = nlohmann::json::parse(read_string(json_));
  ASSERT_EQ(report["frames"].size(), 3u);
  const std::vector<double> identity = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
  EXPECT_EQ(report["frames"][0]["pose"].get<std::vector<double>>(), identity);
  for (const auto& f : report["frames"]) {
    EXPECT_EQ(f["pose"].size(), 12u);
    EXPECT_TRUE(f["inliers"].is_number_integer());
    EXPECT_TRUE(f["features"].is_number_integer());
    EXPECT_TRUE(f["bridged"].is_boolean());
    EXPECT_TRUE(f["timing_ms"]["total"].is_number());
  }
  const std::string pose_text = read_string(poses);
  EXPECT_EQ(std::count(pose_text.begin(), pose_text.end(), '\n'), 3);
  EXPECT_GT(read_rgb8(map).width(), 1);
}

TEST_F(CliOdometry, RefusesBadInputWithoutWritingAnything) {
  const std::string poses = (dir_ / "poses.txt").string();
  const auto refused = [&](std::vector<std::string> args, const std::string& mention) {
    args.insert(args.end(), {"--json", json_, "--poses", poses});
    EXPECT_TRUE(is_input_error(run_keystone(args), mention)) << args[1];
  };
  refused({"odometry", dir_.path().string(), "--calib", calib_}, "not a KITTI raw drive");
  refused({"odometry", drive_.string(), "--calib", (dir_ / "none.txt").string()}, "none.txt");
  const std::string bad_calib = (dir_ / "bad.txt").string();
  write_string(bad_calib, "hello\n");
  refused({"odometry", drive_.string(), "--calib", bad_calib}, "bad.txt");
  refused({"odometry", drive_.string(), "--calib", calib_, "--inlier-threshold", "0"}, "inlier threshold");
  refused({"odometry", drive_.string(), "--calib", calib_, "--map", (dir_ / "no" / "map.png").string()}, "");
  refused({"odometry", drive_.string()}, "--calib");
  fs::remove(drive_ / "image_01" / "data" / "0000000001.png");
  refused({"odometry", drive_.string(), "--calib", calib_}, "right frame");
  write_png(drive_ / "image_01" / "data" / "0000000001.png", render_view(1 + kDisparity));
  write_string((drive_ / "image_00" / "data" / "0000000001.png").string(), "not an image");
  refused({"odometry", drive_.string(), "--calib", calib_}, "0000000001.png");
  refused({"eval-odometry", drive_.string()}, "OXTS");
  EXPECT_FALSE(fs::exists(json_));
  EXPECT_FALSE(fs::exists(poses));
  expect_no_temporaries(dir_.path());
}

// ---- keystone run ------------------------------------------------------------------

std::vector<nlohmann::json> json_lines(const fs::path& path) {
  std::vector<nlohmann::json> records;
  const std::string text = read_string(path);
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    EXPECT_NE(end, std::string::npos) << "the last record is cut off";
    if (end == std::string::npos) break;
    records.push_back(nlohmann::json::parse(text.substr(start, end - start)));
    start = end + 1;
  }
  return records;
}

TEST_F(Cli, RunWritesOneRecordPerFrameAndASummary) {
  const fs::path out = dir_ / "run";
  const CommandResult run =
      run_keystone({"run", left_, right_, "--loop", "--max-frames", "3", "--out", out.string(), "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::vector<nlohmann::json> records = json_lines(out / "frames.jsonl");
  ASSERT_EQ(records.size(), 3u);
  for (std::size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(records[i]["frame"], i);
    EXPECT_EQ(records[i]["width"], kWidth);
    EXPECT_TRUE(records[i].contains("regions"));
    EXPECT_TRUE(records[i].contains("lines"));
    for (const char* stage : {"read", "regions", "lines", "total"}) EXPECT_TRUE(records[i]["timing_ms"].contains(stage));
  }
  EXPECT_GT(records[2]["time_s"].get<double>(), records[1]["time_s"].get<double>());
  const nlohmann::json summary = nlohmann::json::parse(read_string(out / "summary.json"));
  EXPECT_EQ(summary["frames"], 3);
  EXPECT_GT(summary["fps"].get<double>(), 0);
  EXPECT_EQ(summary["end"], "--max-frames reached");
  EXPECT_FALSE(fs::exists(out / "frames.jsonl.part"));
}

TEST_F(Cli, RunWithOdometryWritesThePoses) {
  const fs::path out = dir_ / "run";
  const std::string calib = (dir_ / "calib.txt").string();
  write_string(calib, "cam0=[400 0 80; 0 400 60; 0 0 1]\ncam1=[400 0 80; 0 400 60; 0 0 1]\nbaseline=100\n"
                      "width=160\nheight=120\n");
  const CommandResult run = run_keystone(
      {"run", left_, right_, "--calib", calib, "--odometry", "--loop", "--max-frames", "3", "--out", out.string(), "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::vector<nlohmann::json> records = json_lines(out / "frames.jsonl");
  ASSERT_EQ(records.size(), 3u);
  EXPECT_EQ(records[2]["odometry"]["pose"].size(), 12u);
  EXPECT_TRUE(records[2].contains("lines")) << "odometry implies the lines";
  const std::string poses = read_string(out / "poses.txt");
  EXPECT_EQ(std::count(poses.begin(), poses.end(), '\n'), 3);
  EXPECT_TRUE(is_input_error(run_keystone({"run", left_, right_, "--odometry", "--quiet"}), "needs a calibration"));
}

TEST_F(Cli, RunPrintsRecordsWithoutAnOutputFolder) {
  const CommandResult run = run_keystone({"run", left_, right_, "--lines", "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json record = nlohmann::json::parse(run.out);
  EXPECT_TRUE(record.contains("lines"));
  EXPECT_FALSE(record.contains("regions"));
}

// Ctrl-C ends the loop after the frame in hand: exit code 0, every record whole.
TEST_F(Cli, RunEndsCleanlyOnInterrupt) {
  const fs::path out = dir_ / "run";
  std::string command = "(";
  append_quoted(command, KEYSTONE_BINARY);
  for (const std::string& a : {std::string("run"), left_, right_, std::string("--loop"), std::string("--quiet"),
                               std::string("--out"), out.string()}) {
    command.push_back(' ');
    append_quoted(command, a);
  }
  command += " & pid=$!; sleep 2; kill -INT $pid; wait $pid) 2>/dev/null";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const std::vector<nlohmann::json> records = json_lines(out / "frames.jsonl");
  EXPECT_GT(records.size(), 1u);
  const nlohmann::json summary = nlohmann::json::parse(read_string(out / "summary.json"));
  EXPECT_EQ(summary["frames"], records.size());
  EXPECT_EQ(summary["end"], "stopped by signal 2");
}

TEST_F(Cli, RunRefusesBadSourcesAndCalibrations) {
  const fs::path out = dir_ / "run";
  const auto refused = [&](std::vector<std::string> args, const std::string& mention) {
    args.insert(args.begin(), "run");
    args.insert(args.end(), {"--out", out.string()});
    EXPECT_TRUE(is_input_error(run_keystone(args), mention)) << args[1];
    EXPECT_FALSE(fs::exists(out / "frames.jsonl")) << args[1];
    EXPECT_FALSE(fs::exists(out / "frames.jsonl.part")) << args[1];
  };
  refused({(dir_ / "missing.png").string()}, "no such file");
  refused({"/dev/video99"}, "/dev/video99: no such camera device");
  const std::string noise = (dir_ / "noise.avi").string();
  write_string(noise, "not a video at all");
  refused({noise}, "not a video OpenCV can decode");
  refused({left_, right_, "--faces", (dir_ / "missing.xml").string()}, "missing.xml");
  // The Middlebury calibration describes 718x496 views, not these 160x120 ones.
  const std::string calib = (dir_ / "calib.txt").string();
  write_string(calib, "cam0=[1038 0 322; 0 1038 243; 0 0 1]\ncam1=[1038 0 375; 0 1038 243; 0 0 1]\n"
                      "doffs=53\nbaseline=176.252\nwidth=718\nheight=496\n");
  refused({left_, right_, "--calib", calib}, "not a resized copy");
  const std::string small = (dir_ / "small.png").string();
  write_png(small, render_view(0, 80, 60));
  refused({left_, small}, "the right 80x60");
  refused({left_, right_, "--region-scale", "0"}, "region scale");
  refused({left_, right_, "--camera-size", "640"}, "--camera-size");
}

}  // namespace
}  // namespace keystone
