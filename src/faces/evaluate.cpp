#include <algorithm>
#include <cmath>

#include "keystone/face_evaluate.hpp"
#include "keystone/io.hpp"
#include "keystone/timing.hpp"

namespace keystone {

namespace {

double area(const Rect& r) { return static_cast<double>(r.width) * r.height; }

// Greedy one-to-one matching of detections to boxes, highest IoU first; returns
// per detection whether it was matched.
std::vector<bool> match_greedily(const std::vector<Rect>& detections, const std::vector<Rect>& boxes) {
  struct Candidate {
    double iou;
    std::size_t detection, box;
  };
  std::vector<Candidate> candidates;
  for (std::size_t d = 0; d < detections.size(); ++d) {
    for (std::size_t b = 0; b < boxes.size(); ++b) {
      if (detection_matches(detections[d], boxes[b]))
        candidates.push_back({intersection_over_union(detections[d], boxes[b]), d, b});
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.iou > b.iou; });
  std::vector<bool> detection_used(detections.size(), false), box_used(boxes.size(), false);
  for (const Candidate& c : candidates) {
    if (detection_used[c.detection] || box_used[c.box]) continue;
    detection_used[c.detection] = true;
    box_used[c.box] = true;
  }
  return detection_used;
}

}  // namespace

double intersection_over_union(const Rect& a, const Rect& b) {
  const int x0 = std::max(a.x, b.x), y0 = std::max(a.y, b.y);
  const int x1 = std::min(a.x + a.width, b.x + b.width), y1 = std::min(a.y + a.height, b.y + b.height);
  if (x1 <= x0 || y1 <= y0) return 0;
  const double inter = static_cast<double>(x1 - x0) * (y1 - y0);
  return inter / (area(a) + area(b) - inter);
}

bool detection_matches(const Rect& d, const Rect& g) {
  if (intersection_over_union(d, g) >= kMatchMinIou) return true;
  // Centre inside, compared in doubled coordinates to stay in integers.
  const int cx2 = 2 * g.x + g.width, cy2 = 2 * g.y + g.height;
  const bool centre_inside = cx2 >= 2 * d.x && cx2 <= 2 * (d.x + d.width) && cy2 >= 2 * d.y && cy2 <= 2 * (d.y + d.height);
  const double side_ratio = std::sqrt(area(d) / area(g));
  return centre_inside && side_ratio <= kMatchMaxSizeRatio && side_ratio >= 1 / kMatchMaxSizeRatio;
}

ImageScore score_detections(const std::vector<Rect>& detections, const std::vector<Rect>& faces,
                            const std::vector<Rect>& ignored) {
  ImageScore s;
  s.faces = static_cast<int>(faces.size());
  s.detections = static_cast<int>(detections.size());
  const std::vector<bool> matched = match_greedily(detections, faces);
  std::vector<Rect> unmatched;
  for (std::size_t d = 0; d < detections.size(); ++d) {
    if (matched[d]) {
      ++s.true_positives;
    } else {
      unmatched.push_back(detections[d]);
    }
  }
  const std::vector<bool> on_ignored = match_greedily(unmatched, ignored);
  s.false_positives = static_cast<int>(std::count(on_ignored.begin(), on_ignored.end(), false));
  return s;
}

double FaceEvaluation::recall() const {
  return total.faces > 0 ? static_cast<double>(total.true_positives) / total.faces : 0.0;
}
double FaceEvaluation::precision() const {
  const int counted = total.true_positives + total.false_positives;
  return counted > 0 ? static_cast<double>(total.true_positives) / counted : 1.0;
}
double FaceEvaluation::false_positives_per_image() const {
  const int n = annotated_images + negative_images;
  return n > 0 ? static_cast<double>(total.false_positives) / n : 0.0;
}

FaceEvaluation evaluate_faces(FaceDetector& detector, const FaceDetectParams& params,
                              const std::vector<AnnotatedImage>& annotated,
                              const std::vector<std::filesystem::path>& negatives) {
  FaceEvaluation out;
  const auto run = [&](const std::filesystem::path& path, bool negative, const std::vector<Rect>& faces,
                       const std::vector<Rect>& ignored) {
    const Image<Gray8> gray = read_gray8(path);
    Stopwatch watch;
    std::vector<Rect> detections = detector.detect(gray, params);
    out.detect_ms += watch.lap_ms();
    const ImageScore s = score_detections(detections, faces, ignored);
    out.total.faces += s.faces;
    out.total.detections += s.detections;
    out.total.true_positives += s.true_positives;
    out.total.false_positives += s.false_positives;
    out.images.push_back({path, negative, s, std::move(detections)});
  };
  for (const AnnotatedImage& image : annotated) run(image.path, false, image.boxes, image.ignored);
  for (const std::filesystem::path& path : negatives) run(path, true, {}, {});
  out.annotated_images = static_cast<int>(annotated.size());
  out.negative_images = static_cast<int>(negatives.size());
  return out;
}

}  // namespace keystone
