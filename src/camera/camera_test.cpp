#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>

#include "camera/capture.hpp"
#include "keystone/camera.hpp"
#include "keystone/dataset.hpp"
#include "keystone/io.hpp"
#include "keystone/line_stereo.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

namespace fs = std::filesystem;
using test_support::TempDir;
using test_support::throws_input_error;

// ---- Rectification -----------------------------------------------------------------

using Vec3 = std::array<double, 3>;

// A gray level for every point of the plane Z = depth (left camera coordinates):
// 4 cm cells of pseudo-random brightness, edges in both directions, no repetition.
Gray8 texture(double x, double y) {
  const auto cx = static_cast<std::int64_t>(std::floor(x / 0.04)), cy = static_cast<std::int64_t>(std::floor(y / 0.04));
  std::uint64_t h = static_cast<std::uint64_t>(cx * 73856093) ^ static_cast<std::uint64_t>(cy * 19349663);
  h = (h ^ (h >> 13)) * 0x9E3779B97F4A7C15ull;
  return static_cast<Gray8>(40 + (h >> 56) % 176);
}

// The view of a textured plane at `depth` metres seen by a pinhole camera (f, cx,
// cy) posed so that a left-camera point X is R X + T in its coordinates.
Image<Rgb8> render_plane(int width, int height, double f, double cx, double cy, const Matrix3& r, const Vec3& t,
                         double depth) {
  Image<Rgb8> image(width, height);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Vec3 ray = {(u - cx) / f, (v - cy) / f, 1};
      // In left coordinates the ray from this camera's centre C = -R^T T runs along R^T ray.
      Vec3 centre{}, direction{};
      for (int i = 0; i < 3; ++i) {
        for (int k = 0; k < 3; ++k) {
          centre[i] -= r[k * 3 + i] * t[k];
          direction[i] += r[k * 3 + i] * ray[k];
        }
      }
      const double s = (depth - centre[2]) / direction[2];
      const Gray8 g = texture(centre[0] + s * direction[0], centre[1] + s * direction[1]);
      image(u, v) = {g, g, g};
    }
  }
  return image;
}

Matrix3 rotation_about_x(double angle) {
  return {1, 0, 0, 0, std::cos(angle), -std::sin(angle), 0, std::sin(angle), std::cos(angle)};
}

TEST(Rectifier, RectifiedCalibrationNeedsNoMaps) {
  StereoCalibration c;
  c.fx = c.fy = 1000;
  c.cx = 319.5;
  c.cy = 239.5;
  c.baseline_m = 0.1;
  c.width = 640;
  c.height = 480;
  const StereoRectifier half(CameraCalibration{c}, 320, 240, "calib");
  EXPECT_FALSE(half.remaps());
  EXPECT_DOUBLE_EQ(half.rectified().fx, 500);
  EXPECT_DOUBLE_EQ(half.rectified().cx, 159.5);
  EXPECT_TRUE(throws_input_error([&] { StereoRectifier(CameraCalibration{c}, 320, 320, "calib"); },
                                 "calib: the calibration is for 640x480"));
}

