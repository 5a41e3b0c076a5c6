// Stages 4-6 of the Keystone region pipeline (McKinnon & Baltes, Keystone
// Scavengers 2006): region growing, convex-hull signatures, stereo matching of
// regions, and the whole six-stage pipeline behind one entry point.
//
// Coordinates: pixel centres sit at integer (x, y), x to the right, y down. A
// pixel covers the unit square around its centre, so a region's hull is built on
// pixel corners and a one-pixel region has a hull of area 1.
//
// Thread safety: every function here keeps no state between calls; any number of
// threads may run region_stereo (or its stages) at once.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "keystone/geometry.hpp"
#include "keystone/image.hpp"
#include "keystone/preprocess.hpp"

namespace keystone {

inline constexpr int kSignatureSize = 72;   // one value every 360 / 72 = 5 degrees
using Signature = std::array<float, kSignatureSize>;

// ---- Stage 4: region extraction -------------------------------------------------

// The horizontal extent of a region in one row: pixels x0..x1 inclusive. A region
// need not be convex, but the outermost pixels of each row are all its hull needs.
struct RowExtent {
  int y = 0, x0 = 0, x1 = 0;
};

struct Region {
  int area = 0;                 // pixels
  Point2 centroid;              // mean of the pixel centres
  Rect bounds;                  // bounding box of the pixels
  std::array<double, 3> mean_color{};  // r, g, b
  std::vector<RowExtent> rows;  // one per row the region touches, top to bottom
  // Stage 5 fills these.
  std::vector<Point2> hull;     // convex hull, counter-clockwise on screen (y down)
  Signature signature{};        // centroid-to-hull distance every 5 degrees
};

// One complete segmentation of an image at one colour threshold. Every pixel
// belongs to at most one region of a segmentation; since the pipeline grows several
// segmentations, a pixel belongs to several regions, one per segmentation.
struct Segmentation {
  int color_threshold = 0;
  bool lighting_normalized = false;  // grown on the views' lighting normalisation
  Image<std::int32_t> labels;   // region index, or -1 for barriers and dropped regions
  std::vector<Region> regions;
};

struct RegionGrowingParams {
  // One segmentation per threshold: a pixel joins a region while none of its
  // channels differs from the region's running mean colour by more than this.
  std::vector<int> color_thresholds = {4, 7, 12};
  // More segmentations, one per threshold, grown on both views' lighting
  // normalisation (normalize_lighting()) within the same barriers: where the light
  // differs between the views they still agree. None by default (the paper's).
  std::vector<int> normalized_thresholds;
  // Regions smaller than this carry too little shape to match: dropped.
  int min_area = 30;
  // Regions covering more than this fraction of the image (walls, floor, sky)
  // have no stable shape between views: dropped.
  double max_area_fraction = 0.2;

  void validate() const;
};

// Stack-based region growing. Seeds are taken in scan order from every pixel that
// is neither a barrier nor already in a region; a region grows over 4-connected
// neighbours and never enters a barrier pixel.
Segmentation grow_segmentation(ImageView<const Rgb8> image, ImageView<const Gray8> barrier, int color_threshold,
                               const RegionGrowingParams& params = {});
std::vector<Segmentation> grow_segmentations(ImageView<const Rgb8> image, ImageView<const Gray8> barrier,
                                             const RegionGrowingParams& params = {});

// ---- Stage 5: region simplification ----------------------------------------------


// Graham's scan (Cormen et al., ch. 33): the convex hull of a point set,
// counter-clockwise on screen starting from the top-most (then left-most) point,
// without collinear points. Fewer than three distinct points come back as they are.
std::vector<Point2> graham_scan(std::vector<Point2> points);

// The distance from center to the hull's boundary along the rays at k * 5 degrees,
// k = 0..71, angles measured from +x towards +y. The hull must be oriented as
// graham_scan() returns it, and center must lie inside it.
Signature hull_signature(const std::vector<Point2>& hull, Point2 center);

// Fills hull and signature of every region.
void simplify_regions(Segmentation& segmentation);

// ---- Stage 6: stereo matching of regions -----------------------------------------

enum class RegionMatcher {
  signature,  // SSD of the 72 signature values, centroids superimposed (the paper)
  pixels,     // the baseline: pixel masks superimposed at the centroids, score = pixels that differ
};

// The paper matches every left region to its strongest right partner, with no
// threshold. A robot needs fewer, surer matches; each constraint below is off at
// its default and prunes candidates or matches when set.
struct MatchConstraints {
  // Allowed disparity (left centroid x - right centroid x), in pixels.
  double min_disparity = -std::numeric_limits<double>::infinity();
  double max_disparity = std::numeric_limits<double>::infinity();
  // Allowed |dy| between centroids: a band that tolerates cameras that shake.
  double max_abs_dy = std::numeric_limits<double>::infinity();
  // Mutual best: the right region's best left partner must be the same left region.
  bool left_right_check = false;
  // Lowe's ratio test: best score / second-best score must be at most this (1 = off).
  double max_score_ratio = 1.0;
  // Largest allowed distance between the regions' mean colours (max over channels);
  // meaningful because stage 1 has brought the right camera's colours to the left's.
  double max_color_distance = std::numeric_limits<double>::infinity();
  // Largest allowed area ratio (larger / smaller).
  double max_area_ratio = std::numeric_limits<double>::infinity();
  // Skip regions touching the image border: the other view cuts them differently.
  bool skip_border_regions = false;
  // Largest allowed shape difference of the best match: the rms difference of the
  // signatures in pixels (signature matcher), or the fraction of the two regions'
  // pixels that differ (pixel matcher). A pair that differs more is no match.
  double max_signature_rms = std::numeric_limits<double>::infinity();
  double max_pixel_difference = 1.0;
  // Vertical consistency: shaking cameras move all of the right image at once, so
  // the matches' median dy estimates the pair's current vertical misalignment; a
  // match whose dy deviates from it by more than this is dropped.
  double max_dy_deviation = std::numeric_limits<double>::infinity();

