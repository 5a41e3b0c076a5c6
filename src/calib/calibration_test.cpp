#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "keystone/calibration.hpp"
#include "keystone/dataset.hpp"
#include "keystone/io.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

namespace fs = std::filesystem;
using test_support::throws_input_error;

// Adirondack's calib.txt from the shared quarter-size set, leading spaces and all.
const std::string kMiddlebury =
    "cam0=[ 1038.018 0 322.037 ; 0 1038.018 243.393 ; 0 0 1 ] \n"
    "cam1=[ 1038.018 0 375.308 ; 0 1038.018 243.393 ; 0 0 1 ]\n"
    " doffs= 53.271 \nbaseline= 176.252\n width= 718\nheight= 496\n ndisp= 73\n isint=0\n vmin= 8 \nvmax= 65\n";

const std::string kKitti =
    "calib_time: 09-Jan-2012 13:57:47\ncorner_dist: 9.950000e-02\n"
    "S_rect_00: 1.242000e+03 3.750000e+02\n"
    "P_rect_00: 7.215377e+02 0.000000e+00 6.095593e+02 0.000000e+00 0.000000e+00 7.215377e+02 1.728540e+02 "
    "0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n"
    "P_rect_01: 7.215377e+02 0.000000e+00 6.095593e+02 -3.875744e+02 0.000000e+00 7.215377e+02 1.728540e+02 "
    "0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n";

// What cv::FileStorage writes for stereoCalibrate's results (M1, D1, M2, D2, R, T),
// a 12 cm baseline.
const std::string kOpenCvIntrinsicsYaml =
    "%YAML:1.0\n---\n"
    "M1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
    "   data: [ 7.0e+02, 0., 3.195e+02, 0.,\n       7.0e+02, 2.395e+02, 0., 0., 1. ]\n"
    "D1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n"
    "M2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
    "   data: [ 7.0e+02, 0., 3.215e+02, 0., 7.0e+02, 2.395e+02, 0., 0., 1. ]\n"
    "D2: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n"
    "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n"
    "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ -1.2e-01, 0., 0. ]\n"
    "imageSize: [ 640, 480 ]\n";

// stereoRectify's projections: f = 650, baseline 0.1 m (P2[0][3] = -f * 0.1).
const std::string kOpenCvRectifiedYaml =
    "%YAML:1.0\n---\n"
    "P1: !!opencv-matrix\n   rows: 3\n   cols: 4\n   dt: d\n"
    "   data: [ 650., 0., 310., 0., 0., 650., 245., 0., 0., 0., 1., 0. ]\n"
    "P2: !!opencv-matrix\n   rows: 3\n   cols: 4\n   dt: d\n"
    "   data: [ 650., 0., 310., -65., 0., 650., 245., 0., 0., 0., 1., 0. ]\n"
    "image_width: 640\nimage_height: 480\n";

const std::string kOpenCvRectifiedXml =
    "<?xml version=\"1.0\"?>\n<opencv_storage>\n"
    "<P1 type_id=\"opencv-matrix\">\n  <rows>3</rows>\n  <cols>4</cols>\n  <dt>d</dt>\n"
    "  <data>\n    650. 0. 310. 0. 0. 650. 245. 0. 0. 0. 1. 0.</data></P1>\n"
    "<P2 type_id=\"opencv-matrix\">\n  <rows>3</rows>\n  <cols>4</cols>\n  <dt>d</dt>\n"
    "  <data>\n    650. 0. 310. -65. 0. 650. 245. 0. 0. 0. 1. 0.</data></P2>\n"
    "<imageSize>\n  640 480</imageSize>\n</opencv_storage>\n";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(Calibration, ReadsMiddleburyWithTheBaselineInMetres) {
  const StereoCalibration c = parse_calibration(kMiddlebury, "calib.txt");
  EXPECT_DOUBLE_EQ(c.fx, 1038.018);
  EXPECT_DOUBLE_EQ(c.fy, 1038.018);
  EXPECT_DOUBLE_EQ(c.cx, 322.037);
  EXPECT_DOUBLE_EQ(c.cy, 243.393);
  EXPECT_DOUBLE_EQ(c.baseline_m, 0.176252);
  EXPECT_NEAR(c.doffs, 53.271, 1e-9);
  EXPECT_EQ(c.width, 718);
  EXPECT_EQ(c.height, 496);
  // Middlebury's own formula: Z = baseline * f / (d + doffs).
  EXPECT_NEAR(c.disparity_to_depth(40), 0.176252 * 1038.018 / (40 + 53.271), 1e-12);
  EXPECT_NEAR(c.depth_to_disparity(c.disparity_to_depth(40)), 40, 1e-9);
  EXPECT_TRUE(std::isinf(c.disparity_to_depth(-60)));
}

