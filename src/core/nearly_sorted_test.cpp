#include "core/nearly_sorted.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <utility>
#include <vector>

namespace keystone {
namespace {

using Item = std::pair<int, int>;  // key, then the item's place in the input
bool by_key(const Item& a, const Item& b) { return a.first < b.first; }

std::vector<Item> numbered(const std::vector<int>& keys) {
  std::vector<Item> items;
  for (std::size_t i = 0; i < keys.size(); ++i) items.emplace_back(keys[i], static_cast<int>(i));
  return items;
}

// The keys end up in order and every item is still there, whether the insertion
// sort finishes or hands over to std::sort, at every budget.
TEST(SortNearlySorted, SortsSortedNearlySortedShuffledAndReversedInput) {
  std::mt19937 rng(11);
  for (const int n : {0, 1, 2, 3, 17, 100, 1000}) {
    std::vector<int> sorted(static_cast<std::size_t>(n));
    std::iota(sorted.begin(), sorted.end(), 0);
    std::vector<int> nearly = sorted, shuffled = sorted, reversed(sorted.rbegin(), sorted.rend());
    for (std::size_t i = 0; i + 2 < nearly.size(); i += 5) std::swap(nearly[i], nearly[i + 2]);
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    for (const std::vector<int>* keys : {&sorted, &nearly, &shuffled, &reversed}) {
      for (const std::size_t budget : {0, 1, 4, 1000000}) {
        std::vector<Item> items = numbered(*keys);
        sort_nearly_sorted(std::span<Item>(items), by_key, budget);
        ASSERT_TRUE(std::is_sorted(items.begin(), items.end(), by_key)) << "n " << n << ", budget " << budget;
        std::vector<bool> seen(items.size(), false);
        for (const Item& item : items) seen[static_cast<std::size_t>(item.second)] = true;
        ASSERT_TRUE(std::all_of(seen.begin(), seen.end(), [](bool s) { return s; }));
      }
    }
  }
}

// Within its budget the insertion sort is stable: equal keys keep their order.
TEST(SortNearlySorted, KeepsTheOrderOfEqualKeysWithinItsBudget) {
  std::vector<Item> items = numbered({3, 1, 3, 2, 1, 3, 2});
  sort_nearly_sorted(std::span<Item>(items), by_key, 100);
  const std::vector<Item> expected = {{1, 1}, {1, 4}, {2, 3}, {2, 6}, {3, 0}, {3, 2}, {3, 5}};
  EXPECT_EQ(items, expected);
}

}  // namespace
}  // namespace keystone
