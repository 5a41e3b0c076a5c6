// Images and image views: the currency every Keystone stage trades in.
//
// Image<T> owns its pixels (rows contiguous, stride == width); ImageView<T> is a
// non-owning, strided window onto pixels someone else owns. Stages take views and
// return owning images, so the caller always decides lifetimes. Use a const pixel
// type (ImageView<const Gray8>) for read-only views; an Image converts to both.
// Thread safety: like std::vector: any number of threads may read one image (or views
// of it) at once; a thread writing pixels must be the only one using them.
#pragma once

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace keystone {

using Gray8 = std::uint8_t;
using Gray16 = std::uint16_t;
using GrayF = float;

struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb8&, const Rgb8&) = default;
};
static_assert(sizeof(Rgb8) == 3, "Rgb8 must be tightly packed for interleaved buffers");

// A rectangle of pixels; x, y is the top-left corner.
struct Rect {
  int x = 0, y = 0, width = 0, height = 0;
  friend bool operator==(const Rect&, const Rect&) = default;
};

template <typename T>
class ImageView {
 public:
  using Pixel = T;

  ImageView() = default;
  // stride is in pixels, not bytes.
  ImageView(T* data, int width, int height, std::ptrdiff_t stride)
      : data_(data), width_(width), height_(height), stride_(stride) {
    assert(width >= 0 && height >= 0 && stride >= width);
  }
  // A view of mutable pixels is also a view of const pixels.
  template <typename U>
    requires(std::is_same_v<const U, T> && !std::is_same_v<U, T>)
  ImageView(const ImageView<U>& other)  // NOLINT(google-explicit-constructor)
      : ImageView(other.data(), other.width(), other.height(), other.stride()) {}

  int width() const { return width_; }
  int height() const { return height_; }
  std::ptrdiff_t stride() const { return stride_; }
  bool empty() const { return width_ == 0 || height_ == 0; }
  T* data() const { return data_; }
  T* row(int y) const {
    assert(y >= 0 && y < height_);
    return data_ + y * stride_;
  }
  T& operator()(int x, int y) const {
    assert(x >= 0 && x < width_);
    return row(y)[x];
  }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }
  // A window of this view; the rectangle must lie inside it.
  ImageView sub(Rect r) const {
    assert(r.x >= 0 && r.y >= 0 && r.x + r.width <= width_ && r.y + r.height <= height_);
    return ImageView(data_ + r.y * stride_ + r.x, r.width, r.height, stride_);
  }

 private:
  T* data_ = nullptr;
  int width_ = 0;
  int height_ = 0;
  std::ptrdiff_t stride_ = 0;
};

template <typename T>
class Image {
 public:
  using Pixel = T;

  Image() = default;
  Image(int width, int height, T fill = T{})
      : width_(width), height_(height),
        pixels_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), fill) {
    assert(width >= 0 && height >= 0);
  }
  // A deep copy of any view.
  explicit Image(ImageView<const T> view) : Image(view.width(), view.height()) {
    for (int y = 0; y < height_; ++y) {
      const T* src = view.row(y);
      std::copy(src, src + width_, row(y));
    }
  }

  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return width_ == 0 || height_ == 0; }
  std::size_t size() const { return pixels_.size(); }
  T* data() { return pixels_.data(); }
  const T* data() const { return pixels_.data(); }
  T* row(int y) { return data() + static_cast<std::ptrdiff_t>(y) * width_; }
  const T* row(int y) const { return data() + static_cast<std::ptrdiff_t>(y) * width_; }
  T& operator()(int x, int y) { return row(y)[x]; }
  const T& operator()(int x, int y) const { return row(y)[x]; }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }
  void fill(T value) { std::fill(pixels_.begin(), pixels_.end(), value); }

  ImageView<T> view() { return {data(), width_, height_, width_}; }
  ImageView<const T> view() const { return {data(), width_, height_, width_}; }
  operator ImageView<T>() { return view(); }                  // NOLINT(google-explicit-constructor)
  operator ImageView<const T>() const { return view(); }      // NOLINT(google-explicit-constructor)

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<T> pixels_;
};

// Luma of an RGB pixel, ITU-R BT.601 weights in fixed point (sum 256) so results
// are identical on every platform.
inline Gray8 luma(Rgb8 p) {
  return static_cast<Gray8>((77 * p.r + 150 * p.g + 29 * p.b + 128) >> 8);
}

// "WIDTHxHEIGHT", as messages name image sizes.
std::string size_text(int width, int height);

Image<Gray8> to_gray(ImageView<const Rgb8> rgb);
Image<Rgb8> to_rgb(ImageView<const Gray8> gray);

// Average-pools by an integer factor (>= 1); the last partial row/column is dropped.
template <typename T>
Image<T> downsample(ImageView<const T> image, int factor);

// A photograph as its camera gave it: 8-bit gray or RGB. Gray cameras (KITTI's
// image_00/01, EuRoC's cam0/1) stay gray through rectification and perception,
// which spares expanding every frame to three channels and reducing it again.
class Photo {
 public:
  using Pixels = std::variant<Image<Gray8>, Image<Rgb8>>;

  Photo() = default;
  explicit Photo(Image<Gray8> gray) : pixels_(std::move(gray)) {}
  explicit Photo(Image<Rgb8> rgb) : pixels_(std::move(rgb)) {}

  int width() const;
  int height() const;
  bool is_gray() const { return pixels_.index() == 0; }
  // The pixels of either kind: std::visit them with a generic lambda.
  const Pixels& pixels() const { return pixels_; }
  Pixels& pixels() { return pixels_; }
  // The image of the kind it is (std::bad_variant_access for the other kind).
  const Image<Gray8>& gray() const { return std::get<Image<Gray8>>(pixels_); }
  const Image<Rgb8>& rgb() const { return std::get<Image<Rgb8>>(pixels_); }
  // A copy in the other kind where needed (gray expands to equal channels).
  Image<Gray8> to_gray() const;
  Image<Rgb8> to_rgb() const;

 private:
  Pixels pixels_;
};

// Makes a pair one kind: when one view is colour and the other gray, the gray one
// is expanded to RGB (a pair of files may mix them).
void match_kinds(Photo& left, Photo& right);

}  // namespace keystone