TEST(Calibration, MiddleburyDoffsFollowsFromCam1WhenNotGiven) {
  const StereoCalibration c = parse_calibration(replaced(kMiddlebury, " doffs= 53.271 \n", ""), "calib.txt");
  EXPECT_NEAR(c.doffs, 53.271, 1e-9);
}

// The shared 2014 set is at quarter size, and so are its calib.txt files: each
// describes its own images (width and height equal to im0.png's).
TEST(Calibration, SharedMiddleburyFilesDescribeTheQuarterSizeImages) {
  const fs::path root = data_root() / "middlebury" / "2014-quarter";
  if (!fs::is_directory(root)) GTEST_SKIP() << root << " is missing (the shared data set)";
  int scenes = 0;
  for (const SceneRef& scene : find_middlebury_scenes(data_root() / "middlebury", {"2014-quarter"})) {
    const StereoCalibration c = read_calibration(scene.folder / "calib.txt");
    const Image<Gray8> left = read_gray8(scene.left);
    EXPECT_EQ(c.width, left.width()) << scene.name;
    EXPECT_EQ(c.height, left.height()) << scene.name;
    EXPECT_GT(c.doffs, 0) << scene.name;
    EXPECT_GT(c.baseline_m, 0.1) << scene.name;
    EXPECT_LT(c.baseline_m, 0.5) << scene.name;
    ++scenes;
  }
  EXPECT_EQ(scenes, 7);
}

// A full-size calibration (Adirondack's 2880 x 1988 original) applied to the
// quarter-size images: intrinsics and doffs scale with the image.
TEST(Calibration, ScalesToResizedImages) {
  const std::string full =
      "cam0=[4161.221 0 1445.577; 0 4161.221 984.686; 0 0 1]\ncam1=[4161.221 0 1654.636; 0 4161.221 984.686; 0 0 1]\n"
      "doffs=209.059\nbaseline=176.252\nwidth=2880\nheight=1988\nndisp=280\n";
  const StereoCalibration c = parse_calibration(full, "full.txt").for_image_size(720, 497, "full.txt");
  EXPECT_NEAR(c.fx, 4161.221 / 4, 1e-9);
  EXPECT_NEAR(c.fy, 4161.221 / 4, 1e-9);
  EXPECT_NEAR(c.cx, (1445.577 + 0.5) / 4 - 0.5, 1e-9);
  EXPECT_NEAR(c.doffs, 209.059 / 4, 1e-6);
  EXPECT_DOUBLE_EQ(c.baseline_m, 0.176252);
  EXPECT_EQ(c.width, 720);
  // The depth of a point is the same in both: its disparity scales too.
  const StereoCalibration f = parse_calibration(full, "full.txt");
  EXPECT_NEAR(c.disparity_to_depth(30), f.disparity_to_depth(120), 1e-12);
  EXPECT_TRUE(throws_input_error([&] { (void)f.for_image_size(640, 640, "full.txt"); }, "not a resized copy"));
}

TEST(Calibration, RefusesMalformedMiddleburyFiles) {
  const auto refuses = [](const std::string& text, const std::string& mention) {
    return throws_input_error([&] { (void)parse_middlebury_calibration(text, "calib.txt"); }, mention);
  };
  EXPECT_TRUE(refuses(replaced(kMiddlebury, "baseline= 176.252", ""), "calib.txt: no baseline"));
  EXPECT_TRUE(refuses(replaced(kMiddlebury, "baseline= 176.252", "baseline= 17x"), "baseline: expected a finite number"));
  EXPECT_TRUE(refuses(replaced(kMiddlebury, "baseline= 176.252", "baseline= -176"), "baseline must be positive"));
  EXPECT_TRUE(refuses(replaced(kMiddlebury, "baseline= 176.252", "baseline= 1.79e308"), "times the baseline is too large"));
  EXPECT_TRUE(refuses(replaced(kMiddlebury, "; 0 0 1 ] \n", "] \n"), "cam0: expected a camera matrix"));
  EXPECT_TRUE(refuses(replaced(kMiddlebury, "cam0=[ 1038.018", "cam0= 1038.018"), "cam0: expected a camera matrix"));
  EXPECT_TRUE(refuses(replaced(kMiddlebury, "doffs= 53.271", "doffs= 50"), "disagrees with cam1"));
  EXPECT_TRUE(refuses(replaced(kMiddlebury, "height= 496", ""), "width and height must be given together"));
  EXPECT_TRUE(refuses(replaced(kMiddlebury, "width= 718", "width= 71.5"), "width: expected a whole number"));
  EXPECT_TRUE(refuses(kMiddlebury + "baseline=100\n", "baseline is given twice"));
  EXPECT_TRUE(refuses(replaced(replaced(kMiddlebury, " doffs= 53.271 \n", ""),
                               "cam1=[ 1038.018 0 375.308 ; 0 1038.018 243.393 ; 0 0 1 ]\n", ""),
                      "neither doffs nor cam1"));
  EXPECT_TRUE(refuses(replaced(kMiddlebury, "0 1038.018 243.393 ; 0 0 1 ]\n", "0 1000 243.393 ; 0 0 1 ]\n"),
                      "not a rectified pair"));
}

