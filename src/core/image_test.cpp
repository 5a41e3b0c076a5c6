// Image, ImageView, colour conversion and downsampling.
#include "keystone/image.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <type_traits>

namespace keystone {
namespace {

// A gray image whose pixel (x, y) holds x + 10 * y: every pixel says where it is.
Image<Gray8> coordinate_image(int width, int height) {
  Image<Gray8> image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) image(x, y) = static_cast<Gray8>(x + 10 * y);
  }
  return image;
}

// ---- Image ------------------------------------------------------------------

TEST(Image, DefaultIsEmpty) {
  const Image<Gray8> image;
  EXPECT_TRUE(image.empty());
  EXPECT_EQ(image.width(), 0);
  EXPECT_EQ(image.height(), 0);
  EXPECT_EQ(image.size(), 0u);
  EXPECT_TRUE(image.view().empty());
}

TEST(Image, ZeroWidthOrHeightIsEmpty) {
  EXPECT_TRUE(Image<Gray8>(0, 5).empty());
  EXPECT_TRUE(Image<Gray8>(5, 0).empty());
  EXPECT_FALSE(Image<Gray8>(1, 1).empty());
}

TEST(Image, ConstructsWithFillAndContiguousRows) {
  Image<Rgb8> image(4, 3, Rgb8{1, 2, 3});
  EXPECT_EQ(image.width(), 4);
  EXPECT_EQ(image.height(), 3);
  EXPECT_EQ(image.size(), 12u);
  for (int y = 0; y < 3; ++y) {
    EXPECT_EQ(image.row(y), image.data() + 4 * y);
    for (int x = 0; x < 4; ++x) EXPECT_EQ(image(x, y), (Rgb8{1, 2, 3}));
  }
  image.fill(Rgb8{9, 8, 7});
  for (std::size_t i = 0; i < image.size(); ++i) EXPECT_EQ(image.data()[i], (Rgb8{9, 8, 7}));
}

TEST(Image, PixelAccessIsRowMajor) {
  Image<Gray16> image(3, 2);
  image(2, 1) = 4242;
  EXPECT_EQ(image.data()[1 * 3 + 2], 4242);
  EXPECT_EQ(image.row(1)[2], 4242);
}

TEST(Image, Contains) {
  const Image<Gray8> image(3, 2);
  EXPECT_TRUE(image.contains(0, 0));
  EXPECT_TRUE(image.contains(2, 1));
  EXPECT_FALSE(image.contains(3, 0));
  EXPECT_FALSE(image.contains(0, 2));
  EXPECT_FALSE(image.contains(-1, 0));
  EXPECT_FALSE(image.contains(0, -1));
}

TEST(Image, ViewSharesPixels) {
  Image<Gray8> image = coordinate_image(5, 4);
  const ImageView<Gray8> view = image.view();
  EXPECT_EQ(view.data(), image.data());
  EXPECT_EQ(view.width(), 5);
  EXPECT_EQ(view.height(), 4);
  EXPECT_EQ(view.stride(), 5);
  view(1, 2) = 200;
  EXPECT_EQ(image(1, 2), 200);
}

// ---- ImageView: strided sub-views --------------------------------------------

TEST(ImageView, SubViewAddressesTheWindow) {
  Image<Gray8> image = coordinate_image(7, 5);
  const ImageView<Gray8> sub = image.view().sub({2, 1, 3, 2});
  EXPECT_EQ(sub.width(), 3);
  EXPECT_EQ(sub.height(), 2);
  EXPECT_EQ(sub.stride(), 7);  // the parent's stride, not the window's width
  EXPECT_FALSE(sub.empty());
  for (int y = 0; y < 2; ++y) {
    EXPECT_EQ(sub.row(y), image.row(y + 1) + 2);
    for (int x = 0; x < 3; ++x) EXPECT_EQ(sub(x, y), (x + 2) + 10 * (y + 1)) << x << "," << y;
  }
  EXPECT_TRUE(sub.contains(2, 1));
  EXPECT_FALSE(sub.contains(3, 0));
  EXPECT_FALSE(sub.contains(0, 2));
}

