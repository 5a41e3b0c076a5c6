// The bad-input matrix: every command against every way its inputs and outputs can
// be wrong. The contract (README, "Guarantees"): exit code 2, exactly one line on
// standard error starting with "keystone: ", and no file written or changed. Each
// row runs the binary in a fresh sandbox of generated inputs; a row is
// `Matrix/BadInput.Matrix/<command>_<case>` in CTest (`ctest -R BadInput`).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "keystone/image.hpp"
#include "keystone/io.hpp"
#include "test_support.hpp"

namespace keystone {
namespace {

namespace fs = std::filesystem;
using test_support::bytes_of;
using test_support::read_bytes;
using test_support::TempDir;
using test_support::write_bytes;
using test_support::write_string;

// ---- Running the command -------------------------------------------------------------

enum class RunMode {
  plain,
  disk_full,       // every file write fails (RLIMIT_FSIZE 0, as on a full disk)
  stdout_is_full,  // standard output is /dev/full
};

struct RunResult {
  int exit_code = -1;
  std::string out, err;
};

// Drains both pipes until the child closes them, so that neither can fill up.
void drain(int out_fd, int err_fd, RunResult& result) {
  std::array<pollfd, 2> fds{{{out_fd, POLLIN, 0}, {err_fd, POLLIN, 0}}};
  std::array<std::string*, 2> sinks{&result.out, &result.err};
  int open_fds = 2;
  while (open_fds > 0) {
    if (poll(fds.data(), fds.size(), -1) < 0) break;
    for (std::size_t i = 0; i < fds.size(); ++i) {
      if (fds[i].fd < 0 || fds[i].revents == 0) continue;
      char buffer[4096];
      const ssize_t n = read(fds[i].fd, buffer, sizeof buffer);
      if (n > 0) {
        sinks[i]->append(buffer, static_cast<std::size_t>(n));
      } else {
        close(fds[i].fd);
        fds[i].fd = -1;
        --open_fds;
      }
    }
  }
}

// Runs the keystone binary with args (fork + exec, no shell), its standard output and
// error captured through pipes so that a file-size limit does not touch them.
RunResult run_keystone(const std::vector<std::string>& args, RunMode mode, const fs::path& cwd) {
  std::vector<std::string> argv_strings = {KEYSTONE_BINARY};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& s : argv_strings) argv.push_back(s.data());
  argv.push_back(nullptr);
  int out_pipe[2], err_pipe[2];
  if (pipe(out_pipe) != 0 || pipe(err_pipe) != 0) throw std::runtime_error("test setup: pipe failed");
  const pid_t pid = fork();
  if (pid == 0) {
    // The child: only async-signal-safe calls until exec.
    if (mode == RunMode::stdout_is_full) {
      const int full = open("/dev/full", O_WRONLY);
      dup2(full, STDOUT_FILENO);
    } else {
      dup2(out_pipe[1], STDOUT_FILENO);
    }
    dup2(err_pipe[1], STDERR_FILENO);
    const int null_in = open("/dev/null", O_RDONLY);
    dup2(null_in, STDIN_FILENO);
    for (const int fd : {out_pipe[0], out_pipe[1], err_pipe[0], err_pipe[1]}) close(fd);
    if (mode == RunMode::disk_full) {
      // A write past the limit then fails with EFBIG instead of raising SIGXFSZ.
      signal(SIGXFSZ, SIG_IGN);
      const rlimit none{0, 0};
      setrlimit(RLIMIT_FSIZE, &none);
    }
    if (chdir(cwd.c_str()) != 0) _exit(127);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(out_pipe[1]);
  close(err_pipe[1]);
  RunResult result;
  drain(out_pipe[0], err_pipe[0], result);
  int status = 0;
  waitpid(pid, &status, 0);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

// ---- Generated inputs ---------------------------------------------------------------

constexpr int kWidth = 160, kHeight = 120;

// Coloured rectangles on a gradient, shifted left by `shift` px in a right view: edges
// for the line extractor and regions for the region pipeline.
Image<Rgb8> scene(int shift, int width = kWidth, int height = kHeight) {
  Image<Rgb8> image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x)
      image(x, y) = {static_cast<std::uint8_t>(60 + x / 2), 90, static_cast<std::uint8_t>(70 + y)};
  }
  const std::array<std::pair<Rect, Rgb8>, 3> rects = {
      {{{20, 20, 40, 30}, {230, 40, 40}}, {{80, 30, 30, 50}, {40, 210, 60}}, {{40, 70, 50, 30}, {240, 230, 60}}}};
  for (const auto& [r, color] : rects) {
    for (int y = r.y; y < r.y + r.height && y < height; ++y) {
      for (int x = r.x - shift; x < r.x - shift + r.width; ++x) {
        if (x >= 0 && x < width) image(x, y) = color;
      }
    }
  }
  return image;
}

std::vector<std::uint8_t> first_half(const std::vector<std::uint8_t>& bytes) {
  return {bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(bytes.size() / 2)};
}

// A 12x12 cascade of one stump whose stage no window passes: valid, fast, finds nothing.
const std::string kCascade = R"(<?xml version="1.0"?>
<opencv_storage><cascade type_id="opencv-cascade-classifier">
<stageType>BOOST</stageType><featureType>HAAR</featureType><height>12</height><width>12</width>
<featureParams><maxCatCount>0</maxCatCount></featureParams>
<stages><_><stageThreshold>5.</stageThreshold><weakClassifiers>
<_><internalNodes>0 -1 0 0.5</internalNodes><leafValues>-1. 1.</leafValues></_>
</weakClassifiers></_></stages>
<features><_><rects><_>0 0 12 6 -1.</_><_>0 6 12 6 1.</_></rects></_></features>
</cascade></opencv_storage>
)";