TEST(Calibration, ReadsKittiRectifiedProjections) {
  const StereoCalibration c = parse_calibration(kKitti, "calib_cam_to_cam.txt");
  EXPECT_DOUBLE_EQ(c.fx, 721.5377);
  EXPECT_DOUBLE_EQ(c.cx, 609.5593);
  EXPECT_DOUBLE_EQ(c.cy, 172.854);
  EXPECT_NEAR(c.baseline_m, 387.5744 / 721.5377, 1e-12);
  EXPECT_DOUBLE_EQ(c.doffs, 0);
  EXPECT_EQ(c.width, 1242);
  EXPECT_EQ(c.height, 375);
}

TEST(Calibration, ReadsTheSharedKittiDrive) {
  const fs::path path = data_root() / "kitti" / "raw-2011_09_26_drive_0001" / "calib_cam_to_cam.txt";
  if (!fs::exists(path)) GTEST_SKIP() << path << " is missing (the shared data set)";
  const StereoCalibration c = read_calibration(path);
  EXPECT_DOUBLE_EQ(c.fx, 721.5377);
  EXPECT_NEAR(c.baseline_m, 0.5372, 1e-3);
  EXPECT_EQ(c.width, 1242);
}

TEST(Calibration, RefusesMalformedKittiFiles) {
  const auto refuses = [](const std::string& text, const std::string& mention) {
    return throws_input_error([&] { (void)parse_kitti_calibration(text, "cam.txt"); }, mention);
  };
  const std::string right_row = kKitti.substr(kKitti.find("P_rect_01"));
  EXPECT_TRUE(refuses(replaced(kKitti, right_row, ""), "cam.txt: no P_rect_01"));
  EXPECT_TRUE(refuses(replaced(kKitti, "-3.875744e+02 ", ""), "P_rect_01: expected 12 numbers"));
  EXPECT_TRUE(refuses(replaced(kKitti, "-3.875744e+02", "-3.87x"), "P_rect_01: expected a finite number"));
  EXPECT_TRUE(refuses(replaced(kKitti, "-3.875744e+02", "3.875744e+02"), "baseline must be positive"));
  EXPECT_TRUE(refuses(replaced(kKitti, "P_rect_01: 7.215377e+02", "P_rect_01: 7.0e+02"), "not a horizontally rectified"));
  EXPECT_TRUE(refuses(replaced(kKitti, "1.242000e+03 3.750000e+02", "1.242000e+03"), "S_rect_00: expected width and height"));
}

TEST(Calibration, ReadsOpenCvYamlFromStereoCalibrate) {
  const StereoCalibration c = parse_calibration(kOpenCvIntrinsicsYaml, "stereo.yml");
  EXPECT_DOUBLE_EQ(c.fx, 700);
  EXPECT_DOUBLE_EQ(c.cx, 319.5);
  EXPECT_DOUBLE_EQ(c.cy, 239.5);
  EXPECT_DOUBLE_EQ(c.baseline_m, 0.12);
  EXPECT_DOUBLE_EQ(c.doffs, 2);  // M2's cx - M1's
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  // Older OpenCV wrote no "---" after the header.
  EXPECT_DOUBLE_EQ(parse_calibration(replaced(kOpenCvIntrinsicsYaml, "---\n", ""), "stereo.yml").baseline_m, 0.12);
}

