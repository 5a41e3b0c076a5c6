// Scoring a face detector against annotated boxes.
//
// Matching rule. A detection D and a ground-truth box G may match when
//   IoU(D, G) >= 0.5, or
//   G's centre lies inside D and their sides (square roots of the areas) differ by
//   at most a factor of 2.
// The second clause exists because annotations and detectors frame faces
// differently: MIT+CMU boxes (and dlib's) are tight around eyes and mouth, while
// OpenCV's cascades return boxes about 1.3-1.5 times larger, so a perfectly placed
// OpenCV box often has IoU 0.4-0.5 with the annotation. Candidate pairs are taken
// greedily, highest IoU first (ties: detection order), each box matched at most once.
// An unmatched detection is a false positive unless it matches an `ignored` box
// under the same rule; every detection on a negative image is a false positive.
#pragma once

#include <filesystem>
#include <vector>

#include "keystone/annotations.hpp"
#include "keystone/faces.hpp"

namespace keystone {

inline constexpr double kMatchMinIou = 0.5;
inline constexpr double kMatchMaxSizeRatio = 2.0;

double intersection_over_union(const Rect& a, const Rect& b);
// Whether the rule above lets detection d match ground-truth box g.
bool detection_matches(const Rect& d, const Rect& g);

struct ImageScore {
  int faces = 0;            // ground-truth boxes (ignored ones not counted)
  int detections = 0;
  int true_positives = 0;   // detections matched to a face
  int false_positives = 0;  // detections matched to nothing
};

// Scores one image's detections against its ground truth.
ImageScore score_detections(const std::vector<Rect>& detections, const std::vector<Rect>& faces,
                            const std::vector<Rect>& ignored = {});

struct FaceEvaluation {
  struct Entry {
    std::filesystem::path path;
    bool negative = false;  // from the negatives folder
    ImageScore score;
    std::vector<Rect> detections;
  };
  std::vector<Entry> images;
  ImageScore total;
  int annotated_images = 0, negative_images = 0;
  double detect_ms = 0;  // detector time over all images, without reading them

  double recall() const;                     // true positives / faces
  double precision() const;                  // true positives / detections (1 with none)
  double false_positives_per_image() const;  // over annotated and negative images
};

// Runs the detector on every annotated image and every negative image and scores it.
FaceEvaluation evaluate_faces(FaceDetector& detector, const FaceDetectParams& params,
                              const std::vector<AnnotatedImage>& annotated,
                              const std::vector<std::filesystem::path>& negatives = {});

}  // namespace keystone
