#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <span>

#include "keystone/error.hpp"
#include "keystone/regions.hpp"
#include "keystone/statistics.hpp"

namespace keystone {

void MatchConstraints::validate() const {
  require(!(min_disparity > max_disparity), "matching: min_disparity must not exceed max_disparity");
  require(max_abs_dy >= 0, "matching: max_abs_dy must be non-negative");
  require(max_score_ratio > 0 && max_score_ratio <= 1, "matching: max_score_ratio must be in (0, 1]");
  require(max_color_distance >= 0, "matching: max_color_distance must be non-negative");
  require(max_area_ratio >= 1, "matching: max_area_ratio must be at least 1");
  require(max_signature_rms >= 0, "matching: max_signature_rms must be non-negative");
  require(max_pixel_difference >= 0 && max_pixel_difference <= 1, "matching: max_pixel_difference must be in [0, 1]");
  require(max_dy_deviation >= 0, "matching: max_dy_deviation must be non-negative");
}

namespace {

bool touches_border(const Region& r, int width, int height) {
  return r.bounds.x == 0 || r.bounds.y == 0 || r.bounds.x + r.bounds.width == width ||
         r.bounds.y + r.bounds.height == height;
}

// The geometric and photometric tests that decide whether a pair may be compared.
bool compatible(const Region& l, const Region& r, const MatchConstraints& c) {
  const double d = l.centroid.x - r.centroid.x;
  if (d < c.min_disparity || d > c.max_disparity) return false;
  if (std::abs(l.centroid.y - r.centroid.y) > c.max_abs_dy) return false;
  if (std::max(l.area, r.area) > c.max_area_ratio * std::min(l.area, r.area)) return false;
  for (std::size_t ch = 0; ch < 3; ++ch) {
    if (std::abs(l.mean_color[ch] - r.mean_color[ch]) > c.max_color_distance) return false;
  }
  return true;
}

constexpr double kIncompatible = -1;

// The signature split into blocks of 8 rays. By Cauchy-Schwarz the SSD of two
// signatures is at least sum over blocks of (block sum a - block sum b)^2 / 8, a
// bound that costs 9 operations instead of 72.
constexpr std::size_t kBlock = 8, kBlocks = kSignatureSize / kBlock;
using BlockSums = std::array<float, kBlocks>;

BlockSums block_sums(const Signature& s) {
  BlockSums out{};
  for (std::size_t k = 0; k < static_cast<std::size_t>(kSignatureSize); ++k) out[k / kBlock] += s[k];
  return out;
}

// The SSD of two signatures, or, once it is certain to exceed limit, some value
// above limit: the block bound is tried first, then the sum stops early.
double signature_ssd(const Signature& a, const Signature& b, const BlockSums& ba, const BlockSums& bb, double limit) {
  float bound = 0;
  for (std::size_t i = 0; i < kBlocks; ++i) bound += (ba[i] - bb[i]) * (ba[i] - bb[i]);
  bound /= kBlock;
  if (bound > limit) return bound;
  float sum = 0;
  for (std::size_t i = 0; i < kBlocks; ++i) {
    float lanes[kBlock];  // independent partial sums, so the block vectorises
    for (std::size_t j = 0; j < kBlock; ++j) {
      const float d = a[i * kBlock + j] - b[i * kBlock + j];
      lanes[j] = d * d;
    }
    for (float v : lanes) sum += v;
    if (sum > limit) return sum;
  }
  return sum;
}

// The pixel baseline: the left region's pixels, moved so that the centroids
// coincide, are looked up in the right label image; score = pixels in one region
// but not the other.
class PixelScorer {
 public:
  PixelScorer(const Segmentation& left, const Segmentation& right) : right_(right) {
    pixels_.resize(left.regions.size());
    for (std::size_t i = 0; i < left.regions.size(); ++i) {
      for (const RowExtent& row : left.regions[i].rows) {
        const std::int32_t* line = left.labels.row(row.y);
        for (int x = row.x0; x <= row.x1; ++x) {
          if (line[x] == static_cast<std::int32_t>(i)) pixels_[i].push_back({x, row.y});
        }
      }
    }
  }