// A right camera tilted by 1 degree about x sees the plane about 6 rows higher;
// rectification brings the rows back together to a small fraction of a pixel.
TEST(Rectifier, RemovesATiltBetweenTheCameras) {
  const int width = 320, height = 240;
  const double f = 300, cx = 159.5, cy = 119.5, depth = 2, tilt = 1.0 * std::acos(-1.0) / 180;
  StereoRig rig;
  rig.left.width = rig.right.width = width;
  rig.left.height = rig.right.height = height;
  rig.left.matrix = rig.right.matrix = {f, 0, cx, 0, f, cy, 0, 0, 1};
  rig.rotation = rotation_about_x(tilt);
  rig.translation = {-0.1, 0, 0};
  const Image<Rgb8> left = render_plane(width, height, f, cx, cy, kIdentity3, {0, 0, 0}, depth);
  const Image<Rgb8> right = render_plane(width, height, f, cx, cy, rig.rotation, rig.translation, depth);
  const VerticalOffset before = estimate_vertical_offset(to_gray(left), to_gray(right), 12);
  EXPECT_GT(std::abs(before.dy), 4) << "the rendered pair should start misaligned";

  const StereoRectifier rectifier(CameraCalibration{rig}, width, height, "rig");
  ASSERT_TRUE(rectifier.remaps());
  Photo rectified_left, rectified_right;
  rectifier.rectify(Photo(left), Photo(right), rectified_left, rectified_right);
  const VerticalOffset after = estimate_vertical_offset(rectified_left.to_gray(), rectified_right.to_gray(), 12);
  EXPECT_LT(std::abs(after.dy), 0.3);
  EXPECT_NEAR(rectifier.rectified().baseline_m, 0.1, 1e-9);
  EXPECT_TRUE(throws_input_error([&] { rectifier.rectify(Photo(left), Photo(Image<Rgb8>(10, 10)), rectified_left, rectified_right); },
                                 "rectify: a 10x10 view"));
  EXPECT_TRUE(throws_input_error([&] { rectifier.rectify(Photo(left), Photo(to_gray(right)), rectified_left, rectified_right); },
                                 "one view is gray"));

  // Gray views are remapped in one channel, exactly as their three equal channels would be.
  Photo gray_left, gray_right, expanded_left, expanded_right;
  rectifier.rectify(Photo(to_gray(left)), Photo(to_gray(right)), gray_left, gray_right);
  rectifier.rectify(Photo(to_rgb(to_gray(left))), Photo(to_rgb(to_gray(right))), expanded_left, expanded_right);
  ASSERT_TRUE(gray_left.is_gray());
  ASSERT_EQ(gray_left.width(), expanded_left.width());
  ASSERT_EQ(gray_left.height(), expanded_left.height());
  EXPECT_TRUE(std::equal(gray_left.gray().data(), gray_left.gray().data() + gray_left.gray().size(),
                         expanded_left.to_gray().data()));
  EXPECT_TRUE(std::equal(gray_right.gray().data(), gray_right.gray().data() + gray_right.gray().size(),
                         expanded_right.to_gray().data()));
}

// The EuRoC pairs are raw (the lenses distort, the cameras differ by a small turn):
// rectified, their rows line up and line stereo matches more.
TEST(Rectifier, EurocPairLinesUpAfterRectification) {
  const fs::path mav = data_root() / "euroc" / "v1_01-micro" / "mav0";
  if (!fs::exists(mav / "cam0" / "sensor.yaml")) GTEST_SKIP() << mav << " is missing (shared data)";
  std::unique_ptr<FrameSource> source = open_frame_source({mav.string()});
  const std::optional<StereoFrame> frame = source->next();
  ASSERT_TRUE(frame.has_value());
  const StereoRectifier rectifier(read_camera_calibration({mav}), frame->left.width(), frame->left.height(), "euroc");
  ASSERT_TRUE(frame->left.is_gray()) << "EuRoC's cameras are gray, and their frames stay so";
  Photo left, right;
  rectifier.rectify(frame->left, frame->right, left, right);
  const LineStereoResult raw = line_stereo(frame->left.gray(), frame->right.gray());
  const LineStereoResult rectified = line_stereo(left.gray(), right.gray());
  EXPECT_GT(std::abs(raw.offset.dy), 1.0);
  EXPECT_LT(std::abs(rectified.offset.dy), 0.3);
  EXPECT_GT(rectified.matches.size(), raw.matches.size() * 3 / 2);
}

// ---- Frame sources -----------------------------------------------------------------

// A small frame whose pixels encode (seed, x, y), so each file is recognisable.
Image<Rgb8> numbered_frame(int seed, int width = 32, int height = 24) {
  Image<Rgb8> image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x)
      image(x, y) = {static_cast<std::uint8_t>(seed * 40), static_cast<std::uint8_t>(x * 7), static_cast<std::uint8_t>(y * 9)};
  }
  return image;
}

TEST(FrameSource, ImagePairOnceOrLooped) {
  TempDir dir;
  write_png(dir / "l.png", numbered_frame(1));
  write_png(dir / "r.png", numbered_frame(2));
  std::unique_ptr<FrameSource> once = open_frame_source({(dir / "l.png").string(), (dir / "r.png").string()});
  std::optional<StereoFrame> frame = once->next();
  ASSERT_TRUE(frame.has_value());
  EXPECT_EQ(frame->left.rgb()(3, 4).r, 40);
  EXPECT_EQ(frame->right.rgb()(3, 4).r, 80);
  EXPECT_FALSE(once->next().has_value());

  FrameSourceOptions looped;
  looped.loop = true;
  std::unique_ptr<FrameSource> forever = open_frame_source({(dir / "l.png").string(), (dir / "r.png").string()}, looped);
  double last_time = -1;
  for (int i = 0; i < 5; ++i) {
    frame = forever->next();
    ASSERT_TRUE(frame.has_value());
    EXPECT_EQ(frame->index, i);
    EXPECT_GT(frame->time_s, last_time);
    last_time = frame->time_s;
  }
}

