// Face distance: a ZNCC search for each detected face's central patch along its
// epipolar band in the right image, refined by a parabola.
#include <algorithm>
#include <cmath>
#include <limits>

#include "keystone/error.hpp"
#include "keystone/face_distance.hpp"
#include "keystone/integral.hpp"

namespace keystone {

void FaceDistanceParams::validate() const {
  detection.validate();
  require(patch_fraction > 0 && patch_fraction <= 1, "face distance: patch fraction must be in (0, 1]");
  require(max_disparity >= 0, "face distance: max disparity must be 0 (no limit) or positive");
  require(vertical_tolerance >= 0 && vertical_tolerance <= 64, "face distance: vertical tolerance must be 0 to 64 px");
  require(peak_exclusion >= 1 && peak_exclusion <= 64, "face distance: peak exclusion must be 1 to 64 px");
}

Rect face_patch(Rect box, double patch_fraction) {
  const auto side = [&](int full) {
    return std::min(full, std::max(3, static_cast<int>(std::lround(full * patch_fraction))));
  };
  const int w = side(box.width), h = side(box.height);
  return {box.x + (box.width - w) / 2, box.y + (box.height - h) / 2, w, h};
}

namespace {

// Below this standard deviation (gray levels) a patch carries no texture to match.
constexpr double kMinPatchDeviation = 1.0;

// The vertex of the parabola through (-1, before), (0, at), (1, after), within half
// a pixel of 0; 0 when the three do not bend down.
double parabola_offset(double before, double at, double after) {
  const double curvature = before - 2 * at + after;
  if (!(curvature < 0)) return 0;
  return std::clamp(0.5 * (before - after) / curvature, -0.5, 0.5);
}

}  // namespace

PatchMatch match_patch(ImageView<const Gray8> left, ImageView<const Gray8> right, Rect patch,
                       const FaceDistanceParams& params) {
  require(left.width() == right.width() && left.height() == right.height(),
          "face distance: the left and right images differ in size");
  require(patch.width > 0 && patch.height > 0 && patch.x >= 0 && patch.y >= 0 && patch.x + patch.width <= left.width() &&
              patch.y + patch.height <= left.height(),
          "face distance: the patch is not inside the left image");
  PatchMatch result;
  const int max_d = params.max_disparity > 0 ? std::min(params.max_disparity, patch.x) : patch.x;
  const int top_dy = std::max(-params.vertical_tolerance, -patch.y);
  const int bottom_dy = std::min(params.vertical_tolerance, right.height() - patch.y - patch.height);
  const double n = static_cast<double>(patch.width) * patch.height;

  const ImageView<const Gray8> tile = left.sub(patch);
  double sum_l = 0, sum_l2 = 0;
  for (int y = 0; y < tile.height(); ++y) {
    for (int x = 0; x < tile.width(); ++x) {
      sum_l += tile(x, y);
      sum_l2 += static_cast<double>(tile(x, y)) * tile(x, y);
    }
  }
  const double var_l = sum_l2 - sum_l * sum_l / n;  // n times the variance
  if (!(var_l > n * kMinPatchDeviation * kMinPatchDeviation)) return result;

  // The band of the right image every candidate window lies in, with its box sums.
  const Rect band{patch.x - max_d, patch.y + top_dy, patch.width + max_d, patch.height + bottom_dy - top_dy};
  const ImageView<const Gray8> band_view = right.sub(band);
  const IntegralSum sums = integral_sum(band_view);
  const IntegralSquaredSum squares = integral_squared_sum(band_view);

  const int rows = bottom_dy - top_dy + 1, disparities = max_d + 1;
  std::vector<double> scores(static_cast<std::size_t>(rows) * disparities, -1.0);
  const auto score_at = [&](int row, int d) -> double& { return scores[static_cast<std::size_t>(row) * disparities + d]; };
  for (int row = 0; row < rows; ++row) {
    for (int d = 0; d <= max_d; ++d) {
      // The window at disparity d starts max_d - d columns into the band.
      const Rect window{max_d - d, row, patch.width, patch.height};
      const double sum_r = sums.box(window);
      const double var_r = static_cast<double>(squares.box(window)) - sum_r * sum_r / n;
      if (!(var_r > 0)) continue;
      std::int64_t cross = 0;
      for (int y = 0; y < patch.height; ++y) {
        const Gray8* l = tile.row(y);
        const Gray8* r = band_view.row(row + y) + window.x;
        std::int32_t row_cross = 0;  // at most 255^2 * width: fits for any width below 33000
        for (int x = 0; x < patch.width; ++x) row_cross += static_cast<std::int32_t>(l[x]) * r[x];
        cross += row_cross;
      }
      score_at(row, d) = (static_cast<double>(cross) - sum_l * sum_r / n) / std::sqrt(var_l * var_r);
    }
  }

  // The best score per disparity over the rows: the profile whose peaks compete.
  std::vector<double> profile(static_cast<std::size_t>(disparities), -1.0);
  int best_d = 0, best_row = 0;
  for (int row = 0; row < rows; ++row) {
    for (int d = 0; d <= max_d; ++d) {
      profile[d] = std::max(profile[d], score_at(row, d));
      if (score_at(row, d) > score_at(best_row, best_d)) {
        best_row = row;
        best_d = d;
      }
    }
  }
  result.score = score_at(best_row, best_d);
  if (!(result.score > -1)) return result;

  // The main peak's lobe: at least peak_exclusion either side, and on as long as the
  // profile keeps falling, so that the slope of a wide peak is not taken for a rival.
  int lobe_left = best_d, lobe_right = best_d;
  while (lobe_left > 0 && (best_d - lobe_left < params.peak_exclusion || profile[lobe_left - 1] <= profile[lobe_left]))
    --lobe_left;
  while (lobe_right < max_d &&
         (lobe_right - best_d < params.peak_exclusion || profile[lobe_right + 1] <= profile[lobe_right]))
    ++lobe_right;
  for (int d = 0; d <= max_d; ++d) {
    if (d < lobe_left || d > lobe_right) result.second_score = std::max(result.second_score, profile[d]);
  }

  double offset = 0;
  if (best_d > 0 && best_d < max_d)
    offset = parabola_offset(score_at(best_row, best_d - 1), result.score, score_at(best_row, best_d + 1));
  result.disparity = best_d + offset;
  result.dy = top_dy + best_row;
  result.confidence = std::max(0.0, result.score - std::max(0.0, result.second_score));
  result.found = true;
  return result;
}

std::vector<FaceDistance> face_distances(FaceDetector& detector, ImageView<const Gray8> left,
                                         ImageView<const Gray8> right, const StereoCalibration& calibration,
                                         const FaceDistanceParams& params) {
  params.validate();
  calibration.validate("calibration");
  require(left.width() == right.width() && left.height() == right.height(),
          "face distance: the left and right images differ in size");
  std::vector<FaceDistance> faces;
  for (const Rect& box : detector.detect(left, params.detection)) {
    FaceDistance face;
    face.box = box;
    face.patch = face_patch(box, params.patch_fraction);
    face.match = match_patch(left, right, face.patch, params);
    face.distance_m = face.match.found ? calibration.disparity_to_depth(face.match.disparity)
                                       : std::numeric_limits<double>::infinity();
    faces.push_back(face);
  }
  return faces;
}

void ApproachParams::validate() const {
  require(desired_distance_m > 0, "approach: the desired distance must be positive");
  require(forward_gain >= 0 && turn_gain >= 0, "approach: gains must be non-negative");
  require(max_forward >= 0 && max_turn >= 0, "approach: command limits must be non-negative");
  require(min_confidence >= 0 && min_confidence <= 1, "approach: min_confidence must be in [0, 1]");
}

ApproachCommand approach(const std::vector<FaceDistance>& faces, const StereoCalibration& calibration,
                         const ApproachParams& params) {
  params.validate();
  ApproachCommand command;
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const FaceDistance& f = faces[i];
    if (!f.match.found || f.match.confidence < params.min_confidence || !std::isfinite(f.distance_m)) continue;
    if (command.target < 0 || f.distance_m < faces[static_cast<std::size_t>(command.target)].distance_m) {
      command.target = static_cast<int>(i);
    }
  }
  if (command.target < 0) return command;
  const FaceDistance& f = faces[static_cast<std::size_t>(command.target)];
  const double centre_x = f.box.x + 0.5 * (f.box.width - 1);
  command.distance_error_m = f.distance_m - params.desired_distance_m;
  command.bearing_rad = std::atan2(centre_x - calibration.cx, calibration.fx);
  command.forward = std::clamp(params.forward_gain * command.distance_error_m, -params.max_forward, params.max_forward);
  // A face to the right (positive bearing) needs a clockwise, negative turn.
  command.turn = std::clamp(-params.turn_gain * command.bearing_rad, -params.max_turn, params.max_turn);
  return command;
}

}  // namespace keystone