const std::string kCalibration =
    "cam0=[400 0 80; 0 400 60; 0 0 1]\ncam1=[400 0 80; 0 400 60; 0 0 1]\nbaseline=100\nwidth=160\nheight=120\n";

const fs::path kBoards = "/usr/share/doc/opencv-doc/examples/data";

// KITTI's layout of a rectified pair: f = 400 px, baseline 0.1 m (P_rect_01's -40 px).
const std::string kKittiCalibration =
    "calib_time: 09-Jan-2012 13:57:47\n"
    "S_rect_00: 1.600000e+02 1.200000e+02\n"
    "R_rect_00: 1 0 0 0 1 0 0 0 1\n"
    "P_rect_00: 4.000000e+02 0 8.000000e+01 0 0 4.000000e+02 6.000000e+01 0 0 0 1 0\n"
    "S_rect_01: 1.600000e+02 1.200000e+02\n"
    "R_rect_01: 1 0 0 0 1 0 0 0 1\n"
    "P_rect_01: 4.000000e+02 0 8.000000e+01 -4.000000e+01 0 4.000000e+02 6.000000e+01 0 0 0 1 0\n";

// calib_imu_to_velo.txt and calib_velo_to_cam.txt: the sensors share one frame.
const std::string kKittiIdentityTransform = "calib_time: 25-May-2012 16:47:16\nR: 1 0 0 0 1 0 0 0 1\nT: 0 0 0\n";

constexpr int kDriveFrames = 3;

// A KITTI raw drive (odometry, eval-odometry) of the scene sliding 1 px a frame, with
// its calibration, GPS/IMU records 1.1 m apart, timestamps, and an estimated
// trajectory of one pose per frame beside it (estimate.txt, for --estimate).
void write_kitti_drive(const fs::path& sandbox) {
  const fs::path drive = sandbox / "drive";
  for (const char* folder : {"image_00/data", "image_01/data", "oxts/data"}) fs::create_directories(drive / folder);
  std::string image_times, record_times, estimate;
  for (int k = 0; k < kDriveFrames; ++k) {
    char frame[32], record[32], line[96];
    std::snprintf(frame, sizeof frame, "%010d.png", k);
    std::snprintf(record, sizeof record, "%010d.txt", k);
    write_png(drive / "image_00" / "data" / frame, scene(k));
    write_png(drive / "image_01" / "data" / frame, scene(k + 6));
    std::snprintf(line, sizeof line, "%.5f 8.43430 116.43 0.0357 0.0090 -2.6087\n", 49.015 + 1e-5 * k);
    write_string(drive / "oxts" / "data" / record, line);
    std::snprintf(line, sizeof line, "2011-09-26 13:02:%012.9f\n", 25.9 + 0.1 * k);
    image_times += line;
    std::snprintf(line, sizeof line, "2011-09-26 13:02:%012.9f\n", 25.895 + 0.1 * k);
    record_times += line;
    std::snprintf(line, sizeof line, "1 0 0 0 0 1 0 0 0 0 1 %.1f\n", 1.1 * k);
    estimate += line;
  }
  write_string(drive / "image_00" / "timestamps.txt", image_times);
  write_string(drive / "oxts" / "timestamps.txt", record_times);
  write_string(drive / "calib_cam_to_cam.txt", kKittiCalibration);
  write_string(drive / "calib_imu_to_velo.txt", kKittiIdentityTransform);
  write_string(drive / "calib_velo_to_cam.txt", kKittiIdentityTransform);
  write_string(sandbox / "estimate.txt", estimate);
}

