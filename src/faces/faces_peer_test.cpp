// Keystone's Haar detector against OpenCV's cv::CascadeClassifier on the shared
// face images, for every Haar cascade Debian ships, plus its building blocks
// (bit-exact resize, rotated sums) against the OpenCV functions they mirror.
//
// The default run uses a few images so that it stays short; set
// KEYSTONE_FACES_PEER_ALL=1 to compare on every image of ../shared/data/faces at
// full size.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "faces/resize.hpp"
#include "keystone/cascade.hpp"
#include "keystone/dataset.hpp"
#include "keystone/faces.hpp"
#include "keystone/io.hpp"

namespace keystone {
namespace {

namespace fs = std::filesystem;

const fs::path kHaarFolder = "/usr/share/opencv4/haarcascades";

cv::Mat as_mat(ImageView<const Gray8> image) {
  return cv::Mat(image.height(), image.width(), CV_8U, const_cast<Gray8*>(image.data()),
                 static_cast<std::size_t>(image.stride()));
}

Image<Gray8> random_image(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  Image<Gray8> image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) image(x, y) = static_cast<Gray8>(rng() & 255);
  }
  return image;
}

std::vector<Rect> sorted(std::vector<Rect> boxes) {
  std::sort(boxes.begin(), boxes.end(), [](const Rect& a, const Rect& b) {
    return std::tie(a.x, a.y, a.width, a.height) < std::tie(b.x, b.y, b.width, b.height);
  });
  return boxes;
}

std::vector<Rect> opencv_detect(cv::CascadeClassifier& cascade, ImageView<const Gray8> image,
                                const FaceDetectParams& p) {
  std::vector<cv::Rect> found;
  cascade.detectMultiScale(as_mat(image), found, p.scale_factor, p.min_neighbors, 0,
                           cv::Size(p.min_size.width, p.min_size.height), cv::Size(p.max_size.width, p.max_size.height));
  std::vector<Rect> boxes;
  for (const cv::Rect& r : found) boxes.push_back({r.x, r.y, r.width, r.height});
  return boxes;
}

// Boxes found by one side only, counted with multiplicity.
int differing_boxes(const std::vector<Rect>& ours, const std::vector<Rect>& theirs) {
  std::vector<Rect> a = sorted(ours), b = sorted(theirs), only;
  const auto less = [](const Rect& l, const Rect& r) {
    return std::tie(l.x, l.y, l.width, l.height) < std::tie(r.x, r.y, r.width, r.height);
  };
  std::set_symmetric_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(only), less);
  return static_cast<int>(only.size());
}

struct TestImage {
  std::string name;
  Image<Gray8> pixels;
};

// A few shared face images, halved until they fit 400 px, or all of them at full size.
std::vector<TestImage> face_images() {
  const fs::path root = data_root() / "faces";
  const bool all = std::getenv("KEYSTONE_FACES_PEER_ALL") != nullptr;
  std::vector<fs::path> paths;
  if (all) {
    for (const char* folder : {"cmu-mit/test", "dlib"}) {
      if (!fs::is_directory(root / folder)) continue;
      for (const auto& e : fs::directory_iterator(root / folder)) {
        const std::string ext = e.path().extension().string();
        if (ext == ".png" || ext == ".jpg") paths.push_back(e.path());
      }
    }
    std::sort(paths.begin(), paths.end());
  } else {
    for (const char* name : {"cmu-mit/test/aerosmith-double.png", "cmu-mit/test/cnn1085.png",
                             "cmu-mit/test/mom-baby.png", "dlib/2008_001009.jpg"}) {
      if (fs::exists(root / name)) paths.push_back(root / name);
    }
  }
  std::vector<TestImage> images;
  for (const fs::path& p : paths) {
    Image<Gray8> gray = read_gray8(p);
    while (!all && std::max(gray.width(), gray.height()) > 400) gray = downsample<Gray8>(gray, 2);
    images.push_back({fs::relative(p, root).string(), std::move(gray)});
  }
  return images;
}