TEST(Calibration, ReadsOpenCvRectifiedProjectionsInYamlAndXml) {
  for (const std::string& text : {kOpenCvRectifiedYaml, kOpenCvRectifiedXml}) {
    const StereoCalibration c = parse_calibration(text, "rectified");
    EXPECT_DOUBLE_EQ(c.fx, 650);
    EXPECT_DOUBLE_EQ(c.cx, 310);
    EXPECT_DOUBLE_EQ(c.cy, 245);
    EXPECT_DOUBLE_EQ(c.baseline_m, 0.1);
    EXPECT_DOUBLE_EQ(c.doffs, 0);
    EXPECT_EQ(c.width, 640);
    EXPECT_EQ(c.height, 480);
  }
}

TEST(Calibration, RefusesMalformedOpenCvFiles) {
  const auto refuses = [](const std::string& text, const std::string& mention) {
    return throws_input_error([&] { (void)parse_calibration(text, "cv.yml"); }, mention);
  };
  const std::string& yaml = kOpenCvIntrinsicsYaml;
  EXPECT_TRUE(refuses(replaced(yaml, "0., 0., 1. ]\nD1", "0., 1. ]\nD1"), "M1: data has 8 values, rows x cols is 9"));
  EXPECT_TRUE(refuses(replaced(yaml, "data: [ -1.2e-01, 0., 0. ]", "data: [ -1.2e-01, abc, 0. ]"),
                      "T data item 2: expected a finite number"));
  EXPECT_TRUE(refuses(replaced(yaml, "data: [ -1.2e-01, 0., 0. ]", "data: [ -1.2e-01, 0., 0."), "malformed YAML at line"));
  EXPECT_TRUE(refuses(replaced(yaml, "   rows: 3\n   cols: 1\n   dt: d\n", "   rows: 3\n   cols: 1\n   dt: 3d\n"),
                      "T: dt \"3d\" is not a one-channel"));
  EXPECT_TRUE(refuses(replaced(yaml, "T: !!opencv-matrix", "Tx: !!opencv-matrix"), "no T"));
  EXPECT_TRUE(refuses(replaced(yaml, "imageSize: [ 640, 480 ]", "imageSize: [ 640 ]"), "imageSize: expected [width, height]"));
  EXPECT_TRUE(refuses("%YAML:1.0\n---\n- 1\n- 2\n", "expected a YAML map"));
  EXPECT_TRUE(refuses("%YAML:1.0\n---\nimages: [a.jpg, b.jpg]\n", "not a stereo calibration"));
  EXPECT_TRUE(refuses(replaced(kOpenCvRectifiedYaml, "-65., 0., 650., 245., 0.,", "0., 0., 650., 245., -65.,"),
                      "vertical stereo"));
  EXPECT_TRUE(refuses(replaced(kOpenCvRectifiedYaml, "   rows: 3\n   cols: 4\n", "   rows: 4\n   cols: 3\n"),
                      "P1: expected 3x4, found 4x3"));
  EXPECT_TRUE(refuses(replaced(kOpenCvRectifiedXml, "</P2>", ""), "malformed XML at line"));
  EXPECT_TRUE(refuses(replaced(kOpenCvRectifiedXml, "<cols>4</cols>", ""), "P1: an opencv-matrix needs <cols>"));
  EXPECT_TRUE(refuses("<?xml version=\"1.0\"?>\n<storage></storage>\n", "expected an OpenCV FileStorage document"));
}

// Debian's opencv-doc ships stereo_calib.xml (a list of images, not a calibration)
// and intrinsics.yml (stereoCalibrate's M1, D1, M2, D2 without the extrinsics).
TEST(Calibration, RefusesOpenCvSampleFilesThatAreNoStereoCalibration) {
  const fs::path data = "/usr/share/doc/opencv-doc/examples/data";
  if (!fs::exists(data / "stereo_calib.xml")) GTEST_SKIP() << data << " is missing (Debian package opencv-doc)";
  EXPECT_TRUE(throws_input_error([&] { (void)read_calibration(data / "stereo_calib.xml"); }, "not a stereo calibration"));
  EXPECT_TRUE(throws_input_error([&] { (void)read_calibration(data / "intrinsics.yml"); }, "no T"));
}

TEST(Calibration, RefusesUnknownEmptyAndMissingFiles) {
  EXPECT_TRUE(throws_input_error([] { (void)parse_calibration("focal 700\n", "x.txt"); }, "x.txt: unknown calibration format"));
  EXPECT_TRUE(throws_input_error([] { (void)parse_calibration(" \n", "x.txt"); }, "x.txt: empty calibration file"));
  EXPECT_TRUE(throws_input_error([] { (void)read_calibration("/nonexistent/calib.txt"); }, "/nonexistent/calib.txt"));
}

}  // namespace
}  // namespace keystone
