// Raw stereo rigs: OpenCV stereoCalibrate files, ROS camera_info pairs and EuRoC
// sensor.yaml pairs, and the folders of the data sets that hold their calibration.
#include "keystone/rig.hpp"

#include <cmath>

#include "calib/opencv_storage.hpp"
#include "calib/parse.hpp"
#include "keystone/error.hpp"
#include "keystone/io.hpp"

namespace keystone {

namespace {

namespace fs = std::filesystem;
using calib::fail;
using calib::Matrix;

Matrix3 to_matrix3(const Matrix& m) {
  Matrix3 out{};
  std::copy(m.values.begin(), m.values.end(), out.begin());
  return out;
}

Matrix34 to_matrix34(const Matrix& m) {
  Matrix34 out{};
  std::copy(m.values.begin(), m.values.end(), out.begin());
  return out;
}

Matrix3 multiply(const Matrix3& a, const Matrix3& b) {
  Matrix3 c{};
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j) c[r * 3 + j] += a[r * 3 + k] * b[k * 3 + j];
  return c;
}

Matrix3 transposed(const Matrix3& a) {
  Matrix3 t{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) t[c * 3 + r] = a[r * 3 + c];
  return t;
}

std::array<double, 3> apply(const Matrix3& a, const std::array<double, 3>& v) {
  std::array<double, 3> out{};
  for (int r = 0; r < 3; ++r) out[r] = a[r * 3] * v[0] + a[r * 3 + 1] * v[1] + a[r * 3 + 2] * v[2];
  return out;
}

std::vector<double> distortion_values(const Matrix* matrix, const std::string& name, const std::string& key) {
  if (matrix == nullptr) fail(name, "no " + key);
  const Matrix& m = *matrix;
  if (m.rows != 1 && m.cols != 1) fail(name, key + ": expected a row or a column of coefficients");
  return m.values;
}

std::string text_of(const std::vector<std::uint8_t>& bytes) { return {bytes.begin(), bytes.end()}; }

bool has_key(std::string_view text, std::string_view key) {
  for (std::size_t at = text.find(key); at != std::string_view::npos; at = text.find(key, at + 1)) {
    if (at == 0 || text[at - 1] == '\n') return true;
  }
  return false;
}

// ---- OpenCV stereoCalibrate --------------------------------------------------------

StereoRig rig_from_storage(const calib::Storage& storage, const std::string& name) {
  using calib::lookup;
  using calib::shaped;
  StereoRig rig;
  rig.left.matrix = to_matrix3(shaped(lookup(storage, "M1"), 3, 3, name, "M1"));
  rig.right.matrix = to_matrix3(shaped(lookup(storage, "M2"), 3, 3, name, "M2"));
  rig.left.distortion = distortion_values(lookup(storage, "D1"), name, "D1");
  rig.right.distortion = distortion_values(lookup(storage, "D2"), name, "D2");
  rig.rotation = to_matrix3(shaped(lookup(storage, "R"), 3, 3, name, "R"));
  const Matrix* t = lookup(storage, "T");
  if (t == nullptr || t->values.size() != 3) fail(name, "T: expected the 3 values of the translation");
  std::copy(t->values.begin(), t->values.end(), rig.translation.begin());
  if (lookup(storage, "R1") != nullptr || lookup(storage, "P1") != nullptr) {
    rig.rectification = RectifyingTransform{to_matrix3(shaped(lookup(storage, "R1"), 3, 3, name, "R1")),
                                            to_matrix3(shaped(lookup(storage, "R2"), 3, 3, name, "R2")),
                                            to_matrix34(shaped(lookup(storage, "P1"), 3, 4, name, "P1")),
                                            to_matrix34(shaped(lookup(storage, "P2"), 3, 4, name, "P2"))};
  }
  const Matrix* size = lookup(storage, "imageSize");
  if (size == nullptr) size = lookup(storage, "image_size");
  if (size == nullptr || size->values.size() != 2)
    fail(name, "imageSize: a raw rig needs the calibrated image size [width, height]");
  rig.left.width = rig.right.width = calib::parse_image_side(size->values[0], name, "imageSize width");
  rig.left.height = rig.right.height = calib::parse_image_side(size->values[1], name, "imageSize height");
  return rig;
}

// ---- ROS camera_info ---------------------------------------------------------------

struct RosCamera {
  CameraModel model;
  Matrix3 rectification{};
  Matrix34 projection{};
};

const YAML::Node& required(const YAML::Node& node, const std::string& name, const std::string& key) {
  if (!node) fail(name, "no " + key);
  return node;
}

int yaml_side(const YAML::Node& root, const char* key, const std::string& name) {
  return calib::parse_image_side(calib::yaml_number(required(root[key], name, key), name, key), name, key);
}

Matrix yaml_shaped(const YAML::Node& root, const char* key, int rows, int cols, const std::string& name) {
  const Matrix m = calib::yaml_matrix(required(root[key], name, key), name, key);
  return calib::shaped(&m, rows, cols, name, key);
}

std::string yaml_text(const YAML::Node& root, const char* key, const std::string& name) {
  const YAML::Node node = required(root[key], name, key);
  if (!node.IsScalar()) fail(name, std::string(key) + ": expected a name");
  return node.Scalar();
}

const YAML::Node yaml_map(std::string_view text, const std::string& name, const char* what) {
  const YAML::Node root = calib::load_yaml(text, name);
  if (!root.IsMap()) fail(name, std::string("expected a YAML map (") + what + ")");
  return root;
}

RosCamera parse_ros_camera(std::string_view text, const std::string& name) {
  const YAML::Node root = yaml_map(text, name, "a ROS camera_info file");
  RosCamera camera;
  camera.model.width = yaml_side(root, "image_width", name);
  camera.model.height = yaml_side(root, "image_height", name);
  camera.model.matrix = to_matrix3(yaml_shaped(root, "camera_matrix", 3, 3, name));
  const std::string model = yaml_text(root, "distortion_model", name);
  if (model != "plumb_bob" && model != "rational_polynomial")
    fail(name, "distortion_model " + model + ": only plumb_bob and rational_polynomial lenses are supported");
  const Matrix coefficients = calib::yaml_matrix(required(root["distortion_coefficients"], name,
                                                           "distortion_coefficients"),
                                                  name, "distortion_coefficients");
  camera.model.distortion = distortion_values(&coefficients, name, "distortion_coefficients");
  camera.rectification = to_matrix3(yaml_shaped(root, "rectification_matrix", 3, 3, name));
  camera.projection = to_matrix34(yaml_shaped(root, "projection_matrix", 3, 4, name));
  return camera;
}

// ---- EuRoC sensor.yaml -------------------------------------------------------------

struct EurocCamera {
  CameraModel model;
  Matrix3 body_rotation{};  // T_BS: a point in camera coordinates to body coordinates
  std::array<double, 3> body_translation{};
};

EurocCamera parse_euroc_camera(std::string_view text, const std::string& name) {
  const YAML::Node root = yaml_map(text, name, "an EuRoC sensor.yaml");
  EurocCamera camera;
  const std::string model = yaml_text(root, "camera_model", name);
  if (model != "pinhole") fail(name, "camera_model " + model + ": only pinhole cameras are supported");
  const std::string distortion = yaml_text(root, "distortion_model", name);
  if (distortion != "radial-tangential")
    fail(name, "distortion_model " + distortion + ": only radial-tangential lenses are supported");
  const std::vector<double> size =
      calib::yaml_numbers(required(root["resolution"], name, "resolution"), name, "resolution");
  if (size.size() != 2) fail(name, "resolution: expected [width, height]");
  camera.model.width = calib::parse_image_side(size[0], name, "resolution width");
  camera.model.height = calib::parse_image_side(size[1], name, "resolution height");
  const std::vector<double> k =
      calib::yaml_numbers(required(root["intrinsics"], name, "intrinsics"), name, "intrinsics");
  if (k.size() != 4) fail(name, "intrinsics: expected [fu, fv, cu, cv]");
  camera.model.matrix = {k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1};
  camera.model.distortion = calib::yaml_numbers(required(root["distortion_coefficients"], name,
                                                         "distortion_coefficients"),
                                                name, "distortion_coefficients");
  const Matrix pose = yaml_shaped(root, "T_BS", 4, 4, name);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) camera.body_rotation[r * 3 + c] = pose.at(r, c);
    camera.body_translation[r] = pose.at(r, 3);
  }
  return camera;
}

