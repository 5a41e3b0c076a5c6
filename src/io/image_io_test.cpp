// Reading and writing images and disparity maps: round trips, byte layouts,
// refusal of bad input, and atomic writes.
#include "keystone/io.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "keystone/error.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

namespace fs = std::filesystem;
using test_support::append_be32;
using test_support::append_png_chunk;
using test_support::bytes_of;
using test_support::looks_like_temporary;
using test_support::png_declaring;
using test_support::read_bytes;
using test_support::read_string;
using test_support::TempDir;
using test_support::throws_input_error;
using test_support::write_bytes;
using test_support::write_string;

using namespace std::string_literals;

constexpr float kInf = std::numeric_limits<float>::infinity();

// ---- Test images ------------------------------------------------------------------

Image<Gray8> random_gray(int width, int height, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> v(0, 255);
  Image<Gray8> image(width, height);
  for (std::size_t i = 0; i < image.size(); ++i) image.data()[i] = static_cast<Gray8>(v(rng));
  return image;
}

Image<Rgb8> random_rgb(int width, int height, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> v(0, 255);
  Image<Rgb8> image(width, height);
  for (std::size_t i = 0; i < image.size(); ++i) {
    image.data()[i] = {static_cast<std::uint8_t>(v(rng)), static_cast<std::uint8_t>(v(rng)),
                       static_cast<std::uint8_t>(v(rng))};
  }
  return image;
}

Image<Gray16> random_gray16(int width, int height, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> v(0, 65535);
  Image<Gray16> image(width, height);
  for (std::size_t i = 0; i < image.size(); ++i) image.data()[i] = static_cast<Gray16>(v(rng));
  // The extremes and values that differ only in the low byte.
  image.data()[0] = 0;
  image.data()[1] = 65535;
  image.data()[2] = 1;
  image.data()[3] = 256;
  return image;
}

// Smooth colour gradients: what JPEG is built for.
Image<Rgb8> smooth_rgb(int width, int height) {
  Image<Rgb8> image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image(x, y) = {static_cast<std::uint8_t>(40 + 160 * x / width), static_cast<std::uint8_t>(30 + 180 * y / height),
                     static_cast<std::uint8_t>(100 + 50 * std::sin(0.05 * (x + y)))};
    }
  }
  return image;
}

template <typename T>
::testing::AssertionResult same_pixels(ImageView<const T> a, ImageView<const T> b) {
  if (a.width() != b.width() || a.height() != b.height()) {
    return ::testing::AssertionFailure() << "sizes differ: " << a.width() << "x" << a.height() << " vs " << b.width()
                                         << "x" << b.height();
  }
  for (int y = 0; y < a.height(); ++y) {
    for (int x = 0; x < a.width(); ++x) {
      if (!(a(x, y) == b(x, y))) return ::testing::AssertionFailure() << "pixels differ at " << x << "," << y;
    }
  }
  return ::testing::AssertionSuccess();
}

// The decoded image, which must have pixel type T.
template <typename T>
Image<T> as(AnyImage any) {
  auto* image = std::get_if<Image<T>>(&any);
  if (image == nullptr) {
    throw std::runtime_error("the decoded image has another pixel type (variant index " + std::to_string(any.index()) + ")");
  }
  return std::move(*image);
}

double mean_abs_error(ImageView<const Rgb8> a, ImageView<const Rgb8> b) {
  double sum = 0;
  for (int y = 0; y < a.height(); ++y) {
    for (int x = 0; x < a.width(); ++x) {
      sum += std::abs(a(x, y).r - b(x, y).r) + std::abs(a(x, y).g - b(x, y).g) + std::abs(a(x, y).b - b(x, y).b);
    }
  }
  return sum / (3.0 * a.width() * a.height());
}

std::vector<std::uint8_t> word_bytes(std::uint32_t bits, bool little_endian) {
  std::vector<std::uint8_t> out;
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(bits >> (8 * (little_endian ? i : 3 - i))));
  return out;
}

std::vector<std::uint8_t> float_bytes(float v, bool little_endian) {
  return word_bytes(std::bit_cast<std::uint32_t>(v), little_endian);
}

void append(std::vector<std::uint8_t>& to, const std::vector<std::uint8_t>& bytes) {
  to.insert(to.end(), bytes.begin(), bytes.end());
}

// A PFM file assembled by hand; values are given top row first, as in memory.
std::vector<std::uint8_t> handmade_pfm(int width, int height, const std::vector<float>& top_down, bool little_endian) {
  std::vector<std::uint8_t> file = bytes_of("Pf\n" + std::to_string(width) + " " + std::to_string(height) + "\n" +
                                            (little_endian ? "-1.0" : "1.0") + "\n");
  for (int y = height - 1; y >= 0; --y) {
    for (int x = 0; x < width; ++x) append(file, float_bytes(top_down[static_cast<std::size_t>(y * width + x)], little_endian));
  }
  return file;
}

// A complete PNG assembled by hand, for layouts Keystone's writer never produces.
// samples: the packed rows (16-bit samples big-endian), without filter bytes; the
// image data is stored in an uncompressed deflate block. chunks (type, data) go
// between IHDR and IDAT: PLTE, gAMA, sRGB...
using PngChunks = std::vector<std::pair<std::string, std::vector<std::uint8_t>>>;
std::vector<std::uint8_t> handmade_png(std::uint32_t width, std::uint32_t height, std::uint8_t bit_depth,
                                       std::uint8_t colour_type, const std::vector<std::uint8_t>& samples,
                                       const PngChunks& chunks = {}) {
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<std::uint8_t> ihdr;
  append_be32(ihdr, width);
  append_be32(ihdr, height);
  append(ihdr, {bit_depth, colour_type, 0, 0, 0});
  append_png_chunk(png, "IHDR", ihdr);
  for (const auto& [type, data] : chunks) append_png_chunk(png, type.c_str(), data);
  const std::size_t row_bytes = samples.size() / height;
  std::vector<std::uint8_t> raw;
  for (std::size_t y = 0; y < height; ++y) {
    raw.push_back(0);  // filter type: none
    raw.insert(raw.end(), samples.begin() + static_cast<std::ptrdiff_t>(y * row_bytes),
               samples.begin() + static_cast<std::ptrdiff_t>((y + 1) * row_bytes));
  }
  // zlib header, one final stored block (raw.size() < 65536 here), Adler-32.
  std::vector<std::uint8_t> zlib = {0x78, 0x01, 0x01};
  const auto n = static_cast<std::uint16_t>(raw.size());
  append(zlib, {static_cast<std::uint8_t>(n & 0xFF), static_cast<std::uint8_t>(n >> 8),
                static_cast<std::uint8_t>(~n & 0xFF), static_cast<std::uint8_t>((~n >> 8) & 0xFF)});
  append(zlib, raw);
  std::uint32_t a = 1, b = 0;
  for (std::uint8_t c : raw) a = (a + c) % 65521, b = (b + a) % 65521;
  append_be32(zlib, b << 16 | a);
  append_png_chunk(png, "IDAT", zlib);
  append_png_chunk(png, "IEND", {});
  return png;
}