  // Pixels that differ, or, once that is certain to exceed limit, some value above it.
  double score(const Segmentation& left, int li, int ri, double limit) const {
    const Region& l = left.regions[static_cast<std::size_t>(li)];
    const Region& r = right_.regions[static_cast<std::size_t>(ri)];
    const int sx = static_cast<int>(std::lround(r.centroid.x - l.centroid.x));
    const int sy = static_cast<int>(std::lround(r.centroid.y - l.centroid.y));
    int overlap = 0, remaining = l.area;
    for (const auto& p : pixels_[static_cast<std::size_t>(li)]) {
      const int x = p.x + sx, y = p.y + sy;
      if (right_.labels.contains(x, y) && right_.labels(x, y) == ri) ++overlap;
      // Even if every remaining pixel overlapped, this many would differ.
      if ((--remaining & 63) == 0 && l.area + r.area - 2 * (overlap + remaining) > limit) break;
    }
    return static_cast<double>(l.area + r.area - 2 * overlap);
  }

 private:
  struct Px {
    int x, y;
  };
  const Segmentation& right_;
  std::vector<std::vector<Px>> pixels_;
};

struct Best {
  int index = -1;
  double score = std::numeric_limits<double>::infinity();
  double second = std::numeric_limits<double>::infinity();
  // Equal scores go to the lower index, so the result does not depend on the
  // order in which candidates are visited.
  void offer(int i, double s) {
    if (s < score || (s == score && i < index)) {
      second = score, score = s, index = i;
    } else if (s < second) {
      second = s;
    }
  }
};


// The regions one side offers to the search: a key per region (see match_regions),
// its centroid row, and whether the constraints let it take part at all.
struct SearchSide {
  std::vector<double> keys, rows;
  std::vector<char> usable;
};

// The best (and, when need_second, second-best) candidate of every query. Exact:
// a pair is only skipped when the lower bound on its score already exceeds the
// score it would have to beat. With a vertical band (finite band), candidates are
// taken from the band of centroid rows around the query, where the constraints
// leave few; without one, in order of key distance until the bound stops the walk.
// score(q, c, limit) returns kIncompatible for pairs the constraints exclude, and
// may return any value above limit once the score is certain to exceed it.
template <typename Bound, typename Score>
std::vector<Best> nearest_partners(const SearchSide& queries, const SearchSide& candidates, double band, Bound bound,
                                   bool need_second, Score score) {
  const bool banded = std::isfinite(band);
  const std::vector<double>& sort_by = banded ? candidates.rows : candidates.keys;
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < candidates.keys.size(); ++i) {
    if (candidates.usable[i]) order.push_back(i);
  }
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return sort_by[a] < sort_by[b]; });
  auto first_at_least = [&](double v) {
    return std::lower_bound(order.begin(), order.end(), v, [&](std::size_t i, double x) { return sort_by[i] < x; });
  };
  std::vector<Best> best(queries.keys.size());
  for (std::size_t q = 0; q < queries.keys.size(); ++q) {
    if (!queries.usable[q]) continue;
    const double k = queries.keys[q];
    Best& b = best[q];
    // The score a candidate must beat: scores above it need not be exact.
    auto limit = [&] { return need_second ? b.second : b.score; };
    auto beaten = [&](std::size_t c) { return bound(k, candidates.keys[c]) > limit(); };
    auto offer = [&](std::size_t c) {
      const double s = score(q, c, limit());
      if (s != kIncompatible) b.offer(static_cast<int>(c), s);
    };
    if (banded) {
      const double row = queries.rows[q];
      for (auto it = first_at_least(row - band); it != order.end() && candidates.rows[*it] <= row + band; ++it) {
        if (!beaten(*it)) offer(*it);
      }
      continue;
    }
    auto up = first_at_least(k), down = up;
    while (up != order.end() || down != order.begin()) {
      const bool take_up =
          down == order.begin() || (up != order.end() && candidates.keys[*up] - k < k - candidates.keys[*(down - 1)]);
      const std::size_t c = take_up ? *up++ : *--down;
      if (beaten(c)) break;  // every candidate left is farther in key
      offer(c);
    }
  }
  return best;
}

}  // namespace