CameraCalibration read_folder(const fs::path& folder) {
  for (const fs::path& root : {folder, folder / "mav0"}) {
    if (fs::exists(root / "cam0" / "sensor.yaml"))
      return read_camera_calibration({root / "cam0" / "sensor.yaml", root / "cam1" / "sensor.yaml"});
  }
  for (const char* file : {"calib_cam_to_cam.txt", "calib.txt"}) {
    if (fs::exists(folder / file)) return read_camera_calibration({folder / file});
  }
  fail(folder.string(),
       "no calibration found in this folder (EuRoC cam0/sensor.yaml and cam1/sensor.yaml, KITTI "
       "calib_cam_to_cam.txt or Middlebury calib.txt)");
}

}  // namespace

void StereoRig::validate(const std::string& name) const {
  for (const CameraModel* camera : {&left, &right}) {
    const std::string which = camera == &left ? "left camera" : "right camera";
    require(camera->width > 0 && camera->height > 0, name + ": the " + which + "'s image size is missing");
    for (const double v : camera->matrix) require(std::isfinite(v), name + ": calibration values must be finite");
    for (const double v : camera->distortion) require(std::isfinite(v), name + ": calibration values must be finite");
    require(camera->matrix[0] > 0 && camera->matrix[4] > 0, name + ": the " + which + "'s focal length must be positive");
    const std::size_t n = camera->distortion.size();
    require(n == 0 || n == 4 || n == 5 || n == 8,
            name + ": the " + which + " has " + std::to_string(n) + " distortion coefficients; 4, 5 or 8 are supported");
  }
  require(left.width == right.width && left.height == right.height,
          name + ": the two cameras are calibrated for different image sizes");
  for (const double v : rotation) require(std::isfinite(v), name + ": calibration values must be finite");
  for (const double v : translation) require(std::isfinite(v), name + ": calibration values must be finite");
  require(std::hypot(translation[0], translation[1], translation[2]) > 0,
          name + ": the cameras are at the same place (zero translation)");
}