TEST(ImageView, WritesThroughSubViewReachTheParentOnly) {
  Image<Gray8> image(6, 4, 0);
  ImageView<Gray8> sub = image.view().sub({1, 2, 2, 2});
  for (int y = 0; y < sub.height(); ++y) {
    for (int x = 0; x < sub.width(); ++x) sub(x, y) = 9;
  }
  int nines = 0;
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 6; ++x) {
      const bool inside = x >= 1 && x < 3 && y >= 2 && y < 4;
      EXPECT_EQ(image(x, y), inside ? 9 : 0) << x << "," << y;
      nines += image(x, y) == 9;
    }
  }
  EXPECT_EQ(nines, 4);
}

TEST(ImageView, NestedSubViewsCompose) {
  Image<Gray8> image = coordinate_image(9, 8);
  const ImageView<Gray8> outer = image.view().sub({1, 2, 6, 5});
  const ImageView<Gray8> inner = outer.sub({2, 1, 3, 3});
  EXPECT_EQ(inner.stride(), 9);
  EXPECT_EQ(inner(0, 0), 3 + 10 * 3);
  EXPECT_EQ(inner(2, 2), 5 + 10 * 5);
}

TEST(ImageView, EmptySubView) {
  Image<Gray8> image(4, 4);
  EXPECT_TRUE(image.view().sub({1, 1, 0, 2}).empty());
  EXPECT_TRUE(image.view().sub({1, 1, 2, 0}).empty());
  EXPECT_TRUE(ImageView<Gray8>().empty());
}

// ---- Const conversion ----------------------------------------------------------

static_assert(std::is_convertible_v<ImageView<Gray8>, ImageView<const Gray8>>);
static_assert(!std::is_convertible_v<ImageView<const Gray8>, ImageView<Gray8>>);
static_assert(std::is_convertible_v<Image<Rgb8>&, ImageView<Rgb8>>);
static_assert(std::is_convertible_v<Image<Rgb8>&, ImageView<const Rgb8>>);
static_assert(std::is_convertible_v<const Image<Rgb8>&, ImageView<const Rgb8>>);
static_assert(!std::is_convertible_v<const Image<Rgb8>&, ImageView<Rgb8>>);
// A deep copy is always explicit: no silent copies of pixels.
static_assert(!std::is_convertible_v<ImageView<const Gray8>, Image<Gray8>>);
static_assert(std::is_constructible_v<Image<Gray8>, ImageView<const Gray8>>);
static_assert(std::is_constructible_v<Image<Gray8>, ImageView<Gray8>>);

TEST(ImageView, ConstConversionKeepsGeometry) {
  Image<Gray8> image = coordinate_image(8, 6);
  const ImageView<Gray8> sub = image.view().sub({3, 2, 4, 3});
  const ImageView<const Gray8> read_only = sub;
  EXPECT_EQ(read_only.data(), sub.data());
  EXPECT_EQ(read_only.width(), 4);
  EXPECT_EQ(read_only.height(), 3);
  EXPECT_EQ(read_only.stride(), 8);
  EXPECT_EQ(read_only(1, 1), 4 + 10 * 3);
}

TEST(ImageView, ConstImageGivesConstView) {
  const Image<Gray8> image = coordinate_image(3, 3);
  const ImageView<const Gray8> view = image;
  EXPECT_EQ(view.data(), image.data());
  EXPECT_EQ(view(2, 2), 22);
}

// ---- Deep copies ------------------------------------------------------------------

TEST(Image, DeepCopyOfStridedViewIsContiguousAndIndependent) {
  Image<Gray8> image = coordinate_image(7, 6);
  const ImageView<const Gray8> sub = image.view().sub({2, 3, 4, 2});
  Image<Gray8> copy(sub);
  EXPECT_EQ(copy.width(), 4);
  EXPECT_EQ(copy.height(), 2);
  EXPECT_EQ(copy.size(), 8u);
  EXPECT_EQ(copy.view().stride(), 4);
  EXPECT_NE(copy.data(), sub.data());
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) EXPECT_EQ(copy(x, y), (x + 2) + 10 * (y + 3));
  }
  copy(0, 0) = 255;
  EXPECT_EQ(image(2, 3), 2 + 30);
  image(3, 3) = 254;
  EXPECT_EQ(copy(1, 0), 3 + 30);
}

TEST(Image, DeepCopyOfRgbView) {
  Image<Rgb8> image(5, 4);
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 5; ++x) image(x, y) = {static_cast<std::uint8_t>(x), static_cast<std::uint8_t>(y), 7};
  }
  const Image<Rgb8> copy(image.view().sub({1, 1, 3, 3}));
  ASSERT_EQ(copy.width(), 3);
  ASSERT_EQ(copy.height(), 3);
  EXPECT_EQ(copy(0, 0), (Rgb8{1, 1, 7}));
  EXPECT_EQ(copy(2, 2), (Rgb8{3, 3, 7}));
}

