// Internal: one decoder/encoder per file format, dispatched by io/image_io.cpp.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "keystone/io.hpp"

namespace keystone::detail {

// Refuses empty images and images above kMaxImagePixels, before allocation.
void check_dimensions(std::uint64_t width, std::uint64_t height, const std::string& name);

bool is_png(std::span<const std::uint8_t> bytes);
AnyImage decode_png(std::span<const std::uint8_t> bytes, const std::string& name);
std::vector<std::uint8_t> encode_png(ImageView<const Gray8> image);
std::vector<std::uint8_t> encode_png(ImageView<const Rgb8> image);
std::vector<std::uint8_t> encode_png(ImageView<const Gray16> image);

bool is_jpeg(std::span<const std::uint8_t> bytes);
AnyImage decode_jpeg(std::span<const std::uint8_t> bytes, const std::string& name);
std::vector<std::uint8_t> encode_jpeg(ImageView<const Rgb8> image, int quality);
std::vector<std::uint8_t> encode_jpeg(ImageView<const Gray8> image, int quality);

bool is_pnm(std::span<const std::uint8_t> bytes);
AnyImage decode_pnm(std::span<const std::uint8_t> bytes, const std::string& name);
template <typename T>
std::vector<std::uint8_t> encode_pnm(ImageView<const T> image);

bool is_pfm(std::span<const std::uint8_t> bytes);
Image<GrayF> decode_pfm(std::span<const std::uint8_t> bytes, const std::string& name);
std::vector<std::uint8_t> encode_pfm(ImageView<const GrayF> image);

}  // namespace keystone::detail
