#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <system_error>
#include <unistd.h>

#include "keystone/error.hpp"
#include "keystone/io.hpp"

namespace keystone {

namespace fs = std::filesystem;

std::vector<std::uint8_t> read_file(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(path.string() + ": is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open: " + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw InputError(path.string() + ": cannot determine the file size");
  in.seekg(0, std::ios::beg);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (in.gcount() != size) throw InputError(path.string() + ": read error");
  return bytes;
}

namespace {

// Writes bytes to a new temporary file beside path (so that rename() stays on one
// filesystem) and returns its name; on failure nothing is left behind.
fs::path write_temporary(const fs::path& path, std::span<const std::uint8_t> bytes) {
  // rename() would replace whatever the name points to, a device or a pipe too.
  std::error_code ec;
  const fs::file_status target = fs::symlink_status(path, ec);
  require(!fs::exists(target) || fs::is_regular_file(target),
          path.string() + ": exists and is not a regular file; refusing to replace it");
  std::random_device entropy;
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::string tmp_name = path.filename().string();
  tmp_name.insert(0, 1, '.');
  tmp_name.append(".tmp").append(std::to_string(entropy()));
  const fs::path tmp = dir / tmp_name;
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) throw InputError(path.string() + ": cannot write: " + std::strerror(errno));
  bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  ok = (std::fflush(f) == 0) && ok;
  ok = (fsync(fileno(f)) == 0) && ok;
  const int saved_errno = errno;
  ok = (std::fclose(f) == 0) && ok;
  if (!ok) {
    std::remove(tmp.c_str());
    throw InputError(path.string() + ": write failed: " + std::strerror(saved_errno ? saved_errno : errno));
  }
  return tmp;
}

void replace(const fs::path& tmp, const fs::path& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int rename_errno = errno;
    std::remove(tmp.c_str());
    throw InputError(path.string() + ": cannot replace: " + std::strerror(rename_errno));
  }
}

}  // namespace

void write_file_atomically(const fs::path& path, std::span<const std::uint8_t> bytes) {
  replace(write_temporary(path, bytes), path);
}

void write_files_atomically(const std::vector<OutputFile>& files) {
  // Every file is written to its temporary first; only when all are on disk do the
  // renames begin, so a full disk or a bad folder leaves none of them behind.
  std::vector<fs::path> temporaries;
  try {
    for (const OutputFile& f : files) temporaries.push_back(write_temporary(f.path, f.bytes));
  } catch (...) {
    for (const fs::path& t : temporaries) std::remove(t.c_str());
    throw;
  }
  for (std::size_t i = 0; i < files.size(); ++i) replace(temporaries[i], files[i].path);
}

OutputFile text_file(const fs::path& path, const std::string& text) {
  return {path, std::vector<std::uint8_t>(text.begin(), text.end())};
}

void write_text_atomically(const fs::path& path, const std::string& text) {
  write_file_atomically(path, {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
}

}  // namespace keystone
