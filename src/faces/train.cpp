// Boosted cascade training. Per stage the feature values of every training window
// are computed once and sorted once per feature; each boosting round then finds the
// best stump of every feature in one pass over its sorted windows, accumulating the
// current weights.
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <thread>

#include "core/float_bounds.hpp"
#include "faces/train_window.hpp"
#include "keystone/cascade_train.hpp"
#include "keystone/error.hpp"
#include "keystone/timing.hpp"

namespace keystone {

namespace {

using faces::FlatFeature;
using faces::WindowTables;

// The reader's stage threshold adjustment (cascade_xml.cpp, OpenCV's THRESHOLD_EPS).
constexpr float kStageThresholdEps = 1e-5f;
// Sorted entries hold a window index in 15 bits and, in the top bit, whether the
// next entry has the same value (no threshold can separate them).
constexpr std::uint16_t kTiesNext = 0x8000;
constexpr int kMaxWindows = 0x7fff;
// Features whose values are computed together, so that each window's tables are
// read from cache once per block rather than once per feature.
constexpr int kFeatureBlock = 256;
// Fewer negatives than this stop the training: the cascade already rejects
// (nearly) every window of the negative images.
constexpr int kMinNegatives = 10;
// Windows tried per negative wanted before mining gives up.
constexpr std::int64_t kTriesPerNegative = 1000;

// Runs fn(begin, end) over [0, n) split into contiguous parts, one per thread.
template <typename Fn>
void parallel_for(int n, int threads, Fn&& fn) {
  const int parts = std::max(1, std::min(threads, n));
  if (parts == 1) {
    fn(0, n);
    return;
  }
  std::vector<std::thread> workers;
  for (int p = 1; p < parts; ++p) workers.emplace_back([&, p] { fn(n * p / parts, n * (p + 1) / parts); });
  fn(0, n / parts);
  for (std::thread& t : workers) t.join();
}

// A float as an unsigned key that sorts like the float; -0 is made +0 first, since
// the two compare equal and so cannot be split by a threshold.
std::uint32_t sort_key(float v) {
  const auto bits = std::bit_cast<std::uint32_t>(v + 0.0f);
  return (bits & 0x80000000u) != 0 ? ~bits : bits | 0x80000000u;
}

// The largest float threshold s <= limit that the XML round trip keeps exactly (the
// reader takes float(file value) - 1e-5f): windows with a stage sum >= limit pass.
float stage_threshold_at_most(double limit) {
  const float s = largest_float_not_above(limit);
  float file_value = s + kStageThresholdEps;
  while (file_value - kStageThresholdEps > s) file_value = std::nextafter(file_value, -INFINITY);
  return file_value - kStageThresholdEps;
}

struct Stump {
  int feature = -1;  // in the stage's feature subset
  float threshold = 0;
  float below = 0, above = 0;  // leaf values
};

// The training windows of one stage and the boosting over them.
class StageTrainer {
 public:
  StageTrainer(const std::vector<const WindowTables*>& windows, int positives, std::vector<FlatFeature> features,
               const CascadeTrainParams& params)
      : windows_(windows), positives_(positives), features_(std::move(features)), params_(params) {
    const std::size_t n = windows_.size();
    weight_.resize(n);
    label_.resize(n);
    sum_.assign(n, 0.0);
    // Each class starts with half of the weight.
    for (std::size_t i = 0; i < n; ++i) {
      const bool positive = static_cast<int>(i) < positives_;
      label_[i] = positive ? 1.0 : -1.0;
      weight_[i] = 0.5 / (positive ? positives_ : static_cast<int>(n) - positives_);
    }
    sort_features();
  }

  // Adds the best stump of this round and reweights the windows.
  Stump add_weak_classifier() {
    const std::size_t n = windows_.size();
    std::vector<double> weighted_label(n);
    for (std::size_t i = 0; i < n; ++i) weighted_label[i] = weight_[i] * label_[i];
    const int feature_count = static_cast<int>(features_.size());
    std::vector<double> score(static_cast<std::size_t>(feature_count));
    std::vector<int> split(static_cast<std::size_t>(feature_count));
    parallel_for(feature_count, params_.threads, [&](int begin, int end) {
      for (int f = begin; f < end; ++f) best_split(f, weighted_label, score[static_cast<std::size_t>(f)],
                                                  split[static_cast<std::size_t>(f)]);
    });
    const auto best = static_cast<int>(std::max_element(score.begin(), score.end()) - score.begin());
    Stump stump = make_stump(best, split[static_cast<std::size_t>(best)]);
    // Reweight with the stump's actual decisions (the detector's comparison).
    double total = 0;
    const FlatFeature& feature = features_[static_cast<std::size_t>(best)];
    for (std::size_t i = 0; i < n; ++i) {
      const float leaf = faces::feature_value(feature, *windows_[i]) < stump.threshold ? stump.below : stump.above;
      sum_[i] += leaf;
      weight_[i] *= std::exp(-label_[i] * leaf);
      total += weight_[i];
    }
    for (double& w : weight_) w /= total;
    return stump;
  }

