// A ring of image rows for loops that go down an image and read only the last few
// rows: row y lives in slot y % slots. The line extraction keeps its stages' rows in
// rings, the line stereo its scanlines' integral rows.
#pragma once

#include <cstddef>
#include <vector>

#include "keystone/image.hpp"

namespace keystone {

template <typename T>
class RowRing {
 public:
  RowRing(int slots, int width)
      : slots_(slots),
        width_(width),
        owned_(static_cast<std::size_t>(slots) * static_cast<std::size_t>(width)),
        data_(owned_.data()) {}
  // A ring with a slot for every row of `table`, which holds them and outlives it.
  explicit RowRing(Image<T>& table) : slots_(table.height()), width_(table.width()), data_(table.data()) {}
  RowRing(const RowRing&) = delete;  // data_ may point into owned_
  RowRing& operator=(const RowRing&) = delete;
  T* row(int y) { return data_ + static_cast<std::size_t>(y % slots_) * static_cast<std::size_t>(width_); }

 private:
  int slots_, width_;
  std::vector<T> owned_;
  T* data_;
};

}  // namespace keystone