// The sandbox every row starts from: good inputs for every command.
void write_good_inputs(const fs::path& dir) {
  const Image<Rgb8> left = scene(0), right = scene(6);
  write_png(dir / "left.png", left);
  write_png(dir / "right.png", right);
  Image<Gray8> truth(kWidth, kHeight, 6);
  write_png(dir / "truth.png", truth);
  write_string(dir / "cascade.xml", kCascade);
  write_string(dir / "calib.txt", kCalibration);
  write_string(dir / "not-a-folder", "a file where a folder is expected\n");
  fs::create_directories(dir / "faces");
  write_png(dir / "faces" / "face.png", left);
  write_string(dir / "faces" / "boxes.txt", "face.png 1 20 20 64 64\n");
  fs::create_directories(dir / "negatives");
  write_png(dir / "negatives" / "n0.png", scene(30));
  write_png(dir / "negatives" / "n1.png", scene(50));
  fs::create_directories(dir / "frames");
  // (Names spelt out: building them with operator+ trips GCC 12's -Wrestrict false positive at -O3.)
  write_png(dir / "frames" / "f0.png", scene(0));
  write_png(dir / "frames" / "f1.png", scene(2));
  write_png(dir / "frames" / "f2.png", scene(4));
  const fs::path scene_dir = dir / "data" / "middlebury" / "2014-quarter" / "Box";
  fs::create_directories(scene_dir);
  write_png(scene_dir / "im0.png", left);
  write_png(scene_dir / "im1.png", right);
  write_pfm(scene_dir / "disp0GT.pfm", Image<GrayF>(kWidth, kHeight, 6.0f));
  write_png(scene_dir / "mask0nocc.png", Image<Gray8>(kWidth, kHeight, 255));
  for (const std::string side : {"left", "right"}) {
    fs::create_directories(dir / "boards" / side);
    for (const std::string n : {"01", "02", "03"}) {
      fs::path board = kBoards / side;
      board += n + ".jpg";
      if (fs::exists(board)) fs::copy_file(board, dir / "boards" / side / (n + ".jpg"));
    }
  }
  write_kitti_drive(dir);
}

// ---- What can be wrong ---------------------------------------------------------------

// The role of an input file of a command, which decides the ways it can be wrong. A
// listed image is one of the images of a folder (frames, negatives): without it the
// folder just holds one image fewer, so it cannot be missing. The KITTI raw drive's
// own files: a GPS/IMU (OXTS) record, a timestamps.txt, a rigid transform (R and T
// of calib_imu_to_velo.txt); pose text is a trajectory, one 3x4 pose a line.
enum class Input {
  image,
  second_view,
  listed_image,
  listed_second_view,
  pfm,
  cascade,
  calibration,
  annotations,
  oxts_record,
  timestamps,
  rigid_transform,
  pose_text,
};

// A way an input file can be wrong: the bytes to put in its place (nullopt: delete
// it), made from the good file it replaces. A decoding case tests the image reader,
// which every image of a command goes through alike: it runs on the command's first
// image only (which keeps the matrix, and scripts/test, fast).
struct InputCase {
  const char* name;
  std::vector<Input> applies_to;
  std::function<std::optional<std::vector<std::uint8_t>>(const fs::path& file)> bytes;
  bool decoding = false;
};