// ---- PNG ------------------------------------------------------------------------------

TEST(Png, Gray8RoundTripIsExact) {
  TempDir dir;
  const Image<Gray8> image = random_gray(37, 23, 1);
  write_png(dir / "gray.png", image);
  const auto bytes = read_bytes(dir / "gray.png");
  ASSERT_GE(bytes.size(), 8u);
  EXPECT_EQ(bytes[1], 'P');
  EXPECT_EQ(bytes[2], 'N');
  EXPECT_EQ(bytes[3], 'G');
  const AnyImage any = read_image(dir / "gray.png");
  EXPECT_TRUE(same_pixels<Gray8>(as<Gray8>(any), image));
}

TEST(Png, RgbRoundTripIsExact) {
  TempDir dir;
  const Image<Rgb8> image = random_rgb(29, 31, 2);
  write_png(dir / "rgb.png", image);
  const AnyImage any = read_image(dir / "rgb.png");
  EXPECT_TRUE(same_pixels<Rgb8>(as<Rgb8>(any), image));
  EXPECT_TRUE(same_pixels<Rgb8>(read_rgb8(dir / "rgb.png"), image));
}

TEST(Png, Gray16RoundTripIsExact) {
  TempDir dir;
  const Image<Gray16> image = random_gray16(41, 17, 3);
  write_png(dir / "wide.png", image);
  const AnyImage any = read_image(dir / "wide.png");
  EXPECT_TRUE(same_pixels<Gray16>(as<Gray16>(any), image));
}

TEST(Png, WritesStridedSubViews) {
  TempDir dir;
  const Image<Rgb8> rgb = random_rgb(40, 30, 4);
  const ImageView<const Rgb8> rgb_sub = rgb.view().sub({3, 5, 17, 11});
  write_png(dir / "rgb.png", rgb_sub);
  EXPECT_TRUE(same_pixels<Rgb8>(as<Rgb8>(read_image(dir / "rgb.png")), rgb_sub));

  const Image<Gray8> gray = random_gray(40, 30, 5);
  const ImageView<const Gray8> gray_sub = gray.view().sub({7, 2, 13, 19});
  write_png(dir / "gray.png", gray_sub);
  EXPECT_TRUE(same_pixels<Gray8>(as<Gray8>(read_image(dir / "gray.png")), gray_sub));

  const Image<Gray16> wide = random_gray16(40, 30, 6);
  const ImageView<const Gray16> wide_sub = wide.view().sub({1, 1, 21, 9});
  write_png(dir / "wide.png", wide_sub);
  EXPECT_TRUE(same_pixels<Gray16>(as<Gray16>(read_image(dir / "wide.png")), wide_sub));
}

TEST(Png, ConversionsOnRead) {
  TempDir dir;
  const Image<Gray8> gray = random_gray(8, 6, 7);
  write_png(dir / "gray.png", gray);
  EXPECT_TRUE(same_pixels<Rgb8>(read_rgb8(dir / "gray.png"), to_rgb(gray)));

  const Image<Rgb8> rgb = random_rgb(8, 6, 8);
  write_png(dir / "rgb.png", rgb);
  EXPECT_TRUE(same_pixels<Gray8>(read_gray8(dir / "rgb.png"), to_gray(rgb)));

  const Image<Gray16> wide = random_gray16(8, 6, 9);
  write_png(dir / "wide.png", wide);
  const Image<Gray8> high = read_gray8(dir / "wide.png");
  ASSERT_EQ(high.size(), wide.size());
  for (std::size_t i = 0; i < wide.size(); ++i) EXPECT_EQ(high.data()[i], wide.data()[i] >> 8) << i;
}

// 16-bit files from other programs carry no gamma tag: the samples must come back
// as they are, not run through a gamma curve.
TEST(Png, UntaggedSixteenBitGrayIsExact) {
  TempDir dir;
  write_bytes(dir / "kitti.png", handmade_png(3, 1, 16, 0, {0x00, 0x00, 0x80, 0x00, 0x12, 0x34}));
  const Image<Gray16> image = as<Gray16>(read_image(dir / "kitti.png"));
  ASSERT_EQ(image.width(), 3);
  EXPECT_EQ(image(0, 0), 0);
  EXPECT_EQ(image(1, 0), 0x8000);
  EXPECT_EQ(image(2, 0), 0x1234);
  const Image<GrayF> disparity = read_kitti_disparity(dir / "kitti.png");
  EXPECT_TRUE(std::isinf(disparity(0, 0)));
  EXPECT_EQ(disparity(1, 0), 128.0f);
  EXPECT_EQ(disparity(2, 0), 0x1234 / 256.0f);
}

// 16-bit colour has no pixel type of its own: it is read as 8-bit RGB, each sample
// reduced to 8 bits (within rounding of its high byte), never gamma-encoded.
TEST(Png, SixteenBitColourIsReducedToEightBitsWithoutAGammaCurve) {
  TempDir dir;
  const std::array<std::uint16_t, 6> samples = {0x8000, 0x4000, 0xFFFF, 0x0000, 0x1234, 0xC0DE};
  std::vector<std::uint8_t> bytes;
  for (std::uint16_t v : samples) append(bytes, {static_cast<std::uint8_t>(v >> 8), static_cast<std::uint8_t>(v & 0xFF)});
  write_bytes(dir / "untagged.png", handmade_png(2, 1, 16, 2, bytes));
  write_bytes(dir / "srgb.png", handmade_png(2, 1, 16, 2, bytes, {{"sRGB", {0}}}));
  for (const char* name : {"untagged.png", "srgb.png"}) {
    const Image<Rgb8> image = as<Rgb8>(read_image(dir / name));
    ASSERT_EQ(image.width(), 2) << name;
    ASSERT_EQ(image.height(), 1) << name;
    const std::array<int, 6> got = {image(0, 0).r, image(0, 0).g, image(0, 0).b,
                                    image(1, 0).r, image(1, 0).g, image(1, 0).b};
    for (std::size_t i = 0; i < samples.size(); ++i) {
      EXPECT_NEAR(got[i], samples[i] >> 8, 1) << name << ": sample " << std::hex << samples[i];
    }
    EXPECT_TRUE(same_pixels<Rgb8>(read_rgb8(dir / name), image)) << name;
  }
}

