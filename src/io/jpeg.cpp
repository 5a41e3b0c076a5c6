// JPEG through the TurboJPEG API of libjpeg-turbo, which reports errors by return
// value rather than by longjmp.
#include <turbojpeg.h>

#include <cstdint>
#include <memory>
#include <string>

#include "io/codecs.hpp"
#include "keystone/error.hpp"

namespace keystone::detail {

namespace {

struct TjDeleter {
  void operator()(void* handle) const { tjDestroy(handle); }
};
using TjHandle = std::unique_ptr<void, TjDeleter>;

template <typename T>
std::vector<std::uint8_t> encode(ImageView<const T> image, int quality, int pixel_format, int subsampling) {
  require(quality >= 1 && quality <= 100, "JPEG quality must be in 1..100");
  TjHandle tj(tjInitCompress());
  if (!tj) throw std::runtime_error("cannot initialise the JPEG encoder");
  unsigned char* out = nullptr;
  unsigned long size = 0;  // NOLINT(google-runtime-int): TurboJPEG's type
  const int pitch = static_cast<int>(image.stride() * static_cast<std::ptrdiff_t>(sizeof(T)));
  if (tjCompress2(tj.get(), reinterpret_cast<const unsigned char*>(image.data()), image.width(), pitch,
                  image.height(), pixel_format, &out, &size, subsampling, quality, TJFLAG_ACCURATEDCT) != 0) {
    tjFree(out);
    throw InputError(std::string("JPEG encoding failed: ") + tjGetErrorStr2(tj.get()));
  }
  std::vector<std::uint8_t> bytes(out, out + size);
  tjFree(out);
  return bytes;
}

}  // namespace

bool is_jpeg(std::span<const std::uint8_t> bytes) {
  return bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF;
}

AnyImage decode_jpeg(std::span<const std::uint8_t> bytes, const std::string& name) {
  TjHandle tj(tjInitDecompress());
  if (!tj) throw std::runtime_error("cannot initialise the JPEG decoder");
  int width = 0, height = 0, subsampling = 0, colorspace = 0;
  if (tjDecompressHeader3(tj.get(), bytes.data(), static_cast<unsigned long>(bytes.size()), &width, &height,
                          &subsampling, &colorspace) != 0) {
    throw InputError(name + ": corrupt JPEG: " + tjGetErrorStr2(tj.get()));
  }
  check_dimensions(static_cast<std::uint64_t>(width), static_cast<std::uint64_t>(height), name);
  // A few bytes can declare a huge image, and libjpeg allocates by the declared size
  // before it reads the data (a progressive JPEG buffers every coefficient, 128 bytes
  // per 8x8 block). Each block takes at least one bit of Huffman-coded data, so a JPEG
  // with fewer bytes than blocks / 8 cannot hold its pixels: refused first.
  const std::int64_t blocks = (std::int64_t{width} + 7) / 8 * ((std::int64_t{height} + 7) / 8);
  require(static_cast<std::int64_t>(bytes.size()) * 8 >= blocks,
          name + ": corrupt JPEG: too short for its declared " + std::to_string(width) + "x" + std::to_string(height) +
              " pixels");
  auto decode = [&](auto image, int pixel_format) -> AnyImage {
    // A truncated stream is a warning to libjpeg (it pads with gray); we refuse it.
    const int flags = TJFLAG_ACCURATEDCT | TJFLAG_STOPONWARNING;
    if (tjDecompress2(tj.get(), bytes.data(), static_cast<unsigned long>(bytes.size()),
                      reinterpret_cast<unsigned char*>(image.data()), width, 0, height, pixel_format, flags) != 0) {
      throw InputError(name + ": corrupt JPEG: " + tjGetErrorStr2(tj.get()));
    }
    return image;
  };
  if (colorspace == TJCS_GRAY) return decode(Image<Gray8>(width, height), TJPF_GRAY);
  return decode(Image<Rgb8>(width, height), TJPF_RGB);
}

std::vector<std::uint8_t> encode_jpeg(ImageView<const Rgb8> image, int quality) {
  return encode(image, quality, TJPF_RGB, TJSAMP_444);
}
std::vector<std::uint8_t> encode_jpeg(ImageView<const Gray8> image, int quality) {
  return encode(image, quality, TJPF_GRAY, TJSAMP_GRAY);
}

}  // namespace keystone::detail