// What the matrix puts in place of an input.
const std::vector<InputCase>& input_cases() {
  using Bytes = std::optional<std::vector<std::uint8_t>>;
  const std::vector<Input> files = {Input::image,       Input::second_view, Input::pfm,
                                    Input::cascade,     Input::calibration, Input::annotations,
                                    Input::oxts_record, Input::timestamps,  Input::rigid_transform,
                                    Input::pose_text};
  std::vector<Input> all = files;
  all.insert(all.end(), {Input::listed_image, Input::listed_second_view});
  const std::vector<Input> images = {Input::image, Input::second_view, Input::listed_image, Input::listed_second_view};
  static const std::vector<InputCase> cases = {
      {"missing", files, [](const fs::path&) -> Bytes { return std::nullopt; }},
      {"empty", all, [](const fs::path&) -> Bytes { return std::vector<std::uint8_t>{}; }},
      {"truncated", all, [](const fs::path& f) -> Bytes { return first_half(read_bytes(f)); }},
      {"corrupt_png", images,
       [](const fs::path& f) -> Bytes {
         std::vector<std::uint8_t> png = read_bytes(f);
         std::mt19937 rng(7);
         for (std::size_t i = 40; i < png.size(); ++i) png[i] = static_cast<std::uint8_t>(rng());
         return png;
       },
       true},
      {"truncated_jpeg", images,
       [](const fs::path&) -> Bytes {
         const TempDir tmp;
         write_jpeg(tmp / "a.jpg", scene(0).view());
         return first_half(read_bytes(tmp / "a.jpg"));
       },
       true},
      {"wrong_magic", images, [](const fs::path&) -> Bytes { return bytes_of("GIF89a\x10\x01\x10\x01"); }, true},
      {"huge_png", images, [](const fs::path&) -> Bytes { return test_support::png_declaring(100000, 100000); }, true},
      {"huge_pnm", images,
       [](const fs::path&) -> Bytes { return bytes_of("P5\n70000 70000\n255\n" + std::string(64, 'x')); }, true},
      // Within the pixel limit but with almost no data: refused before the 256 MB are taken.
      {"huge_pnm_truncated", images,
       [](const fs::path&) -> Bytes { return bytes_of("P5\n16384 16384\n255\n" + std::string(64, 'x')); }, true},
      {"pfm_as_photo", images,
       [](const fs::path&) -> Bytes { return encode_pfm(Image<GrayF>(kWidth, kHeight, 1.0f).view()); }, true},
      {"other_size",
       {Input::second_view, Input::listed_second_view},
       [](const fs::path&) -> Bytes { return encode_png(scene(0, kWidth / 2, kHeight).view()); }},
      {"pfm_minus_infinity",
       {Input::pfm},
       [](const fs::path&) -> Bytes {
         Image<GrayF> map(kWidth, kHeight, 6.0f);
         map(3, 4) = -std::numeric_limits<float>::infinity();
         return encode_pfm(map.view());
       }},
      {"pfm_other_size",
       {Input::pfm},
       [](const fs::path&) -> Bytes { return encode_pfm(Image<GrayF>(kWidth, kHeight - 1, 6.0f).view()); }},
      {"not_a_cascade",
       {Input::cascade},
       [](const fs::path&) -> Bytes { return bytes_of("<opencv_storage><matrix>1 2 3</matrix></opencv_storage>"); }},
      {"calibration_nan",
       {Input::calibration},
       [](const fs::path&) -> Bytes { return bytes_of("cam0=[nan 0 80; 0 400 60; 0 0 1]\ndoffs=0\nbaseline=100\n"); }},
      {"calibration_other_aspect",
       {Input::calibration},
       [](const fs::path&) -> Bytes {
         return bytes_of("cam0=[400 0 80; 0 400 60; 0 0 1]\ndoffs=0\nbaseline=100\nwidth=160\nheight=160\n");
       }},
      {"unknown_format",
       {Input::calibration, Input::annotations},
       [](const fs::path&) -> Bytes { return bytes_of("this is not a calibration or annotation file\n"); }},
      {"annotated_image_missing",
       {Input::annotations},
       [](const fs::path&) -> Bytes { return bytes_of("no-such-face.png 1 20 20 64 64\n"); }},
      {"box_outside_image",
       {Input::annotations},
       [](const fs::path&) -> Bytes { return bytes_of("face.png 1 2147483000 20 2000 64\n"); }},
      {"oxts_out_of_range",
       {Input::oxts_record},
       [](const fs::path&) -> Bytes { return bytes_of("149.01500 8.43430 116.43 0.0357 0.0090 -2.6087\n"); }},
      // Whole lines, each valid: one line too few for the drive's frames.
      {"last_line_missing",
       {Input::timestamps, Input::pose_text},
       [](const fs::path& f) -> Bytes {
         std::vector<std::uint8_t> text = read_bytes(f);
         text.pop_back();  // the last line's newline
         text.erase(std::find(text.rbegin(), text.rend(), '\n').base(), text.end());
         return text;
       }},
      {"timestamps_back_in_time",
       {Input::timestamps},
       [](const fs::path&) -> Bytes {
         return bytes_of("2011-09-26 13:02:26.0\n2011-09-26 13:02:25.9\n2011-09-26 13:02:26.1\n");
       }},
      {"transform_not_a_rotation",
       {Input::rigid_transform},
       [](const fs::path&) -> Bytes { return bytes_of("R: 2 0 0 0 1 0 0 0 1\nT: 0 0 0\n"); }},
      {"pose_not_a_rotation",
       {Input::pose_text},
       [](const fs::path&) -> Bytes {
         return bytes_of("1 0 0 0 0 1 0 0 0 0 1 0\n2 0 0 0 0 1 0 0 0 0 1 1.1\n1 0 0 0 0 1 0 0 0 0 1 2.2\n");
       }},
      {"pose_nan",
       {Input::pose_text},
       [](const fs::path&) -> Bytes {
         return bytes_of("1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 nan\n1 0 0 0 0 1 0 0 0 0 1 2.2\n");
       }},
  };
  return cases;
}

