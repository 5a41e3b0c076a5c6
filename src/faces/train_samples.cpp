// Training windows: positives cut from annotated boxes (with augmentation) and
// negatives mined from images without faces.
#include <algorithm>
#include <cmath>
#include <random>

#include "faces/resize.hpp"
#include "faces/train_window.hpp"
#include "keystone/cascade_train.hpp"
#include "keystone/error.hpp"
#include "keystone/io.hpp"

namespace keystone {

namespace {

// Resizes a region of the image to the window with the detector's own bilinear
// arithmetic, so positives look like the windows the detector will scan.
Image<Gray8> cut_window(ImageView<const Gray8> image, Rect region, int width, int height, bool mirror,
                        faces::ResizeScratch& scratch) {
  Image<Gray8> window(width, height);
  faces::resize_linear_exact(image.sub(region), window.view(), scratch);
  if (mirror) {
    for (int y = 0; y < height; ++y) std::reverse(window.row(y), window.row(y) + width);
  }
  return window;
}

}  // namespace

std::vector<Image<Gray8>> positive_windows(const std::vector<AnnotatedImage>& annotated,
                                           const CascadeTrainParams& params) {
  params.validate();
  std::mt19937_64 rng(params.seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  faces::ResizeScratch scratch;
  std::vector<Image<Gray8>> out;
  for (const AnnotatedImage& entry : annotated) {
    if (entry.boxes.empty()) continue;
    const Image<Gray8> image = read_gray8(entry.path);
    for (const Rect& box : entry.boxes) {
      for (int k = 0; k < params.samples_per_box; ++k) {
        // Sample 0 is the box as drawn, 1 its mirror image, the rest jittered copies.
        const bool jitter = k >= 2;
        const double side = std::sqrt(static_cast<double>(box.width) * box.height);
        const double shift_x = jitter ? unit(rng) * params.max_shift * side : 0;
        const double shift_y = jitter ? unit(rng) * params.max_shift * side : 0;
        const double scale = jitter ? std::pow(1 + params.max_scale, unit(rng)) : 1;
        const double cx = box.x + box.width / 2.0 + shift_x, cy = box.y + box.height / 2.0 + shift_y;
        const double w = box.width * scale, h = box.height * scale;
        const Rect region{static_cast<int>(std::lround(cx - w / 2)), static_cast<int>(std::lround(cy - h / 2)),
                          std::max(1, static_cast<int>(std::lround(w))), std::max(1, static_cast<int>(std::lround(h)))};
        if (region.x < 0 || region.y < 0 || region.x + region.width > image.width() ||
            region.y + region.height > image.height())
          continue;
        out.push_back(cut_window(image, region, params.window_width, params.window_height, k % 2 == 1, scratch));
      }
    }
  }
  return out;
}

struct NegativeMiner::Pool {
  std::vector<Image<Gray8>> images;
};

NegativeMiner::NegativeMiner(std::vector<std::filesystem::path> images) : pool_(std::make_unique<Pool>()) {
  for (const auto& path : images) pool_->images.push_back(read_gray8(path));
}
NegativeMiner::NegativeMiner(std::vector<Image<Gray8>> images) : pool_(std::make_unique<Pool>()) {
  pool_->images = std::move(images);
}
NegativeMiner::~NegativeMiner() = default;
NegativeMiner::NegativeMiner(NegativeMiner&&) noexcept = default;
NegativeMiner& NegativeMiner::operator=(NegativeMiner&&) noexcept = default;

std::vector<Image<Gray8>> NegativeMiner::mine(const HaarCascade& cascade, int window_width, int window_height,
                                              int count, std::uint64_t seed, std::int64_t max_tries,
                                              std::int64_t& tries) {
  std::vector<const Image<Gray8>*> usable;
  for (const Image<Gray8>& image : pool_->images) {
    if (image.width() >= window_width && image.height() >= window_height) usable.push_back(&image);
  }
  require(!usable.empty(), "no negative image is at least " + std::to_string(window_width) + "x" +
                               std::to_string(window_height) + " pixels");
  const bool with_tilted = cascade.has_tilted_features();
  const faces::WindowCascade evaluator(cascade);
  std::mt19937_64 rng(seed);
  faces::ResizeScratch scratch;
  Image<Gray8> resized, window(window_width, window_height);
  std::vector<Image<Gray8>> out;
  // Windows tried per visit of an image at one scale: enough to pay for the resize,
  // few enough that every image and scale contributes.
  constexpr std::int64_t kTriesPerVisit = 200;
  tries = 0;
  while (static_cast<int>(out.size()) < count && tries < max_tries) {
    const Image<Gray8>& image = *usable[std::uniform_int_distribution<std::size_t>(0, usable.size() - 1)(rng)];
    // Scales log-uniform between 1 and the largest at which the window still fits,
    // as the detector's geometric series of scales is.
    const double largest = std::min(static_cast<double>(image.width()) / window_width,
                                    static_cast<double>(image.height()) / window_height);
    const double scale = std::exp(std::uniform_real_distribution<double>(0, std::log(largest))(rng));
    const int w = std::max(window_width, static_cast<int>(std::lround(image.width() / scale)));
    const int h = std::max(window_height, static_cast<int>(std::lround(image.height() / scale)));
    resized = Image<Gray8>(w, h);
    faces::resize_linear_exact(image, resized.view(), scratch);
    std::uniform_int_distribution<int> pick_x(0, w - window_width), pick_y(0, h - window_height);
    for (std::int64_t k = 0; k < kTriesPerVisit && static_cast<int>(out.size()) < count && tries < max_tries; ++k) {
      ++tries;
      const int x = pick_x(rng), y = pick_y(rng);
      for (int row = 0; row < window_height; ++row) {
        const Gray8* src = resized.row(y + row) + x;
        std::copy(src, src + window_width, window.row(row));
      }
      const faces::WindowTables tables = faces::window_tables(window, with_tilted);
      if (tables.usable && evaluator.accepts(tables)) out.push_back(window);
    }
  }
  return out;
}

}  // namespace keystone