// Middlebury v2 ground truth and masks are palette and 1-bit images, some with a
// gAMA chunk of 1/2.2: the values must survive exactly.
TEST(Png, PaletteAndLowBitDepthImagesKeepTheirValues) {
  TempDir dir;
  const std::vector<std::uint8_t> gray_palette = {0, 0, 0, 224, 224, 224, 176, 176, 176, 96, 96, 96};
  std::vector<std::uint8_t> gama;
  append_be32(gama, 45454);
  // 4-bit indices 0 1 2 3 / 3 2 1 0, two rows of four pixels.
  write_bytes(dir / "groundtruth.png", handmade_png(4, 2, 4, 3, {0x01, 0x23, 0x32, 0x10},
                                                    {{"gAMA", gama}, {"PLTE", gray_palette}}));
  const Image<Gray8> gray = read_gray8(dir / "groundtruth.png");
  ASSERT_EQ(gray.width(), 4);
  ASSERT_EQ(gray.height(), 2);
  const Gray8 expected[8] = {0, 224, 176, 96, 96, 176, 224, 0};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(gray.data()[i], expected[i]) << i;

  const std::vector<std::uint8_t> colour_palette = {255, 0, 0, 0, 128, 255, 10, 20, 30};
  write_bytes(dir / "colour.png", handmade_png(3, 1, 8, 3, {2, 1, 0}, {{"PLTE", colour_palette}}));
  const Image<Rgb8> rgb = read_rgb8(dir / "colour.png");
  ASSERT_EQ(rgb.width(), 3);
  EXPECT_EQ(rgb(0, 0), (Rgb8{10, 20, 30}));
  EXPECT_EQ(rgb(1, 0), (Rgb8{0, 128, 255}));
  EXPECT_EQ(rgb(2, 0), (Rgb8{255, 0, 0}));

  write_bytes(dir / "mask.png", handmade_png(10, 1, 1, 0, {0xA5, 0x80}));  // 1010 0101 10
  const Image<Gray8> mask = as<Gray8>(read_image(dir / "mask.png"));
  ASSERT_EQ(mask.width(), 10);
  const Gray8 bits[10] = {255, 0, 255, 0, 0, 255, 0, 255, 255, 0};
  for (int x = 0; x < 10; ++x) EXPECT_EQ(mask(x, 0), bits[x]) << x;
}

TEST(Png, FormatIsRecognisedByContentNotName) {
  TempDir dir;
  const Image<Gray8> image = random_gray(5, 4, 10);
  write_png(dir / "misnamed.jpg", image);
  EXPECT_TRUE(same_pixels<Gray8>(as<Gray8>(read_image(dir / "misnamed.jpg")), image));
}

// ---- JPEG -----------------------------------------------------------------------------

TEST(Jpeg, RgbRoundTripIsClose) {
  TempDir dir;
  const Image<Rgb8> image = smooth_rgb(67, 45);  // not a multiple of the 8x8 block size
  write_jpeg(dir / "photo.jpg", image, 95);
  const auto bytes = read_bytes(dir / "photo.jpg");
  ASSERT_GE(bytes.size(), 3u);
  EXPECT_EQ(bytes[0], 0xFF);
  EXPECT_EQ(bytes[1], 0xD8);
  const Image<Rgb8>& back = as<Rgb8>(read_image(dir / "photo.jpg"));
  ASSERT_EQ(back.width(), 67);
  ASSERT_EQ(back.height(), 45);
  EXPECT_LT(mean_abs_error(back, image), 1.5);
}

TEST(Jpeg, QualityChangesTheResult) {
  TempDir dir;
  const Image<Rgb8> image = random_rgb(32, 32, 11);
  write_jpeg(dir / "q95.jpg", image, 95);
  write_jpeg(dir / "q10.jpg", image, 10);
  EXPECT_LT(fs::file_size(dir / "q10.jpg"), fs::file_size(dir / "q95.jpg"));
  const double error95 = mean_abs_error(read_rgb8(dir / "q95.jpg"), image);
  const double error10 = mean_abs_error(read_rgb8(dir / "q10.jpg"), image);
  EXPECT_LT(error95, error10);
}

TEST(Jpeg, GrayRoundTripIsCloseAndStaysGray) {
  TempDir dir;
  const Image<Gray8> image = to_gray(smooth_rgb(50, 38));
  write_jpeg(dir / "gray.jpg", image, 95);
  const Image<Gray8>& back = as<Gray8>(read_image(dir / "gray.jpg"));
  ASSERT_EQ(back.width(), 50);
  ASSERT_EQ(back.height(), 38);
  double sum = 0;
  for (std::size_t i = 0; i < image.size(); ++i) sum += std::abs(back.data()[i] - image.data()[i]);
  EXPECT_LT(sum / static_cast<double>(image.size()), 1.5);
}

TEST(Jpeg, WritesStridedSubViews) {
  TempDir dir;
  const Image<Rgb8> image = smooth_rgb(80, 60);
  const ImageView<const Rgb8> sub = image.view().sub({10, 7, 33, 25});
  write_jpeg(dir / "sub.jpg", sub, 95);
  const Image<Rgb8> back = read_rgb8(dir / "sub.jpg");
  ASSERT_EQ(back.width(), 33);
  ASSERT_EQ(back.height(), 25);
  EXPECT_LT(mean_abs_error(back, sub), 1.5);
}

TEST(Jpeg, QualityOutOfRangeIsRefused) {
  TempDir dir;
  const Image<Rgb8> image = smooth_rgb(8, 8);
  const fs::path path = dir / "bad.jpg";
  EXPECT_TRUE(throws_input_error([&] { write_jpeg(path, image, 0); }, path.string()));
  EXPECT_TRUE(throws_input_error([&] { write_jpeg(path, image, 101); }, path.string()));
  EXPECT_TRUE(throws_input_error([&] { write_jpeg(path, to_gray(image), -5); }, path.string()));
  EXPECT_FALSE(fs::exists(path));
  EXPECT_NO_THROW(write_jpeg(path, image, 1));
  EXPECT_NO_THROW(write_jpeg(path, image, 100));
}

// ---- PNM -------------------------------------------------------------------------------

TEST(Pnm, P5RoundTripAndLayout) {
  TempDir dir;
  Image<Gray8> image(3, 2);
  const Gray8 values[6] = {0, 1, 2, 128, 254, 255};
  for (int i = 0; i < 6; ++i) image.data()[i] = values[i];
  write_pnm(dir / "gray.pgm", image);
  const std::vector<std::uint8_t> expected = {'P', '5', '\n', '3', ' ', '2', '\n', '2', '5', '5', '\n',
                                              0, 1, 2, 128, 254, 255};
  EXPECT_EQ(read_bytes(dir / "gray.pgm"), expected);
  EXPECT_TRUE(same_pixels<Gray8>(as<Gray8>(read_image(dir / "gray.pgm")), image));

  const Image<Gray8> big = random_gray(31, 19, 12);
  write_pnm(dir / "big.pgm", big);
  EXPECT_TRUE(same_pixels<Gray8>(as<Gray8>(read_image(dir / "big.pgm")), big));
}

