// Ground-truth poses of a KITTI raw drive from its OXTS records (as the KITTI raw
// devkit's convertOxtsToPose), relative trajectory errors (as the odometry
// devkit's calcSequenceErrors), and a top-view plot.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "calib/parse.hpp"
#include "core/text_lines.hpp"
#include "keystone/error.hpp"
#include "keystone/io.hpp"
#include "keystone/odometry.hpp"

namespace keystone {

namespace fs = std::filesystem;

namespace {

constexpr double kEarthRadiusM = 6378137.0;  // the devkit's Mercator sphere

std::string read_text(const fs::path& path) {
  const std::vector<std::uint8_t> bytes = read_file(path);
  return {bytes.begin(), bytes.end()};
}

// The numbers after `key:` in a KITTI calibration text; exactly `count` of them.
std::vector<double> calibration_values(const fs::path& path, const std::string& key, std::size_t count) {
  const std::string text = read_text(path);
  const std::string name = path.string();
  std::vector<double> values;
  for_each_line(text, [&](std::string_view line, int) {
    line = calib::trim(line);
    if (line.size() > key.size() && line.substr(0, key.size()) == key && line[key.size()] == ':') {
      values = calib::parse_numbers(line.substr(key.size() + 1), name, key);
    }
  });
  require(values.size() == count,
          name + ": " + key + " needs " + std::to_string(count) + " numbers, found " + std::to_string(values.size()));
  return values;
}

// A rigid transform from a file's row-major R (3 x 3) and T (3).
Pose3 read_rigid(const fs::path& path) {
  const std::vector<double> r = calibration_values(path, "R", 9), t = calibration_values(path, "T", 3);
  Pose3 pose = Pose3::Identity();
  pose.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r.data());
  pose.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  require(std::abs(pose.linear().determinant() - 1) < 1e-3, path.string() + ": R is not a rotation");
  return pose;
}

double rotation_angle(const Eigen::Matrix3d& r) {
  return std::acos(std::clamp((r.trace() - 1) / 2, -1.0, 1.0));
}

}  // namespace

OxtsRecord parse_oxts_record(std::string_view text, const std::string& name) {
  const std::vector<double> values = calib::parse_numbers(text, name, "OXTS record");
  require(values.size() >= 6, name + ": an OXTS record needs lat lon alt roll pitch yaw, found " +
                                  std::to_string(values.size()) + " numbers");
  require(std::abs(values[0]) < 90 && std::abs(values[1]) <= 180, name + ": latitude or longitude out of range");
  return {values[0], values[1], values[2], values[3], values[4], values[5]};
}

