// A tiny detection problem for the trainer's tests: bright squares on noise.
// Positives are 12 x 12 windows centred on a square of side 5 to 7; negatives are
// images of noise and smooth gradients. A few stages learn it in a second.
#pragma once

#include <random>
#include <vector>

#include "keystone/cascade_train.hpp"
#include "keystone/image.hpp"

namespace keystone::test_problem {

inline constexpr int kWindow = 12;

inline void add_noise(Image<Gray8>& image, std::mt19937& rng, int low, int high) {
  std::uniform_int_distribution<int> level(low, high);
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) image(x, y) = static_cast<Gray8>(level(rng));
  }
}

inline void draw_square(Image<Gray8>& image, int x0, int y0, int side, std::mt19937& rng) {
  std::uniform_int_distribution<int> level(190, 240);
  for (int y = y0; y < y0 + side; ++y) {
    for (int x = x0; x < x0 + side; ++x) image(x, y) = static_cast<Gray8>(level(rng));
  }
}

inline std::vector<Image<Gray8>> positives(int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<Image<Gray8>> out;
  for (int i = 0; i < count; ++i) {
    Image<Gray8> w(kWindow, kWindow);
    add_noise(w, rng, 0, 100);
    const int side = 5 + i % 3, offset = (kWindow - side) / 2 + static_cast<int>(rng() % 3) - 1;
    draw_square(w, offset, (kWindow - side) / 2 + static_cast<int>(rng() % 3) - 1, side, rng);
    out.push_back(std::move(w));
  }
  return out;
}

inline std::vector<Image<Gray8>> negative_images(int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<Image<Gray8>> out;
  for (int i = 0; i < count; ++i) {
    Image<Gray8> image(96, 96);
    add_noise(image, rng, 0, 100 + 30 * (i % 4));
    if (i % 2 == 1) {  // a gradient under the noise
      for (int y = 0; y < image.height(); ++y) {
        for (int x = 0; x < image.width(); ++x) image(x, y) = static_cast<Gray8>(std::min(255, image(x, y) + x));
      }
    }
    out.push_back(std::move(image));
  }
  return out;
}

// A noise image with squares of side 6 at (20, 20) and of side 12 at (60, 50): the
// first fits the window at scale 1, the second at scale 2.
inline Image<Gray8> scene(unsigned seed) {
  std::mt19937 rng(seed);
  Image<Gray8> image(110, 90);
  add_noise(image, rng, 0, 100);
  draw_square(image, 20, 20, 6, rng);
  draw_square(image, 60, 50, 12, rng);
  return image;
}

inline CascadeTrainParams params(HaarFeatureSet set) {
  CascadeTrainParams p;
  p.window_width = p.window_height = kWindow;
  p.feature_set = set;
  p.stages = 3;
  p.negatives_per_stage = 200;
  p.features_per_stage = 0;
  p.threads = 1;
  return p;
}

inline HaarCascade train(const CascadeTrainParams& p, int stages, HaarCascade start = {}) {
  NegativeMiner miner(negative_images(8, 7));
  CascadeTrainParams q = p;
  q.stages = stages;
  return train_cascade(std::move(start), positives(200, 3), miner, q, [](const HaarCascade&, const StageReport&) {});
}

}  // namespace keystone::test_problem