TEST(FrameSource, SideBySideImageIsSplitInHalves) {
  TempDir dir;
  Image<Rgb8> both(64, 24);
  for (int y = 0; y < 24; ++y) {
    for (int x = 0; x < 64; ++x) both(x, y) = {static_cast<std::uint8_t>(x < 32 ? 10 : 200), 0, 0};
  }
  write_png(dir / "both.png", both);
  std::optional<StereoFrame> frame = open_frame_source({(dir / "both.png").string()})->next();
  ASSERT_TRUE(frame.has_value());
  EXPECT_EQ(frame->left.width(), 32);
  EXPECT_EQ(frame->left.rgb()(31, 0).r, 10);
  EXPECT_EQ(frame->right.rgb()(0, 0).r, 200);

  write_png(dir / "odd.png", Image<Rgb8>(63, 24));
  std::unique_ptr<FrameSource> odd = open_frame_source({(dir / "odd.png").string()});
  EXPECT_FALSE(odd->next().has_value());
  EXPECT_NE(odd->end_reason().find("even width"), std::string::npos) << odd->end_reason();
}

TEST(FrameSource, KittiDriveWithTimestampsAndAFrameThatCannotBeRead) {
  TempDir dir;
  fs::create_directories(dir / "image_00" / "data");
  fs::create_directories(dir / "image_01" / "data");
  for (int i = 0; i < 4; ++i) {
    const std::string name = "000000000" + std::to_string(i) + ".png";
    write_png(dir.path() / "image_00" / "data" / name, numbered_frame(i));
    write_png(dir.path() / "image_01" / "data" / name, numbered_frame(i));
  }
  test_support::write_string(dir.path() / "image_01" / "data" / "0000000002.png", "not a png");
  test_support::write_string(dir.path() / "image_00" / "timestamps.txt",
                             "2011-09-26 13:02:25.000000000\n2011-09-26 13:02:25.100000000\n"
                             "2011-09-26 13:02:25.200000000\n2011-09-26 13:02:25.350000000\n");
  std::unique_ptr<FrameSource> source = open_frame_source({dir.path().string()});
  EXPECT_NE(source->description().find("KITTI"), std::string::npos);
  std::vector<double> times;
  while (std::optional<StereoFrame> frame = source->next()) times.push_back(frame->time_s);
  ASSERT_EQ(times.size(), 3u);
  EXPECT_NEAR(times[0], 0, 1e-9);
  EXPECT_NEAR(times[1], 0.1, 1e-6);
  EXPECT_NEAR(times[2], 0.35, 1e-6);
  EXPECT_EQ(source->dropped(), 1);
}

// Frames named other than by number still play, in name order at 10 Hz; a bad
// timestamps file is refused with its name.
TEST(FrameSource, KittiDriveWithFramesNotNamedByNumber) {
  TempDir dir;
  fs::create_directories(dir / "image_00" / "data");
  fs::create_directories(dir / "image_01" / "data");
  for (const char* name : {"a.png", "b.png"}) {
    write_png(dir.path() / "image_00" / "data" / name, numbered_frame(1));
    write_png(dir.path() / "image_01" / "data" / name, numbered_frame(2));
  }
  std::unique_ptr<FrameSource> source = open_frame_source({dir.path().string()});
  std::vector<double> times;
  while (std::optional<StereoFrame> frame = source->next()) times.push_back(frame->time_s);
  ASSERT_EQ(times.size(), 2u);
  EXPECT_NEAR(times[1] - times[0], 0.1, 1e-9);

  test_support::write_string(dir.path() / "image_00" / "timestamps.txt", "2011-09-26 13:02:25.5\n2011-09-26 13:02:25.4\n");
  EXPECT_TRUE(throws_input_error([&] { open_frame_source({dir.path().string()}); }, "timestamps.txt: line 2 goes back"));
}