std::vector<fs::path> haar_cascades() {
  std::vector<fs::path> paths;
  if (!fs::is_directory(kHaarFolder)) return paths;
  for (const auto& e : fs::directory_iterator(kHaarFolder)) {
    if (e.path().extension() == ".xml") paths.push_back(e.path());
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

TEST(FacePeer, ResizeMatchesOpenCvLinearExactBitForBit) {
  faces::ResizeScratch scratch;
  int checked = 0;
  for (const auto& [sw, sh] : {std::pair{97, 61}, std::pair{320, 240}, std::pair{2, 3}, std::pair{1, 7}}) {
    const Image<Gray8> src = random_image(sw, sh, static_cast<unsigned>(sw * 1000 + sh));
    for (const auto& [dw, dh] : {std::pair{sw / 2, sh / 2}, std::pair{sw * 10 / 11, sh * 10 / 11},
                                 std::pair{sw * 3, sh * 2}, std::pair{sw, sh + 1}, std::pair{sw / 3 + 1, sh / 5 + 1}}) {
      if (dw < 1 || dh < 1) continue;
      Image<Gray8> ours(dw, dh);
      faces::resize_linear_exact(src, ours, scratch);
      cv::Mat theirs;
      cv::resize(as_mat(src), theirs, cv::Size(dw, dh), 0, 0, cv::INTER_LINEAR_EXACT);
      for (int y = 0; y < dh; ++y) {
        for (int x = 0; x < dw; ++x) ASSERT_EQ(ours(x, y), theirs.at<Gray8>(y, x)) << sw << "x" << sh << " -> " << dw << "x" << dh << " at " << x << "," << y;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 15);
}

TEST(FacePeer, TiltedIntegralMatchesOpenCv) {
  for (const auto& [w, h] : {std::pair{1, 1}, std::pair{1, 9}, std::pair{9, 1}, std::pair{2, 2}, std::pair{37, 23}}) {
    const Image<Gray8> image = random_image(w, h, static_cast<unsigned>(w * 31 + h));
    cv::Mat sum, squares, tilted;
    cv::integral(as_mat(image), sum, squares, tilted, CV_32S, CV_32S);
    const Image<std::uint32_t> ours = tilted_integral(image);
    for (int y = 0; y <= h; ++y) {
      for (int x = 0; x <= w; ++x)
        ASSERT_EQ(static_cast<std::int32_t>(ours(x, y)), tilted.at<std::int32_t>(y, x)) << w << "x" << h << " at " << x << "," << y;
    }
  }
}

TEST(FacePeer, EveryDebianHaarCascadeLoadsInBoth) {
  const std::vector<fs::path> cascades = haar_cascades();
  if (cascades.empty()) GTEST_SKIP() << kHaarFolder << " is missing (Debian package opencv-data)";
  EXPECT_EQ(cascades.size(), 17u);
  for (const fs::path& path : cascades) {
    const HaarCascade ours = load_haar_cascade(path);
    cv::CascadeClassifier theirs(path.string());
    ASSERT_FALSE(theirs.empty()) << path;
    EXPECT_EQ(ours.window_width, theirs.getOriginalWindowSize().width) << path;
    EXPECT_EQ(ours.window_height, theirs.getOriginalWindowSize().height) << path;
  }
}

// Raw hits (no grouping) and grouped boxes must both be identical, per cascade. The
// grouped boxes come from each side's grouping of its own raw hits, which is what
// detectMultiScale does with min_neighbors 3 (the boxes all lie inside the image).
TEST(FacePeer, SameBoxesAsOpenCvForEveryHaarCascade) {
  const std::vector<fs::path> cascades = haar_cascades();
  if (cascades.empty()) GTEST_SKIP() << kHaarFolder << " is missing (Debian package opencv-data)";
  const std::vector<TestImage> images = face_images();
  if (images.empty()) GTEST_SKIP() << "no face images under " << (data_root() / "faces") << " (set KEYSTONE_DATA)";
  cv::setNumThreads(1);
  FaceDetectParams raw_params;
  raw_params.min_neighbors = 0;
  for (const fs::path& path : cascades) {
    FaceDetector ours(load_haar_cascade(path));
    cv::CascadeClassifier theirs(path.string());
    int raw = 0, grouped = 0, raw_differing = 0, grouped_differing = 0;
    for (const TestImage& image : images) {
      const std::vector<Rect> our_raw = ours.detect(image.pixels, raw_params);
      const std::vector<Rect> their_raw = opencv_detect(theirs, image.pixels, raw_params);
      std::vector<cv::Rect> their_grouped;
      for (const Rect& r : their_raw) their_grouped.emplace_back(r.x, r.y, r.width, r.height);
      cv::groupRectangles(their_grouped, 3, 0.2);
      std::vector<Rect> their_boxes;
      for (const cv::Rect& r : their_grouped) their_boxes.push_back({r.x, r.y, r.width, r.height});
      const std::vector<Rect> our_boxes = group_rectangles(our_raw, 3);
      raw += static_cast<int>(their_raw.size());
      grouped += static_cast<int>(their_boxes.size());
      const int differing_raw = differing_boxes(our_raw, their_raw), differing = differing_boxes(our_boxes, their_boxes);
      raw_differing += differing_raw;
      grouped_differing += differing;
      EXPECT_EQ(differing_raw, 0) << path.filename() << " on " << image.name << ": " << our_raw.size()
                                  << " raw hits against OpenCV's " << their_raw.size();
      EXPECT_EQ(differing, 0) << path.filename() << " on " << image.name << ": " << our_boxes.size()
                              << " boxes against OpenCV's " << their_boxes.size();
    }
    std::cout << "[ peer     ] " << path.filename().string() << ": raw " << raw - raw_differing << "/" << raw
              << " identical, grouped " << grouped - grouped_differing << "/" << grouped << " identical ("
              << images.size() << " images)\n";
  }
}

TEST(FacePeer, SameBoxesWithOtherParameters) {
  const fs::path path = kHaarFolder / "haarcascade_frontalface_alt.xml";
  if (!fs::exists(path)) GTEST_SKIP() << path << " is missing (Debian package opencv-data)";
  const std::vector<TestImage> images = face_images();
  if (images.empty()) GTEST_SKIP() << "no face images under " << (data_root() / "faces") << " (set KEYSTONE_DATA)";
  cv::setNumThreads(1);
  FaceDetector ours(load_haar_cascade(path));
  cv::CascadeClassifier theirs(path.string());
  std::vector<FaceDetectParams> variants(5);
  variants[0].scale_factor = 1.05;
  variants[1].scale_factor = 1.3;
  variants[1].min_neighbors = 1;
  variants[2].min_size = {30, 30};
  variants[2].max_size = {80, 80};
  variants[3].min_size = {37, 37};  // no scale gives 37: OpenCV takes the closest one
  variants[3].max_size = {37, 37};
  variants[4].scale_factor = 2;
  for (const TestImage& image : images) {
    for (std::size_t v = 0; v < variants.size(); ++v) {
      EXPECT_EQ(differing_boxes(ours.detect(image.pixels, variants[v]), opencv_detect(theirs, image.pixels, variants[v])), 0)
          << image.name << " with parameter set " << v;
    }
  }
}

}  // namespace
}  // namespace keystone