  // The threshold keeping min_hit_rate of the positives, with the resulting hit and
  // false-alarm rates.
  void stage_threshold(float& threshold, double& hit_rate, double& false_alarm) const {
    std::vector<double> positive_sums(sum_.begin(), sum_.begin() + positives_);
    std::sort(positive_sums.begin(), positive_sums.end());
    const auto dropped = static_cast<std::size_t>(std::floor((1 - params_.min_hit_rate) * positives_));
    threshold = stage_threshold_at_most(positive_sums[std::min(dropped, positive_sums.size() - 1)]);
    int hits = 0, alarms = 0;
    for (std::size_t i = 0; i < sum_.size(); ++i) {
      if (sum_[i] < threshold) continue;
      (static_cast<int>(i) < positives_ ? hits : alarms)++;
    }
    hit_rate = static_cast<double>(hits) / positives_;
    false_alarm = static_cast<double>(alarms) / (static_cast<int>(sum_.size()) - positives_);
  }

 private:
  void sort_features() {
    const std::size_t n = windows_.size();
    const int feature_count = static_cast<int>(features_.size());
    order_.resize(static_cast<std::size_t>(feature_count) * n);
    const int blocks = (feature_count + kFeatureBlock - 1) / kFeatureBlock;
    parallel_for(blocks, params_.threads, [&](int begin, int end) {
      std::vector<std::uint64_t> keys(static_cast<std::size_t>(kFeatureBlock) * n);
      for (int b = begin; b < end; ++b) {
        const int first = b * kFeatureBlock, count = std::min(kFeatureBlock, feature_count - first);
        for (std::size_t i = 0; i < n; ++i) {
          for (int k = 0; k < count; ++k) {
            const float v = faces::feature_value(features_[static_cast<std::size_t>(first + k)], *windows_[i]);
            keys[static_cast<std::size_t>(k) * n + i] = (std::uint64_t{sort_key(v)} << 32) | i;
          }
        }
        for (int k = 0; k < count; ++k) {
          const auto key = keys.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(k) * n);
          std::sort(key, key + static_cast<std::ptrdiff_t>(n));
          std::uint16_t* out = order_.data() + static_cast<std::size_t>(first + k) * n;
          for (std::size_t j = 0; j < n; ++j) {
            const bool ties_next = j + 1 < n && (key[static_cast<std::ptrdiff_t>(j)] >> 32) == (key[static_cast<std::ptrdiff_t>(j + 1)] >> 32);
            out[j] = static_cast<std::uint16_t>((key[static_cast<std::ptrdiff_t>(j)] & 0xffffffffu) | (ties_next ? kTiesNext : 0));
          }
        }
      }
    });
  }

  // The best split of feature f: score is higher for better (Gentle: the reduction
  // of the weighted squared error; Discrete: minus the weighted error), split the
  // number of sorted windows on the `below` side.
  void best_split(int f, const std::vector<double>& weighted_label, double& score, int& split) const {
    const std::size_t n = windows_.size();
    const std::uint16_t* order = order_.data() + static_cast<std::size_t>(f) * n;
    double total_weight = 0, total_label = 0;
    for (std::size_t i = 0; i < n; ++i) {
      total_weight += weight_[i];
      total_label += weighted_label[i];
    }
    score = -INFINITY;
    split = 0;
    double w_below = 0, l_below = 0;
    for (std::size_t j = 0; j + 1 < n; ++j) {
      const std::size_t i = order[j] & ~kTiesNext;
      w_below += weight_[i];
      l_below += weighted_label[i];
      if ((order[j] & kTiesNext) != 0) continue;
      const double w_above = total_weight - w_below, l_above = total_label - l_below;
      double s;
      if (params_.boost == BoostType::gentle) {
        if (w_below <= 0 || w_above <= 0) continue;
        s = l_below * l_below / w_below + l_above * l_above / w_above;
      } else {
        // Positive and negative weight below from total and signed sums.
        const double pos_below = (w_below + l_below) / 2, neg_below = (w_below - l_below) / 2;
        const double pos_above = (w_above + l_above) / 2, neg_above = (w_above - l_above) / 2;
        s = -std::min(neg_below + pos_above, pos_below + neg_above);
      }
      if (s > score) {
        score = s;
        split = static_cast<int>(j) + 1;
      }
    }
  }