// A way the output can be wrong: the output argument replaced, or the run's conditions.
struct OutputCase {
  const char* name;
  std::function<std::string(const fs::path& sandbox, const std::string& output)> output;
  RunMode run = RunMode::plain;
  bool files_only = false;  // not for an output folder, which the command creates with its parents
};

const std::vector<OutputCase>& output_cases() {
  static const std::vector<OutputCase> cases = {
      {"output_folder_missing",
       [](const fs::path& s, const std::string& o) { return (s / "no-such-folder" / o).string(); }, RunMode::plain,
       true},
      // /proc takes no new files, whoever runs the test (root ignores a folder's mode).
      {"output_folder_unwritable", [](const fs::path&, const std::string& o) { return "/proc/" + o; }},
      {"output_folder_is_a_file",
       [](const fs::path& s, const std::string& o) { return (s / "not-a-folder" / o).string(); }},
      {"output_is_dev_full", [](const fs::path&, const std::string&) { return std::string("/dev/full"); }},
      {"disk_full", [](const fs::path& s, const std::string& o) { return (s / o).string(); }, RunMode::disk_full},
  };
  return cases;
}

// ---- The commands ------------------------------------------------------------------------

// A command run on the good sandbox. In args, "{out}" stands for the output path
// (output_name in the sandbox unless an output case replaces it); inputs are the
// files it reads, by role, relative to the sandbox. stdout_args, if any, run it with
// its result going to standard output instead of a file: the row
// `<command>_stdout_is_dev_full` runs them with /dev/full as standard output (and
// checks that no file they also name is written).
struct CommandSpec {
  const char* name;
  std::vector<std::string> args;
  std::string output_name;  // a folder when it has no extension
  std::vector<std::pair<Input, std::string>> inputs;
  std::vector<std::string> stdout_args;
  fs::path needs;  // skipped when this file is missing (Debian data some commands need)
};

