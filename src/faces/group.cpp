#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>
#include <vector>

#include "keystone/faces.hpp"

namespace keystone {

namespace {

bool similar(const Rect& a, const Rect& b, double eps) {
  const double delta = eps * (std::min(a.width, b.width) + std::min(a.height, b.height)) * 0.5;
  return std::abs(a.x - b.x) <= delta && std::abs(a.y - b.y) <= delta &&
         std::abs(a.x + a.width - b.x - b.width) <= delta && std::abs(a.y + a.height - b.y - b.height) <= delta;
}

int find_root(std::vector<int>& parent, int i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    i = parent[static_cast<std::size_t>(i)];
  }
  return i;
}

// Connected components of the similarity graph, numbered by their first member.
std::vector<int> cluster_labels(const std::vector<Rect>& rects, double eps, int& count) {
  const int n = static_cast<int>(rects.size());
  std::vector<int> parent(rects.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if (!similar(rects[static_cast<std::size_t>(i)], rects[static_cast<std::size_t>(j)], eps)) continue;
      const int a = find_root(parent, i), b = find_root(parent, j);
      if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }
  }
  std::vector<int> label(rects.size()), root_label(rects.size(), -1);
  count = 0;
  for (int i = 0; i < n; ++i) {
    int& l = root_label[static_cast<std::size_t>(find_root(parent, i))];
    if (l < 0) l = count++;
    label[static_cast<std::size_t>(i)] = l;
  }
  return label;
}

// OpenCV's cvRound of a float and of a double: to nearest, ties to even.
int round_float(float v) { return static_cast<int>(std::lrint(v)); }
int round_double(double v) { return static_cast<int>(std::lrint(v)); }

}  // namespace

std::vector<Rect> group_rectangles(const std::vector<Rect>& rects, int min_neighbors, double eps) {
  if (min_neighbors <= 0 || rects.empty()) return rects;
  int count = 0;
  const std::vector<int> label = cluster_labels(rects, eps, count);
  std::vector<Rect> sum(static_cast<std::size_t>(count));
  std::vector<int> support(static_cast<std::size_t>(count), 0);
  for (std::size_t i = 0; i < rects.size(); ++i) {
    Rect& s = sum[static_cast<std::size_t>(label[i])];
    s.x += rects[i].x;
    s.y += rects[i].y;
    s.width += rects[i].width;
    s.height += rects[i].height;
    ++support[static_cast<std::size_t>(label[i])];
  }
  std::vector<Rect> mean(sum.size());
  for (std::size_t c = 0; c < sum.size(); ++c) {
    // The mean as OpenCV computes it: int times float reciprocal, rounded.
    const float inverse = 1.f / static_cast<float>(support[c]);
    mean[c] = {round_float(static_cast<float>(sum[c].x) * inverse), round_float(static_cast<float>(sum[c].y) * inverse),
               round_float(static_cast<float>(sum[c].width) * inverse),
               round_float(static_cast<float>(sum[c].height) * inverse)};
  }
  std::vector<Rect> kept;
  for (std::size_t i = 0; i < mean.size(); ++i) {
    const int n1 = support[i];
    if (n1 <= min_neighbors) continue;
    const Rect& r1 = mean[i];
    bool inside_better = false;
    for (std::size_t j = 0; j < mean.size() && !inside_better; ++j) {
      const int n2 = support[j];
      if (j == i || n2 <= min_neighbors) continue;
      const Rect& r2 = mean[j];
      const int dx = round_double(r2.width * eps), dy = round_double(r2.height * eps);
      inside_better = r1.x >= r2.x - dx && r1.y >= r2.y - dy && r1.x + r1.width <= r2.x + r2.width + dx &&
                      r1.y + r1.height <= r2.y + r2.height + dy && (n2 > std::max(3, n1) || n1 < 3);
    }
    if (!inside_better) kept.push_back(r1);
  }
  return kept;
}

}  // namespace keystone
