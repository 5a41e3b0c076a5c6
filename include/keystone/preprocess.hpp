// Stages 1-3 of the region pipeline: colour correction, blur, edge detection.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "keystone/image.hpp"

namespace keystone {

// ---- Stage 1: colour correction -------------------------------------------------
//
// Cheap webcams differ in gain and white balance, so a region's colour in the right
// image is not its colour in the left. Per channel we fit left = gain * right + offset.
// The two views see almost the same scene, so their intensity distributions agree
// even though their pixels do not correspond; the fit is a least-squares line through
// matching quantiles of the two histograms, which ignores the disparity entirely and
// is robust to occlusions. Quantiles at a clipped level (0 or 255 in either image)
// are left out, since saturation hides the true response.
//
// The map applied is either that line or, by default, the histograms matched level
// by level (histogram specification: each right level goes to the left level at the
// same quantile), which also follows a response that is not a line (gamma, the knee
// before saturation): on MotorcycleE, whose right view is exposed differently, it
// leaves 5.7 levels of colour difference at the true correspondences instead of 9.0
// (docs/regions.md). A channel whose views already agree is left alone either way.
struct ColorCorrectionParams {
  enum class Model { gain_offset, histogram };
  Model model = Model::histogram;
  // Quantiles used for the fit, evenly spaced in [low_quantile, high_quantile].
  int quantile_count = 19;
  double low_quantile = 0.05;
  double high_quantile = 0.95;
  // Gains outside [1/max_gain, max_gain] mean the two images do not show the same
  // scene; the fit is clamped to this range.
  double max_gain = 4.0;
  // Fraction of the width left out at the left camera's left edge and the right
  // camera's right edge, which the other camera does not see (about the largest
  // disparity over the width).
  double margin_fraction = 0.1;
  // A channel whose quantiles differ by at most this many levels on average is left
  // alone: below that, differences in what the two views see (a bright object
  // half occluded, say) bias the fit more than the cameras differ. Measured on the
  // Middlebury pairs (docs/regions.md), 8 levels leaves every well-matched pair
  // untouched and still corrects MotorcycleE's exposure change.
  double min_level_difference = 8.0;

  void validate() const;
};

struct ChannelMap {
  double gain = 1.0;
  double offset = 0.0;
  friend bool operator==(const ChannelMap&, const ChannelMap&) = default;
};

// The map taking right-camera colours to left-camera colours, channels r, g, b: the
// fitted gain and offset, and with the histogram model the left level each right
// level goes to, which is then what apply_color_correction() uses.
struct ColorCorrection {
  std::array<ChannelMap, 3> channels{};
  using LevelMap = std::array<std::uint8_t, 256>;
  std::optional<std::array<LevelMap, 3>> levels;
};

ColorCorrection estimate_color_correction(ImageView<const Rgb8> left, ImageView<const Rgb8> right,
                                          const ColorCorrectionParams& params = {});
Image<Rgb8> apply_color_correction(ImageView<const Rgb8> image, const ColorCorrection& correction);

// ---- For stage 4's extra segmentations: lighting normalisation -----------------
//
// A global colour map cannot undo a change of light source: a lamp moved or
// switched on shades the scene differently across the image (Middlebury's PianoL).
// Dividing every pixel by the mean brightness around it removes such smooth
// shading and keeps what the surfaces reflect (a retinex-like normalisation):
// out = v * 128 / (local mean luma + offset), per channel, so hues stay as they
// were unless a channel clips at 255. The pipeline normalises the blurred views.
// Region growing on both views normalised gives segmentations that agree across
// lighting where the plain ones do not; they compete with the others by match
// quality (RegionGrowingParams::normalized_thresholds).
struct LightingParams {
  // Half-width of the box the local mean is taken over, 1..64 pixels: larger than
  // the regions worth matching, smaller than the shading's changes (docs/regions.md
  // measures 15 and 40 against this default).
  int radius = 25;
  // Added to the local mean, gray levels, in (0, 255]: dark surroundings would
  // otherwise amplify their noise without bound.
  double offset = 4;

  void validate() const;
};

Image<Rgb8> normalize_lighting(ImageView<const Rgb8> image, const LightingParams& params = {});

// ---- Stage 2: blur --------------------------------------------------------------
//
// Repeated separable box filters: running column sums down the image; across each
// row the taps summed up to radius 5, running sums beyond, so the cost stops
// growing with the radius there. p passes of radius r approximate a Gaussian of
// sigma = sqrt(p r (r + 1) / 3).
// Borders replicate the edge pixel.
struct BlurParams {
  int radius = 1;  // box half-width in pixels; 0 disables the stage
  int passes = 2;  // 1 = box, 2 = triangle, 3 ~ Gaussian

  void validate() const;
};

Image<Rgb8> box_blur(ImageView<const Rgb8> image, const BlurParams& params = {});
Image<Gray8> box_blur(ImageView<const Gray8> image, const BlurParams& params = {});

// ---- Stage 3: edges ---------------------------------------------------------------
//
// Sobel gradient per colour channel; a pixel's strength is the largest channel
// magnitude (|gx| + |gy|, so an ideal step of height h gives 4h). Pixels at or above
// the threshold are barriers that region growing does not cross. Non-maximum
// suppression thins the barriers to one pixel across the gradient, which lets
// regions reach closer to their true boundary.
struct EdgeParams {
  int threshold = 96;       // on the |gx| + |gy| scale: a clean step of 24 levels
  bool non_maximum_suppression = false;

  void validate() const;
};

struct EdgeMap {
  Image<std::uint16_t> strength;  // |gx| + |gy|, the largest over channels
  Image<Gray8> barrier;           // 255 where region growing must stop, else 0
};

EdgeMap detect_edges(ImageView<const Rgb8> image, const EdgeParams& params = {});

}  // namespace keystone
