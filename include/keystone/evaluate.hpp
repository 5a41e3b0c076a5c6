// Accuracy against ground truth.
#pragma once

#include <cstdint>
#include <vector>

#include "keystone/image.hpp"
#include "keystone/regions.hpp"

namespace keystone {

// The median of the known ground-truth disparities at pixel centres inside a
// convex hull, or +inf when none is known there.
double median_disparity_in_hull(const std::vector<Point2>& hull, ImageView<const GrayF> ground_truth);

struct RegionMatchAccuracy {
  int matches = 0;    // matches reported for the best segmentation
  int evaluated = 0;  // of those, matches whose left hull holds known ground truth
  int correct = 0;    // evaluated matches within the tolerance of the hull's median disparity
  double fraction() const { return evaluated > 0 ? static_cast<double>(correct) / evaluated : 0.0; }
};

// A match is correct when |disparity - median ground truth in its left hull| <= tolerance.
RegionMatchAccuracy evaluate_region_matches(const RegionStereoResult& result, ImageView<const GrayF> ground_truth,
                                            double tolerance = 2.0);

// Dense-map metrics in the Middlebury style, over the pixels a mask marks
// (non-occluded with known ground truth, as StereoScene::evaluated): density is
// the share of those pixels the method gave a finite disparity; bad-N is the share
// of the estimated ones off by more than N px; mae their mean absolute error.
struct DisparityMetrics {
  std::int64_t evaluated = 0;  // pixels in the mask
  std::int64_t estimated = 0;  // of those, pixels with a finite estimate
  double density = 0, bad1 = 0, bad2 = 0, bad4 = 0, mae = 0;
};
DisparityMetrics evaluate_disparity(ImageView<const GrayF> estimate, ImageView<const GrayF> ground_truth,
                                    ImageView<const Gray8> evaluated);

// The metrics of several maps pooled over all their pixels, as if one map: every
// evaluated pixel of every scene counts once.
// Thread safety: add() mutates: one object per thread, or pool the results afterwards.
class DisparityMetricsPool {
 public:
  void add(const DisparityMetrics& m);
  DisparityMetrics pooled() const;

 private:
  DisparityMetrics sums_;  // bad-N and mae weighted by the estimated pixels
};

// How well the right image's colours agree with the left's: the mean absolute
// difference over r, g, b between each evaluated left pixel and the right pixel
// its ground-truth disparity points at (linearly interpolated along the row).
// Pixels whose match falls outside the right image are skipped.
double photometric_error(ImageView<const Rgb8> left, ImageView<const Rgb8> right, ImageView<const GrayF> disparity,
                         ImageView<const Gray8> evaluated);

}  // namespace keystone