TEST(Image, DeepCopyOfEmptyView) {
  const Image<Gray8> copy{ImageView<const Gray8>()};
  EXPECT_TRUE(copy.empty());
}

// ---- Colour conversion ---------------------------------------------------------

TEST(ToGray, UsesFixedPointBt601Weights) {
  Image<Rgb8> rgb(5, 1);
  rgb(0, 0) = {255, 0, 0};
  rgb(1, 0) = {0, 255, 0};
  rgb(2, 0) = {0, 0, 255};
  rgb(3, 0) = {255, 255, 255};
  rgb(4, 0) = {10, 200, 30};
  const Image<Gray8> gray = to_gray(rgb);
  ASSERT_EQ(gray.width(), 5);
  ASSERT_EQ(gray.height(), 1);
  EXPECT_EQ(gray(0, 0), 77);   // (77 * 255 + 128) >> 8
  EXPECT_EQ(gray(1, 0), 149);  // (150 * 255 + 128) >> 8
  EXPECT_EQ(gray(2, 0), 29);   // (29 * 255 + 128) >> 8
  EXPECT_EQ(gray(3, 0), 255);
  EXPECT_EQ(gray(4, 0), (77 * 10 + 150 * 200 + 29 * 30 + 128) >> 8);
}

TEST(ToGray, GrayPixelsKeepTheirLevel) {
  for (int v = 0; v <= 255; ++v) {
    const auto g = static_cast<std::uint8_t>(v);
    EXPECT_EQ(luma({g, g, g}), g) << v;
  }
}

TEST(ToGray, ConvertsAStridedView) {
  Image<Rgb8> rgb(6, 4, Rgb8{0, 0, 0});
  rgb(2, 1) = {255, 255, 255};
  rgb(4, 2) = {255, 0, 0};
  const Image<Gray8> gray = to_gray(rgb.view().sub({2, 1, 3, 2}));
  ASSERT_EQ(gray.width(), 3);
  ASSERT_EQ(gray.height(), 2);
  EXPECT_EQ(gray(0, 0), 255);
  EXPECT_EQ(gray(2, 1), 77);
  EXPECT_EQ(gray(1, 0), 0);
}

TEST(ToRgb, ReplicatesTheLevelAndRoundTrips) {
  Image<Gray8> gray(16, 16);
  for (int i = 0; i < 256; ++i) gray.data()[i] = static_cast<Gray8>(i);
  const Image<Rgb8> rgb = to_rgb(gray);
  ASSERT_EQ(rgb.width(), 16);
  ASSERT_EQ(rgb.height(), 16);
  for (int i = 0; i < 256; ++i) {
    const auto v = static_cast<std::uint8_t>(i);
    EXPECT_EQ(rgb.data()[i], (Rgb8{v, v, v}));
  }
  const Image<Gray8> back = to_gray(rgb);
  for (int i = 0; i < 256; ++i) EXPECT_EQ(back.data()[i], gray.data()[i]);
}

TEST(ToRgb, ConvertsAStridedView) {
  Image<Gray8> gray = coordinate_image(5, 5);
  const Image<Rgb8> rgb = to_rgb(gray.view().sub({1, 2, 2, 2}));
  ASSERT_EQ(rgb.width(), 2);
  ASSERT_EQ(rgb.height(), 2);
  EXPECT_EQ(rgb(1, 1), (Rgb8{32, 32, 32}));
}

// ---- Downsampling ------------------------------------------------------------------

TEST(Downsample, FactorOneCopies) {
  const Image<Gray8> image = coordinate_image(5, 3);
  const Image<Gray8> out = downsample<Gray8>(image, 1);
  ASSERT_EQ(out.width(), 5);
  ASSERT_EQ(out.height(), 3);
  for (std::size_t i = 0; i < out.size(); ++i) EXPECT_EQ(out.data()[i], image.data()[i]);
}

