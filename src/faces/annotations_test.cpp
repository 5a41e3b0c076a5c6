#include <gtest/gtest.h>

#include <filesystem>

#include "keystone/annotations.hpp"
#include "keystone/dataset.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

using test_support::throws_input_error;

TEST(FaceAnnotations, ReadsDlibXml) {
  const auto images = parse_face_annotations(
      "<?xml version='1.0'?><dataset><name>x</name><images>\n"
      "<image file='a.jpg'><box top='10' left='20' width='30' height='31'/>"
      "<box top='1' left='2' width='3' height='4' ignore='1'/></image>\n"
      "<image file='/abs/b.png'></image></images></dataset>",
      "t.xml", "root");
  ASSERT_EQ(images.size(), 2u);
  EXPECT_EQ(images[0].path, std::filesystem::path("root/a.jpg"));
  ASSERT_EQ(images[0].boxes.size(), 1u);
  EXPECT_EQ(images[0].boxes[0], (Rect{20, 10, 30, 31}));
  ASSERT_EQ(images[0].ignored.size(), 1u);
  EXPECT_EQ(images[1].path, std::filesystem::path("/abs/b.png"));
  EXPECT_TRUE(images[1].boxes.empty());
}

TEST(FaceAnnotations, ReadsBoxLists) {
  const auto images = parse_face_annotations("# comment\ntest/a.png 2 1 2 3 4 5 6 7 8\r\n\n  test/b.png 0\n", "boxes.txt",
                                             "cmu");
  ASSERT_EQ(images.size(), 2u);
  EXPECT_EQ(images[0].path, std::filesystem::path("cmu/test/a.png"));
  ASSERT_EQ(images[0].boxes.size(), 2u);
  EXPECT_EQ(images[0].boxes[1], (Rect{5, 6, 7, 8}));
  EXPECT_TRUE(images[1].boxes.empty());
}

TEST(FaceAnnotations, MalformedInputIsOneLineNamingTheFileAndLine) {
  EXPECT_TRUE(throws_input_error([] { parse_face_annotations("<dataset><images><image file='a'>", "t.xml", "."); },
                                 "t.xml:1: malformed XML"));
  EXPECT_TRUE(throws_input_error([] { parse_face_annotations("<other/>", "t.xml", "."); }, "no <dataset>"));
  EXPECT_TRUE(throws_input_error(
      [] { parse_face_annotations("<dataset><images>\n<image file='a'><box top='1' left='x' width='2' height='2'/></image></images></dataset>", "t.xml", "."); },
      "t.xml:2: <box> needs integer top, left, width and height"));
  EXPECT_TRUE(throws_input_error(
      [] { parse_face_annotations("<dataset><images><image><box/></image></images></dataset>", "t.xml", "."); },
      "no file attribute"));
  EXPECT_TRUE(throws_input_error([] { parse_face_annotations("a.png 1 0 0 5 5\nb.png 2 1 1 4 4\n", "b.txt", "."); },
                                 "b.txt:2: the line announces 2 boxes but holds 4 numbers"));
  EXPECT_TRUE(throws_input_error([] { parse_face_annotations("a.png 1 0 0 5 q\n", "b.txt", "."); },
                                 "b.txt:1: box height: expected an integer, found \"q\""));
  EXPECT_TRUE(throws_input_error([] { parse_face_annotations("a.png 1 0 0 0 5\n", "b.txt", "."); },
                                 "width or height below 1"));
  // Coordinates beyond any image's size would overflow the evaluation's sums (2 * x + width).
  EXPECT_TRUE(throws_input_error([] { parse_face_annotations("a.png 1 2147483000 0 2000 5\n", "b.txt", "."); },
                                 "b.txt:1: box 1 has a width or height below 1, or a value beyond 2^20"));
  EXPECT_TRUE(throws_input_error(
      [] { parse_face_annotations("<dataset><images><image file='a'><box top='-2000000' left='0' width='2' height='2'/>"
                                  "</image></images></dataset>", "t.xml", "."); },
      "t.xml:1: <box> has a width or height below 1, or a value beyond 2^20"));
  EXPECT_TRUE(throws_input_error([] { parse_face_annotations("a.png\n", "b.txt", "."); }, "expected `path n x y w h"));
  EXPECT_TRUE(throws_input_error([] { parse_face_annotations("\n# nothing\n", "b.txt", "."); }, "no annotated images"));
  EXPECT_TRUE(throws_input_error([] { read_face_annotations("/nonexistent/boxes.txt"); }, "/nonexistent/boxes.txt"));
}

TEST(FaceAnnotations, ReadsTheSharedFaceData) {
  const std::filesystem::path faces = data_root() / "faces";
  if (!std::filesystem::exists(faces / "dlib/training.xml")) GTEST_SKIP() << "no shared face data at " << faces;
  const auto count = [](const std::vector<AnnotatedImage>& images) {
    std::size_t n = 0;
    for (const AnnotatedImage& i : images) {
      EXPECT_TRUE(std::filesystem::exists(i.path)) << i.path;
      n += i.boxes.size();
    }
    return n;
  };
  EXPECT_EQ(count(read_face_annotations(faces / "dlib/training.xml")), 18u);
  EXPECT_EQ(count(read_face_annotations(faces / "dlib/testing.xml")), 25u);
  EXPECT_EQ(count(read_face_annotations(faces / "cmu-mit/boxes.txt")), 326u);
}

}  // namespace
}  // namespace keystone
