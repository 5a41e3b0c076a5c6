#include "keystone/dataset.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>

#include "keystone/error.hpp"
#include "keystone/io.hpp"

namespace keystone {

namespace fs = std::filesystem;

fs::path data_root() {
  if (const char* env = std::getenv("KEYSTONE_DATA"); env != nullptr && *env != '\0') return env;
  return fs::path("..") / "shared" / "data";
}

namespace {

struct Layout {
  const char* name;
  const char* left;
  const char* right;
};
constexpr Layout kLayouts[] = {
    {"v2", "imL.png", "imR.png"},
    {"2001", "im2.ppm", "im6.ppm"},
    {"2003", "imL.png", "imR.png"},
    {"2005-2006-third", "view1.png", "view5.png"},
    {"2014-quarter", "im0.png", "im1.png"},
};
static_assert(std::size(kLayouts) == kMiddleburyLayouts.size(), "one file layout per name in kMiddleburyLayouts");

// 8-bit ground truth: disparity = value / scale, 0 = unknown.
Image<GrayF> scaled_disparity(const fs::path& path, double scale) {
  const Image<Gray8> raw = read_gray8(path);
  Image<GrayF> d(raw.width(), raw.height());
  for (std::size_t i = 0; i < d.size(); ++i) {
    d.data()[i] = raw.data()[i] == 0 ? std::numeric_limits<float>::infinity()
                                     : static_cast<float>(raw.data()[i] / scale);
  }
  return d;
}

double v2_scale(const fs::path& folder) {
  std::ifstream info(folder / "info.txt");
  double scale = 0;
  require(static_cast<bool>(info >> scale) && scale > 0, (folder / "info.txt").string() + ": missing scale factor");
  return scale;
}

}  // namespace

std::vector<SceneRef> find_middlebury_scenes(const fs::path& root, const std::vector<std::string>& layouts) {
  std::error_code ec;
  require(fs::is_directory(root, ec), root.string() + ": no such data folder");
  std::string known;
  for (const Layout& layout : kLayouts) known += (known.empty() ? "" : ", ") + std::string(layout.name);
  for (const std::string& name : layouts) {
    require(std::any_of(std::begin(kLayouts), std::end(kLayouts), [&](const Layout& l) { return name == l.name; }),
            "unknown Middlebury layout '" + name + "' (known: " + known + ")");
  }
  std::vector<SceneRef> scenes;
  for (const Layout& layout : kLayouts) {
    if (!layouts.empty() && std::find(layouts.begin(), layouts.end(), layout.name) == layouts.end()) continue;
    const fs::path dir = root / layout.name;
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (!entry.is_directory() || !fs::exists(entry.path() / layout.left)) continue;
      scenes.push_back({std::string(layout.name) + "/" + entry.path().filename().string(), layout.name, entry.path(),
                        entry.path() / layout.left, entry.path() / layout.right});
    }
  }
  std::sort(scenes.begin(), scenes.end(), [](const SceneRef& a, const SceneRef& b) { return a.name < b.name; });
  return scenes;
}

StereoScene load_scene(const SceneRef& ref) {
  StereoScene s{ref, read_rgb8(ref.left), read_rgb8(ref.right), {}, {}};
  const fs::path& f = ref.folder;
  std::optional<Image<Gray8>> mask;
  if (ref.layout == "v2") {
    s.disparity = scaled_disparity(f / "groundtruth.png", v2_scale(f));
    mask = read_gray8(f / "nonocc.png");
  } else if (ref.layout == "2001") {
    s.disparity = scaled_disparity(f / "disp2.pgm", 8);
  } else if (ref.layout == "2003") {
    s.disparity = scaled_disparity(f / "disp2.png", 4);
  } else if (ref.layout == "2005-2006-third") {
    s.disparity = scaled_disparity(f / "disp1.png", 3);
  } else if (ref.layout == "2014-quarter") {
    s.disparity = read_pfm(f / "disp0GT.pfm");
    mask = read_gray8(f / "mask0nocc.png");
  } else {
    throw InputError(ref.name + ": unknown layout " + ref.layout);
  }
  require(s.disparity.width() == s.left.width() && s.disparity.height() == s.left.height(),
          ref.name + ": ground truth and image differ in size");
  // The mask is read pixel by pixel below: one of another size would be read out of bounds.
  require(!mask || (mask->width() == s.left.width() && mask->height() == s.left.height()),
          ref.name + ": mask and image differ in size");
  s.evaluated = Image<Gray8>(s.left.width(), s.left.height());
  for (int y = 0; y < s.left.height(); ++y) {
    for (int x = 0; x < s.left.width(); ++x) {
      const bool known = std::isfinite(s.disparity(x, y));
      const bool visible = !mask || (*mask)(x, y) == 255;
      s.evaluated(x, y) = (known && visible) ? 255 : 0;
    }
  }
  return s;
}

}  // namespace keystone
