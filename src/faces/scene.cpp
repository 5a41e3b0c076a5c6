// The synthetic face stereo pairs: face crops from annotated photographs, a procedural
// background, and ray-cast rendering of both views.
#include <algorithm>
#include <cmath>
#include <random>

#include "keystone/annotations.hpp"
#include "keystone/error.hpp"
#include "keystone/face_scene.hpp"
#include "keystone/io.hpp"

namespace keystone {

namespace fs = std::filesystem;

// ---- Face crops --------------------------------------------------------------------

namespace {

FaceCrop crop_face(const Image<Gray8>& photo, Rect face, double margin, std::string source) {
  const int mx = static_cast<int>(std::lround(face.width * margin)), my = static_cast<int>(std::lround(face.height * margin));
  const int x0 = std::max(0, face.x - mx), y0 = std::max(0, face.y - my);
  const int x1 = std::min(photo.width(), face.x + face.width + mx), y1 = std::min(photo.height(), face.y + face.height + my);
  const Rect crop{x0, y0, x1 - x0, y1 - y0};
  return {Image<Gray8>(photo.view().sub(crop)), Rect{face.x - x0, face.y - y0, face.width, face.height}, std::move(source)};
}

}  // namespace

std::vector<FaceCrop> load_face_crops(const fs::path& annotations, int min_side, double margin) {
  require(min_side >= 1, "face crops: min side must be positive");
  require(margin >= 0 && margin <= 4, "face crops: margin must be 0 to 4 box sides");
  std::vector<FaceCrop> crops;
  for (const AnnotatedImage& annotated : read_face_annotations(annotations)) {
    const auto big_enough = [&](const Rect& r) { return r.width >= min_side && r.height >= min_side; };
    if (std::none_of(annotated.boxes.begin(), annotated.boxes.end(), big_enough)) continue;  // not worth reading
    const Image<Gray8> photo = read_gray8(annotated.path);
    for (std::size_t i = 0; i < annotated.boxes.size(); ++i) {
      const Rect& r = annotated.boxes[i];
      if (!big_enough(r)) continue;
      const std::string source = annotated.path.string() + " #" + std::to_string(i + 1);
      require(r.x >= 0 && r.y >= 0 && r.x + r.width <= photo.width() && r.y + r.height <= photo.height(),
              annotations.string() + ": " + source + " is not inside its image");
      crops.push_back(crop_face(photo, r, margin, source));
    }
  }
  return crops;
}

// ---- Rendering ---------------------------------------------------------------------

StereoCalibration IdealRig::calibration() const {
  StereoCalibration c;
  c.fx = c.fy = focal_px;
  // The image centre, pixel centres being at integers.
  c.cx = (width - 1) / 2.0;
  c.cy = (height - 1) / 2.0;
  c.baseline_m = baseline_m;
  c.width = width;
  c.height = height;
  return c;
}

void FaceSceneParams::validate() const {
  require(rig.width >= 16 && rig.height >= 16 && rig.width <= 8192 && rig.height <= 8192,
          "face scene: the image must be 16 to 8192 px a side");
  require(rig.focal_px > 0 && rig.baseline_m > 0, "face scene: focal length and baseline must be positive");
  require(face_width_m > 0 && background_depth_m > 0, "face scene: face width and background depth must be positive");
  require(supersampling >= 1 && supersampling <= 16, "face scene: supersampling must be 1 to 16");
  require(noise_sigma >= 0, "face scene: noise must not be negative");
  require(right_gain > 0 && std::abs(right_row_shift_px) <= 16, "face scene: right gain must be positive, row shift at most 16 px");
}

namespace {

// A fronto-parallel textured rectangle: texel (i, j) covers [x0 + i s, x0 + (i+1) s)
// x [y0 + j s, ...) at the plane's depth. A tiled plane repeats its texture without
// end; its sides are powers of two, so that wrapping is a mask, not a division.
struct Plane {
  const Image<Gray8>* texture = nullptr;
  double x0 = 0, y0 = 0, texel_m = 0, depth_m = 0;
  bool tiled = false;
};

// Bilinear at texel coordinates (u, v) with texel centres at integers; outside the
// texture it repeats (tiled) or its edge extends.
double bilinear(const Image<Gray8>& t, double u, double v, bool tiled) {
  const double fu = std::floor(u), fv = std::floor(v);
  const double a = u - fu, b = v - fv;
  int x0 = static_cast<int>(fu), y0 = static_cast<int>(fv), x1 = x0 + 1, y1 = y0 + 1;
  const int w = t.width(), h = t.height();
  if (tiled) {
    // Two's complement masking wraps negative coordinates too.
    x0 &= w - 1;
    y0 &= h - 1;
    x1 &= w - 1;
    y1 &= h - 1;
  } else {
    x0 = std::clamp(x0, 0, w - 1);
    x1 = std::clamp(x1, 0, w - 1);
    y0 = std::clamp(y0, 0, h - 1);
    y1 = std::clamp(y1, 0, h - 1);
  }
  const double top = (1 - a) * t(x0, y0) + a * t(x1, y0);
  const double bottom = (1 - a) * t(x0, y1) + a * t(x1, y1);
  return (1 - b) * top + b * bottom;
}

// One view from a camera at x = camera_x whose rows lie row_shift px lower and whose
// response is gain * light + offset.
struct ViewCamera {
  double camera_x = 0, row_shift = 0, gain = 1, offset = 0;
  std::uint32_t noise_seed = 0;
};

// Where a plane's texture lies in one view: texel coordinate (edges at integers) =
// scale * image coordinate + offset, on each axis, for a fronto-parallel plane.
struct PlaneInView {
  const Plane* plane = nullptr;
  double scale_u = 0, offset_u = 0, scale_v = 0, offset_v = 0;
};

std::vector<PlaneInView> planes_in_view(const std::vector<Plane>& planes, const StereoCalibration& c, double camera_x) {
  std::vector<PlaneInView> mapped;
  for (const Plane& p : planes) {
    // A ray through (u, v) meets the plane at x = camera_x + (u - cx) depth / fx,
    // y = (v - cy) depth / fy.
    const double su = p.depth_m / (c.fx * p.texel_m), sv = p.depth_m / (c.fy * p.texel_m);
    mapped.push_back({&p, su, (camera_x - p.x0) / p.texel_m - c.cx * su, sv, -p.y0 / p.texel_m - c.cy * sv});
  }
  return mapped;
}

// The brightness a ray through image point (u, v) sees: the nearest plane it hits
// (planes sorted near to far; the last one is tiled).
double trace(const std::vector<PlaneInView>& planes, double u, double v) {
  for (const PlaneInView& m : planes) {
    const Plane& p = *m.plane;
    const double tu = m.scale_u * u + m.offset_u, tv = m.scale_v * v + m.offset_v;
    if (!p.tiled && (tu < 0 || tv < 0 || tu >= p.texture->width() || tv >= p.texture->height())) continue;
    return bilinear(*p.texture, tu - 0.5, tv - 0.5, p.tiled);
  }
  return 0;
}

Image<Gray8> render_view(const std::vector<Plane>& planes, const StereoCalibration& c, const ViewCamera& camera,
                         const FaceSceneParams& params) {
  Image<Gray8> view(params.rig.width, params.rig.height);
  std::mt19937 rng(camera.noise_seed);
  std::normal_distribution<double> noise(0.0, params.noise_sigma);
  const int k = params.supersampling;
  const std::vector<PlaneInView> mapped = planes_in_view(planes, c, camera.camera_x);
  for (int y = 0; y < view.height(); ++y) {
    for (int x = 0; x < view.width(); ++x) {
      double sum = 0;
      for (int j = 0; j < k; ++j) {
        const double v = y - camera.row_shift + (j + 0.5) / k - 0.5;
        for (int i = 0; i < k; ++i) sum += trace(mapped, x + (i + 0.5) / k - 0.5, v);
      }
      const double light = sum / (k * k);
      const double value = camera.gain * light + camera.offset + (params.noise_sigma > 0 ? noise(rng) : 0.0);
      view(x, y) = static_cast<Gray8>(std::clamp(std::lround(value), 0L, 255L));
    }
  }
  return view;
}

std::uint32_t mix(std::uint32_t h) {
  h ^= h >> 16;
  h *= 0x7feb352dU;
  h ^= h >> 15;
  h *= 0x846ca68bU;
  h ^= h >> 16;
  return h;
}

// Tileable value noise: octaves of smoothly interpolated random lattices, coarse
// ones strongest, so the wall has texture at every scale a matcher might lock onto.
Image<Gray8> background_texture(std::uint32_t seed) {
  constexpr int kSide = 256;
  std::vector<double> sum(static_cast<std::size_t>(kSide) * kSide, 0.0);
  double amplitude_total = 0;
  for (int cell = 32; cell >= 2; cell /= 2) {
    const int lattice = kSide / cell;
    const double amplitude = std::sqrt(static_cast<double>(cell));
    amplitude_total += amplitude;
    const auto value = [&](int i, int j) {
      const std::uint32_t h = mix(seed ^ mix(static_cast<std::uint32_t>((i % lattice) + 1000 * (j % lattice) + 1000000 * cell)));
      return h / 4294967296.0;
    };
    for (int y = 0; y < kSide; ++y) {
      for (int x = 0; x < kSide; ++x) {
        const double fx = static_cast<double>(x) / cell, fy = static_cast<double>(y) / cell;
        const int i = static_cast<int>(fx), j = static_cast<int>(fy);
        const auto smooth = [](double t) { return t * t * (3 - 2 * t); };
        const double a = smooth(fx - i), b = smooth(fy - j);
        const double top = (1 - a) * value(i, j) + a * value(i + 1, j);
        const double bottom = (1 - a) * value(i, j + 1) + a * value(i + 1, j + 1);
        sum[static_cast<std::size_t>(y) * kSide + x] += amplitude * ((1 - b) * top + b * bottom);
      }
    }
  }
  Image<Gray8> texture(kSide, kSide);
  for (int y = 0; y < kSide; ++y) {
    for (int x = 0; x < kSide; ++x)
      texture(x, y) = static_cast<Gray8>(std::lround(20 + 215 * sum[static_cast<std::size_t>(y) * kSide + x] / amplitude_total));
  }
  return texture;
}

}  // namespace

FaceStereoPair render_face_pair(const FaceCrop& face, double depth_m, const FaceSceneParams& params) {
  params.validate();
  require(face.face.width > 0 && !face.image.empty(), "face scene: empty face crop");
  require(depth_m > 0 && depth_m < params.background_depth_m, "face scene: the face must be between the cameras and the background");
  FaceStereoPair pair;
  pair.calibration = params.rig.calibration();
  pair.depth_m = depth_m;
  pair.disparity = pair.calibration.depth_to_disparity(depth_m);

  // The face box's centre sits at the chosen point; the crop's margin extends around it.
  const double texel_m = params.face_width_m / face.face.width;
  const double centre_x = params.rig.baseline_m / 2 + params.offset_x_m, centre_y = params.offset_y_m;
  Plane face_plane{&face.image, centre_x - (face.face.x + face.face.width / 2.0) * texel_m,
                   centre_y - (face.face.y + face.face.height / 2.0) * texel_m, texel_m, depth_m, false};
  const Image<Gray8> wall = background_texture(params.seed);
  // Wall texels about 1.5 px wide in the views: fine texture, still resolved.
  const double wall_texel_m = 1.5 * params.background_depth_m / params.rig.focal_px;
  const std::vector<Plane> planes = {face_plane, {&wall, 0, 0, wall_texel_m, params.background_depth_m, true}};

  pair.left = render_view(planes, pair.calibration, {0, 0, 1, 0, params.seed * 2 + 1}, params);
  pair.right = render_view(planes, pair.calibration,
                           {params.rig.baseline_m, params.right_row_shift_px, params.right_gain, params.right_offset,
                            params.seed * 2 + 2},
                           params);

  const StereoCalibration& c = pair.calibration;
  const double box_x = face_plane.x0 + face.face.x * texel_m, box_y = face_plane.y0 + face.face.y * texel_m;
  // Pixel edges sit half a pixel before the centres.
  const int x0 = static_cast<int>(std::lround(c.fx * box_x / depth_m + c.cx + 0.5));
  const int y0 = static_cast<int>(std::lround(c.fy * box_y / depth_m + c.cy + 0.5));
  const int side_x = static_cast<int>(std::lround(c.fx * face.face.width * texel_m / depth_m));
  const int side_y = static_cast<int>(std::lround(c.fy * face.face.height * texel_m / depth_m));
  pair.face_box = {x0, y0, side_x, side_y};
  return pair;
}

}  // namespace keystone
