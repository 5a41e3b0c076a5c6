// Drawing for overlays: lines, polygons, markers and a colour per label.
#pragma once

#include <vector>

#include "keystone/image.hpp"

namespace keystone {

// A distinct, saturated colour for label i (golden-ratio hue steps).
Rgb8 label_color(int i);

// Disparity as colour, blue at 0 to green to red at max_disparity (clamped).
Rgb8 disparity_color(double disparity, double max_disparity);

// Pixels outside the image are clipped. Coordinates are pixel centres.
void draw_line(ImageView<Rgb8> image, double x0, double y0, double x1, double y1, Rgb8 color);
void draw_polygon(ImageView<Rgb8> image, const std::vector<double>& xy, Rgb8 color);  // x0,y0,x1,y1,... closed
void draw_cross(ImageView<Rgb8> image, double x, double y, int half_size, Rgb8 color);
void draw_rect(ImageView<Rgb8> image, Rect r, Rgb8 color);

// a and b next to each other (b to the right); heights may differ.
Image<Rgb8> side_by_side(ImageView<const Rgb8> a, ImageView<const Rgb8> b);
// Mixes color into a pixel: alpha in [0, 1] is the weight of color.
Rgb8 blend(Rgb8 base, Rgb8 color, double alpha);

}  // namespace keystone
