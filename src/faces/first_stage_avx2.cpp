// Built with -mavx2 (and without FMA, which would round differently from OpenCV).
#include <immintrin.h>

#include "faces/first_stage.hpp"

namespace keystone::faces {

namespace {

constexpr int kLanes = 8;

// Table entries at one corner offset for eight windows: consecutive windows from a
// first one, or any eight windows given by their first entries.
struct Consecutive {
  const std::uint32_t* windows;
  __m256i at(std::int32_t offset) const {
    return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(windows + offset));
  }
};
struct Scattered {
  const std::uint32_t* tables;
  __m256i bases;
  __m256i at(std::int32_t offset) const {
    return _mm256_i32gather_epi32(reinterpret_cast<const int*>(tables + offset), bases, 4);
  }
};

// The feature value at eight windows, before variance normalisation, with the
// operation order of the scalar evaluation.
template <typename Windows>
inline __m256 feature_value8(const FlatNode& n, const Windows& windows) {
  const auto box = [&](int k) {
    const std::int32_t* c = n.corner[k];
    const auto at = [&](int i) { return windows.at(c[i]); };
    return _mm256_cvtepi32_ps(_mm256_add_epi32(_mm256_sub_epi32(_mm256_sub_epi32(at(0), at(1)), at(2)), at(3)));
  };
  __m256 value = _mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(n.weight[0]), box(0)),
                               _mm256_mul_ps(_mm256_set1_ps(n.weight[1]), box(1)));
  if (n.weight[2] != 0.f) value = _mm256_add_ps(value, _mm256_mul_ps(_mm256_set1_ps(n.weight[2]), box(2)));
  return value;
}

// The leaf each of eight windows reaches in one tree.
template <typename Windows>
inline __m256 tree_leaf8(const FlatCascade& c, int tree, const Windows& windows, __m256 factor) {
  const FlatNode* nodes = c.nodes + c.tree_first_node[tree];
  const float* leaves = c.leaves + c.tree_first_leaf[tree];
  const int node_count = c.tree_node_count[tree];
  if (node_count == 1) {
    const __m256 value = _mm256_mul_ps(feature_value8(nodes[0], windows), factor);
    const __m256 below = _mm256_cmp_ps(value, _mm256_set1_ps(nodes[0].threshold), _CMP_LT_OQ);
    return _mm256_blendv_ps(_mm256_set1_ps(leaves[-nodes[0].right]), _mm256_set1_ps(leaves[-nodes[0].left]), below);
  }
  // All lanes walk the tree together: children come after their parent, so one pass
  // over the nodes in order takes every lane to its leaf.
  __m256i at = _mm256_setzero_si256();
  for (int n = 0; n < node_count; ++n) {
    const __m256i here = _mm256_cmpeq_epi32(at, _mm256_set1_epi32(n));
    if (_mm256_testz_si256(here, here)) continue;
    const __m256 value = _mm256_mul_ps(feature_value8(nodes[n], windows), factor);
    const __m256 below = _mm256_cmp_ps(value, _mm256_set1_ps(nodes[n].threshold), _CMP_LT_OQ);
    const __m256i next = _mm256_castps_si256(_mm256_blendv_ps(_mm256_castsi256_ps(_mm256_set1_epi32(nodes[n].right)),
                                                              _mm256_castsi256_ps(_mm256_set1_epi32(nodes[n].left)), below));
    at = _mm256_blendv_epi8(at, next, here);
  }
  return _mm256_i32gather_ps(leaves, _mm256_sub_epi32(_mm256_setzero_si256(), at), 4);
}

// The windows (as bits) that one stage rejects. Each lane sums its leaves in double
// in tree order, as OpenCV does for one window.
template <typename Windows>
inline int stage_rejects8(const FlatCascade& c, int stage, const Windows& windows, __m256 factor) {
  __m256d low = _mm256_setzero_pd(), high = _mm256_setzero_pd();
  const int first = c.stage_first_tree[stage], end = first + c.stage_tree_count[stage];
  for (int t = first; t < end; ++t) {
    const __m256 leaf = tree_leaf8(c, t, windows, factor);
    low = _mm256_add_pd(low, _mm256_cvtps_pd(_mm256_castps256_ps128(leaf)));
    high = _mm256_add_pd(high, _mm256_cvtps_pd(_mm256_extractf128_ps(leaf, 1)));
  }
  const __m256d threshold = _mm256_set1_pd(c.stage_threshold[stage]);
  return _mm256_movemask_pd(_mm256_cmp_pd(low, threshold, _CMP_LT_OQ)) |
         (_mm256_movemask_pd(_mm256_cmp_pd(high, threshold, _CMP_LT_OQ)) << 4);
}

}  // namespace

void first_stage_avx2(const FlatCascade& cascade, const std::uint32_t* row_tables, const float* norm, int columns,
                      std::uint8_t* passes) {
  for (int i = 0; i < columns; i += kLanes) {
    const int rejected = stage_rejects8(cascade, 0, Consecutive{row_tables + i}, _mm256_loadu_ps(norm + i));
    for (int k = 0; k < kLanes; ++k) passes[i + k] = ((rejected >> k) & 1) == 0;
  }
}

int later_stages_avx2(const FlatCascade& cascade, const std::uint32_t* windows, const float* norm, int alive,
                      int min_lanes, int& stage) {
  const __m256 factor = _mm256_loadu_ps(norm);
  for (; stage < cascade.stage_count && __builtin_popcount(static_cast<unsigned>(alive)) > min_lanes; ++stage)
    alive &= ~stage_rejects8(cascade, stage, Consecutive{windows}, factor);
  return alive;
}

int stage_of_windows_avx2(const FlatCascade& cascade, int stage, const std::uint32_t* tables, Window* windows, int count) {
  int kept = 0;
  for (int i = 0; i < count; i += kLanes) {
    const int lanes = count - i < kLanes ? count - i : kLanes;
    alignas(32) std::int32_t bases[kLanes];
    alignas(32) float norms[kLanes];
    for (int k = 0; k < kLanes; ++k) {
      const Window& w = windows[i + (k < lanes ? k : 0)];  // spare lanes repeat the first window
      bases[k] = w.base;
      norms[k] = w.norm;
    }
    const Scattered at{tables, _mm256_load_si256(reinterpret_cast<const __m256i*>(bases))};
    const int rejected = stage_rejects8(cascade, stage, at, _mm256_load_ps(norms));
    for (int k = 0; k < lanes; ++k) {
      if (((rejected >> k) & 1) == 0) windows[kept++] = windows[i + k];
    }
  }
  return kept;
}

}  // namespace keystone::faces