TEST(FrameSource, EurocSequenceIsTimedByItsFileNames) {
  TempDir dir;
  for (const char* cam : {"cam0", "cam1"}) {
    fs::create_directories(dir.path() / "mav0" / cam / "data");
    for (const char* ns : {"1403715277512143104", "1403715277562142976"})
      write_png(dir.path() / "mav0" / cam / "data" / (std::string(ns) + ".png"), numbered_frame(1));
  }
  std::unique_ptr<FrameSource> source = open_frame_source({dir.path().string()});
  ASSERT_TRUE(source->next().has_value());
  const std::optional<StereoFrame> second = source->next();
  ASSERT_TRUE(second.has_value());
  EXPECT_NEAR(second->time_s, 0.049999872, 1e-9);
}

TEST(FrameSource, FoldersOfViewsOfDifferentSizesAreDropped) {
  TempDir dir;
  fs::create_directories(dir / "left");
  fs::create_directories(dir / "right");
  write_png(dir.path() / "left" / "a.png", numbered_frame(1));
  write_png(dir.path() / "right" / "a.png", numbered_frame(1, 30, 24));
  write_png(dir.path() / "left" / "b.png", numbered_frame(1));
  write_png(dir.path() / "right" / "b.png", numbered_frame(1));
  std::unique_ptr<FrameSource> source = open_frame_source({(dir / "left").string(), (dir / "right").string()});
  ASSERT_TRUE(source->next().has_value());
  EXPECT_FALSE(source->next().has_value());
  EXPECT_EQ(source->dropped(), 1);

  write_png(dir.path() / "left" / "c.png", numbered_frame(1));
  EXPECT_TRUE(throws_input_error([&] { open_frame_source({(dir / "left").string(), (dir / "right").string()}); },
                                 "3 and 2 images"));
}

TEST(FrameSource, SideBySideVideoWrittenAndReadBack) {
  TempDir dir;
  const fs::path video = dir / "pair.avi";
  {
    VideoSink sink(video, 64, 48, 10);
    for (int i = 0; i < 5; ++i) {
      Image<Rgb8> both(64, 48);
      for (int y = 0; y < 48; ++y) {
        for (int x = 0; x < 64; ++x) both(x, y) = {static_cast<std::uint8_t>(x < 32 ? 40 : 200), 100, static_cast<std::uint8_t>(i * 40)};
      }
      sink.write(both);
    }
    EXPECT_TRUE(fs::exists(dir / "pair.part.avi")) << "the video grows under a temporary name";
  }
  ASSERT_TRUE(fs::exists(video));
  std::unique_ptr<FrameSource> source = open_frame_source({video.string()});
  int frames = 0;
  while (std::optional<StereoFrame> frame = source->next()) {
    EXPECT_EQ(frame->left.width(), 32);
    EXPECT_NEAR(frame->left.rgb()(16, 24).r, 40, 8);
    EXPECT_NEAR(frame->right.rgb()(16, 24).r, 200, 8);
    EXPECT_NEAR(frame->right.rgb()(16, 24).b, frames * 40, 8);
    ++frames;
  }
  EXPECT_EQ(frames, 5);
}

TEST(FrameSource, BadSourcesAreRefused) {
  TempDir dir;
  EXPECT_TRUE(throws_input_error([] { open_frame_source({"/dev/video99"}); }, "/dev/video99: no such camera device"));
  EXPECT_TRUE(throws_input_error([&] { open_frame_source({"/dev/video99", (dir / "x.png").string()}); },
                                 "a camera pairs with a camera only"));
  EXPECT_TRUE(throws_input_error([&] { open_frame_source({(dir / "missing.png").string()}); }, "no such file"));
  EXPECT_TRUE(throws_input_error([&] { open_frame_source({dir.path().string()}); }, "not a sequence folder"));
  test_support::write_string(dir / "noise.avi", "this is not a video at all");
  EXPECT_TRUE(throws_input_error([&] { open_frame_source({(dir / "noise.avi").string()}); }, "not a video"));
  EXPECT_TRUE(throws_input_error([] { open_frame_source({}); }, "one or two paths"));
}

// ---- Cameras, faked ----------------------------------------------------------------

// What a fake camera does at one grab.
struct Shot {
  bool grabbed = true, retrieved = true;
  double time_s = 0;
  Photo view;
};

Shot taken(double time_s, Image<Rgb8> view) { return {true, true, time_s, Photo(std::move(view))}; }
Shot not_grabbed() { return {false, false, 0, {}}; }
Shot not_retrieved(double time_s) { return {true, false, time_s, {}}; }

// A camera that plays its shots in order and then grabs nothing, as a silent one
// does; nothing either once its device file is gone. It counts its failed grabs.
class FakeCamera final : public CaptureDevice {
 public:
  FakeCamera(fs::path path, std::vector<Shot> shots, int& failed_grabs)
      : path_(std::move(path)), shots_(std::move(shots)), failed_grabs_(failed_grabs) {}

