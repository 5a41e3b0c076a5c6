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

#include "keystone/error.hpp"

namespace keystone::test_support {

namespace fs = std::filesystem;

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

// True for the names write_file_atomically gives its temporaries: ".<name>.tmp<n>".
inline bool looks_like_temporary(const std::string& name) {
  return !name.empty() && name[0] == '.' && name.find(".tmp") != std::string::npos;
}

}  // namespace keystone::test_support
