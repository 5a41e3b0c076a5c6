// Sorting runs that come nearly in order, as the line stereo's crossings of one
// scanline do.
#pragma once

#include <algorithm>
#include <cstddef>
#include <span>
#include <utility>

namespace keystone {

// Sorts `items` by `before`, a strict weak order. An insertion sort takes items
// that are nearly in order in about one pass; once it has moved items
// `moves_per_item` times their number, std::sort takes over, so that items far out
// of order cost no more than O(n log n) beyond that budget. Stable only where the
// budget suffices: give `before` a total order where equal items must not move.
template <typename T, typename Before>
void sort_nearly_sorted(std::span<T> items, Before before, std::size_t moves_per_item = 4) {
  std::size_t budget = moves_per_item * items.size();
  for (std::size_t i = 1; i < items.size(); ++i) {
    T item = std::move(items[i]);
    std::size_t j = i;
    for (; j > 0 && budget > 0 && before(item, items[j - 1]); --j, --budget) items[j] = std::move(items[j - 1]);
    items[j] = std::move(item);
    if (budget == 0) {
      std::sort(items.begin(), items.end(), before);
      return;
    }
  }
}

}  // namespace keystone