  Stump make_stump(int f, int split) const {
    const std::size_t n = windows_.size();
    const std::uint16_t* order = order_.data() + static_cast<std::size_t>(f) * n;
    const FlatFeature& feature = features_[static_cast<std::size_t>(f)];
    Stump stump;
    stump.feature = f;
    if (split == 0) {
      // Every value tied: a constant stump (threshold below all values).
      stump.threshold = std::numeric_limits<float>::lowest();
    } else {
      const float a = faces::feature_value(feature, *windows_[order[split - 1] & ~kTiesNext]);
      const float b = faces::feature_value(feature, *windows_[order[split] & ~kTiesNext]);
      stump.threshold = static_cast<float>((static_cast<double>(a) + b) / 2);
      if (!(a < stump.threshold)) stump.threshold = b;
    }
    double w_below = 0, l_below = 0, w_above = 0, l_above = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double w = weight_[i], l = w * label_[i];
      if (faces::feature_value(feature, *windows_[i]) < stump.threshold) {
        w_below += w;
        l_below += l;
      } else {
        w_above += w;
        l_above += l;
      }
    }
    if (params_.boost == BoostType::gentle) {
      stump.below = static_cast<float>(w_below > 0 ? l_below / w_below : 0);
      stump.above = static_cast<float>(w_above > 0 ? l_above / w_above : 0);
    } else {
      // The side's majority class, weighted by alpha = log((1 - e) / e) / 2.
      const double pos_below = (w_below + l_below) / 2, neg_below = (w_below - l_below) / 2;
      const double pos_above = (w_above + l_above) / 2, neg_above = (w_above - l_above) / 2;
      const double total = w_below + w_above;
      const bool below_positive = neg_below + pos_above < pos_below + neg_above;
      const double error = std::clamp((below_positive ? neg_below + pos_above : pos_below + neg_above) / total, 1e-10, 1 - 1e-10);
      const auto alpha = static_cast<float>(0.5 * std::log((1 - error) / error));
      stump.below = below_positive ? alpha : -alpha;
      stump.above = -stump.below;
    }
    return stump;
  }

  const std::vector<const WindowTables*>& windows_;
  int positives_;
  std::vector<FlatFeature> features_;
  const CascadeTrainParams& params_;
  std::vector<double> weight_, label_, sum_;  // per window; sum_ = the stage's sum so far
  std::vector<std::uint16_t> order_;          // per feature, the windows sorted by value
};

// A feature subset for one stage, drawn without replacement, in set order.
std::vector<int> draw_features(int available, int wanted, std::mt19937_64& rng) {
  std::vector<int> all(static_cast<std::size_t>(available));
  std::iota(all.begin(), all.end(), 0);
  if (wanted <= 0 || wanted >= available) return all;
  for (int k = 0; k < wanted; ++k) {
    const int pick = std::uniform_int_distribution<int>(k, available - 1)(rng);
    std::swap(all[static_cast<std::size_t>(k)], all[static_cast<std::size_t>(pick)]);
  }
  all.resize(static_cast<std::size_t>(wanted));
  std::sort(all.begin(), all.end());
  return all;
}

// Every k-th of the items, so that at most `limit` remain.
template <typename T>
std::vector<T> thin_out(std::vector<T> items, std::size_t limit) {
  if (items.size() <= limit) return items;
  std::vector<T> kept;
  for (std::size_t k = 0; k < limit; ++k) kept.push_back(items[k * items.size() / limit]);
  return kept;
}

}  // namespace

void CascadeTrainParams::validate() const {
  require(window_width >= 8 && window_height >= 8 && window_width <= 64 && window_height <= 64,
          "window size must be 8 .. 64 pixels a side");
  require(stages >= 1 && stages <= 100, "stages must be 1 .. 100");
  require(min_hit_rate > 0 && min_hit_rate <= 1, "min hit rate must be in (0, 1]");
  require(max_false_alarm > 0 && max_false_alarm < 1, "max false alarm must be in (0, 1)");
  require(max_weak_per_stage >= 1 && max_weak_per_stage <= 10000, "weak classifiers per stage must be 1 .. 10000");
  require(negatives_per_stage >= kMinNegatives && negatives_per_stage <= kMaxWindows / 2,
          "negatives per stage must be " + std::to_string(kMinNegatives) + " .. " + std::to_string(kMaxWindows / 2));
  require(features_per_stage >= 0, "features per stage must be 0 (all) or more");
  require(samples_per_box >= 1 && samples_per_box <= 100, "samples per box must be 1 .. 100");
  require(max_shift >= 0 && max_shift <= 0.5 && max_scale >= 0 && max_scale <= 0.5,
          "augmentation shift and scale must be 0 .. 0.5");
  require(threads >= 1 && threads <= 256, "threads must be 1 .. 256");
}

