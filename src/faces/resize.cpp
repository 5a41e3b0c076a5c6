#include "faces/resize.hpp"

#include <algorithm>
#include <cmath>

namespace keystone::faces {

namespace {

constexpr int kOne = 256;  // weights in 1/256

// Destination indices below begin take the first source sample, those from end on
// the last one; the others blend offset[d] and offset[d] + 1.
struct AxisRange {
  int begin = 0, end = 0;
};

AxisRange axis_weights(int src_size, int dst_size, std::vector<int>& offset, std::vector<std::uint16_t>& weight) {
  offset.assign(static_cast<std::size_t>(dst_size), 0);
  weight.assign(static_cast<std::size_t>(dst_size), 0);
  AxisRange range{0, dst_size};
  const double step = 1.0 / (static_cast<double>(dst_size) / src_size);
  for (int d = 0; d < dst_size; ++d) {
    const double position = step * (d + 0.5) - 0.5;  // source coordinate of the sample centre
    const double whole = std::floor(position);
    if (whole >= 0 && src_size > 1) {
      if (whole < src_size - 1) {
        offset[static_cast<std::size_t>(d)] = static_cast<int>(whole);
        weight[static_cast<std::size_t>(d)] = static_cast<std::uint16_t>(std::nearbyint((position - whole) * kOne));
      } else {
        range.end = std::min(range.end, d);
      }
    } else {
      range.begin = std::max(range.begin, d + 1);
    }
  }
  return range;
}

void resize_row(const Gray8* src, int src_width, AxisRange range, const std::vector<int>& offset,
                const std::vector<std::uint16_t>& weight, int dst_width, std::uint16_t* out) {
  int d = 0;
  for (; d < range.begin; ++d) out[d] = static_cast<std::uint16_t>(src[0] * kOne);
  for (; d < range.end; ++d) {
    const Gray8* p = src + offset[static_cast<std::size_t>(d)];
    const int w1 = weight[static_cast<std::size_t>(d)];
    out[d] = static_cast<std::uint16_t>((kOne - w1) * p[0] + w1 * p[1]);
  }
  for (; d < dst_width; ++d) out[d] = static_cast<std::uint16_t>(src[src_width - 1] * kOne);
}

}  // namespace

void resize_linear_exact(ImageView<const Gray8> src, ImageView<Gray8> dst, ResizeScratch& s) {
  const int dst_width = dst.width(), dst_height = dst.height();
  if (dst_width == src.width() && dst_height == src.height()) {
    for (int y = 0; y < dst_height; ++y) std::copy(src.row(y), src.row(y) + dst_width, dst.row(y));
    return;
  }
  const AxisRange xr = axis_weights(src.width(), dst_width, s.x_offset, s.x_weight);
  const AxisRange yr = axis_weights(src.height(), dst_height, s.y_offset, s.y_weight);
  s.rows.resize(2 * static_cast<std::size_t>(dst_width));
  std::uint16_t* row_buffer[2] = {s.rows.data(), s.rows.data() + dst_width};
  int row_source[2] = {-1, -1};  // which source row each buffer holds
  const auto source_row = [&](int y) -> const std::uint16_t* {
    const int slot = y & 1;
    if (row_source[slot] != y) {
      resize_row(src.row(y), src.width(), xr, s.x_offset, s.x_weight, dst_width, row_buffer[slot]);
      row_source[slot] = y;
    }
    return row_buffer[slot];
  };
  const auto edge_row = [&](const std::uint16_t* h, Gray8* out) {
    for (int d = 0; d < dst_width; ++d) out[d] = static_cast<Gray8>((h[d] + kOne / 2) >> 8);
  };
  for (int y = 0; y < dst_height; ++y) {
    Gray8* out = dst.row(y);
    if (y < yr.begin) {
      edge_row(source_row(0), out);
    } else if (y >= yr.end) {
      edge_row(source_row(src.height() - 1), out);
    } else {
      const int sy = s.y_offset[static_cast<std::size_t>(y)];
      const std::uint32_t w1 = s.y_weight[static_cast<std::size_t>(y)], w0 = kOne - w1;
      const std::uint16_t* h0 = source_row(sy);
      const std::uint16_t* h1 = source_row(sy + 1);
      for (int d = 0; d < dst_width; ++d)
        out[d] = static_cast<Gray8>((w0 * h0[d] + w1 * h1[d] + (1u << 15)) >> 16);
    }
  }
}

}  // namespace keystone::faces
