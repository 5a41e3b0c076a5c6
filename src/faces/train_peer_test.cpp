// A cascade trained by Keystone, loaded by OpenCV's cv::CascadeClassifier, finds the
// same boxes there as in Keystone's detector.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/objdetect.hpp>
#include <tuple>
#include <vector>

#include "faces/train_test_problem.hpp"
#include "keystone/cascade_train.hpp"
#include "keystone/dataset.hpp"
#include "keystone/faces.hpp"
#include "keystone/io.hpp"

namespace keystone {
namespace {

namespace fs = std::filesystem;

std::vector<std::tuple<int, int, int, int>> opencv_boxes(cv::CascadeClassifier& cascade, ImageView<const Gray8> image,
                                                         int min_neighbors) {
  const cv::Mat mat(image.height(), image.width(), CV_8U, const_cast<Gray8*>(image.data()),
                    static_cast<std::size_t>(image.stride()));
  std::vector<cv::Rect> found;
  cascade.detectMultiScale(mat, found, 1.1, min_neighbors);
  std::vector<std::tuple<int, int, int, int>> out;
  for (const cv::Rect& r : found) out.emplace_back(r.x, r.y, r.width, r.height);
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::tuple<int, int, int, int>> keystone_boxes(FaceDetector& detector, ImageView<const Gray8> image,
                                                           int min_neighbors) {
  FaceDetectParams p;
  p.min_neighbors = min_neighbors;
  std::vector<std::tuple<int, int, int, int>> out;
  for (const Rect& r : detector.detect(image, p)) out.emplace_back(r.x, r.y, r.width, r.height);
  std::sort(out.begin(), out.end());
  return out;
}

TEST(CascadeTrainPeer, OpenCVLoadsATrainedCascadeAndFindsTheSameBoxes) {
  cv::setNumThreads(1);
  for (const HaarFeatureSet set : {HaarFeatureSet::basic, HaarFeatureSet::all}) {
    const CascadeTrainParams params = test_problem::params(set);
    const HaarCascade trained = test_problem::train(params, 3);
    const fs::path path = fs::temp_directory_path() / "keystone_trained_peer.xml";
    write_text_atomically(path, cascade_to_xml(trained, params));
    cv::CascadeClassifier opencv;
    ASSERT_TRUE(opencv.load(path.string()));
    FaceDetector ours(load_haar_cascade(path));
    fs::remove(path);

    std::vector<Image<Gray8>> images = {test_problem::scene(5), test_problem::scene(6)};
    const fs::path photo = data_root() / "faces/cmu-mit/test/people.png";
    if (fs::exists(photo)) images.push_back(read_gray8(photo));
    std::size_t raw_hits = 0;
    for (const Image<Gray8>& image : images) {
      for (int neighbours : {0, 3}) {
        const auto expected = opencv_boxes(opencv, image, neighbours);
        EXPECT_EQ(keystone_boxes(ours, image, neighbours), expected) << "min neighbours " << neighbours;
        if (neighbours == 0) raw_hits += expected.size();
      }
    }
    EXPECT_GT(raw_hits, 0u) << "the comparison needs some hits";
  }
}

}  // namespace
}  // namespace keystone
