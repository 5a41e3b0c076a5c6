// The face-distance evaluation on rendered pairs: every face at every depth.
#include <algorithm>
#include <cmath>
#include <limits>

#include "keystone/face_scene.hpp"
#include "keystone/statistics.hpp"

namespace keystone {

namespace {

bool contains_centre(Rect outer, Rect inner) {
  const double x = inner.x + inner.width / 2.0, y = inner.y + inner.height / 2.0;
  return x >= outer.x && y >= outer.y && x < outer.x + outer.width && y < outer.y + outer.height;
}

// The detection of the rendered face: its centre inside the true box, the closest
// such centre when several are.
const FaceDistance* detection_of(const std::vector<FaceDistance>& found, Rect truth) {
  const FaceDistance* best = nullptr;
  double best_offset = std::numeric_limits<double>::infinity();
  for (const FaceDistance& f : found) {
    if (!contains_centre(truth, f.box)) continue;
    const double offset = std::hypot(f.box.x + f.box.width / 2.0 - (truth.x + truth.width / 2.0),
                                     f.box.y + f.box.height / 2.0 - (truth.y + truth.height / 2.0));
    if (offset < best_offset) {
      best = &f;
      best_offset = offset;
    }
  }
  return best;
}

}  // namespace

FaceDistanceEvaluation evaluate_face_distance(FaceDetector& detector, const std::vector<FaceCrop>& faces,
                                              const std::vector<double>& depths, const FaceSceneParams& scene,
                                              const FaceDistanceParams& params) {
  FaceDistanceEvaluation evaluation;
  std::vector<double> all_errors;
  for (const double depth : depths) {
    DepthSummary summary;
    summary.depth_m = depth;
    std::vector<double> errors;
    for (std::size_t i = 0; i < faces.size(); ++i) {
      FaceSceneParams placed = scene;
      // Left of centre, centred, right of centre in turn, and above or below: a
      // tenth of the depth keeps the face in both views at 0.5 m with f = 700 px.
      placed.offset_x_m = 0.1 * depth * (static_cast<int>(i % 3) - 1);
      placed.offset_y_m = 0.05 * depth * (i % 2 == 0 ? -1 : 1);
      placed.seed = scene.seed + static_cast<std::uint32_t>(i);
      const FaceStereoPair pair = render_face_pair(faces[i], depth, placed);
      const std::vector<FaceDistance> found = face_distances(detector, pair.left, pair.right, pair.calibration, params);

      FaceDistanceTrial trial;
      trial.source = faces[i].source;
      trial.depth_m = depth;
      const FaceDistance* face = detection_of(found, pair.face_box);
      trial.detected = face != nullptr;
      trial.measured = trial.detected && face->match.found;
      ++summary.rendered;
      summary.detected += trial.detected ? 1 : 0;
      if (trial.measured) {
        trial.distance_m = face->distance_m;
        trial.relative_error = std::abs(face->distance_m - depth) / depth;
        trial.confidence = face->match.confidence;
        errors.push_back(trial.relative_error);
        ++summary.measured;
        summary.max_relative_error = std::max(summary.max_relative_error, trial.relative_error);
      }
      evaluation.trials.push_back(trial);
    }
    summary.median_relative_error = median(errors);
    all_errors.insert(all_errors.end(), errors.begin(), errors.end());
    evaluation.rendered += summary.rendered;
    evaluation.detected += summary.detected;
    evaluation.measured += summary.measured;
    evaluation.depths.push_back(summary);
  }
  evaluation.median_relative_error = median(all_errors);
  return evaluation;
}

}  // namespace keystone