TEST(Pnm, P6RoundTripAndLayout) {
  TempDir dir;
  Image<Rgb8> image(2, 1);
  image(0, 0) = {1, 2, 3};
  image(1, 0) = {250, 251, 252};
  write_pnm(dir / "rgb.ppm", image);
  const std::vector<std::uint8_t> expected = {'P', '6', '\n', '2', ' ', '1', '\n', '2', '5', '5', '\n',
                                              1, 2, 3, 250, 251, 252};
  EXPECT_EQ(read_bytes(dir / "rgb.ppm"), expected);

  const Image<Rgb8> big = random_rgb(23, 29, 13);
  write_pnm(dir / "big.ppm", big.view().sub({2, 3, 17, 20}));
  EXPECT_TRUE(same_pixels<Rgb8>(as<Rgb8>(read_image(dir / "big.ppm")), big.view().sub({2, 3, 17, 20})));
}

TEST(Pnm, SixteenBitP5IsBigEndian) {
  TempDir dir;
  Image<Gray16> image(2, 1);
  image(0, 0) = 0x1234;
  image(1, 0) = 0xFF01;
  write_pnm(dir / "wide.pgm", image);
  const std::vector<std::uint8_t> expected = {'P', '5', '\n', '2', ' ', '1', '\n', '6', '5', '5', '3', '5', '\n',
                                              0x12, 0x34, 0xFF, 0x01};
  EXPECT_EQ(read_bytes(dir / "wide.pgm"), expected);

  const Image<Gray16> big = random_gray16(19, 13, 14);
  write_pnm(dir / "big.pgm", big);
  EXPECT_TRUE(same_pixels<Gray16>(as<Gray16>(read_image(dir / "big.pgm")), big));
}

TEST(Pnm, DecodesHandWrittenAsciiP2) {
  TempDir dir;
  write_string(dir / "ascii.pgm", "P2\n# a comment\n3 2 # another\n255\n0 1 2\n 253\t254\n255\n");
  const Image<Gray8>& image = as<Gray8>(read_image(dir / "ascii.pgm"));
  ASSERT_EQ(image.width(), 3);
  ASSERT_EQ(image.height(), 2);
  const Gray8 expected[6] = {0, 1, 2, 253, 254, 255};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(image.data()[i], expected[i]) << i;
}

TEST(Pnm, DecodesHandWrittenAsciiP3) {
  TempDir dir;
  write_string(dir / "ascii.ppm", "P3\n2 2\n255\n255 0 0   0 255 0\n0 0 255   10 20 30\n");
  const Image<Rgb8>& image = as<Rgb8>(read_image(dir / "ascii.ppm"));
  ASSERT_EQ(image.width(), 2);
  ASSERT_EQ(image.height(), 2);
  EXPECT_EQ(image(0, 0), (Rgb8{255, 0, 0}));
  EXPECT_EQ(image(1, 0), (Rgb8{0, 255, 0}));
  EXPECT_EQ(image(0, 1), (Rgb8{0, 0, 255}));
  EXPECT_EQ(image(1, 1), (Rgb8{10, 20, 30}));
}

TEST(Pnm, SmallMaxvalIsRescaledToTheFullRange) {
  TempDir dir;
  write_string(dir / "ascii15.pgm", "P2\n4 1\n15\n0 1 8 15\n");
  const Image<Gray8>& ascii = as<Gray8>(read_image(dir / "ascii15.pgm"));
  ASSERT_EQ(ascii.width(), 4);
  EXPECT_EQ(ascii(0, 0), 0);
  EXPECT_EQ(ascii(1, 0), 17);
  EXPECT_EQ(ascii(2, 0), 136);
  EXPECT_EQ(ascii(3, 0), 255);

  std::vector<std::uint8_t> binary = bytes_of("P5\n3 1\n100\n");
  append(binary, {0, 50, 100});
  write_bytes(dir / "binary100.pgm", binary);
  const Image<Gray8>& scaled = as<Gray8>(read_image(dir / "binary100.pgm"));
  EXPECT_EQ(scaled(0, 0), 0);
  EXPECT_EQ(scaled(1, 0), 128);  // 50 * 255 / 100 = 127.5, rounded
  EXPECT_EQ(scaled(2, 0), 255);

  write_string(dir / "ascii1023.pgm", "P2\n2 1\n1023\n1023 0\n");
  const Image<Gray16>& wide = as<Gray16>(read_image(dir / "ascii1023.pgm"));
  EXPECT_EQ(wide(0, 0), 65535);
  EXPECT_EQ(wide(1, 0), 0);
}

// ---- PFM ------------------------------------------------------------------------------

TEST(Pfm, RowsAreStoredBottomUpLittleEndian) {
  TempDir dir;
  Image<GrayF> image(2, 2);
  image(0, 0) = 1.0f;
  image(1, 0) = 2.0f;
  image(0, 1) = 3.0f;
  image(1, 1) = kInf;
  write_pfm(dir / "d.pfm", image);
  std::vector<std::uint8_t> expected = bytes_of("Pf\n2 2\n-1\n");
  for (float v : {3.0f, kInf, 1.0f, 2.0f}) append(expected, float_bytes(v, true));
  EXPECT_EQ(read_bytes(dir / "d.pfm"), expected);
}

TEST(Pfm, RoundTripPreservesValuesAndInfinity) {
  TempDir dir;
  Image<GrayF> image(5, 3);
  const float values[15] = {0.0f, 1.5f, -2.25f, 1e-7f, 3.4e38f, kInf, 17.0f, 255.5f, 0.125f, -0.0f,
                            1000.0f, kInf, 42.0f, 7.75f, 1.0f / 3.0f};
  for (int i = 0; i < 15; ++i) image.data()[i] = values[i];
  write_pfm(dir / "d.pfm", image);
  const Image<GrayF> back = read_pfm(dir / "d.pfm");
  ASSERT_EQ(back.width(), 5);
  ASSERT_EQ(back.height(), 3);
  for (int i = 0; i < 15; ++i) {
    EXPECT_EQ(std::bit_cast<std::uint32_t>(back.data()[i]), std::bit_cast<std::uint32_t>(values[i])) << i;
  }
  EXPECT_TRUE(same_pixels<GrayF>(as<GrayF>(read_image(dir / "d.pfm")), back));
}

