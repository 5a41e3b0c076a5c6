// Reading and writing images and disparity maps.
//
// Formats are recognised by their content, never by the file name: PNG (libpng),
// JPEG (libjpeg-turbo), binary and ASCII PNM (P2, P3, P5, P6, maxval up to 65535)
// and PFM (one channel, either byte order). Every failure is an InputError whose
// message names the file. Writers encode into memory and then replace the target
// atomically (temporary file + rename), so a failed write never leaves a partial
// file behind and never destroys an existing one.
//
// Thread safety: no state between calls; readers and writers may run on any number
// of threads. Two writes to one path at once leave one complete file (the last rename).
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "keystone/image.hpp"

namespace keystone {

// Images larger than this are refused before any pixel memory is allocated.
inline constexpr std::int64_t kMaxImagePixels = std::int64_t{1} << 28;

// An image as stored in a file: the pixel type follows the file (16-bit colour PNG,
// which has no pixel type of its own, is read as Rgb8).
using AnyImage = std::variant<Image<Gray8>, Image<Rgb8>, Image<Gray16>, Image<GrayF>>;

// Decodes a file of any supported format into its natural pixel type.
AnyImage read_image(const std::filesystem::path& path);
AnyImage decode_image(std::span<const std::uint8_t> bytes, const std::string& name);

// Reads a photograph in the kind the file holds: gray stays gray (16-bit gray to its
// high byte), colour stays RGB; float (PFM) is refused.
Photo read_photo(const std::filesystem::path& path);
// The photographs in a folder (.png .jpg .jpeg .ppm .pgm .pnm, any case), sorted by
// name: the frames of a sequence.
std::vector<std::filesystem::path> photo_files_in(const std::filesystem::path& folder);
// Reads and converts as read_photo, then colour to luma or gray to equal channels.
Image<Rgb8> read_rgb8(const std::filesystem::path& path);
Image<Gray8> read_gray8(const std::filesystem::path& path);

// Writes PNG (8/16-bit gray, RGB), JPEG (8-bit gray, RGB; quality 1..100) or PNM.
void write_png(const std::filesystem::path& path, ImageView<const Gray8> image);
void write_png(const std::filesystem::path& path, ImageView<const Rgb8> image);
void write_png(const std::filesystem::path& path, ImageView<const Gray16> image);
void write_jpeg(const std::filesystem::path& path, ImageView<const Rgb8> image, int quality = 95);
void write_jpeg(const std::filesystem::path& path, ImageView<const Gray8> image, int quality = 95);
void write_pnm(const std::filesystem::path& path, ImageView<const Gray8> image);
void write_pnm(const std::filesystem::path& path, ImageView<const Rgb8> image);
void write_pnm(const std::filesystem::path& path, ImageView<const Gray16> image);

// Disparity maps. Keystone's in-memory convention: float disparity in pixels,
// +infinity where unknown.
//
// PFM (Middlebury): rows stored bottom-up, little-endian written, +inf = unknown.
// Reading accepts either byte order; NaN is read as unknown, -inf is refused.
Image<GrayF> read_pfm(const std::filesystem::path& path);
void write_pfm(const std::filesystem::path& path, ImageView<const GrayF> disparity);
// 16-bit PNG (KITTI): disparity = value / 256, 0 = unknown. Writing rounds to the
// nearest 1/256 px; disparities outside (0, 255.99] are written as unknown.
Image<GrayF> read_kitti_disparity(const std::filesystem::path& path);
void write_kitti_disparity(const std::filesystem::path& path, ImageView<const GrayF> disparity);

// In-memory encoders, for writing several outputs together (write_files_atomically).
std::vector<std::uint8_t> encode_png(ImageView<const Gray8> image);
std::vector<std::uint8_t> encode_png(ImageView<const Rgb8> image);
std::vector<std::uint8_t> encode_png(ImageView<const Gray16> image);
std::vector<std::uint8_t> encode_pfm(ImageView<const GrayF> disparity);

// Whole files, with the same error and atomicity rules as the image writers.
std::vector<std::uint8_t> read_file(const std::filesystem::path& path);
void write_file_atomically(const std::filesystem::path& path, std::span<const std::uint8_t> bytes);
void write_text_atomically(const std::filesystem::path& path, const std::string& text);

// A set of outputs written all or nothing: each goes to a temporary file first, and
// the renames start only once every temporary is complete.
struct OutputFile {
  std::filesystem::path path;
  std::vector<std::uint8_t> bytes;
};
void write_files_atomically(const std::vector<OutputFile>& files);
OutputFile text_file(const std::filesystem::path& path, const std::string& text);

}  // namespace keystone
