// Training a boosted Haar cascade (Viola-Jones, with Lienhart's extended feature
// set) that Keystone's FaceDetector and OpenCV's cv::CascadeClassifier both load.
//
// Every stage is a boosted sum of stumps (one Haar feature and a threshold each)
// trained on the positives the cascade so far still accepts and on fresh negatives
// mined from negative images: windows the cascade so far accepts. Weak classifiers
// are added until the stage, with its threshold set to keep min_hit_rate of the
// positives, accepts at most max_false_alarm of the negatives. Feature values are
// computed exactly as the detector computes them (float arithmetic, the window's
// inner standard deviation as normaliser, low-variance windows never evaluated),
// so a training window and the same window in the detector's scan get the same
// decisions.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "keystone/annotations.hpp"
#include "keystone/cascade.hpp"
#include "keystone/image.hpp"

namespace keystone {

// OpenCV traincascade's sets: BASIC (upright edge, line and checkerboard features),
// CORE (adds the wide lines and the centre-surround) and ALL (adds the 45-degree
// tilted edge and line features).
enum class HaarFeatureSet { basic, core, all };
enum class BoostType { gentle, discrete };

// Every feature of the set at a window size, in OpenCV traincascade's order.
std::vector<HaarFeature> haar_features(int window_width, int window_height, HaarFeatureSet set);

struct CascadeTrainParams {
  int window_width = 24, window_height = 24;
  HaarFeatureSet feature_set = HaarFeatureSet::basic;
  BoostType boost = BoostType::gentle;
  int stages = 10;
  double min_hit_rate = 0.995;      // per stage, of the positives reaching it
  double max_false_alarm = 0.5;     // per stage, of the negatives reaching it
  int max_weak_per_stage = 100;
  int negatives_per_stage = 2000;
  // Features searched per stage: a random subset of the set (redrawn each stage),
  // since all of them (up to ~10^5 at 24x24) would cost memory and time; 0 = all.
  int features_per_stage = 20000;
  // Positives per annotated box: the box itself, its mirror image, then copies
  // shifted by up to max_shift of the side and scaled by up to 1 +- max_scale.
  int samples_per_box = 8;
  double max_shift = 0.05, max_scale = 0.05;
  std::uint32_t seed = 1;
  int threads = 2;
  // Throws InputError for a value out of range.
  void validate() const;
};

// Gray windows of the window size, one per positive sample (augmented as the
// parameters say). Boxes reaching outside their image are skipped.
std::vector<Image<Gray8>> positive_windows(const std::vector<AnnotatedImage>& annotated,
                                           const CascadeTrainParams& params);

// What happened in one trained stage.
struct StageReport {
  int stage = 0;                 // 0-based
  int weak_classifiers = 0;
  int positives = 0, negatives = 0;
  double hit_rate = 0, false_alarm = 0;  // of this stage on its training windows
  // Negatives found / windows tried while mining for this stage: the false-alarm
  // rate of the cascade before it.
  double negative_acceptance = 0;
  double seconds = 0;
};

// Mines negative windows the current cascade accepts from a list of negative images.
// Thread safety: one object per training run; train_cascade's own worker threads
// (params.threads) never call it.
class NegativeMiner {
 public:
  explicit NegativeMiner(std::vector<std::filesystem::path> images);
  // Like the above, with images already in memory (tests).
  explicit NegativeMiner(std::vector<Image<Gray8>> images);
  ~NegativeMiner();
  NegativeMiner(NegativeMiner&&) noexcept;
  NegativeMiner& operator=(NegativeMiner&&) noexcept;

  // Up to `count` windows of window_width x window_height, at random positions and
  // scales, that pass every stage of the cascade (any window of enough variance
  // when it has none), trying at most max_tries windows; `tries` gets the number tried.
  std::vector<Image<Gray8>> mine(const HaarCascade& cascade, int window_width, int window_height, int count,
                                 std::uint64_t seed, std::int64_t max_tries, std::int64_t& tries);

 private:
  struct Pool;
  std::unique_ptr<Pool> pool_;
};

// Adds stages to `cascade` (empty, or the stages of an interrupted run) until it has
// params.stages, calling on_stage with the cascade after every finished stage (for
// saving and progress). Stops early, with fewer stages, when the negatives run out:
// the cascade then rejects (nearly) every window of the negative images.
// Deterministic: the same inputs and seed give the same cascade, resumed or not.
HaarCascade train_cascade(HaarCascade cascade, const std::vector<Image<Gray8>>& positives, NegativeMiner& negatives,
                          const CascadeTrainParams& params,
                          const std::function<void(const HaarCascade&, const StageReport&)>& on_stage);

// The cascade in OpenCV's current XML format (`opencv-cascade-classifier`), which
// parse_haar_cascade reads back into an equal cascade and cv::CascadeClassifier
// loads. Stage thresholds are written so that the reader's float(value) - 1e-5
// gives back the stored threshold. Only features that nodes use are written.
std::string cascade_to_xml(const HaarCascade& cascade, const CascadeTrainParams& params);

}  // namespace keystone
