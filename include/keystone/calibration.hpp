// Calibration of a rectified stereo pair: what turns a disparity into a distance.
//
// Three file formats are read, recognised by their content, never by the name:
//   - Middlebury 2014 `calib.txt`: `cam0=[f 0 cx; 0 f cy; 0 0 1]`, `cam1=[...]`,
//     `doffs=`, `baseline=` (millimetres), `width=`, `height=`; the other keys
//     (ndisp, isint, vmin, vmax, dyavg, dymax) describe the ground truth, not the
//     cameras, and are read over.
//   - KITTI `calib_cam_to_cam.txt`: the rectified projections `P_rect_00` (left) and
//     `P_rect_01` (right), 3 x 4 row-major, and `S_rect_00` (the rectified size).
//   - OpenCV FileStorage YAML (`%YAML:1.0`, matrices tagged `!!opencv-matrix` with
//     rows, cols, dt, data) or XML (`<opencv_storage>`, `type_id="opencv-matrix"`),
//     as stereoCalibrate / stereoRectify results are saved: with P1 and P2 the
//     rectified projections are used; otherwise M1 (M2) and T, the images being taken
//     as rectified already. T (and so the baseline) is in the units of the
//     calibration target, which Keystone takes to be metres. D1 / D2 are not
//     applied: images must be undistorted already. The image size comes from
//     `imageSize` / `image_size` ([w, h]) or `image_width` + `image_height` if given.
// Every malformed or incomplete file is an InputError of one line naming the file
// and the problem.
//
// Thread safety: the readers keep no state; a StereoCalibration is a plain value.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace keystone {

struct StereoCalibration {
  double fx = 0, fy = 0;   // focal length, px
  double cx = 0, cy = 0;   // principal point of the left view, px (pixel centres at integers)
  double baseline_m = 0;   // distance between the optical centres, metres
  // Right principal point x minus left (Middlebury's doffs), px: a disparity d
  // measured as left x - right x means depth fx * baseline / (d + doffs).
  double doffs = 0;
  int width = 0, height = 0;  // the image size the calibration describes; 0 = not given

  // Depth in metres of a disparity in pixels; +infinity when d + doffs <= 0 (at or
  // beyond infinity).
  double disparity_to_depth(double disparity) const;
  // The disparity in pixels of a point at depth_m metres (> 0).
  double depth_to_disparity(double depth_m) const;
  // The calibration of the same cameras for images resized to width x height: a
  // file describing the full-size images applies to a half or quarter-size copy.
  // Without a size of its own the calibration is returned unchanged. Refused when
  // the two sizes do not have the same aspect ratio (within 1 %): those images are
  // not a resized copy of the calibrated ones.
  StereoCalibration for_image_size(int image_width, int image_height, const std::string& name) const;
  // Throws InputError naming `name` unless the focal lengths and baseline are
  // positive and every value finite.
  void validate(const std::string& name) const;
};

// A calibration file of any of the three formats. `name` (usually the path)
// prefixes error messages.
StereoCalibration parse_calibration(std::string_view text, const std::string& name);
StereoCalibration read_calibration(const std::filesystem::path& path);

// The readers of each format, for callers that know what they hold.
StereoCalibration parse_middlebury_calibration(std::string_view text, const std::string& name);
StereoCalibration parse_kitti_calibration(std::string_view text, const std::string& name);
StereoCalibration parse_opencv_yaml_calibration(std::string_view text, const std::string& name);
StereoCalibration parse_opencv_xml_calibration(std::string_view text, const std::string& name);

}  // namespace keystone