const std::vector<CommandSpec>& commands() {
  static const std::vector<CommandSpec> specs = {
      {"regions",
       {"regions", "left.png", "right.png", "--json", "{out}", "--overlay", "overlays", "--disparity", "d.pfm"},
       "regions.json",
       {{Input::image, "left.png"}, {Input::second_view, "right.png"}},
       {"regions", "left.png", "right.png"},
       {}},
      {"demo",
       {"demo", "--left", "left.png", "--right", "right.png", "--ground-truth", "truth.png", "--faces",
        "faces/face.png", "--cascade", "cascade.xml", "--out", "{out}"},
       "demo",
       {{Input::image, "left.png"},
        {Input::second_view, "right.png"},
        {Input::second_view, "truth.png"},
        {Input::image, "faces/face.png"},
        {Input::cascade, "cascade.xml"}},
       {},
       {}},
      {"eval_regions",
       {"eval", "--method", "regions", "--data", "data", "--layouts", "2014-quarter", "--presets", "paper", "--json",
        "{out}"},
       "eval.json",
       {{Input::image, "data/middlebury/2014-quarter/Box/im0.png"},
        {Input::second_view, "data/middlebury/2014-quarter/Box/im1.png"},
        {Input::pfm, "data/middlebury/2014-quarter/Box/disp0GT.pfm"},
        {Input::second_view, "data/middlebury/2014-quarter/Box/mask0nocc.png"}},
       {"eval", "--method", "regions", "--data", "data", "--layouts", "2014-quarter", "--presets", "paper"},
       {}},
      {"eval_lines",
       {"eval", "--method", "lines", "--data", "data", "--layouts", "2014-quarter", "--max-disparity", "16", "--json",
        "{out}"},
       "eval.json",
       {{Input::image, "data/middlebury/2014-quarter/Box/im0.png"},
        {Input::pfm, "data/middlebury/2014-quarter/Box/disp0GT.pfm"}},
       {"eval", "--method", "lines", "--data", "data", "--layouts", "2014-quarter", "--max-disparity", "16"},
       {}},
      {"lines",
       {"lines", "left.png", "--json", "{out}", "--overlay", "lines.png"},
       "lines.json",
       {{Input::image, "left.png"}},
       {"lines", "left.png"},
       {}},
      {"stereo",
       {"stereo", "left.png", "right.png", "--max-disparity", "16", "--calib", "calib.txt", "--disparity", "{out}",
        "--depth", "depth.pfm", "--cloud", "cloud.ply", "--json", "stereo.json"},
       "disparity.pfm",
       {{Input::image, "left.png"}, {Input::second_view, "right.png"}, {Input::calibration, "calib.txt"}},
       {"stereo", "left.png", "right.png", "--max-disparity", "16"},
       {}},
      {"track",
       {"track", "frames", "--json", "{out}"},
       "track.json",
       {{Input::listed_image, "frames/f0.png"}, {Input::listed_second_view, "frames/f2.png"}},
       {"track", "frames"},
       {}},
      {"faces",
       {"faces", "left.png", "--cascade", "cascade.xml", "--json", "{out}", "--overlay", "faces.png"},
       "faces.json",
       {{Input::image, "left.png"}, {Input::cascade, "cascade.xml"}},
       {"faces", "left.png", "--cascade", "cascade.xml"},
       {}},
      {"eval_faces",
       {"eval-faces", "faces/boxes.txt", "--cascade", "cascade.xml", "--negatives", "negatives", "--json", "{out}"},
       "eval-faces.json",
       {{Input::annotations, "faces/boxes.txt"},
        {Input::image, "faces/face.png"},
        {Input::listed_image, "negatives/n1.png"},
        {Input::cascade, "cascade.xml"}},
       {"eval-faces", "faces/boxes.txt", "--cascade", "cascade.xml", "--negatives", "negatives"},
       {}},
      {"train_cascade",
       {"train-cascade", "--positives", "faces/boxes.txt", "--negatives", "negatives", "--out", "{out}", "--stages",
        "1", "--window", "12", "--negatives-per-stage", "20", "--features-per-stage", "100", "--samples-per-box", "2"},
       "trained",
       {{Input::annotations, "faces/boxes.txt"},
        {Input::image, "faces/face.png"},
        {Input::listed_image, "negatives/n1.png"}},
       {},
       {}},
      {"face_distance",
       {"face-distance", "left.png", "right.png", "--calib", "calib.txt", "--cascade", "cascade.xml", "--json", "{out}",
        "--overlay", "distance.png"},
       "distance.json",
       {{Input::image, "left.png"},
        {Input::second_view, "right.png"},
        {Input::calibration, "calib.txt"},
        {Input::cascade, "cascade.xml"}},
       {"face-distance", "left.png", "right.png", "--calib", "calib.txt", "--cascade", "cascade.xml"},
       {}},
      {"eval_face_distance",
       {"eval-face-distance", "--faces", "faces/boxes.txt", "--cascade", "cascade.xml", "--depths", "1", "--min-face",
        "40", "--json", "{out}"},
       "eval-distance.json",
       {{Input::annotations, "faces/boxes.txt"}, {Input::image, "faces/face.png"}, {Input::cascade, "cascade.xml"}},
       {"eval-face-distance", "--faces", "faces/boxes.txt", "--cascade", "cascade.xml", "--depths", "1", "--min-face",
        "40"},
       {}},
      {"run",
       {"run", "left.png", "right.png", "--calib", "calib.txt", "--loop", "--max-frames", "2", "--quiet", "--out",
        "{out}"},
       "run",
       {{Input::image, "left.png"}, {Input::second_view, "right.png"}, {Input::calibration, "calib.txt"}},
       {"run", "left.png", "right.png", "--max-frames", "1", "--quiet"},
       {}},
      {"calibrate",
       {"calibrate", "--left", "boards/left", "--right", "boards/right", "--out", "{out}", "--json", "calib.json"},
       "calib.yml",
       {{Input::image, "boards/left/02.jpg"}, {Input::second_view, "boards/right/03.jpg"}},
       {},
       kBoards / "left03.jpg"},
      // A left frame is one of a folder's; the right frame of the same name must exist.
      {"odometry",
       {"odometry", "drive", "--calib", "drive/calib_cam_to_cam.txt", "--json", "{out}", "--poses",
        "odometry-poses.txt", "--map", "odometry-map.png"},
       "odometry.json",
       {{Input::listed_image, "drive/image_00/data/0000000001.png"},
        {Input::second_view, "drive/image_01/data/0000000002.png"},
        {Input::calibration, "drive/calib_cam_to_cam.txt"}},
       {"odometry", "drive", "--calib", "drive/calib_cam_to_cam.txt", "--poses", "odometry-poses.txt"},
       {}},
      {"eval_odometry",
       {"eval-odometry", "drive", "--lengths", "1", "--json", "{out}", "--svg", "trajectory.svg", "--poses",
        "eval-poses.txt", "--truth-poses", "truth-poses.txt", "--map", "eval-map.png"},
       "eval-odometry.json",
       {{Input::listed_image, "drive/image_00/data/0000000001.png"},
        {Input::second_view, "drive/image_01/data/0000000002.png"},
        {Input::calibration, "drive/calib_cam_to_cam.txt"},
        {Input::oxts_record, "drive/oxts/data/0000000001.txt"},
        {Input::timestamps, "drive/image_00/timestamps.txt"},
        {Input::timestamps, "drive/oxts/timestamps.txt"},
        {Input::rigid_transform, "drive/calib_imu_to_velo.txt"},
        {Input::rigid_transform, "drive/calib_velo_to_cam.txt"}},
       // The summary goes to standard output whatever files are written.
       {"eval-odometry", "drive", "--lengths", "1", "--json", "eval-odometry.json", "--map", "eval-map.png"},
       {}},
      {"eval_odometry_estimate",
       {"eval-odometry", "drive", "--estimate", "estimate.txt", "--lengths", "1", "--json", "{out}", "--svg",
        "trajectory.svg", "--poses", "eval-poses.txt", "--truth-poses", "truth-poses.txt"},
       "eval-estimate.json",
       {{Input::pose_text, "estimate.txt"}},
       {"eval-odometry", "drive", "--estimate", "estimate.txt", "--lengths", "1", "--svg", "trajectory.svg"},
       {}},
  };
  return specs;
}