CameraCalibration parse_camera_calibration(std::string_view text, const std::string& name) {
  if (has_key(text, "camera_matrix:"))
    fail(name, "a ROS camera_info file describes one camera: give the left and the right camera's files");
  if (has_key(text, "T_BS:"))
    fail(name, "an EuRoC sensor.yaml describes one camera: give cam0's and cam1's files, or the sequence folder");
  const std::string_view body = calib::trim(text);
  if (body.starts_with("<") || body.starts_with("%YAML")) {
    const calib::Storage storage = calib::read_opencv_storage(text, name);
    if (calib::lookup(storage, "D1") != nullptr && calib::lookup(storage, "R") != nullptr) {
      StereoRig rig = rig_from_storage(storage, name);
      rig.validate(name);
      return rig;
    }
  }
  return parse_calibration(text, name);
}

StereoRig parse_ros_camera_info(std::string_view left, std::string_view right, const std::string& left_name,
                                const std::string& right_name) {
  const RosCamera l = parse_ros_camera(left, left_name), r = parse_ros_camera(right, right_name);
  StereoRig rig;
  rig.left = l.model;
  rig.right = r.model;
  rig.rectification = RectifyingTransform{l.rectification, r.rectification, l.projection, r.projection};
  // The rectified views differ by a shift along x: x_rect_r = x_rect_l + (Tx, Ty, 0)
  // with Tx = P_r[0][3] / fx'. Undoing each rectifying rotation gives R and T.
  const double fx = r.projection[0], fy = r.projection[5];
  if (!(fx > 0 && fy > 0)) fail(right_name, "projection_matrix: the focal length must be positive");
  const Matrix3 back = transposed(r.rectification);
  rig.rotation = multiply(back, l.rectification);
  rig.translation = apply(back, {r.projection[3] / fx, r.projection[7] / fy, 0});
  rig.validate(left_name + " and " + right_name);
  return rig;
}

StereoRig parse_euroc_sensors(std::string_view cam0, std::string_view cam1, const std::string& cam0_name,
                              const std::string& cam1_name) {
  const EurocCamera c0 = parse_euroc_camera(cam0, cam0_name), c1 = parse_euroc_camera(cam1, cam1_name);
  StereoRig rig;
  rig.left = c0.model;
  rig.right = c1.model;
  // x_body = R0 x_0 + t0 = R1 x_1 + t1, so x_1 = R1^T R0 x_0 + R1^T (t0 - t1).
  const Matrix3 back = transposed(c1.body_rotation);
  rig.rotation = multiply(back, c0.body_rotation);
  rig.translation = apply(back, {c0.body_translation[0] - c1.body_translation[0],
                                 c0.body_translation[1] - c1.body_translation[1],
                                 c0.body_translation[2] - c1.body_translation[2]});
  rig.validate(cam0_name + " and " + cam1_name);
  return rig;
}

CameraCalibration read_camera_calibration(const std::vector<fs::path>& paths) {
  require(paths.size() == 1 || paths.size() == 2,
          "--calib: give one calibration file or folder, or two camera files (left first)");
  if (paths.size() == 1) {
    if (fs::is_directory(paths[0])) return read_folder(paths[0]);
    return parse_camera_calibration(text_of(read_file(paths[0])), paths[0].string());
  }
  const std::string left = text_of(read_file(paths[0])), right = text_of(read_file(paths[1]));
  if (has_key(left, "camera_matrix:")) return parse_ros_camera_info(left, right, paths[0].string(), paths[1].string());
  if (has_key(left, "T_BS:")) return parse_euroc_sensors(left, right, paths[0].string(), paths[1].string());
  fail(paths[0].string(), "two calibration files must be ROS camera_info or EuRoC sensor.yaml files, left first");
}

}  // namespace keystone
