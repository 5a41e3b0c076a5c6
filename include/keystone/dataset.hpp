// Stereo data sets with ground truth, read in place.
//
// Middlebury layouts understood (folder names as in the shared data set):
//   v2/<scene>               imL.png imR.png groundtruth.png (value / s, s on line 1 of info.txt) nonocc.png
//   2001/<scene>             im2.ppm im6.ppm disp2.pgm (value / 8)
//   2003/<scene>             imL.png imR.png disp2.png (value / 4)
//   2005-2006-third/<scene>  view1.png view5.png disp1.png (value / 3)
//   2014-quarter/<scene>     im0.png im1.png disp0GT.pfm mask0nocc.png
// A ground-truth value of 0 (8-bit layouts) or +inf (PFM) means unknown.
#pragma once

#include <array>
#include <filesystem>
#include <string_view>
#include <optional>
#include <string>
#include <vector>

#include "keystone/image.hpp"

namespace keystone {

// The layouts find_middlebury_scenes understands.
inline constexpr std::array<std::string_view, 5> kMiddleburyLayouts = {"v2", "2001", "2003", "2005-2006-third",
                                                                         "2014-quarter"};

// The data root: $KEYSTONE_DATA if set, else ../shared/data relative to the
// working directory.
std::filesystem::path data_root();

struct SceneRef {
  std::string name;    // "<layout>/<scene>", e.g. "2014-quarter/PianoL"
  std::string layout;  // "v2", "2001", "2003", "2005-2006-third", "2014-quarter"
  std::filesystem::path folder;
  std::filesystem::path left, right;
};

struct StereoScene {
  SceneRef ref;
  Image<Rgb8> left, right;
  Image<GrayF> disparity;   // left-view ground truth in pixels, +inf where unknown
  Image<Gray8> evaluated;   // 255 where known and not occluded (the mask, if the layout has one)
};

// Every scene found under middlebury_root (the folder holding v2/, 2014-quarter/, ...),
// optionally only those whose layout is listed, sorted by name. An unknown layout
// name is an InputError.
std::vector<SceneRef> find_middlebury_scenes(const std::filesystem::path& middlebury_root,
                                             const std::vector<std::string>& layouts = {});
StereoScene load_scene(const SceneRef& ref);

}  // namespace keystone