  bool grab() override {
    const bool grabbed = fs::exists(path_) && next_ < shots_.size() && shots_[next_].grabbed;
    if (next_ < shots_.size()) last_ = shots_[next_++];
    if (!grabbed) ++failed_grabs_;
    return grabbed;
  }
  double grab_time_s() const override { return last_.time_s; }
  bool retrieve(Photo& view) override {
    if (!last_.retrieved) return false;
    view = last_.view;
    return true;
  }

 private:
  fs::path path_;
  std::vector<Shot> shots_;
  std::size_t next_ = 0;
  Shot last_;
  int& failed_grabs_;
};

// Fake cameras whose device files are in a temporary folder: removing one's file
// unplugs it. One list of shots is a side-by-side camera, two a left and a right.
class FakeRig {
 public:
  explicit FakeRig(std::vector<std::vector<Shot>> cameras)
      : shots_(std::move(cameras)), failed_grabs_(shots_.size(), 0) {
    for (std::size_t i = 0; i < shots_.size(); ++i) {
      paths_.push_back((dir_ / ("video" + std::to_string(i))).string());
      test_support::write_string(paths_.back(), "");
    }
  }

  // The source reads the rig's shots; the rig must outlive it.
  std::unique_ptr<FrameSource> open(const FrameSourceOptions& options = {}) {
    return camera_source(paths_, options, [this](const std::string& path) {
      const auto camera = static_cast<std::size_t>(std::find(paths_.begin(), paths_.end(), path) - paths_.begin());
      return std::make_unique<FakeCamera>(path, shots_.at(camera), failed_grabs_.at(camera));
    });
  }

  void unplug(std::size_t camera) { fs::remove(paths_.at(camera)); }
  int failed_grabs(std::size_t camera) const { return failed_grabs_.at(camera); }
  const std::vector<std::string>& paths() const { return paths_; }

 private:
  TempDir dir_;
  std::vector<std::vector<Shot>> shots_;
  std::vector<int> failed_grabs_;
  std::vector<std::string> paths_;
};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

TEST(FrameSource, CameraPairsWithinTheSkewComeInOrderWithTheirTimes) {
  FakeRig rig({{taken(0.100, numbered_frame(1)), taken(0.133, numbered_frame(2)), taken(0.166, numbered_frame(3))},
               {taken(0.105, numbered_frame(4)), taken(0.1245, numbered_frame(5)), taken(0.166, numbered_frame(6))}});
  std::unique_ptr<FrameSource> source = rig.open();
  EXPECT_EQ(source->description(), "camera " + rig.paths()[0] + " + " + rig.paths()[1]);
  const double times[] = {0.100, 0.133, 0.166};
  for (int i = 0; i < 3; ++i) {
    const std::optional<StereoFrame> frame = source->next();
    ASSERT_TRUE(frame.has_value()) << "pair " << i << ": " << source->end_reason();
    EXPECT_EQ(frame->index, i);
    EXPECT_DOUBLE_EQ(frame->time_s, times[i]) << "a pair is timed by its left grab";
    EXPECT_EQ(frame->name, "camera");
    EXPECT_EQ(frame->left.rgb()(3, 4).r, (i + 1) * 40);
    EXPECT_EQ(frame->right.rgb()(3, 4).r, (i + 4) * 40);
  }
  EXPECT_EQ(source->dropped(), 0);
}

TEST(FrameSource, CameraPairTooFarApartIsDropped) {
  // The second pair's right view is 15 ms late, the fourth's 15 ms early.
  FakeRig rig({{taken(0.100, numbered_frame(1)), taken(0.133, numbered_frame(1)), taken(0.166, numbered_frame(2)),
                taken(0.200, numbered_frame(1)), taken(0.233, numbered_frame(3))},
               {taken(0.102, numbered_frame(4)), taken(0.148, numbered_frame(4)), taken(0.167, numbered_frame(5)),
                taken(0.185, numbered_frame(4)), taken(0.233, numbered_frame(6))}});
  std::unique_ptr<FrameSource> source = rig.open();
  ASSERT_TRUE(source->next().has_value());
  EXPECT_EQ(source->dropped(), 0);
  std::optional<StereoFrame> frame = source->next();
  ASSERT_TRUE(frame.has_value()) << source->end_reason();
  EXPECT_DOUBLE_EQ(frame->time_s, 0.166);
  EXPECT_EQ(frame->index, 1);
  EXPECT_EQ(frame->left.rgb()(3, 4).r, 80);
  EXPECT_EQ(frame->right.rgb()(3, 4).r, 200);
  EXPECT_EQ(source->dropped(), 1);
  frame = source->next();
  ASSERT_TRUE(frame.has_value()) << source->end_reason();
  EXPECT_DOUBLE_EQ(frame->time_s, 0.233);
  EXPECT_EQ(frame->index, 2);
  EXPECT_EQ(source->dropped(), 2);
}

