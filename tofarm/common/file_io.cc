#include "tofarm/common/file_io.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

namespace tofarm::common {

std::string ReadFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw std::runtime_error(path.string() + ": is a directory, expected a file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw std::runtime_error(path.string() + ": cannot open for reading (" +
                             std::strerror(errno) + ")");
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw std::runtime_error(path.string() + ": read error");
  return ss.str();
}

void WriteFileAtomically(const std::filesystem::path& requested, std::string_view contents) {
  // Only regular files are replaced: the rename would turn a device, a FIFO or a socket into
  // a regular file (as root even /dev/null). A symbolic link is followed, and the file it
  // points to is replaced, not the link.
  std::filesystem::path path = requested;
  std::error_code status_ec;
  const std::filesystem::file_status st = std::filesystem::status(requested, status_ec);
  if (!status_ec && std::filesystem::exists(st)) {
    if (!std::filesystem::is_regular_file(st)) {
      const char* what = std::filesystem::is_directory(st)         ? "a directory"
                         : std::filesystem::is_character_file(st) ? "a character device"
                         : std::filesystem::is_block_file(st)     ? "a block device"
                         : std::filesystem::is_fifo(st)           ? "a FIFO"
                         : std::filesystem::is_socket(st)         ? "a socket"
                                                                  : "not a regular file";
      throw std::runtime_error(requested.string() + ": is " + what +
                               "; refusing to replace it (outputs go to regular files)");
    }
    if (std::filesystem::is_symlink(std::filesystem::symlink_status(requested))) {
      path = std::filesystem::canonical(requested);
    }
  }
  const std::filesystem::path dir =
      path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  // The temporary is created exclusively ("x"), so two writers of the same file never share
  // one; on the rare clash of random names another name is tried.
  std::random_device rd;
  std::filesystem::path tmp;
  std::FILE* f = nullptr;
  for (int attempt = 0; attempt < 16 && f == nullptr; ++attempt) {
    std::string tmp_name = ".";
    tmp_name.append(path.filename().string()).append(".tmp").append(std::to_string(rd() % 1000000));
    tmp = dir / tmp_name;
    f = std::fopen(tmp.c_str(), "wbx");
    if (f == nullptr && errno != EEXIST) break;
  }
  if (f == nullptr) {
    throw std::runtime_error(path.string() + ": cannot create (" + std::strerror(errno) + ")");
  }
  {
    bool ok = std::fwrite(contents.data(), 1, contents.size(), f) == contents.size() &&
              std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
    int saved = errno;
    if (std::fclose(f) != 0 && ok) {  // a failed close can also lose data
      ok = false;
      saved = errno;
    }
    if (!ok) {
      std::remove(tmp.c_str());
      throw std::runtime_error(path.string() + ": write failed (" + std::strerror(saved) + ")");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path.string() + ": cannot replace (" + ec.message() + ")");
  }
}

}  // namespace tofarm::common
