// PNG through libpng's simplified API, which reports errors as messages instead of
// longjmp-ing through C++ frames.
#include <png.h>

#include <cstdint>
#include <cstring>
#include <string>

#include "io/codecs.hpp"
#include "keystone/error.hpp"

namespace keystone::detail {

namespace {

struct PngImage {
  png_image image{};
  PngImage() {
    image.version = PNG_IMAGE_VERSION;
  }
  ~PngImage() { png_image_free(&image); }
  PngImage(const PngImage&) = delete;
  PngImage& operator=(const PngImage&) = delete;
};

template <typename T>
T finish_read(PngImage& png, std::uint32_t format, const std::string& name) {
  png.image.format = format;
  T out(static_cast<int>(png.image.width), static_cast<int>(png.image.height));
  if (png_image_finish_read(&png.image, nullptr, out.data(), 0, nullptr) == 0) {
    throw InputError(name + ": corrupt PNG: " + png.image.message);
  }
  return out;
}

template <typename T>
std::vector<std::uint8_t> encode(ImageView<const T> view, std::uint32_t format) {
  PngImage png;
  png.image.width = static_cast<png_uint_32>(view.width());
  png.image.height = static_cast<png_uint_32>(view.height());
  png.image.format = format;
  const auto row_stride = static_cast<png_int_32>(view.stride() * (std::is_same_v<T, Rgb8> ? 3 : 1));
  png_alloc_size_t size = 0;
  if (png_image_write_to_memory(&png.image, nullptr, &size, 0, view.data(), row_stride, nullptr) == 0) {
    throw InputError(std::string("PNG encoding failed: ") + png.image.message);
  }
  std::vector<std::uint8_t> bytes(size);
  if (png_image_write_to_memory(&png.image, bytes.data(), &size, 0, view.data(), row_stride, nullptr) == 0) {
    throw InputError(std::string("PNG encoding failed: ") + png.image.message);
  }
  bytes.resize(size);
  return bytes;
}

}  // namespace

bool is_png(std::span<const std::uint8_t> bytes) {
  static constexpr std::uint8_t kMagic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  return bytes.size() >= 8 && std::memcmp(bytes.data(), kMagic, 8) == 0;
}

AnyImage decode_png(std::span<const std::uint8_t> bytes, const std::string& name) {
  PngImage png;
  if (png_image_begin_read_from_memory(&png.image, bytes.data(), bytes.size()) == 0) {
    throw InputError(name + ": corrupt PNG: " + png.image.message);
  }
  check_dimensions(png.image.width, png.image.height, name);
  // Deflate packs at most 1032 bytes into one (a 258-byte match in two bits), and each
  // row holds a filter byte and at least one bit per pixel: a file shorter than that
  // bound cannot hold the pixels it declares and is refused before they are allocated.
  const std::uint64_t width = png.image.width, height = png.image.height;
  const std::uint64_t least_raw_bytes = height * (1 + (width + 7) / 8);
  require(bytes.size() * std::uint64_t{1032} >= least_raw_bytes,
          name + ": corrupt PNG: too short for its declared " + std::to_string(width) + "x" + std::to_string(height) +
              " pixels");
  const bool colour = (png.image.format & PNG_FORMAT_FLAG_COLOR) != 0;
  const bool wide = (png.image.format & PNG_FORMAT_FLAG_LINEAR) != 0;
  if (wide && !colour) return finish_read<Image<Gray16>>(png, PNG_FORMAT_LINEAR_Y, name);
  // 16-bit colour has no pixel type of its own and becomes 8-bit RGB. Untagged samples
  // are taken as they are, like 8-bit ones: by default libpng takes them for linear
  // light and gamma-encodes them, which brightens every mid-tone (0x4000 -> 136).
  if (wide) png.image.flags |= PNG_IMAGE_FLAG_16BIT_sRGB;
  // Palette images keep their palette's values: gray palettes become gray levels.
  if (colour) return finish_read<Image<Rgb8>>(png, PNG_FORMAT_RGB, name);
  return finish_read<Image<Gray8>>(png, PNG_FORMAT_GRAY, name);
}

std::vector<std::uint8_t> encode_png(ImageView<const Gray8> image) { return encode(image, PNG_FORMAT_GRAY); }
std::vector<std::uint8_t> encode_png(ImageView<const Rgb8> image) { return encode(image, PNG_FORMAT_RGB); }
std::vector<std::uint8_t> encode_png(ImageView<const Gray16> image) { return encode(image, PNG_FORMAT_LINEAR_Y); }

}  // namespace keystone::detail