  void validate() const;
};

struct RegionMatch {
  int left = -1, right = -1;  // region indices in the two segmentations
  double score = 0;           // signature: SSD in px^2; pixels: differing pixels
  double similarity = 0;      // in (0, 1], higher is better; see match_regions()
  double disparity = 0;       // left centroid x - right centroid x
  double dy = 0;              // left centroid y - right centroid y
};

// Matches every left region to its best right region of the same segmentation.
// similarity = 1 / (1 + rms signature difference in px) for signatures, and
// 1 - differing / (left area + right area) for pixel masks.
struct RegionMatches {
  std::vector<RegionMatch> matches;
  double vertical_offset = 0;  // median dy of the matches, px (0 when there are none)
};
RegionMatches match_regions(const Segmentation& left, const Segmentation& right, RegionMatcher matcher,
                            const MatchConstraints& constraints = {});

// ---- The six stages together -------------------------------------------------------

struct RegionStereoParams {
  bool color_correction = true;
  ColorCorrectionParams color;
  LightingParams lighting;  // for growing.normalized_thresholds
  BlurParams blur;
  EdgeParams edges;
  RegionGrowingParams growing;
  RegionMatcher matcher = RegionMatcher::signature;
  MatchConstraints constraints;

  // The paper's rule: every region matched to its strongest partner, no threshold.
  static RegionStereoParams paper();
  // Constraints a robot on rectified (or nearly rectified) webcams wants: disparity
  // range 0..max_disparity, a vertical band of max_abs_dy, mutual best, ratio test,
  // similar colour and area, no border regions, signatures within 1 px rms, and dy
  // within 1 px of the pair's median dy. And segmentations that survive a change of
  // light: thresholds 4 and 7 on the views as they are, 7 on their lighting
  // normalisation (three segmentations, as the paper's rule grows).
  static RegionStereoParams robot(double max_disparity = 128, double max_abs_dy = 4);

  void validate() const;
};

struct RegionStereoTiming {
  double color = 0, blur = 0, edges = 0, regions = 0, hulls = 0, matching = 0, total = 0;  // ms
};

struct RegionStereoResult {
  int width = 0, height = 0;
  ColorCorrection correction;
  std::vector<Segmentation> left, right;           // one per colour threshold
  std::vector<RegionMatches> matches;              // per segmentation
  std::vector<double> segmentation_scores;         // sum of match similarities
  int best_segmentation = 0;                       // the one whose matches score best
  RegionStereoTiming timing;

  const std::vector<RegionMatch>& best_matches() const {
    return matches[static_cast<std::size_t>(best_segmentation)].matches;
  }
  double vertical_offset() const { return matches[static_cast<std::size_t>(best_segmentation)].vertical_offset; }
};

// Smaller images hold no region worth matching: refused as bad input.
inline constexpr int kMinImageSide = 8;

// The whole pipeline on one stereo pair of equal size, at least kMinImageSide on
// each side.
RegionStereoResult region_stereo(ImageView<const Rgb8> left, ImageView<const Rgb8> right,
                                 const RegionStereoParams& params = RegionStereoParams::paper());

// The sparse disparity map of the best segmentation: each matched left region's
// pixels carry its disparity, +infinity elsewhere.
Image<GrayF> sparse_disparity(const RegionStereoResult& result);

// Pictures like the paper's Figure 2, for the best segmentation.
struct RegionOverlays {
  Image<Rgb8> segments;  // left and right side by side, each region in its own colour
  Image<Rgb8> hulls;     // hulls and signature lines over the images
  Image<Rgb8> matches;   // matched regions in the same colour, centroids joined
};
RegionOverlays draw_region_overlays(const RegionStereoResult& result, ImageView<const Rgb8> left,
                                    ImageView<const Rgb8> right);

}  // namespace keystone