RegionMatches match_regions(const Segmentation& left, const Segmentation& right, RegionMatcher matcher,
                            const MatchConstraints& constraints) {
  constraints.validate();
  const int w = left.labels.width(), h = left.labels.height();
  auto usable = [&](const Region& r) { return !constraints.skip_border_regions || !touches_border(r, w, h); };
  const std::size_t nl = left.regions.size();

  std::optional<PixelScorer> pixels;
  if (matcher == RegionMatcher::pixels) pixels.emplace(left, right);
  std::vector<BlockSums> left_blocks, right_blocks;
  if (matcher == RegionMatcher::signature) {
    for (const Region& r : left.regions) left_blocks.push_back(block_sums(r.signature));
    for (const Region& r : right.regions) right_blocks.push_back(block_sums(r.signature));
  }
  // The score of a compatible pair, exact when it is at most limit (see
  // nearest_partners); kIncompatible for pairs the constraints exclude.
  auto score = [&](std::size_t li, std::size_t ri, double limit) {
    if (!compatible(left.regions[li], right.regions[ri], constraints)) return kIncompatible;
    if (matcher == RegionMatcher::pixels) {
      return pixels->score(left, static_cast<int>(li), static_cast<int>(ri), limit);
    }
    return signature_ssd(left.regions[li].signature, right.regions[ri].signature, left_blocks[li], right_blocks[ri],
                         limit);
  };
  // A key per region and a lower bound on the score from two keys let the search
  // skip most pairs without changing its result: by Cauchy-Schwarz a signature SSD
  // is at least (sum a - sum b)^2 / 72, and at least |area a - area b| pixels differ.
  auto key = [&](const Region& r) {
    if (matcher == RegionMatcher::pixels) return static_cast<double>(r.area);
    double sum = 0;
    for (float v : r.signature) sum += v;
    return sum;
  };
  auto bound = [&](double a, double b) {
    return matcher == RegionMatcher::pixels ? std::abs(a - b) : (a - b) * (a - b) / kSignatureSize;
  };
  auto side = [&](const Segmentation& seg) {
    SearchSide out;
    for (const Region& r : seg.regions) {
      out.keys.push_back(key(r));
      out.rows.push_back(r.centroid.y);
      out.usable.push_back(usable(r));
    }
    return out;
  };
  const SearchSide left_side = side(left), right_side = side(right);

  // The best (and, for the ratio test, second-best) right partner of every left
  // region; with the mutual check also the best left partner of every right region.
  const bool need_second = constraints.max_score_ratio < 1;
  const double band = constraints.max_abs_dy;
  const std::vector<Best> best_right = nearest_partners(left_side, right_side, band, bound, need_second, score);
  std::vector<Best> best_left;
  if (constraints.left_right_check) {
    best_left = nearest_partners(right_side, left_side, band, bound, false,
                                 [&](std::size_t ri, std::size_t li, double limit) { return score(li, ri, limit); });
  }

  std::vector<RegionMatch> matches;
  for (std::size_t li = 0; li < nl; ++li) {
    const Best& b = best_right[li];
    if (b.index < 0) continue;
    if (constraints.left_right_check && best_left[static_cast<std::size_t>(b.index)].index != static_cast<int>(li)) continue;
    // Two equally perfect partners (both scores 0) are as ambiguous as it gets.
    if (need_second && std::isfinite(b.second) && (b.second <= 0 || b.score > constraints.max_score_ratio * b.second)) {
      continue;
    }
    const Region& l = left.regions[li];
    const Region& r = right.regions[static_cast<std::size_t>(b.index)];
    RegionMatch m;
    m.left = static_cast<int>(li);
    m.right = b.index;
    m.score = b.score;
    if (matcher == RegionMatcher::signature) {
      const double rms = std::sqrt(b.score / kSignatureSize);
      if (rms > constraints.max_signature_rms) continue;
      m.similarity = 1.0 / (1.0 + rms);
    } else {
      const double differing = b.score / (l.area + r.area);
      if (differing > constraints.max_pixel_difference) continue;
      m.similarity = 1.0 - differing;
    }
    m.disparity = l.centroid.x - r.centroid.x;
    m.dy = l.centroid.y - r.centroid.y;
    matches.push_back(m);
  }

  RegionMatches result;
  if (!matches.empty()) {
    std::vector<double> dys;
    for (const RegionMatch& m : matches) dys.push_back(m.dy);
    result.vertical_offset = upper_median(std::span<double>(dys));
  }
  for (const RegionMatch& m : matches) {
    if (std::abs(m.dy - result.vertical_offset) <= constraints.max_dy_deviation) result.matches.push_back(m);
  }
  return result;
}

}  // namespace keystone