// ---- The matrix ---------------------------------------------------------------------------

struct Row {
  std::string name;
  const CommandSpec* command;
  const InputCase* input_case = nullptr;  // with the input it replaces
  std::string input;
  const OutputCase* output_case = nullptr;  // neither: the stdout_is_dev_full row
};

std::vector<Row> matrix() {
  std::vector<Row> rows;
  for (const CommandSpec& c : commands()) {
    std::map<std::string, int> seen;  // a case hitting two inputs of one command gets numbered names
    for (const auto& [role, file] : c.inputs) {
      for (const InputCase& k : input_cases()) {
        if (std::find(k.applies_to.begin(), k.applies_to.end(), role) == k.applies_to.end()) continue;
        if (k.decoding && seen[k.name] > 0) continue;
        const int n = seen[k.name]++;
        rows.push_back(
            {std::string(c.name) + "_" + k.name + (n > 0 ? std::to_string(n + 1) : ""), &c, &k, file, nullptr});
      }
    }
    for (const OutputCase& o : output_cases()) {
      if (o.files_only && !fs::path(c.output_name).has_extension()) continue;
      rows.push_back({std::string(c.name) + "_" + o.name, &c, nullptr, {}, &o});
    }
    if (!c.stdout_args.empty()) rows.push_back({std::string(c.name) + "_stdout_is_dev_full", &c, nullptr, {}, nullptr});
  }
  return rows;
}