Trajectory oxts_to_imu_poses(const std::vector<OxtsRecord>& records) {
  Trajectory poses;
  if (records.empty()) return poses;
  const double scale = std::cos(records.front().lat * std::numbers::pi / 180);
  Pose3 first_inverse = Pose3::Identity();
  for (std::size_t i = 0; i < records.size(); ++i) {
    const OxtsRecord& o = records[i];
    Pose3 pose = Pose3::Identity();
    pose.translation() = Eigen::Vector3d(scale * o.lon * std::numbers::pi * kEarthRadiusM / 180,
                                         scale * kEarthRadiusM * std::log(std::tan((90 + o.lat) * std::numbers::pi / 360)),
                                         o.alt);
    pose.linear() = (Eigen::AngleAxisd(o.yaw, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(o.pitch, Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(o.roll, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
    if (i == 0) first_inverse = pose.inverse();
    poses.push_back(first_inverse * pose);
  }
  return poses;
}

Pose3 read_kitti_cam_to_imu(const fs::path& calib_dir) {
  const Pose3 velo_from_imu = read_rigid(calib_dir / "calib_imu_to_velo.txt");
  const Pose3 cam_from_velo = read_rigid(calib_dir / "calib_velo_to_cam.txt");
  const std::vector<double> r = calibration_values(calib_dir / "calib_cam_to_cam.txt", "R_rect_00", 9);
  Pose3 rectified_from_cam = Pose3::Identity();
  rectified_from_cam.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r.data());
  return (rectified_from_cam * cam_from_velo * velo_from_imu).inverse();
}

Trajectory kitti_ground_truth(const fs::path& drive, const fs::path& calib_dir, bool at_image_times) {
  const fs::path folder = drive / "oxts" / "data";
  std::error_code ec;
  require(fs::is_directory(folder, ec), folder.string() + ": no OXTS records (a KITTI raw drive has oxts/data/*.txt)");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder)) {
    if (e.path().extension() == ".txt") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  require(!files.empty(), folder.string() + ": no OXTS records");
  std::vector<OxtsRecord> records;
  for (const fs::path& f : files) records.push_back(parse_oxts_record(read_text(f), f.string()));
  Trajectory imu = oxts_to_imu_poses(records);
  if (at_image_times) {
    const std::vector<double> record_times = read_kitti_timestamps(drive / "oxts" / "timestamps.txt");
    const std::vector<double> image_times = read_kitti_timestamps(drive / "image_00" / "timestamps.txt");
    require(record_times.size() == imu.size(), drive.string() + ": oxts/timestamps.txt does not list every record");
    imu = interpolate_poses(imu, record_times, image_times);
    const Pose3 first_inverse = imu.front().inverse();
    for (Pose3& p : imu) p = first_inverse * p;
  }
  const Pose3 imu_from_cam = read_kitti_cam_to_imu(calib_dir);
  const Pose3 cam_from_imu = imu_from_cam.inverse();
  Trajectory poses;
  for (const Pose3& p : imu) poses.push_back(cam_from_imu * p * imu_from_cam);
  return poses;
}

std::vector<double> read_kitti_timestamps(const fs::path& path) {
  return parse_kitti_timestamps(read_text(path), path.string());
}

std::vector<double> parse_kitti_timestamps(std::string_view text, const std::string& name) {
  std::vector<double> times;
  for_each_line(text, [&](std::string_view line, int number) {
    line = calib::trim(line);
    if (line.empty()) return;
    const std::string where = "line " + std::to_string(number);
    const std::size_t space = line.find(' ');
    require(space != std::string_view::npos, name + ": " + where + " is not 'YYYY-MM-DD HH:MM:SS.fraction'");
    const std::vector<double> hms = calib::parse_numbers(line.substr(space + 1), name, where, ":");
    require(hms.size() == 3, name + ": " + where + " is not 'YYYY-MM-DD HH:MM:SS.fraction'");
    times.push_back(3600 * hms[0] + 60 * hms[1] + hms[2]);
    require(times.size() < 2 || times.back() >= times[times.size() - 2], name + ": " + where + " goes back in time");
  });
  require(!times.empty(), name + ": no timestamps");
  return times;
}

Trajectory interpolate_poses(const Trajectory& poses, const std::vector<double>& times, const std::vector<double>& at) {
  require(!poses.empty() && poses.size() == times.size(), "interpolation: one time per pose is needed");
  Trajectory out;
  for (const double t : at) {
    const auto after = std::upper_bound(times.begin(), times.end(), t);
    if (after == times.begin() || after == times.end()) {
      out.push_back(after == times.begin() ? poses.front() : poses.back());
      continue;
    }
    const std::size_t i = static_cast<std::size_t>(after - times.begin());
    const double span = times[i] - times[i - 1];
    const double f = span > 0 ? (t - times[i - 1]) / span : 0.0;
    Pose3 p = Pose3::Identity();
    p.linear() = Eigen::Quaterniond(poses[i - 1].linear()).slerp(f, Eigen::Quaterniond(poses[i].linear())).toRotationMatrix();
    p.translation() = (1 - f) * poses[i - 1].translation() + f * poses[i].translation();
    out.push_back(p);
  }
  return out;
}

TrajectoryErrors relative_errors(const Trajectory& estimate, const Trajectory& ground_truth,
                                 const std::vector<double>& lengths_m, int step) {
  require(estimate.size() == ground_truth.size(), "evaluation: the estimate has " + std::to_string(estimate.size()) +
                                                      " poses, the ground truth " + std::to_string(ground_truth.size()));
  require(step >= 1, "evaluation: step must be >= 1");
  TrajectoryErrors errors;
  std::vector<double> distance(ground_truth.size(), 0.0);  // along the path from frame 0
  for (std::size_t i = 1; i < ground_truth.size(); ++i) {
    distance[i] = distance[i - 1] + (ground_truth[i].translation() - ground_truth[i - 1].translation()).norm();
  }
  errors.path_length_m = distance.empty() ? 0.0 : distance.back();
  for (std::size_t first = 0; first < ground_truth.size(); first += static_cast<std::size_t>(step)) {
    for (const double length : lengths_m) {
      const auto last = std::find_if(distance.begin() + static_cast<std::ptrdiff_t>(first), distance.end(),
                                     [&](double d) { return d > distance[first] + length; });
      if (last == distance.end()) continue;
      const std::size_t l = static_cast<std::size_t>(last - distance.begin());
      const Pose3 truth = ground_truth[first].inverse() * ground_truth[l];
      const Pose3 estimated = estimate[first].inverse() * estimate[l];
      const Pose3 error = estimated.inverse() * truth;
      errors.segments.push_back({static_cast<int>(first), static_cast<int>(l), length,
                                 100 * error.translation().norm() / length,
                                 rotation_angle(error.linear()) * 180 / std::numbers::pi / length});
    }
  }
  for (const SegmentError& s : errors.segments) {
    errors.translation_percent += s.translation_percent / static_cast<double>(errors.segments.size());
    errors.rotation_deg_per_m += s.rotation_deg_per_m / static_cast<double>(errors.segments.size());
  }
  return errors;
}

std::string trajectory_svg(const Trajectory& estimate, const Trajectory& ground_truth) {
  constexpr double kSize = 600, kMargin = 40;
  double min_x = 0, max_x = 0, min_z = 0, max_z = 0;
  for (const Trajectory* t : {&estimate, &ground_truth}) {
    for (const Pose3& p : *t) {
      min_x = std::min(min_x, p.translation().x()), max_x = std::max(max_x, p.translation().x());
      min_z = std::min(min_z, p.translation().z()), max_z = std::max(max_z, p.translation().z());
    }
  }
  // One scale for both axes, so the plot keeps the path's shape.
  const double span = std::max({max_x - min_x, max_z - min_z, 1.0});
  const double scale = (kSize - 2 * kMargin) / span;
  // The narrower extent is centred.
  const double left = kMargin + (span - (max_x - min_x)) * scale / 2;
  const double bottom = kSize - kMargin - (span - (max_z - min_z)) * scale / 2;
  const auto point = [&](const Pose3& p) {
    char xy[64];
    std::snprintf(xy, sizeof xy, "%.2f,%.2f ", left + (p.translation().x() - min_x) * scale,
                  bottom - (p.translation().z() - min_z) * scale);
    return std::string(xy);
  };
  const auto polyline = [&](const Trajectory& t, const char* color) {
    std::string s = "<polyline fill=\"none\" stroke-width=\"2\" stroke=\"" + std::string(color) + "\" points=\"";
    for (const Pose3& p : t) s += point(p);
    return s + "\"/>\n";
  };
  char caption[160];
  std::snprintf(caption, sizeof caption,
                "<text x=\"%.0f\" y=\"%.0f\" font-size=\"12\">top view (x right, z forward), %.1f m across</text>\n",
                kMargin, kSize - 12, span);
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"600\" height=\"600\" viewBox=\"0 0 600 600\">\n"
         "<rect width=\"600\" height=\"600\" fill=\"white\"/>\n" +
         polyline(ground_truth, "black") + polyline(estimate, "red") +
         "<text x=\"40\" y=\"24\" font-size=\"14\" fill=\"black\">ground truth (OXTS)</text>\n"
         "<text x=\"200\" y=\"24\" font-size=\"14\" fill=\"red\">Keystone odometry</text>\n" +
         caption + "</svg>\n";
}

}  // namespace keystone
