// The Haar feature sets of OpenCV's traincascade (haarfeatures.cpp), in its order:
// for every top-left corner (x, y) and base size (dx, dy), each prototype that fits.
// Weights make every feature a difference of areas whose sum over a flat window is 0.
#include "keystone/cascade_train.hpp"

namespace keystone {

namespace {

HaarFeature make_feature(bool tilted, std::initializer_list<HaarRect> rects) {
  HaarFeature f;
  f.tilted = tilted;
  for (const HaarRect& r : rects) f.rects[static_cast<std::size_t>(f.rect_count++)] = r;
  return f;
}

}  // namespace

std::vector<HaarFeature> haar_features(int window_width, int window_height, HaarFeatureSet set) {
  const int W = window_width, H = window_height;
  const bool extended = set != HaarFeatureSet::basic, tilted = set == HaarFeatureSet::all;
  std::vector<HaarFeature> out;
  for (int x = 0; x < W; ++x) {
    for (int y = 0; y < H; ++y) {
      for (int dx = 1; dx <= W; ++dx) {
        for (int dy = 1; dy <= H; ++dy) {
          if (x + 2 * dx <= W && y + dy <= H)  // edge, left / right
            out.push_back(make_feature(false, {{x, y, 2 * dx, dy, -1}, {x + dx, y, dx, dy, 2}}));
          if (x + dx <= W && y + 2 * dy <= H)  // edge, top / bottom
            out.push_back(make_feature(false, {{x, y, dx, 2 * dy, -1}, {x, y + dy, dx, dy, 2}}));
          if (x + 3 * dx <= W && y + dy <= H)  // vertical line
            out.push_back(make_feature(false, {{x, y, 3 * dx, dy, -1}, {x + dx, y, dx, dy, 3}}));
          if (x + dx <= W && y + 3 * dy <= H)  // horizontal line
            out.push_back(make_feature(false, {{x, y, dx, 3 * dy, -1}, {x, y + dy, dx, dy, 3}}));
          if (extended && x + 4 * dx <= W && y + dy <= H)  // wide vertical line
            out.push_back(make_feature(false, {{x, y, 4 * dx, dy, -1}, {x + dx, y, 2 * dx, dy, 2}}));
          if (extended && x + dx <= W && y + 4 * dy <= H)  // wide horizontal line
            out.push_back(make_feature(false, {{x, y, dx, 4 * dy, -1}, {x, y + dy, dx, 2 * dy, 2}}));
          if (x + 2 * dx <= W && y + 2 * dy <= H)  // checkerboard
            out.push_back(make_feature(
                false, {{x, y, 2 * dx, 2 * dy, -1}, {x, y, dx, dy, 2}, {x + dx, y + dy, dx, dy, 2}}));
          if (extended && x + 3 * dx <= W && y + 3 * dy <= H)  // centre-surround
            out.push_back(make_feature(false, {{x, y, 3 * dx, 3 * dy, -1}, {x + dx, y + dy, dx, dy, 9}}));
          if (!tilted) continue;
          // Tilted rectangles hang from their top corner: (x, y, w, h) spans
          // x - h .. x + w across and y .. y + w + h down.
          if (x + 2 * dx <= W && y + 2 * dx + dy <= H && x - dy >= 0)
            out.push_back(make_feature(true, {{x, y, 2 * dx, dy, -1}, {x, y, dx, dy, 2}}));
          if (x + dx <= W && y + dx + 2 * dy <= H && x - 2 * dy >= 0)
            out.push_back(make_feature(true, {{x, y, dx, 2 * dy, -1}, {x, y, dx, dy, 2}}));
          if (x + 3 * dx <= W && y + 3 * dx + dy <= H && x - dy >= 0)
            out.push_back(make_feature(true, {{x, y, 3 * dx, dy, -1}, {x + dx, y + dx, dx, dy, 3}}));
          if (x + dx <= W && y + dx + 3 * dy <= H && x - 3 * dy >= 0)
            out.push_back(make_feature(true, {{x, y, dx, 3 * dy, -1}, {x - dy, y + dy, dx, dy, 3}}));
          if (x + 4 * dx <= W && y + 4 * dx + dy <= H && x - dy >= 0)
            out.push_back(make_feature(true, {{x, y, 4 * dx, dy, -1}, {x + dx, y + dx, 2 * dx, dy, 2}}));
          if (x + dx <= W && y + dx + 4 * dy <= H && x - 4 * dy >= 0)
            out.push_back(make_feature(true, {{x, y, dx, 4 * dy, -1}, {x - dy, y + dy, dx, 2 * dy, 2}}));
        }
      }
    }
  }
  return out;
}

}  // namespace keystone