TEST(Pfm, ReadsBothByteOrders) {
  TempDir dir;
  const std::vector<float> values = {1.0f, -2.5f, 3.25f, kInf, 100.0f, 0.5f};  // 3x2, top row first
  write_bytes(dir / "little.pfm", handmade_pfm(3, 2, values, true));
  write_bytes(dir / "big.pfm", handmade_pfm(3, 2, values, false));
  for (const char* name : {"little.pfm", "big.pfm"}) {
    const Image<GrayF> image = read_pfm(dir / name);
    ASSERT_EQ(image.width(), 3) << name;
    ASSERT_EQ(image.height(), 2) << name;
    for (std::size_t i = 0; i < values.size(); ++i) EXPECT_EQ(image.data()[i], values[i]) << name << " " << i;
  }
}

TEST(Pfm, NanIsReadAsUnknown) {
  TempDir dir;
  std::vector<std::uint8_t> file = bytes_of("Pf\n4 1\n-1\n");
  append(file, float_bytes(std::numeric_limits<float>::quiet_NaN(), true));
  append(file, float_bytes(-std::numeric_limits<float>::quiet_NaN(), true));
  append(file, word_bytes(0x7F800001u, true));  // a signalling NaN
  append(file, float_bytes(2.0f, true));
  write_bytes(dir / "nan.pfm", file);
  const Image<GrayF> image = read_pfm(dir / "nan.pfm");
  ASSERT_EQ(image.width(), 4);
  for (int x = 0; x < 3; ++x) {
    EXPECT_TRUE(std::isinf(image(x, 0)) && image(x, 0) > 0) << x << ": " << image(x, 0);
  }
  EXPECT_EQ(image(3, 0), 2.0f);
}

// -inf means nothing in a disparity map (+inf is unknown): refused, naming the pixel.
TEST(Pfm, MinusInfinityIsRefused) {
  TempDir dir;
  write_bytes(dir / "minus.pfm", handmade_pfm(2, 2, {1.0f, 2.0f, -std::numeric_limits<float>::infinity(), 3.0f}, true));
  EXPECT_TRUE(throws_input_error([&] { read_pfm(dir / "minus.pfm"); }, "-infinity at pixel (0, 1)"));
  EXPECT_TRUE(throws_input_error([&] { read_image(dir / "minus.pfm"); }, "-infinity"));
}

TEST(Pfm, WritesStridedSubViews) {
  TempDir dir;
  Image<GrayF> image(6, 5);
  for (std::size_t i = 0; i < image.size(); ++i) image.data()[i] = static_cast<float>(i) * 0.5f;
  const ImageView<const GrayF> sub = image.view().sub({1, 2, 4, 3});
  write_pfm(dir / "sub.pfm", sub);
  EXPECT_TRUE(same_pixels<GrayF>(read_pfm(dir / "sub.pfm"), sub));
}

// ---- KITTI disparity ------------------------------------------------------------------

TEST(Kitti, RoundTripInStepsOfOneOver256) {
  TempDir dir;
  Image<GrayF> disparity(3, 2);
  const float values[6] = {0.5f, 1.25f, 100.0f, 255.99609375f /* 65535 / 256 */, 1.0f / 256, kInf};
  for (int i = 0; i < 6; ++i) disparity.data()[i] = values[i];
  write_kitti_disparity(dir / "d.png", disparity);

  const Image<Gray16>& raw = as<Gray16>(read_image(dir / "d.png"));
  const Gray16 expected_raw[6] = {128, 320, 25600, 65535, 1, 0};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(raw.data()[i], expected_raw[i]) << i;

  const Image<GrayF> back = read_kitti_disparity(dir / "d.png");
  ASSERT_EQ(back.width(), 3);
  ASSERT_EQ(back.height(), 2);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(back.data()[i], values[i]) << i;
}

TEST(Kitti, RoundsToTheNearestStep) {
  TempDir dir;
  Image<GrayF> disparity(2, 1);
  disparity(0, 0) = 10.001f;          // 2560.26 -> 2560
  disparity(1, 0) = 10.0f + 0.7f / 256;  // 2560.7 -> 2561
  write_kitti_disparity(dir / "d.png", disparity);
  const Image<Gray16>& raw = as<Gray16>(read_image(dir / "d.png"));
  EXPECT_EQ(raw(0, 0), 2560);
  EXPECT_EQ(raw(1, 0), 2561);
}

TEST(Kitti, ZeroIsUnknownOnRead) {
  TempDir dir;
  Image<Gray16> raw(3, 1);
  raw(0, 0) = 0;
  raw(1, 0) = 512;
  raw(2, 0) = 65535;
  write_png(dir / "raw.png", raw);
  const Image<GrayF> disparity = read_kitti_disparity(dir / "raw.png");
  EXPECT_TRUE(std::isinf(disparity(0, 0)) && disparity(0, 0) > 0);
  EXPECT_EQ(disparity(1, 0), 2.0f);
  EXPECT_EQ(disparity(2, 0), 65535.0f / 256.0f);
}

TEST(Kitti, OutOfRangeIsWrittenAsUnknown) {
  TempDir dir;
  Image<GrayF> disparity(7, 1);
  const float values[7] = {0.0f, -1.0f, 256.5f, 1000.0f, kInf, -kInf, std::numeric_limits<float>::quiet_NaN()};
  for (int i = 0; i < 7; ++i) disparity.data()[i] = values[i];
  write_kitti_disparity(dir / "d.png", disparity);
  const Image<Gray16>& raw = as<Gray16>(read_image(dir / "d.png"));
  for (int i = 0; i < 7; ++i) EXPECT_EQ(raw.data()[i], 0) << "value " << values[i];
  const Image<GrayF> back = read_kitti_disparity(dir / "d.png");
  for (int i = 0; i < 7; ++i) EXPECT_TRUE(std::isinf(back.data()[i]) && back.data()[i] > 0) << i;
}

TEST(Kitti, EightBitPngIsRefused) {
  TempDir dir;
  write_png(dir / "gray.png", random_gray(4, 4, 15));
  EXPECT_TRUE(throws_input_error([&] { read_kitti_disparity(dir / "gray.png"); }, (dir / "gray.png").string()));
}

// ---- Bad input --------------------------------------------------------------------------
//
// Every failure is an InputError naming the file.

class BadInput : public ::testing::Test {
 protected:
  fs::path file(const std::string& name, const std::vector<std::uint8_t>& bytes) {
    const fs::path path = dir_ / name;
    write_bytes(path, bytes);
    return path;
  }
  fs::path file(const std::string& name, const std::string& text) { return file(name, bytes_of(text)); }
  ::testing::AssertionResult refused(const fs::path& path) {
    return throws_input_error([&] { read_image(path); }, path.string());
  }
  ::testing::AssertionResult refused_as_pfm(const fs::path& path) {
    return throws_input_error([&] { read_pfm(path); }, path.string());
  }
  // A valid file of each format, to cut short.
  std::vector<std::uint8_t> valid(const std::string& name, auto write) {
    const fs::path path = dir_ / ("valid-" + name);
    write(path);
    return read_bytes(path);
  }
  static std::vector<std::uint8_t> prefix(const std::vector<std::uint8_t>& bytes, std::size_t n) {
    return {bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(std::min(n, bytes.size()))};
  }