TEST(Downsample, AveragesBlocksAndDropsPartialRowsAndColumns) {
  // 5x3 at factor 2 gives 2x1: the last column and the last row are dropped.
  Image<Gray8> image(5, 3, 250);
  const Gray8 block0[4] = {1, 2, 2, 2};  // mean 1.75 -> 2
  const Gray8 block1[4] = {0, 0, 1, 1};  // mean 0.5 -> 1 (halves round up)
  image(0, 0) = block0[0], image(1, 0) = block0[1], image(0, 1) = block0[2], image(1, 1) = block0[3];
  image(2, 0) = block1[0], image(3, 0) = block1[1], image(2, 1) = block1[2], image(3, 1) = block1[3];
  const Image<Gray8> out = downsample<Gray8>(image, 2);
  ASSERT_EQ(out.width(), 2);
  ASSERT_EQ(out.height(), 1);
  EXPECT_EQ(out(0, 0), 2);
  EXPECT_EQ(out(1, 0), 1);
}

TEST(Downsample, RoundsToNearest) {
  Image<Gray8> image(2, 2, 0);
  image(1, 1) = 1;  // mean 0.25 -> 0
  EXPECT_EQ(downsample<Gray8>(image, 2)(0, 0), 0);
  image(0, 0) = 255, image(1, 0) = 255, image(0, 1) = 255, image(1, 1) = 255;
  EXPECT_EQ(downsample<Gray8>(image, 2)(0, 0), 255);
}

TEST(Downsample, RgbChannelsAreIndependent) {
  Image<Rgb8> image(3, 3, Rgb8{0, 0, 0});
  image(0, 0) = {200, 0, 9};
  image(1, 0) = {100, 40, 9};
  image(2, 0) = {0, 40, 9};
  image(0, 1) = {0, 40, 9};
  image(1, 1) = {0, 40, 9};
  image(2, 1) = {0, 40, 9};
  image(0, 2) = {0, 40, 9};
  image(1, 2) = {0, 40, 9};
  image(2, 2) = {0, 0, 9};
  const Image<Rgb8> out = downsample<Rgb8>(image, 3);
  ASSERT_EQ(out.width(), 1);
  ASSERT_EQ(out.height(), 1);
  EXPECT_EQ(out(0, 0), (Rgb8{33, 31, 9}));  // 300/9 = 33.3, 280/9 = 31.1, 81/9 = 9
}

TEST(Downsample, FloatIsExact) {
  Image<GrayF> image(4, 2);
  const float values[8] = {0.5f, 1.0f, 2.0f, -2.0f, 1.5f, 3.0f, 4.0f, 0.0f};
  for (int i = 0; i < 8; ++i) image.data()[i] = values[i];
  const Image<GrayF> out = downsample<GrayF>(image, 2);
  ASSERT_EQ(out.width(), 2);
  ASSERT_EQ(out.height(), 1);
  EXPECT_FLOAT_EQ(out(0, 0), (0.5f + 1.0f + 1.5f + 3.0f) / 4);
  EXPECT_FLOAT_EQ(out(1, 0), (2.0f - 2.0f + 4.0f + 0.0f) / 4);
}

TEST(Downsample, SixteenBitKeepsFullRange) {
  Image<Gray16> image(2, 2, 65535);
  EXPECT_EQ(downsample<Gray16>(image, 2)(0, 0), 65535);
  image(0, 0) = 65534;  // mean 65534.75 -> 65535
  image(1, 0) = 65533;  // mean now 65534.25 -> 65534
  EXPECT_EQ(downsample<Gray16>(image, 2)(0, 0), 65534);
}

TEST(Downsample, ReadsAStridedView) {
  Image<Gray8> image(6, 6, 0);
  for (int y = 2; y < 6; ++y) {
    for (int x = 2; x < 6; ++x) image(x, y) = static_cast<Gray8>(x < 4 ? 10 : 20);
  }
  const Image<Gray8> out = downsample<Gray8>(image.view().sub({2, 2, 4, 4}), 2);
  ASSERT_EQ(out.width(), 2);
  ASSERT_EQ(out.height(), 2);
  EXPECT_EQ(out(0, 0), 10);
  EXPECT_EQ(out(1, 0), 20);
  EXPECT_EQ(out(0, 1), 10);
  EXPECT_EQ(out(1, 1), 20);
}

TEST(Downsample, FactorLargerThanImageGivesEmpty) {
  const Image<Gray8> image(3, 5);
  const Image<Gray8> out = downsample<Gray8>(image, 4);
  EXPECT_EQ(out.width(), 0);
  EXPECT_EQ(out.height(), 1);
  EXPECT_TRUE(out.empty());
}

}  // namespace
}  // namespace keystone
