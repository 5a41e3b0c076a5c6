// The trainer's view of one window: its summed-area tables and normaliser, and the
// feature and cascade evaluation on them, with the detector's arithmetic (see
// detect.cpp: float feature values, inner-window variance, double stage sums).
// Built with -ffp-contract=off like the detector, so no build fuses what OpenCV
// rounds separately.
#pragma once

#include <cstdint>
#include <vector>

#include "keystone/cascade.hpp"
#include "keystone/image.hpp"

namespace keystone::faces {

struct WindowTables {
  std::vector<std::uint32_t> sum;     // (width + 1) x (height + 1), row-major
  std::vector<std::uint32_t> tilted;  // the rotated sums, when tilted features are used
  float norm = 1;                     // 1 / (inner area * standard deviation)
  bool usable = false;                // the detector evaluates the window at all
};

WindowTables window_tables(ImageView<const Gray8> window, bool with_tilted);

// A feature's rectangle corners as offsets into the window's tables.
struct FlatFeature {
  std::int32_t corner[3][4] = {};
  float weight[3] = {};
  bool tilted = false;
};
FlatFeature flatten_feature(const HaarFeature& feature, int window_width);

// The normalised feature value the detector compares with a node threshold.
float feature_value(const FlatFeature& f, const WindowTables& w);

// A cascade flattened for evaluation on training windows.
class WindowCascade {
 public:
  explicit WindowCascade(const HaarCascade& cascade);
  // The sum of a stage's leaves (in tree order, in double, as the detector adds them).
  double stage_sum(int stage, const WindowTables& w) const;
  // Whether a usable window passes every stage.
  bool accepts(const WindowTables& w) const;

 private:
  const HaarCascade& cascade_;
  bool stumps_ = true;
  std::vector<FlatFeature> features_;
};

}  // namespace keystone::faces