  TempDir dir_;
};

TEST_F(BadInput, MissingFile) {
  const fs::path path = dir_ / "does-not-exist.png";
  EXPECT_TRUE(refused(path));
  EXPECT_TRUE(throws_input_error([&] { read_rgb8(path); }, path.string()));
  EXPECT_TRUE(throws_input_error([&] { read_file(path); }, path.string()));
}

TEST_F(BadInput, Folder) { EXPECT_TRUE(refused(dir_.path())); }

TEST_F(BadInput, EmptyFile) {
  EXPECT_TRUE(refused(file("empty.png", std::string())));
  EXPECT_TRUE(refused_as_pfm(file("empty.pfm", std::string())));
  EXPECT_TRUE(throws_input_error([&] { decode_image({}, "memory.png"); }, "memory.png"));
}

TEST_F(BadInput, UnknownMagic) {
  EXPECT_TRUE(refused(file("notes.png", "This is a text file, not an image.\n")));
  EXPECT_TRUE(refused(file("one-byte.png", "P")));
  EXPECT_TRUE(refused(file("bitmap.pbm", "P4\n8 1\n\xff")));  // PBM is not supported
  EXPECT_TRUE(refused_as_pfm(file("notes.pfm", "This is a text file.\n")));
  const auto png = valid("png", [](const fs::path& p) { write_png(p, random_gray(4, 4, 16)); });
  EXPECT_TRUE(refused_as_pfm(file("photo.png", png)));  // read_pfm wants a PFM
}

TEST_F(BadInput, TruncatedPng) {
  const auto png = valid("png", [](const fs::path& p) { write_png(p, random_rgb(32, 32, 17)); });
  for (std::size_t n : {std::size_t{7}, std::size_t{8}, std::size_t{20}, std::size_t{40}, png.size() / 2, png.size() - 13}) {
    EXPECT_TRUE(refused(file("cut" + std::to_string(n) + ".png", prefix(png, n)))) << n << " of " << png.size() << " bytes";
  }
}

TEST_F(BadInput, CorruptPng) {
  std::mt19937 rng(18);
  std::vector<std::uint8_t> bytes = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  for (int i = 0; i < 500; ++i) bytes.push_back(static_cast<std::uint8_t>(rng()));
  EXPECT_TRUE(refused(file("random.png", bytes)));

  // A flipped bit in the pixel data breaks the IDAT checksum.
  auto png = valid("png", [](const fs::path& p) { write_png(p, random_gray(32, 32, 19)); });
  png[png.size() / 2] ^= 0x10;
  EXPECT_TRUE(refused(file("flipped.png", png)));
}

TEST_F(BadInput, TruncatedJpeg) {
  const auto jpeg = valid("jpg", [](const fs::path& p) { write_jpeg(p, smooth_rgb(64, 48), 90); });
  for (std::size_t n : {std::size_t{3}, std::size_t{100}, jpeg.size() / 2, jpeg.size() - 40}) {
    EXPECT_TRUE(refused(file("cut" + std::to_string(n) + ".jpg", prefix(jpeg, n)))) << n << " of " << jpeg.size() << " bytes";
  }
}

TEST_F(BadInput, TruncatedPnm) {
  std::vector<std::uint8_t> p5 = bytes_of("P5\n4 4\n255\n");
  append(p5, std::vector<std::uint8_t>(10, 7));
  EXPECT_TRUE(refused(file("short.pgm", p5)));
  std::vector<std::uint8_t> p6 = bytes_of("P6\n2 2\n255\n");
  append(p6, std::vector<std::uint8_t>(11, 7));
  EXPECT_TRUE(refused(file("short.ppm", p6)));
  std::vector<std::uint8_t> wide = bytes_of("P5\n2 2\n65535\n");
  append(wide, std::vector<std::uint8_t>(7, 7));
  EXPECT_TRUE(refused(file("short16.pgm", wide)));
  EXPECT_TRUE(refused(file("header1.pgm", "P5\n4")));
  EXPECT_TRUE(refused(file("header2.pgm", "P5\n4 4\n255")));  // no byte after maxval
  EXPECT_TRUE(refused(file("header3.pgm", "P5")));
  EXPECT_TRUE(refused(file("ascii.pgm", "P2\n2 2\n255\n1 2 3")));
  EXPECT_TRUE(refused(file("ascii.ppm", "P3\n1 1\n255\n1 2\n")));
}

TEST_F(BadInput, TruncatedPfm) {
  std::vector<std::uint8_t> pfm = bytes_of("Pf\n2 2\n-1\n");
  append(pfm, std::vector<std::uint8_t>(15, 0));
  EXPECT_TRUE(refused_as_pfm(file("short.pfm", pfm)));
  EXPECT_TRUE(refused(file("short-any.pfm", pfm)));
  EXPECT_TRUE(refused_as_pfm(file("header1.pfm", "Pf\n2 2\n")));
  EXPECT_TRUE(refused_as_pfm(file("header2.pfm", "Pf\n2")));
  EXPECT_TRUE(refused_as_pfm(file("header3.pfm", "Pf\n2 2\n-1")));
}

// Declared sizes whose allocation would fail: if they were not refused before
// allocating, the test would see std::bad_alloc (or a sanitizer abort), not an
// InputError.
TEST_F(BadInput, HugeDimensionsAreRefusedBeforeAllocating) {
  EXPECT_TRUE(refused(file("huge.pgm", "P5\n1048576 1048576\n255\n\x01\x02")));
  EXPECT_TRUE(refused(file("huge.ppm", "P6\n1048576 1048576\n255\n\x01\x02")));
  EXPECT_TRUE(refused(file("huge16.pgm", "P5\n1048576 1048576\n65535\n\x01\x02")));
  EXPECT_TRUE(refused(file("huge-ascii.pgm", "P2\n1048576 1048576\n255\n1 2 3\n")));
  EXPECT_TRUE(refused(file("wide.pgm", "P5\n99999999999999999999999 1\n255\n\x01")));
  EXPECT_TRUE(refused(file("tall.pgm", "P5\n1 4294967297\n255\n\x01")));
  EXPECT_TRUE(refused_as_pfm(file("huge.pfm", "Pf\n1048576 1048576\n-1\n\x01\x02\x03\x04")));
  EXPECT_TRUE(refused_as_pfm(file("wide.pfm", "Pf\n4294967296 1\n-1\n\x01\x02\x03\x04")));
  EXPECT_TRUE(refused(file("huge.png", png_declaring(1000000, 1000000))));
}

