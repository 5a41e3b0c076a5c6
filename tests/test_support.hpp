// Shared helpers for the test suite: per-test temporary folders, raw file access
// and a check that an operation fails with an InputError naming what it should.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <set>
#include <string>
#include <typeinfo>
#include <vector>

#include "keystone/calibration.hpp"
#include "keystone/error.hpp"

namespace keystone::test_support {

namespace fs = std::filesystem;

// The calibration of an ideal rectified pair: square pixels of focal length focal_px,
// the left principal point (cx, cy), the right one level with it (doffs 0); width
// and height 0 leave the image size unstated.
inline StereoCalibration ideal_calibration(double focal_px, double cx, double cy, double baseline_m, int width = 0,
                                           int height = 0) {
  StereoCalibration c;
  c.fx = c.fy = focal_px;
  c.cx = cx;
  c.cy = cy;
  c.baseline_m = baseline_m;
  c.width = width;
  c.height = height;
  return c;
}

// A fresh, empty folder for one test, removed again when the test ends. The name
// holds the test's name, the process id and a random number, so tests running in
// parallel (ctest -j) never share a folder.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "keystone-test-";
    if (info != nullptr) name += std::string(info->test_suite_name()) + "." + info->name() + "-";
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    name += std::to_string(::getpid()) + "-" + std::to_string(std::random_device{}());
    path_ = fs::temp_directory_path() / name;
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& name) const { return path_ / name; }

  // The names of everything in the folder (not recursive).
  std::set<std::string> entries() const {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.insert(e.path().filename().string());
    return names;
  }

 private:
  fs::path path_;
};

inline void write_bytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("test setup: cannot write " + path.string());
}

inline void write_string(const fs::path& path, const std::string& text) {
  write_bytes(path, std::vector<std::uint8_t>(text.begin(), text.end()));
}

inline std::vector<std::uint8_t> read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("test setup: cannot read " + path.string());
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline std::string read_string(const fs::path& path) {
  const auto bytes = read_bytes(path);
  return {bytes.begin(), bytes.end()};
}

inline std::vector<std::uint8_t> bytes_of(const std::string& text) { return {text.begin(), text.end()}; }

// Succeeds when f() throws keystone::InputError whose message contains mention.
template <typename F>
::testing::AssertionResult throws_input_error(F&& f, const std::string& mention) {
  try {
    f();
  } catch (const InputError& e) {
    const std::string message = e.what();
    if (message.find(mention) != std::string::npos) return ::testing::AssertionSuccess() << message;
    return ::testing::AssertionFailure() << "InputError \"" << message << "\" does not mention \"" << mention << "\"";
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "threw " << typeid(e).name() << " (\"" << e.what()
                                         << "\") instead of keystone::InputError";
  } catch (...) {
    return ::testing::AssertionFailure() << "threw something that is not a std::exception";
  }
  return ::testing::AssertionFailure() << "did not throw (expected an InputError mentioning \"" << mention << "\")";
}

// ---- Hand-made PNG files, for layouts and lies Keystone's writer never produces ----

inline std::uint32_t crc32(const std::uint8_t* data, std::size_t size) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

inline void append_be32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(v >> shift));
}

inline void append_png_chunk(std::vector<std::uint8_t>& png, const char type[4], const std::vector<std::uint8_t>& data) {
  append_be32(png, static_cast<std::uint32_t>(data.size()));
  std::vector<std::uint8_t> typed(type, type + 4);
  typed.insert(typed.end(), data.begin(), data.end());
  png.insert(png.end(), typed.begin(), typed.end());
  append_be32(png, crc32(typed.data(), typed.size()));
}

// A well-formed PNG header (valid CRCs) declaring an 8-bit gray image of any size,
// followed by a token IDAT chunk and IEND: enough for a reader to learn the size.
inline std::vector<std::uint8_t> png_declaring(std::uint32_t width, std::uint32_t height) {
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<std::uint8_t> ihdr;
  append_be32(ihdr, width);
  append_be32(ihdr, height);
  ihdr.insert(ihdr.end(), {8, 0, 0, 0, 0});  // bit depth 8, gray, deflate, adaptive filter, no interlace
  append_png_chunk(png, "IHDR", ihdr);
  append_png_chunk(png, "IDAT", {0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01});
  append_png_chunk(png, "IEND", {});
  return png;
}

// True for the names write_file_atomically gives its temporaries: ".<name>.tmp<n>".
inline bool looks_like_temporary(const std::string& name) {
  return !name.empty() && name[0] == '.' && name.find(".tmp") != std::string::npos;
}

}  // namespace keystone::test_support