HaarCascade train_cascade(HaarCascade cascade, const std::vector<Image<Gray8>>& positives, NegativeMiner& negatives,
                          const CascadeTrainParams& params,
                          const std::function<void(const HaarCascade&, const StageReport&)>& on_stage) {
  params.validate();
  const int W = params.window_width, H = params.window_height;
  if (cascade.stages.empty()) {
    cascade = HaarCascade{};
    cascade.window_width = W;
    cascade.window_height = H;
  }
  require(cascade.window_width == W && cascade.window_height == H,
          "the cascade to continue has a " + std::to_string(cascade.window_width) + "x" +
              std::to_string(cascade.window_height) + " window, not " + std::to_string(W) + "x" + std::to_string(H));
  const std::vector<HaarFeature> all_features = haar_features(W, H, params.feature_set);
  const bool with_tilted = params.feature_set == HaarFeatureSet::all;
  std::vector<WindowTables> positive_tables;
  for (const Image<Gray8>& p : positives) {
    require(p.width() == W && p.height() == H, "positive windows must be " + std::to_string(W) + "x" + std::to_string(H));
    WindowTables t = faces::window_tables(p, with_tilted);
    if (t.usable) positive_tables.push_back(std::move(t));  // the detector never evaluates the others
  }
  require(!positive_tables.empty(), "no positive window has enough contrast for the detector to evaluate it");

  for (int stage = static_cast<int>(cascade.stages.size()); stage < params.stages; ++stage) {
    Stopwatch watch;
    const faces::WindowCascade current(cascade);
    std::vector<const WindowTables*> windows;
    for (const WindowTables& t : positive_tables) {
      if (current.accepts(t)) windows.push_back(&t);
    }
    windows = thin_out(std::move(windows), static_cast<std::size_t>(kMaxWindows - params.negatives_per_stage));
    const int positive_count = static_cast<int>(windows.size());
    require(positive_count > 0, "no positive window passes the first " + std::to_string(stage) + " stages");

    std::int64_t tries = 0;
    const std::vector<Image<Gray8>> mined =
        negatives.mine(cascade, W, H, params.negatives_per_stage, params.seed + 7919u * static_cast<std::uint64_t>(stage),
                       kTriesPerNegative * params.negatives_per_stage, tries);
    if (static_cast<int>(mined.size()) < kMinNegatives) break;
    std::vector<WindowTables> negative_tables;
    for (const Image<Gray8>& n : mined) negative_tables.push_back(faces::window_tables(n, with_tilted));
    for (const WindowTables& t : negative_tables) windows.push_back(&t);

    std::mt19937_64 rng(params.seed ^ (0x9e3779b97f4a7c15ull * static_cast<std::uint64_t>(stage + 1)));
    const std::vector<int> subset =
        draw_features(static_cast<int>(all_features.size()), params.features_per_stage, rng);
    std::vector<FlatFeature> flat;
    for (int f : subset) flat.push_back(faces::flatten_feature(all_features[static_cast<std::size_t>(f)], W));
    StageTrainer trainer(windows, positive_count, std::move(flat), params);

    HaarStage result;
    result.first_tree = static_cast<int>(cascade.trees.size());
    StageReport report;
    report.stage = stage;
    report.positives = positive_count;
    report.negatives = static_cast<int>(mined.size());
    report.negative_acceptance = tries > 0 ? static_cast<double>(mined.size()) / static_cast<double>(tries) : 0;
    do {
      const Stump stump = trainer.add_weak_classifier();
      cascade.trees.push_back({static_cast<int>(cascade.nodes.size()), 1, static_cast<int>(cascade.leaves.size())});
      cascade.nodes.push_back({static_cast<int>(cascade.features.size()), stump.threshold, 0, -1});
      cascade.features.push_back(all_features[static_cast<std::size_t>(subset[static_cast<std::size_t>(stump.feature)])]);
      cascade.leaves.push_back(stump.below);
      cascade.leaves.push_back(stump.above);
      ++result.tree_count;
      trainer.stage_threshold(result.threshold, report.hit_rate, report.false_alarm);
    } while (report.false_alarm > params.max_false_alarm && result.tree_count < params.max_weak_per_stage);
    cascade.stages.push_back(result);
    // Continue from the cascade as a file gives it back, so that a resumed run and an
    // uninterrupted one see the same numbers.
    cascade = parse_haar_cascade(cascade_to_xml(cascade, params), "trained cascade");
    report.weak_classifiers = result.tree_count;
    report.seconds = watch.lap_ms() / 1000;
    on_stage(cascade, report);
  }
  return cascade;
}

}  // namespace keystone
