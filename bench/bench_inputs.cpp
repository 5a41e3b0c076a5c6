#include "bench_inputs.hpp"

#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <map>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "keystone/io.hpp"

namespace keystone::bench {

namespace {

constexpr const char* kDefaultLeft = "/usr/share/doc/opencv-doc/examples/data/aloeL.jpg";
constexpr const char* kDefaultRight = "/usr/share/doc/opencv-doc/examples/data/aloeR.jpg";

std::string env_or(const char* name, const char* fallback) {
  const char* value = std::getenv(name);
  return value != nullptr && *value != '\0' ? std::string(value) : std::string(fallback);
}

// The full-size pair, read once.
struct FullPair {
  std::string error;
  Image<Rgb8> left, right;
};

const FullPair& full_pair() {
  static const FullPair pair = [] {
    FullPair p;
    const bool left_set = std::getenv("KEYSTONE_BENCH_LEFT") != nullptr;
    const bool right_set = std::getenv("KEYSTONE_BENCH_RIGHT") != nullptr;
    if (left_set != right_set) {
      p.error = "set both KEYSTONE_BENCH_LEFT and KEYSTONE_BENCH_RIGHT, or neither";
      return p;
    }
    const std::string hint = left_set ? " (from KEYSTONE_BENCH_LEFT/KEYSTONE_BENCH_RIGHT)"
                                      : " (install the Debian package opencv-doc, or set "
                                        "KEYSTONE_BENCH_LEFT and KEYSTONE_BENCH_RIGHT to another pair)";
    for (const std::string& path : {bench_left_path(), bench_right_path()}) {
      std::error_code ec;
      if (!std::filesystem::is_regular_file(path, ec)) {
        p.error = "benchmark input not found: " + path + hint;
        return p;
      }
    }
    try {
      p.left = read_rgb8(bench_left_path());
      p.right = read_rgb8(bench_right_path());
    } catch (const std::exception& e) {
      p.error = std::string("cannot read benchmark input: ") + e.what();
      return p;
    }
    if (p.left.width() != p.right.width() || p.left.height() != p.right.height()) {
      p.error = "benchmark inputs differ in size: " + size_label(p.left.width(), p.left.height()) + " vs " +
                size_label(p.right.width(), p.right.height());
    }
    return p;
  }();
  return pair;
}

}  // namespace

std::string bench_left_path() { return env_or("KEYSTONE_BENCH_LEFT", kDefaultLeft); }
std::string bench_right_path() { return env_or("KEYSTONE_BENCH_RIGHT", kDefaultRight); }

std::string size_label(int width, int height) { return std::to_string(width) + "x" + std::to_string(height); }

cv::Mat to_mat(ImageView<const Rgb8> image) {
  cv::Mat mat(image.height(), image.width(), CV_8UC3);
  for (int y = 0; y < image.height(); ++y) {
    std::memcpy(mat.ptr(y), image.row(y), static_cast<std::size_t>(image.width()) * sizeof(Rgb8));
  }
  return mat;
}

Image<Rgb8> to_image(const cv::Mat& rgb) {
  CV_Assert(rgb.type() == CV_8UC3);
  Image<Rgb8> image(rgb.cols, rgb.rows);
  for (int y = 0; y < rgb.rows; ++y) {
    std::memcpy(image.row(y), rgb.ptr(y), static_cast<std::size_t>(rgb.cols) * sizeof(Rgb8));
  }
  return image;
}

const StereoInput& stereo_input(int width, int height) {
  static std::map<std::pair<int, int>, StereoInput> cache;
  const auto key = std::make_pair(width, height);
  if (const auto it = cache.find(key); it != cache.end()) return it->second;

  StereoInput in;
  in.width = width;
  in.height = height;
  in.left_path = bench_left_path();
  in.right_path = bench_right_path();
  const FullPair& full = full_pair();
  in.error = full.error;
  if (in.ok()) {
    try {
      const cv::Size size(width, height);
      cv::Mat left, right;
      cv::resize(to_mat(full.left), left, size, 0, 0, cv::INTER_AREA);
      cv::resize(to_mat(full.right), right, size, 0, 0, cv::INTER_AREA);
      in.left = to_image(left);
      in.right = to_image(right);
      cv::cvtColor(left, in.left_gray, cv::COLOR_RGB2GRAY);
      cv::cvtColor(right, in.right_gray, cv::COLOR_RGB2GRAY);
    } catch (const std::exception& e) {
      in.error = std::string("cannot prepare benchmark input: ") + e.what();
    }
  }
  return cache.emplace(key, std::move(in)).first->second;
}

}  // namespace keystone::bench
