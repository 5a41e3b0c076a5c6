// Depth in metres and coloured point clouds from a disparity map, for any stereo
// method (regions, lines, or a peer's map read from PFM).
//
// Conventions, shared by every output:
//   - The disparity map is the left view's, in pixels: d = left x - right x, +inf
//     (or NaN) where unknown. The images are rectified (no distortion applied).
//   - Depth Z = fx * baseline / (d + doffs) metres along the left camera's optical
//     axis; +inf where the disparity is unknown or d + doffs <= 0 (at or beyond
//     infinity).
//   - Points are in the left (reference) camera's frame, metres, origin at its
//     optical centre: x right, y down, z forward, i.e. X = (u - cx) * Z / fx,
//     Y = (v - cy) * Z / fy for the pixel at column u, row v (pixel centres at
//     integers). Pixels without a finite depth give no point.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "keystone/calibration.hpp"
#include "keystone/image.hpp"

namespace keystone {

// The depth map of a disparity map, same size. The calibration must describe images
// of the map's size (see StereoCalibration::for_image_size) or carry no size;
// otherwise an InputError names `name`.
Image<GrayF> disparity_to_depth(ImageView<const GrayF> disparity, const StereoCalibration& calibration,
                                const std::string& name = "calibration");

struct CloudPoint {
  float x = 0, y = 0, z = 0;  // metres, left camera frame
  Rgb8 color;
};

// One point per pixel of finite depth, in row-major pixel order, coloured by the
// left image (the same size as the map, else an InputError).
std::vector<CloudPoint> point_cloud(ImageView<const GrayF> disparity, ImageView<const Rgb8> left,
                                    const StereoCalibration& calibration, const std::string& name = "calibration");

// Binary little-endian PLY: one `vertex` element with float x, y, z and uchar red,
// green, blue, and a comment stating the frame and units.
std::vector<std::uint8_t> encode_ply(const std::vector<CloudPoint>& points);
// The same, written atomically (temporary file + rename) like every Keystone output.
void write_ply(const std::filesystem::path& path, const std::vector<CloudPoint>& points);

}  // namespace keystone
