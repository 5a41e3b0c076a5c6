// Multi-scale object detection with a Haar cascade, giving the same boxes as
// OpenCV's cv::CascadeClassifier::detectMultiScale with the same parameters.
//
// Like OpenCV, the image (not the cascade) is scaled: for each scale factor s in
// 1, f, f^2, ... whose window fits the image, the image is resized by 1/s with
// OpenCV's bit-exact bilinear arithmetic, its sum, squared-sum and (for tilted
// features) rotated-sum tables are built, and the base-size window is tried every
// 2 pixels (every pixel once s >= 2; after a window fails the first stage the next
// position is skipped). A window is normalised by the standard deviation of its
// inner pixels and refused outright when that is 10 gray levels or less. Raw hits
// are grouped as cv::groupRectangles does with eps 0.2: clusters of similar boxes
// are averaged, clusters of min_neighbors boxes or fewer dropped, and so are boxes
// inside a larger, better-supported one.
#pragma once

#include <memory>
#include <vector>

#include "keystone/cascade.hpp"
#include "keystone/image.hpp"

namespace keystone {

struct ObjectSize {
  int width = 0, height = 0;
  friend bool operator==(const ObjectSize&, const ObjectSize&) = default;
};

// Defaults are OpenCV's.
struct FaceDetectParams {
  double scale_factor = 1.1;  // ratio between successive scales, at least 1.001
  int min_neighbors = 3;      // a box needs more than this many raw hits; 0 returns the raw hits
  ObjectSize min_size;        // smallest box; 0 x 0 = no limit
  ObjectSize max_size;        // largest box; 0 in either side = the image size
  // Throws InputError for a value out of range.
  void validate() const;
};

// A detector owns its cascade and the working memory of the scan, which it reuses
// from one image to the next; it is not safe to share between threads.
// Thread safety: one object per thread (detect() writes the scan's memory). Detectors
// made from copies of one loaded HaarCascade run in parallel (tests/concurrency_test.cpp).
class FaceDetector {
 public:
  explicit FaceDetector(HaarCascade cascade);
  ~FaceDetector();
  FaceDetector(FaceDetector&&) noexcept;
  FaceDetector& operator=(FaceDetector&&) noexcept;

  // Boxes in image pixels, in the order of their clusters' first raw hit.
  std::vector<Rect> detect(ImageView<const Gray8> image, const FaceDetectParams& params = {});
  const HaarCascade& cascade() const { return cascade_; }

 private:
  struct Scan;
  HaarCascade cascade_;
  std::unique_ptr<Scan> scan_;
};

// cv::groupRectangles(rects, min_neighbors, eps): clusters boxes whose corners
// differ by at most eps times their mean smaller side, keeps clusters of more than
// min_neighbors boxes (all boxes unchanged when min_neighbors <= 0), averages each,
// and drops an average lying inside a larger one with more support.
std::vector<Rect> group_rectangles(const std::vector<Rect>& rects, int min_neighbors, double eps = 0.2);

}  // namespace keystone