// Every regular file under dir with its content.
std::map<std::string, std::vector<std::uint8_t>> snapshot(const fs::path& dir) {
  std::map<std::string, std::vector<std::uint8_t>> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = read_bytes(e.path());
  }
  return files;
}

// Rows print as their names in test output.
void PrintTo(const Row& row, std::ostream* os) { *os << row.name; }

class BadInput : public ::testing::TestWithParam<Row> {};

TEST_P(BadInput, Matrix) {
  const Row& row = GetParam();
  if (!row.command->needs.empty() && !fs::exists(row.command->needs))
    GTEST_SKIP() << row.command->needs << " is missing (Debian package opencv-doc)";
  const TempDir sandbox;
  write_good_inputs(sandbox.path());
  std::string output = row.command->output_name;
  RunMode mode = RunMode::plain;
  std::vector<std::string> args = row.command->args;
  if (row.input_case != nullptr) {
    const fs::path file = sandbox / row.input;
    const auto bytes = row.input_case->bytes(file);
    if (bytes)
      write_bytes(file, *bytes);
    else
      fs::remove(file);
  } else if (row.output_case != nullptr) {
    output = row.output_case->output(sandbox.path(), output);
    mode = row.output_case->run;
  } else {
    args = row.command->stdout_args;
    mode = RunMode::stdout_is_full;
  }
  std::replace(args.begin(), args.end(), std::string("{out}"), output);
  const auto before = snapshot(sandbox.path());

  const RunResult run = run_keystone(args, mode, sandbox.path());

  EXPECT_EQ(run.exit_code, 2) << "stderr: " << run.err;
  EXPECT_EQ(run.err.rfind("keystone: ", 0), 0u) << run.err;
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  const auto after = snapshot(sandbox.path());
  for (const auto& [name, bytes] : after) {
    const auto was = before.find(name);
    EXPECT_TRUE(was != before.end() && was->second == bytes) << name << " was written; stderr: " << run.err;
  }
  EXPECT_EQ(after.size(), before.size());
}

// The control: on the good sandbox every command succeeds and writes its output (to
// the file, or to standard output), so that each row above fails for its own reason.
class GoodInput : public ::testing::TestWithParam<const CommandSpec*> {};

TEST_P(GoodInput, Succeeds) {
  const CommandSpec& command = *GetParam();
  if (!command.needs.empty() && !fs::exists(command.needs))
    GTEST_SKIP() << command.needs << " is missing (Debian package opencv-doc)";
  const TempDir sandbox;
  write_good_inputs(sandbox.path());
  std::vector<std::string> args = command.args;
  std::replace(args.begin(), args.end(), std::string("{out}"), command.output_name);
  const RunResult run = run_keystone(args, RunMode::plain, sandbox.path());
  EXPECT_EQ(run.exit_code, 0) << "stderr: " << run.err;
  EXPECT_TRUE(fs::exists(sandbox / command.output_name)) << command.output_name;
  if (!command.stdout_args.empty()) {
    const RunResult printed = run_keystone(command.stdout_args, RunMode::plain, sandbox.path());
    EXPECT_EQ(printed.exit_code, 0) << "stderr: " << printed.err;
    EXPECT_FALSE(printed.out.empty());
  }
}

std::vector<const CommandSpec*> every_command() {
  std::vector<const CommandSpec*> all;
  for (const CommandSpec& c : commands()) all.push_back(&c);
  return all;
}

INSTANTIATE_TEST_SUITE_P(Matrix, GoodInput, ::testing::ValuesIn(every_command()),
                         [](const ::testing::TestParamInfo<const CommandSpec*>& command_info) {
                           return std::string(command_info.param->name);
                         });

INSTANTIATE_TEST_SUITE_P(Matrix, BadInput, ::testing::ValuesIn(matrix()),
                         [](const ::testing::TestParamInfo<Row>& row_info) { return row_info.param.name; });

}  // namespace
}  // namespace keystone
