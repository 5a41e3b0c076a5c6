// Synthetic stereo pairs for the stage 6 and pipeline tests: flat-coloured shapes
// on a flat background, each shape seen in the right image shifted left by its own
// disparity (and optionally up or down, recoloured, or left out).
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "keystone/image.hpp"
#include "keystone/regions.hpp"

namespace keystone::test {

struct Shape {
  std::function<bool(int, int)> in;  // the shape's pixels in the left image
  Rgb8 color;
  int disparity = 0;    // the right image shows the shape this many pixels to the left
  int right_dy = 0;     // and this many pixels lower (0 for rectified cameras)
  Rgb8 right_color{};   // its colour in the right image, if right_recolored
  bool right_recolored = false;
  bool in_right = true; // false: occluded in the right image
  bool in_left = true;  // false: only the right image shows it

  bool in_left_image(int x, int y) const { return in_left && in(x, y); }
  bool in_right_image(int x, int y) const { return in_right && in(x + disparity, y - right_dy); }
};

inline Shape rect_shape(int x, int y, int w, int h, Rgb8 c, int disparity) {
  return {[=](int px, int py) { return px >= x && px < x + w && py >= y && py < y + h; }, c, disparity};
}

inline Shape disc_shape(int cx, int cy, int r, Rgb8 c, int disparity) {
  return {[=](int px, int py) { return (px - cx) * (px - cx) + (py - cy) * (py - cy) <= r * r; }, c, disparity};
}

inline Shape ellipse_shape(int cx, int cy, int rx, int ry, Rgb8 c, int disparity) {
  return {[=](int px, int py) {
            const double u = double(px - cx) / rx, v = double(py - cy) / ry;
            return u * u + v * v <= 1.0;
          },
          c, disparity};
}

// Pixel centres inside (or on) the triangle a, b, c.
inline Shape triangle_shape(Point2 a, Point2 b, Point2 c, Rgb8 col, int disparity) {
  return {[=](int px, int py) {
            const Point2 p{double(px), double(py)};
            auto side = [](Point2 u, Point2 v, Point2 w) { return (v.x - u.x) * (w.y - u.y) - (v.y - u.y) * (w.x - u.x); };
            const double d1 = side(a, b, p), d2 = side(b, c, p), d3 = side(c, a, p);
            const bool neg = d1 < 0 || d2 < 0 || d3 < 0, pos = d1 > 0 || d2 > 0 || d3 > 0;
            return !(neg && pos);
          },
          col, disparity};
}

constexpr int kSceneW = 160, kSceneH = 120;
constexpr Rgb8 kSceneBackground{30, 30, 30};

// Four shapes of different kinds, sizes, colours and disparities, well inside the
// image and at clearly different heights (centroids > 10 px apart in y).
inline std::vector<Shape> standard_shapes() {
  return {
      rect_shape(20, 10, 21, 15, {220, 60, 60}, 6),                                 // centroid (30, 17)
      triangle_shape({90, 35}, {120, 62}, {72, 62}, {60, 220, 60}, 10),              // y ~ 53
      disc_shape(40, 78, 10, {60, 60, 220}, 3),                                      // (40, 78)
      ellipse_shape(115, 100, 14, 8, {220, 220, 60}, 8),                             // (115, 100)
  };
}

inline Image<Rgb8> render(const std::vector<Shape>& shapes, bool right, int w = kSceneW, int h = kSceneH,
                          Rgb8 background = kSceneBackground) {
  Image<Rgb8> img(w, h, background);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (const Shape& s : shapes) {
        if (right ? s.in_right_image(x, y) : s.in_left_image(x, y)) img(x, y) = right && s.right_recolored ? s.right_color : s.color;
      }
    }
  }
  return img;
}

// A barrier like the one edge detection draws, but outside the shapes only: every
// background pixel next to (8-connected) a non-background pixel. The shapes keep
// their exact pixels and the background never touches a shape directly.
inline Image<Gray8> outline_barrier(const Image<Rgb8>& img, Rgb8 background = kSceneBackground) {
  Image<Gray8> barrier(img.width(), img.height(), 0);
  for (int y = 0; y < img.height(); ++y) {
    for (int x = 0; x < img.width(); ++x) {
      if (!(img(x, y) == background)) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (img.contains(x + dx, y + dy) && !(img(x + dx, y + dy) == background)) barrier(x, y) = 255;
        }
      }
    }
  }
  return barrier;
}

// The shape whose left-image pixels hold (x, y), or -1.
inline int shape_at(const std::vector<Shape>& shapes, int x, int y) {
  for (std::size_t i = shapes.size(); i-- > 0;) {
    if (shapes[i].in_left_image(x, y)) return static_cast<int>(i);
  }
  return -1;
}

// Ground truth disparity of the left image: each shape's disparity on its pixels,
// +inf (unknown) on the background.
inline Image<GrayF> ground_truth(const std::vector<Shape>& shapes, int w = kSceneW, int h = kSceneH) {
  Image<GrayF> gt(w, h, std::numeric_limits<float>::infinity());
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int s = shape_at(shapes, x, y);
      if (s >= 0) gt(x, y) = static_cast<float>(shapes[static_cast<std::size_t>(s)].disparity);
    }
  }
  return gt;
}

}  // namespace keystone::test
