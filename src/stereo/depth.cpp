#include "keystone/depth.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "keystone/error.hpp"
#include "keystone/io.hpp"

namespace keystone {

namespace {

void require_fits(const StereoCalibration& c, int width, int height, const std::string& name) {
  require(c.width == 0 || (c.width == width && c.height == height),
          name + ": the calibration is for " + std::to_string(c.width) + "x" + std::to_string(c.height) +
              " images, the disparity map is " + std::to_string(width) + "x" + std::to_string(height));
}

// Depth of one disparity, +inf when unknown: the comparison is false for NaN too.
float depth_of(float disparity, const StereoCalibration& c) {
  const double shifted = static_cast<double>(disparity) + c.doffs;
  if (!std::isfinite(disparity) || !(shifted > 0)) return std::numeric_limits<float>::infinity();
  return static_cast<float>(c.fx * c.baseline_m / shifted);
}

}  // namespace

Image<GrayF> disparity_to_depth(ImageView<const GrayF> disparity, const StereoCalibration& calibration,
                                const std::string& name) {
  require_fits(calibration, disparity.width(), disparity.height(), name);
  Image<GrayF> depth(disparity.width(), disparity.height());
  for (int y = 0; y < disparity.height(); ++y) {
    const GrayF* in = disparity.row(y);
    GrayF* out = depth.row(y);
    for (int x = 0; x < disparity.width(); ++x) out[x] = depth_of(in[x], calibration);
  }
  return depth;
}

std::vector<CloudPoint> point_cloud(ImageView<const GrayF> disparity, ImageView<const Rgb8> left,
                                    const StereoCalibration& calibration, const std::string& name) {
  require_fits(calibration, disparity.width(), disparity.height(), name);
  require(left.width() == disparity.width() && left.height() == disparity.height(),
          name + ": the colour image and the disparity map differ in size");
  std::vector<CloudPoint> points;
  for (int y = 0; y < disparity.height(); ++y) {
    for (int x = 0; x < disparity.width(); ++x) {
      const double z = depth_of(disparity(x, y), calibration);
      if (!std::isfinite(z)) continue;
      points.push_back({static_cast<float>((x - calibration.cx) * z / calibration.fx),
                        static_cast<float>((y - calibration.cy) * z / calibration.fy), static_cast<float>(z),
                        left(x, y)});
    }
  }
  return points;
}

std::vector<std::uint8_t> encode_ply(const std::vector<CloudPoint>& points) {
  // The floats are copied as the host stores them, which is what the header declares.
  static_assert(std::endian::native == std::endian::little, "the PLY writer assumes a little-endian host");
  const std::string header =
      "ply\n"
      "format binary_little_endian 1.0\n"
      "comment Keystone point cloud: metres, left camera frame, x right, y down, z forward\n"
      "element vertex " +
      std::to_string(points.size()) +
      "\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "end_header\n";
  constexpr std::size_t kVertexBytes = 3 * sizeof(float) + 3;
  std::vector<std::uint8_t> bytes(header.begin(), header.end());
  bytes.resize(header.size() + points.size() * kVertexBytes);
  std::uint8_t* out = bytes.data() + header.size();
  for (const CloudPoint& p : points) {
    const float xyz[3] = {p.x, p.y, p.z};
    std::memcpy(out, xyz, sizeof xyz);
    out[12] = p.color.r;
    out[13] = p.color.g;
    out[14] = p.color.b;
    out += kVertexBytes;
  }
  return bytes;
}

void write_ply(const std::filesystem::path& path, const std::vector<CloudPoint>& points) {
  write_file_atomically(path, encode_ply(points));
}

}  // namespace keystone
