// OpenCV FileStorage calibrations, YAML (yaml-cpp) and XML (tinyxml2). Both are read
// into the same table of named matrices, from which one function builds the
// calibration, so the two syntaxes cannot drift apart in what they accept.
#include "calib/opencv_storage.hpp"

#include <tinyxml2.h>

#include <cmath>
#include <optional>

#include "calib/parse.hpp"
#include "keystone/calibration.hpp"

namespace keystone {

namespace calib {

namespace {

// Only these keys are read: the rectified pair's depth needs M1, M2, T, P1, P2 and
// the size; the raw rig (keystone/rig.hpp) also D1, D2, R, R1, R2. The rest of a
// file (E, F, Q, rms, ...) is not needed.
const std::vector<std::string> kUsedKeys = {"M1", "M2", "D1", "D2", "R", "T", "R1", "R2", "P1", "P2",
                                            "imageSize", "image_size", "image_width", "image_height"};

// OpenCV's element type codes (a single channel only: calibrations are never packed).
bool is_opencv_depth(const std::string& dt) { return dt.size() == 1 && std::string("ucwsifd").find(dt[0]) != std::string::npos; }

Matrix checked_matrix(int rows, int cols, const std::string& dt, std::vector<double> values, const std::string& name,
                      const std::string& key) {
  if (rows < 1 || cols < 1 || rows > 16 || cols > 16) fail(name, key + ": rows and cols must be 1 to 16");
  if (!is_opencv_depth(dt)) fail(name, key + ": dt \"" + dt + "\" is not a one-channel OpenCV type (u c w s i f d)");
  if (values.size() != static_cast<std::size_t>(rows * cols))
    fail(name, key + ": data has " + std::to_string(values.size()) + " values, rows x cols is " +
                   std::to_string(rows * cols));
  return {rows, cols, std::move(values)};
}

Matrix row_vector(std::vector<double> values, const std::string& name, const std::string& key) {
  if (values.empty()) fail(name, key + ": no value");
  const int count = static_cast<int>(values.size());
  return {1, count, std::move(values)};
}

}  // namespace

// ---- YAML --------------------------------------------------------------------------

double yaml_number(const YAML::Node& node, const std::string& name, const std::string& what) {
  if (!node.IsScalar()) fail(name, what + ": expected a number");
  return parse_number(node.Scalar(), name, what);
}

namespace {

int yaml_int(const YAML::Node& map, const char* field, const std::string& name, const std::string& key) {
  const YAML::Node node = map[field];
  if (!node) fail(name, key + ": an opencv-matrix needs " + field);
  const double value = yaml_number(node, name, key + " " + field);
  if (value != std::floor(value) || std::abs(value) > 1e6) fail(name, key + " " + field + ": expected an integer");
  return static_cast<int>(value);
}

}  // namespace

std::vector<double> yaml_numbers(const YAML::Node& sequence, const std::string& name, const std::string& what) {
  if (!sequence.IsSequence()) fail(name, what + ": expected a sequence of numbers [a, b, ...]");
  std::vector<double> values;
  for (std::size_t i = 0; i < sequence.size(); ++i)
    values.push_back(yaml_number(sequence[i], name, what + " item " + std::to_string(i + 1)));
  return values;
}

Matrix yaml_matrix(const YAML::Node& node, const std::string& name, const std::string& key) {
  if (node.IsMap()) {
    // ROS camera_info and EuRoC matrices have no dt: their values are doubles.
    const YAML::Node dt = node["dt"], data = node["data"];
    if (dt && !dt.IsScalar()) fail(name, key + ": dt must be a type letter");
    if (!data) fail(name, key + ": a matrix needs data");
    return checked_matrix(yaml_int(node, "rows", name, key), yaml_int(node, "cols", name, key),
                          dt ? dt.Scalar() : "d", yaml_numbers(data, name, key + " data"), name, key);
  }
  if (node.IsSequence()) return row_vector(yaml_numbers(node, name, key), name, key);
  return row_vector({yaml_number(node, name, key)}, name, key);
}

YAML::Node load_yaml(std::string_view text, const std::string& name) {
  try {
    // yaml-cpp reads OpenCV's "%YAML:1.0" header as a YAML 1.0 directive and its
    // "!!opencv-matrix" tags as ordinary tags, so the text goes in unchanged.
    return YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    fail(name, "malformed YAML at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

namespace {

Storage read_yaml(std::string_view text, const std::string& name) {
  // Const, so that looking a key up never adds it.
  const YAML::Node root = load_yaml(text, name);
  if (!root.IsMap()) fail(name, "expected a YAML map of named matrices (M1, T, P1, ...)");
  Storage storage;
  for (const std::string& key : kUsedKeys) {
    if (const YAML::Node node = root[key]) storage[key] = yaml_matrix(node, name, key);
  }
  return storage;
}

// ---- XML ---------------------------------------------------------------------------

using tinyxml2::XMLElement;

std::string xml_text(const XMLElement& e) { return e.GetText() == nullptr ? "" : e.GetText(); }

const XMLElement& xml_child(const XMLElement& parent, const char* tag, const std::string& name, const std::string& key) {
  const XMLElement* e = parent.FirstChildElement(tag);
  if (e == nullptr) fail(name, key + ": an opencv-matrix needs <" + tag + ">");
  return *e;
}

int xml_int(const XMLElement& parent, const char* tag, const std::string& name, const std::string& key) {
  const double value = calib::parse_number(calib::trim(xml_text(xml_child(parent, tag, name, key))), name,
                                           key + " " + tag);
  if (value != std::floor(value) || std::abs(value) > 1e6) fail(name, key + " " + tag + ": expected an integer");
  return static_cast<int>(value);
}

Matrix xml_matrix(const XMLElement& e, const std::string& name, const std::string& key) {
  const char* type = e.Attribute("type_id");
  if (type != nullptr && std::string_view(type) == "opencv-matrix") {
    const std::string dt(calib::trim(xml_text(xml_child(e, "dt", name, key))));
    return checked_matrix(xml_int(e, "rows", name, key), xml_int(e, "cols", name, key), dt,
                          calib::parse_numbers(xml_text(xml_child(e, "data", name, key)), name, key + " data"), name,
                          key);
  }
  return row_vector(calib::parse_numbers(xml_text(e), name, key), name, key);
}

Storage read_xml(std::string_view text, const std::string& name) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS)
    fail(name, "malformed XML at line " + std::to_string(doc.ErrorLineNum()) + ": " + doc.ErrorName());
  const XMLElement* root = doc.RootElement();
  if (root == nullptr || std::string_view(root->Name()) != "opencv_storage")
    fail(name, "expected an OpenCV FileStorage document (<opencv_storage>)");
  Storage storage;
  for (const std::string& key : kUsedKeys) {
    if (const XMLElement* e = root->FirstChildElement(key.c_str())) storage[key] = xml_matrix(*e, name, key);
  }
  return storage;
}

}  // namespace

Storage read_opencv_storage(std::string_view text, const std::string& name) {
  return trim(text).starts_with("<") ? read_xml(text, name) : read_yaml(text, name);
}

// ---- From matrices to the calibration ----------------------------------------------

const Matrix* lookup(const Storage& storage, const std::string& key) {
  const auto it = storage.find(key);
  return it == storage.end() ? nullptr : &it->second;
}

const Matrix& shaped(const Matrix* m, int rows, int cols, const std::string& name, const std::string& key) {
  if (m == nullptr) fail(name, "no " + key);
  if (m->rows != rows || m->cols != cols)
    fail(name, key + ": expected " + std::to_string(rows) + "x" + std::to_string(cols) + ", found " +
                   std::to_string(m->rows) + "x" + std::to_string(m->cols));
  return *m;
}

namespace {

void read_image_size(const Storage& storage, StereoCalibration& c, const std::string& name) {
  for (const char* key : {"imageSize", "image_size"}) {
    if (const Matrix* m = lookup(storage, key)) {
      if (m->values.size() != 2) fail(name, std::string(key) + ": expected [width, height]");
      c.width = calib::parse_image_side(m->values[0], name, std::string(key) + " width");
      c.height = calib::parse_image_side(m->values[1], name, std::string(key) + " height");
      return;
    }
  }
  const Matrix* w = lookup(storage, "image_width");
  const Matrix* h = lookup(storage, "image_height");
  if ((w == nullptr) != (h == nullptr)) fail(name, "image_width and image_height must be given together");
  if (w != nullptr) {
    c.width = calib::parse_image_side(shaped(w, 1, 1, name, "image_width").values[0], name, "image_width");
    c.height = calib::parse_image_side(shaped(h, 1, 1, name, "image_height").values[0], name, "image_height");
  }
}

StereoCalibration from_storage(const Storage& storage, const std::string& name) {
  StereoCalibration c;
  const Matrix* p1 = lookup(storage, "P1");
  const Matrix* p2 = lookup(storage, "P2");
  if (p1 != nullptr || p2 != nullptr) {
    // stereoRectify's projections: P2 = [f 0 cx2 Tx*f; 0 f cy 0; 0 0 1 0] for a
    // horizontal pair, Tx being the right camera's offset (negative for a right camera).
    const Matrix& left = shaped(p1, 3, 4, name, "P1");
    const Matrix& right = shaped(p2, 3, 4, name, "P2");
    if (right.at(1, 3) != 0) fail(name, "P2 shifts rows (vertical stereo): only horizontal pairs are supported");
    c.fx = left.at(0, 0);
    c.fy = left.at(1, 1);
    c.cx = left.at(0, 2);
    c.cy = left.at(1, 2);
    c.baseline_m = left.at(0, 3) / left.at(0, 0) - right.at(0, 3) / right.at(0, 0);
    c.doffs = right.at(0, 2) - left.at(0, 2);
  } else {
    // No rectification stored: the images are taken as rectified already, with the
    // intrinsics of M1 and the baseline the length of T.
    if (lookup(storage, "M1") == nullptr)
      fail(name, "neither P1 / P2 nor M1 / T: not a stereo calibration (stereoCalibrate / stereoRectify output)");
    const Matrix& m1 = shaped(lookup(storage, "M1"), 3, 3, name, "M1");
    const Matrix* t = lookup(storage, "T");
    if (t == nullptr) fail(name, "no T (the translation between the cameras gives the baseline)");
    if (t->values.size() != 3) fail(name, "T: expected 3 values");
    c.fx = m1.at(0, 0);
    c.fy = m1.at(1, 1);
    c.cx = m1.at(0, 2);
    c.cy = m1.at(1, 2);
    c.baseline_m = std::hypot(t->values[0], t->values[1], t->values[2]);
    if (const Matrix* m2 = lookup(storage, "M2")) c.doffs = shaped(m2, 3, 3, name, "M2").at(0, 2) - c.cx;
  }
  read_image_size(storage, c, name);
  c.validate(name);
  return c;
}

}  // namespace

}  // namespace calib

StereoCalibration parse_opencv_yaml_calibration(std::string_view text, const std::string& name) {
  return calib::from_storage(calib::read_yaml(text, name), name);
}

StereoCalibration parse_opencv_xml_calibration(std::string_view text, const std::string& name) {
  return calib::from_storage(calib::read_xml(text, name), name);
}

}  // namespace keystone
