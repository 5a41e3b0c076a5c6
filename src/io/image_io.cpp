#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "io/codecs.hpp"
#include "keystone/error.hpp"
#include "keystone/io.hpp"

namespace keystone {

namespace fs = std::filesystem;

namespace detail {

void check_dimensions(std::uint64_t width, std::uint64_t height, const std::string& name) {
  if (width == 0 || height == 0) throw InputError(name + ": image is empty (" + std::to_string(width) + "x" + std::to_string(height) + ")");
  if (width > (1u << 20) || height > (1u << 20) || width * height > static_cast<std::uint64_t>(kMaxImagePixels)) {
    throw InputError(name + ": image too large (" + std::to_string(width) + "x" + std::to_string(height) + ")");
  }
}

}  // namespace detail

AnyImage decode_image(std::span<const std::uint8_t> bytes, const std::string& name) {
  if (bytes.empty()) throw InputError(name + ": file is empty");
  if (detail::is_png(bytes)) return detail::decode_png(bytes, name);
  if (detail::is_jpeg(bytes)) return detail::decode_jpeg(bytes, name);
  if (detail::is_pnm(bytes)) return detail::decode_pnm(bytes, name);
  if (detail::is_pfm(bytes)) return detail::decode_pfm(bytes, name);
  throw InputError(name + ": unsupported image format (expected PNG, JPEG, PNM or PFM)");
}

AnyImage read_image(const fs::path& path) { return decode_image(read_file(path), path.string()); }

Photo read_photo(const fs::path& path) {
  AnyImage any = read_image(path);
  if (auto* gray = std::get_if<Image<Gray8>>(&any)) return Photo(std::move(*gray));
  if (auto* rgb = std::get_if<Image<Rgb8>>(&any)) return Photo(std::move(*rgb));
  if (auto* wide = std::get_if<Image<Gray16>>(&any)) {
    Image<Gray8> high(wide->width(), wide->height());
    for (std::size_t i = 0; i < high.size(); ++i) high.data()[i] = static_cast<std::uint8_t>(wide->data()[i] >> 8);
    return Photo(std::move(high));
  }
  throw InputError(path.string() + ": a float image (PFM) cannot be used as a photograph");
}

std::vector<fs::path> photo_files_in(const fs::path& folder) {
  static const std::set<std::string> kPhotoExtensions = {".png", ".jpg", ".jpeg", ".ppm", ".pgm", ".pnm"};
  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (entry.is_regular_file() && kPhotoExtensions.contains(ext)) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

Image<Rgb8> read_rgb8(const fs::path& path) {
  Photo photo = read_photo(path);
  return photo.is_gray() ? photo.to_rgb() : std::move(std::get<Image<Rgb8>>(photo.pixels()));
}

Image<Gray8> read_gray8(const fs::path& path) {
  Photo photo = read_photo(path);
  return photo.is_gray() ? std::move(std::get<Image<Gray8>>(photo.pixels())) : photo.to_gray();
}

namespace {
// Every writer: refuse an empty image, encode in memory, then replace atomically.
template <typename T, typename Encode>
void write_encoded(const fs::path& path, ImageView<const T> image, Encode encode) {
  require(!image.empty(), path.string() + ": refusing to write an empty image");
  write_file_atomically(path, encode(image));
}
// Checked here, not only in the encoder, so that the message names the file.
void require_jpeg_quality(int quality, const fs::path& path) {
  require(quality >= 1 && quality <= 100,
          path.string() + ": JPEG quality " + std::to_string(quality) + " is outside 1..100");
}
const auto kPng = [](auto image) { return detail::encode_png(image); };
const auto kPnm = [](auto image) { return detail::encode_pnm(image); };
}  // namespace

std::vector<std::uint8_t> encode_png(ImageView<const Gray8> image) { return detail::encode_png(image); }
std::vector<std::uint8_t> encode_png(ImageView<const Rgb8> image) { return detail::encode_png(image); }
std::vector<std::uint8_t> encode_png(ImageView<const Gray16> image) { return detail::encode_png(image); }
std::vector<std::uint8_t> encode_pfm(ImageView<const GrayF> disparity) { return detail::encode_pfm(disparity); }

void write_png(const fs::path& path, ImageView<const Gray8> image) { write_encoded(path, image, kPng); }
void write_png(const fs::path& path, ImageView<const Rgb8> image) { write_encoded(path, image, kPng); }
void write_png(const fs::path& path, ImageView<const Gray16> image) { write_encoded(path, image, kPng); }
void write_pnm(const fs::path& path, ImageView<const Gray8> image) { write_encoded(path, image, kPnm); }
void write_pnm(const fs::path& path, ImageView<const Rgb8> image) { write_encoded(path, image, kPnm); }
void write_pnm(const fs::path& path, ImageView<const Gray16> image) { write_encoded(path, image, kPnm); }
void write_jpeg(const fs::path& path, ImageView<const Rgb8> image, int quality) {
  require_jpeg_quality(quality, path);
  write_encoded(path, image, [quality](auto v) { return detail::encode_jpeg(v, quality); });
}
void write_jpeg(const fs::path& path, ImageView<const Gray8> image, int quality) {
  require_jpeg_quality(quality, path);
  write_encoded(path, image, [quality](auto v) { return detail::encode_jpeg(v, quality); });
}

Image<GrayF> read_pfm(const fs::path& path) {
  const auto bytes = read_file(path);
  require(detail::is_pfm(bytes), path.string() + ": not a PFM file");
  return detail::decode_pfm(bytes, path.string());
}

void write_pfm(const fs::path& path, ImageView<const GrayF> disparity) {
  write_encoded(path, disparity, [](auto v) { return detail::encode_pfm(v); });
}

Image<GrayF> read_kitti_disparity(const fs::path& path) {
  AnyImage any = read_image(path);
  const auto* raw = std::get_if<Image<Gray16>>(&any);
  require(raw != nullptr, path.string() + ": a KITTI disparity map must be a 16-bit gray PNG");
  Image<GrayF> disparity(raw->width(), raw->height());
  for (std::size_t i = 0; i < disparity.size(); ++i) {
    const Gray16 v = raw->data()[i];
    disparity.data()[i] = v == 0 ? std::numeric_limits<float>::infinity() : static_cast<float>(v) / 256.0f;
  }
  return disparity;
}

void write_kitti_disparity(const fs::path& path, ImageView<const GrayF> disparity) {
  Image<Gray16> raw(disparity.width(), disparity.height());
  for (int y = 0; y < disparity.height(); ++y) {
    for (int x = 0; x < disparity.width(); ++x) {
      const float d = disparity(x, y);
      const double scaled = std::isfinite(d) ? std::round(static_cast<double>(d) * 256.0) : 0.0;
      raw(x, y) = (scaled >= 1.0 && scaled <= 65535.0) ? static_cast<Gray16>(scaled) : Gray16{0};
    }
  }
  write_png(path, raw.view());
}

}  // namespace keystone