TEST(FrameSource, CameraFailedGrabOrRetrieveIsDropped) {
  // The second pair's right view cannot be grabbed, the third's left one not retrieved.
  FakeRig rig({{taken(0.100, numbered_frame(1)), taken(0.133, numbered_frame(1)), not_retrieved(0.166),
                taken(0.200, numbered_frame(3))},
               {taken(0.100, numbered_frame(4)), not_grabbed(), taken(0.166, numbered_frame(4)),
                taken(0.200, numbered_frame(6))}});
  std::unique_ptr<FrameSource> source = rig.open();
  std::optional<StereoFrame> frame = source->next();
  ASSERT_TRUE(frame.has_value()) << source->end_reason();
  EXPECT_DOUBLE_EQ(frame->time_s, 0.100);
  frame = source->next();
  ASSERT_TRUE(frame.has_value()) << source->end_reason();
  EXPECT_DOUBLE_EQ(frame->time_s, 0.200);
  EXPECT_EQ(frame->index, 1);
  EXPECT_EQ(frame->left.rgb()(3, 4).r, 120);
  EXPECT_EQ(frame->right.rgb()(3, 4).r, 240);
  EXPECT_EQ(source->dropped(), 2);
}

TEST(FrameSource, SilentCameraEndsTheSourceAfterTheTimeout) {
  FakeRig rig({{taken(0.100, numbered_frame(1))}, {taken(0.100, numbered_frame(2))}});
  FrameSourceOptions options;
  options.camera_timeout_s = 0.05;
  std::unique_ptr<FrameSource> source = rig.open(options);
  ASSERT_TRUE(source->next().has_value()) << source->end_reason();
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(source->next().has_value());
  const double waited_s = seconds_since(start);
  EXPECT_EQ(source->end_reason(), "no frame from the camera for 0.050000 s");
  EXPECT_GE(waited_s, 0.05);
  EXPECT_LT(waited_s, 0.5);
  // Waiting for frames that never come drops nothing.
  EXPECT_GE(rig.failed_grabs(0), 1);
  EXPECT_EQ(source->dropped(), 0);
}

TEST(FrameSource, UnpluggedCameraEndsTheSource) {
  FakeRig rig({{taken(0.100, numbered_frame(1)), taken(0.133, numbered_frame(1))},
               {taken(0.100, numbered_frame(2)), taken(0.133, numbered_frame(2))}});
  std::unique_ptr<FrameSource> source = rig.open();
  ASSERT_TRUE(source->next().has_value()) << source->end_reason();
  rig.unplug(1);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(source->next().has_value());
  EXPECT_EQ(source->end_reason(), "camera unplugged");
  EXPECT_LT(seconds_since(start), 1.0) << "the unplugging ends the source, not the 2 s timeout";
  EXPECT_EQ(source->dropped(), 1);
}

TEST(FrameSource, SideBySideCameraIsSplitInHalves) {
  FakeRig rig({{taken(0.100, numbered_frame(1, 64, 24))}});
  std::unique_ptr<FrameSource> source = rig.open();
  EXPECT_EQ(source->description(), "camera " + rig.paths()[0] + " (side by side)");
  const std::optional<StereoFrame> frame = source->next();
  ASSERT_TRUE(frame.has_value()) << source->end_reason();
  EXPECT_EQ(frame->left.width(), 32);
  EXPECT_EQ(frame->right.width(), 32);
  EXPECT_EQ(frame->left.height(), 24);
  EXPECT_EQ(frame->left.rgb()(31, 5).g, 31 * 7);
  EXPECT_EQ(frame->right.rgb()(0, 5).g, 32 * 7);
  EXPECT_EQ(frame->right.rgb()(0, 5).b, 5 * 9);
  EXPECT_DOUBLE_EQ(frame->time_s, 0.100);
}

}  // namespace
}  // namespace keystone
