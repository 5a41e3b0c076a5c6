// Synthetic stereo pairs with faces at known depths, and the face-distance
// evaluation on them.
//
// No public stereo data set shows faces, so the pairs are rendered: a real face
// photograph (cropped to the face with a margin) is a fronto-parallel plane at a
// chosen depth in front of a far, textured background plane, and both views of an
// ideal rectified rig are ray-cast through a pinhole model: each pixel averages
// supersampling x supersampling rays, each ray samples the texture it hits
// bilinearly (the averaging keeps a face shrunk several times from aliasing
// differently in the two views), and each view gets its own Gaussian sensor noise.
// The right camera differs from the left as real ones do: in gain and offset, and
// by a fraction of a row of rectification error.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "keystone/calibration.hpp"
#include "keystone/face_distance.hpp"
#include "keystone/faces.hpp"
#include "keystone/image.hpp"

namespace keystone {

// A face cut from a photograph: the annotated box, in crop pixels, and a margin.
struct FaceCrop {
  Image<Gray8> image;
  Rect face;
  std::string source;  // "<image path> #<face index>"
};

// The annotated faces of a data set (annotations.hpp: dlib XML or an MIT+CMU box
// list) whose box is at least min_side px wide and high, each cropped with margin x
// the box's side beyond it on every side, or to the photograph's edge. A box outside
// its image is an InputError naming the file.
std::vector<FaceCrop> load_face_crops(const std::filesystem::path& annotations, int min_side = 60,
                                      double margin = 0.5);

// An ideal rectified rig: both cameras alike, the right one baseline_m to the right,
// principal points at the image centre.
struct IdealRig {
  int width = 640, height = 480;
  double focal_px = 700;
  double baseline_m = 0.12;
  StereoCalibration calibration() const;
};

struct FaceSceneParams {
  IdealRig rig;
  // Physical width of the annotated box. MIT+CMU boxes span brows to mouth, about
  // 9 cm on an adult, which makes the Haar detector's box about 16 cm, a face's width.
  double face_width_m = 0.09;
  double background_depth_m = 12;   // the textured wall behind
  // The face's centre, from the point midway between the cameras (x right, y down), metres.
  double offset_x_m = 0, offset_y_m = 0;
  int supersampling = 4;            // rays per pixel along each axis
  double noise_sigma = 2;           // sensor noise, gray levels, independent per view
  // The right camera's response to the same light, gain * value + offset: two
  // cameras never quite agree in exposure.
  double right_gain = 0.9, right_offset = 8;
  // The right view's rows lie this much lower than the left's, px: what a real
  // rectification leaves.
  double right_row_shift_px = 0.3;
  std::uint32_t seed = 1;           // of the background texture and the noise
  // Throws InputError for a value out of range.
  void validate() const;
};

struct FaceStereoPair {
  Image<Gray8> left, right;
  StereoCalibration calibration;
  Rect face_box;          // the annotated box as the left camera sees it
  double depth_m = 0;
  double disparity = 0;   // of the face plane, px
};

FaceStereoPair render_face_pair(const FaceCrop& face, double depth_m, const FaceSceneParams& params = {});

// ---- Evaluation --------------------------------------------------------------------

struct FaceDistanceTrial {
  std::string source;
  double depth_m = 0;
  bool detected = false;      // a detection's centre lies in the rendered face box
  bool measured = false;      // detected, and its patch matched
  double distance_m = 0;      // when measured
  double relative_error = 0;  // |distance - depth| / depth, when measured
  double confidence = 0;
};

struct DepthSummary {
  double depth_m = 0;
  int rendered = 0, detected = 0, measured = 0;
  double median_relative_error = 0;  // over the measured trials (NaN when none)
  double max_relative_error = 0;
};

struct FaceDistanceEvaluation {
  std::vector<FaceDistanceTrial> trials;
  std::vector<DepthSummary> depths;
  double median_relative_error = 0;  // over every measured trial
  int rendered = 0, detected = 0, measured = 0;
};

// Renders every face at every depth, each placed a little off-centre (the offset
// cycles with the face's index, proportional to the depth so it stays in view),
// and measures its distance with face_distances.
FaceDistanceEvaluation evaluate_face_distance(FaceDetector& detector, const std::vector<FaceCrop>& faces,
                                              const std::vector<double>& depths, const FaceSceneParams& scene,
                                              const FaceDistanceParams& params = {});

}  // namespace keystone