// Within the pixel limit, but far too short for the size it declares: deflate packs at
// most 1032 bytes into one, so this file cannot hold its 16384 x 16384 pixels, and is
// refused before they are allocated (256 MB) rather than after.
TEST_F(BadInput, PngTooShortForItsSizeIsRefusedBeforeAllocating) {
  EXPECT_TRUE(throws_input_error([&] { read_image(file("lying.png", png_declaring(16384, 16384))); }, "too short"));
  // A real image that compresses extremely well (all zero) still reads.
  EXPECT_NO_THROW(read_image(file("flat.png", encode_png(Image<Gray8>(2048, 2048, 0).view()))));
}

// A valid JPEG whose header is made to claim 16000 x 16000: refused from its size
// (under one bit per 8x8 block) before the 256 MB of pixels are allocated. The fuzz
// build found the progressive variant: 56 bytes made libjpeg allocate 489 MB.
TEST_F(BadInput, JpegTooShortForItsSizeIsRefusedBeforeAllocating) {
  std::vector<std::uint8_t> jpeg = valid("jpg", [](const fs::path& p) { write_jpeg(p, smooth_rgb(64, 48), 90); });
  const std::vector<std::uint8_t> sof0 = {0xFF, 0xC0};  // then length (2), precision (1), height (2), width (2)
  const auto at = std::search(jpeg.begin(), jpeg.end(), sof0.begin(), sof0.end());
  ASSERT_NE(at, jpeg.end());
  for (std::ptrdiff_t k : {5, 7}) {
    at[k] = 16000 >> 8;
    at[k + 1] = 16000 & 0xFF;
  }
  EXPECT_TRUE(throws_input_error([&] { read_image(file("lying.jpg", jpeg)); }, "too short for its declared 16000x16000"));
  // A real JPEG of flat gray (about 6 bits a block) still reads.
  write_jpeg(dir_ / "large.jpg", Image<Gray8>(4200, 4100, 90).view());
  EXPECT_EQ(read_gray8(dir_ / "large.jpg").width(), 4200);
}

TEST_F(BadInput, ZeroDimensions) {
  EXPECT_TRUE(refused(file("zero-w.pgm", "P5\n0 4\n255\n")));
  EXPECT_TRUE(refused(file("zero-h.ppm", "P6\n4 0\n255\n")));
  EXPECT_TRUE(refused(file("zero.pgm", "P2\n0 0\n255\n")));
  EXPECT_TRUE(refused_as_pfm(file("zero.pfm", "Pf\n0 0\n-1\n")));
  EXPECT_TRUE(refused_as_pfm(file("zero-w.pfm", "Pf\n0 3\n-1\n")));
  EXPECT_TRUE(refused(file("zero.png", png_declaring(0, 5))));
}

TEST_F(BadInput, BadMaxval) {
  EXPECT_TRUE(refused(file("max0.pgm", "P5\n2 2\n0\n\x00\x00\x00\x00"s)));
  EXPECT_TRUE(refused(file("max65536.pgm", "P5\n1 1\n65536\n\x00\x00"s)));
  EXPECT_TRUE(refused(file("max-text.pgm", "P5\n1 1\nabc\n\x00"s)));
  EXPECT_TRUE(refused(file("max-neg.pgm", "P5\n1 1\n-1\n\x00"s)));
  EXPECT_TRUE(refused(file("wide-colour.ppm", "P6\n1 1\n1000\n\x00\x00\x00\x00\x00\x00"s)));
  EXPECT_TRUE(refused(file("above.pgm", "P2\n2 1\n10\n5 11\n")));  // a sample above maxval
}

TEST_F(BadInput, BadHeaderFields) {
  EXPECT_TRUE(refused(file("width-text.pgm", "P5\nfour 4\n255\n")));
  EXPECT_TRUE(refused(file("width-neg.pgm", "P5\n-4 4\n255\n")));
  EXPECT_TRUE(refused_as_pfm(file("scale0.pfm", "Pf\n1 1\n0\n\x00\x00\x00\x00"s)));
  EXPECT_TRUE(refused_as_pfm(file("scale-text.pfm", "Pf\n1 1\nabc\n\x00\x00\x00\x00"s)));
  EXPECT_TRUE(refused_as_pfm(file("scale-nan.pfm", "Pf\n1 1\nnan\n\x00\x00\x00\x00"s)));
}

TEST_F(BadInput, ColourPfmIsRefused) {
  std::vector<std::uint8_t> pfm = bytes_of("PF\n1 1\n-1\n");
  for (int c = 0; c < 3; ++c) append(pfm, float_bytes(1.0f, true));
  EXPECT_TRUE(refused_as_pfm(file("colour.pfm", pfm)));
  EXPECT_TRUE(refused(file("colour-any.pfm", pfm)));
}

TEST_F(BadInput, FloatImageIsNotAPhotograph) {
  const auto pfm = valid("pfm", [](const fs::path& p) { write_pfm(p, Image<GrayF>(2, 2, 1.0f)); });
  const fs::path path = file("d.pfm", pfm);
  EXPECT_TRUE(throws_input_error([&] { read_rgb8(path); }, path.string()));
  EXPECT_TRUE(throws_input_error([&] { read_gray8(path); }, path.string()));
  EXPECT_TRUE(throws_input_error([&] { read_kitti_disparity(path); }, path.string()));
}

TEST_F(BadInput, EmptyImagesAreNotWritten) {
  const fs::path path = dir_ / "empty.png";
  EXPECT_TRUE(throws_input_error([&] { write_png(path, Image<Gray8>()); }, path.string()));
  EXPECT_TRUE(throws_input_error([&] { write_png(path, Image<Rgb8>(0, 3)); }, path.string()));
  EXPECT_TRUE(throws_input_error([&] { write_jpeg(path, Image<Rgb8>(3, 0)); }, path.string()));
  EXPECT_TRUE(throws_input_error([&] { write_pnm(path, Image<Gray16>()); }, path.string()));
  EXPECT_TRUE(throws_input_error([&] { write_pfm(path, Image<GrayF>()); }, path.string()));
  EXPECT_TRUE(throws_input_error([&] { write_kitti_disparity(path, Image<GrayF>()); }, path.string()));
  EXPECT_TRUE(dir_.entries().empty());
}

// ---- Atomic writes ------------------------------------------------------------------------

