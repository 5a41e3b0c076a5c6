// Bilinear down- and up-scaling of 8-bit gray images with the same fixed-point
// arithmetic as OpenCV's cv::resize(..., INTER_LINEAR_EXACT): weights rounded to
// 1/256, a horizontal pass kept in 1/256 units, a vertical pass rounded once at the
// end, and pixels outside the source clamped to its edge. The Haar detector scans
// these images, so its output matches OpenCV's only if every pixel does.
#pragma once

#include <cstdint>
#include <vector>

#include "keystone/image.hpp"

namespace keystone::faces {

// Working memory reused across calls, so repeated resizing does not allocate.
struct ResizeScratch {
  std::vector<int> x_offset, y_offset;
  std::vector<std::uint16_t> x_weight, y_weight;  // weight of the second source sample, 0..256
  std::vector<std::uint16_t> rows;                // two horizontally resized rows
};

// Resizes src into dst (dst's size chooses the scale; both non-empty).
void resize_linear_exact(ImageView<const Gray8> src, ImageView<Gray8> dst, ResizeScratch& scratch);

}  // namespace keystone::faces