TEST(AtomicWrite, IntoAMissingFolderThrowsAndLeavesNothing) {
  TempDir dir;
  const fs::path missing = dir / "no-such-folder";
  const Image<Rgb8> rgb = random_rgb(4, 4, 20);
  const std::vector<fs::path> paths = {missing / "a.png", missing / "b.jpg", missing / "c.ppm",
                                       missing / "d.pfm", missing / "e.png", missing / "f.json"};
  EXPECT_TRUE(throws_input_error([&] { write_png(paths[0], rgb); }, paths[0].string()));
  EXPECT_TRUE(throws_input_error([&] { write_jpeg(paths[1], rgb); }, paths[1].string()));
  EXPECT_TRUE(throws_input_error([&] { write_pnm(paths[2], rgb); }, paths[2].string()));
  EXPECT_TRUE(throws_input_error([&] { write_pfm(paths[3], Image<GrayF>(2, 2)); }, paths[3].string()));
  EXPECT_TRUE(throws_input_error([&] { write_kitti_disparity(paths[4], Image<GrayF>(2, 2)); }, paths[4].string()));
  EXPECT_TRUE(throws_input_error([&] { write_text_atomically(paths[5], "{}\n"); }, paths[5].string()));
  EXPECT_FALSE(fs::exists(missing));
  EXPECT_TRUE(dir.entries().empty());
}

TEST(AtomicWrite, SuccessLeavesNoTemporaries) {
  TempDir dir;
  const Image<Rgb8> rgb = random_rgb(6, 5, 21);
  write_png(dir / "a.png", rgb);
  write_png(dir / "b.png", to_gray(rgb));
  write_png(dir / "c.png", random_gray16(6, 5, 22));
  write_jpeg(dir / "d.jpg", rgb);
  write_pnm(dir / "e.ppm", rgb);
  write_pfm(dir / "f.pfm", Image<GrayF>(3, 3, 1.0f));
  write_kitti_disparity(dir / "g.png", Image<GrayF>(3, 3, 1.0f));
  write_text_atomically(dir / "h.json", "{}\n");
  write_png(dir / "a.png", rgb);  // replacing an existing file
  const std::set<std::string> expected = {"a.png", "b.png", "c.png", "d.jpg", "e.ppm", "f.pfm", "g.png", "h.json"};
  EXPECT_EQ(dir.entries(), expected);
  for (const std::string& name : dir.entries()) EXPECT_FALSE(looks_like_temporary(name)) << name;
}

TEST(AtomicWrite, ReplacesAnExistingFile) {
  TempDir dir;
  write_string(dir / "out.json", "old contents that are longer than the new ones\n");
  write_text_atomically(dir / "out.json", "new\n");
  EXPECT_EQ(read_string(dir / "out.json"), "new\n");
  const std::vector<std::uint8_t> bytes = {0, 1, 2, 255};
  write_file_atomically(dir / "out.json", bytes);
  EXPECT_EQ(read_file(dir / "out.json"), bytes);
  EXPECT_EQ(dir.entries(), std::set<std::string>{"out.json"});
}

TEST(AtomicWrite, RelativePathInTheWorkingFolder) {
  TempDir dir;
  const fs::path saved = fs::current_path();
  fs::current_path(dir.path());
  EXPECT_NO_THROW(write_text_atomically("plain.txt", "hello\n"));
  fs::current_path(saved);
  EXPECT_EQ(read_string(dir / "plain.txt"), "hello\n");
  EXPECT_EQ(dir.entries(), std::set<std::string>{"plain.txt"});
}

TEST(AtomicWrite, RefusedWritesKeepTheExistingFile) {
  TempDir dir;
  const fs::path path = dir / "keep.jpg";
  write_string(path, "precious");
  EXPECT_TRUE(throws_input_error([&] { write_jpeg(path, smooth_rgb(8, 8), 0); }, path.string()));
  EXPECT_TRUE(throws_input_error([&] { write_png(path, Image<Rgb8>()); }, path.string()));
  EXPECT_EQ(read_string(path), "precious");
  EXPECT_EQ(dir.entries(), std::set<std::string>{"keep.jpg"});
}

// The rename step fails when the target is a non-empty folder: the folder and its
// contents stay, and the temporary is cleaned up.
TEST(AtomicWrite, FailedReplaceKeepsTheTargetAndCleansUp) {
  TempDir dir;
  const fs::path target = dir / "out.png";
  fs::create_directory(target);
  write_string(target / "inside.txt", "precious");
  EXPECT_TRUE(throws_input_error([&] { write_png(target, random_gray(4, 4, 23)); }, target.string()));
  EXPECT_TRUE(fs::is_directory(target));
  EXPECT_EQ(read_string(target / "inside.txt"), "precious");
  EXPECT_EQ(dir.entries(), std::set<std::string>{"out.png"});
}

// A write that fails half-way (the file size limit is reached, so write() fails
// with EFBIG) must not touch the file it was meant to replace.
TEST(AtomicWrite, FailedWriteKeepsTheExistingFile) {
  TempDir dir;
  const fs::path path = dir / "data.bin";
  write_string(path, "precious");

  struct rlimit saved {};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  struct rlimit limited = saved;
  limited.rlim_cur = 64 * 1024;
  void (*saved_handler)(int) = signal(SIGXFSZ, SIG_IGN);
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &limited), 0);
  const std::vector<std::uint8_t> big(1 << 20, 0xAB);
  const auto result = throws_input_error([&] { write_file_atomically(path, big); }, path.string());
  setrlimit(RLIMIT_FSIZE, &saved);
  signal(SIGXFSZ, saved_handler);

  EXPECT_TRUE(result);
  EXPECT_EQ(read_string(path), "precious");
  EXPECT_EQ(dir.entries(), std::set<std::string>{"data.bin"});
}

TEST(AtomicWrite, FailedWriteOfANewFileLeavesNothing) {
  TempDir dir;
  struct rlimit saved {};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  struct rlimit limited = saved;
  limited.rlim_cur = 4096;
  void (*saved_handler)(int) = signal(SIGXFSZ, SIG_IGN);
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &limited), 0);
  const fs::path path = dir / "noise.png";
  const auto result = throws_input_error([&] { write_png(path, random_rgb(128, 128, 24)); }, path.string());
  setrlimit(RLIMIT_FSIZE, &saved);
  signal(SIGXFSZ, saved_handler);

  EXPECT_TRUE(result);
  EXPECT_TRUE(dir.entries().empty());
}

TEST(ReadFile, ReturnsTheExactBytes) {
  TempDir dir;
  std::vector<std::uint8_t> bytes(1000);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i * 7);
  write_bytes(dir / "raw.bin", bytes);
  EXPECT_EQ(read_file(dir / "raw.bin"), bytes);
  write_bytes(dir / "empty.bin", {});
  EXPECT_TRUE(read_file(dir / "empty.bin").empty());
}

}  // namespace
}  // namespace keystone
