#include "tofarm/common/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

namespace tofarm::common {
namespace {

/// What a path that exists and is not a regular file is, for messages.
const char* KindOf(mode_t mode) {
  return S_ISREG(mode)    ? "a regular file"
         : S_ISDIR(mode)  ? "a directory"
         : S_ISCHR(mode)  ? "a character device"
         : S_ISBLK(mode)  ? "a block device"
         : S_ISFIFO(mode) ? "a FIFO"
         : S_ISSOCK(mode) ? "a socket"
                          : "not a regular file";
}

}  // namespace

std::string ReadFile(const std::filesystem::path& path) {
  // O_NONBLOCK: opening a FIFO would otherwise wait for a writer, for ever. The type is
  // checked on the open descriptor, so what is read is what was checked.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int saved = errno;
    if (saved == ENOENT) throw std::runtime_error(path.string() + ": no such file");
    throw std::runtime_error(path.string() + ": cannot open for reading (" +
                             std::strerror(saved) + ")");
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    throw std::runtime_error(path.string() + ": cannot read (" + std::strerror(errno) + ")");
  }
  if (!S_ISREG(st.st_mode)) {
    throw std::runtime_error(path.string() + ": is " + KindOf(st.st_mode) +
                             ", expected a regular file");
  }
  const auto too_big = [&] {
    return std::runtime_error(path.string() + ": larger than " +
                              std::to_string(kMaxInputFileBytes >> 20) +
                              " MiB, the most tofarm reads from one file");
  };
  if (static_cast<std::uint64_t>(st.st_size) > kMaxInputFileBytes) throw too_big();
  std::string out;
  out.reserve(static_cast<std::size_t>(st.st_size));
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(path.string() + ": read error (" + std::strerror(errno) + ")");
    }
    if (n == 0) break;
    out.append(buf, static_cast<std::size_t>(n));
    if (out.size() > kMaxInputFileBytes) throw too_big();  // it grew while being read
  }
  return out;
}

namespace {

/// The path to replace for `requested`: the file a symbolic link names. Throws when
/// `requested` exists and is not a regular file: the rename would turn a device, a FIFO or a
/// socket into a regular file (as root even /dev/null).
std::filesystem::path ReplaceablePath(const std::filesystem::path& requested) {
  struct stat st {};
  if (::stat(requested.c_str(), &st) != 0) return requested;  // nothing there (yet)
  if (!S_ISREG(st.st_mode)) {
    throw std::runtime_error(requested.string() + ": is " + KindOf(st.st_mode) +
                             "; refusing to replace it (outputs go to regular files)");
  }
  if (std::filesystem::is_symlink(std::filesystem::symlink_status(requested))) {
    return std::filesystem::canonical(requested);
  }
  return requested;
}

/// Writes `contents` to the new file `f` (opened for `tmp`) and closes it, with fsync. On a
/// failure removes `tmp` and throws std::runtime_error naming `path`.
void WriteAndClose(std::FILE* f, const std::filesystem::path& tmp,
                   const std::filesystem::path& path, std::string_view contents) {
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

}  // namespace

void WriteFileAtomically(const std::filesystem::path& requested, std::string_view contents) {
  const std::filesystem::path path = ReplaceablePath(requested);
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
  WriteAndClose(f, tmp, path, contents);
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path.string() + ": cannot replace (" + ec.message() + ")");
  }
}

void WriteFileSet(const std::filesystem::path& dir, const std::vector<NamedFile>& files) {
  namespace fs = std::filesystem;
  std::error_code ec;
  struct stat dir_status {};
  const bool dir_existed = ::stat(dir.c_str(), &dir_status) == 0;
  if (dir_existed && !S_ISDIR(dir_status.st_mode)) {
    throw std::runtime_error(dir.string() + ": is " + KindOf(dir_status.st_mode) +
                             ", expected a folder for the output files");
  }
  // Everything that could be in the way is checked before anything is written.
  std::vector<fs::path> targets;
  for (const auto& [name, contents] : files) targets.push_back(ReplaceablePath(dir / name));
  if (!dir_existed) {
    fs::create_directories(dir, ec);
    if (ec) throw std::runtime_error(dir.string() + ": cannot create the folder (" + ec.message() + ")");
  }
  std::string pattern = (dir / ".tofarm-set-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    const int saved = errno;
    if (!dir_existed) fs::remove(dir, ec);
    throw std::runtime_error(dir.string() + ": cannot write in the folder (" +
                             std::strerror(saved) + ")");
  }
  const fs::path staging = pattern;
  const auto give_up = [&](bool set_started) {
    fs::remove_all(staging, ec);
    // Part of the set renamed into place: remove all of it, so the folder holds no mixture.
    if (set_started) {
      for (const fs::path& target : targets) fs::remove(target, ec);
    }
    if (!dir_existed) fs::remove(dir, ec);
  };
  try {
    for (std::size_t k = 0; k < files.size(); ++k) {
      const fs::path tmp = staging / files[k].first;
      std::FILE* f = std::fopen(tmp.c_str(), "wbx");
      if (f == nullptr) {
        throw std::runtime_error(targets[k].string() + ": cannot create (" + std::strerror(errno) +
                                 ")");
      }
      WriteAndClose(f, tmp, targets[k], files[k].second);
    }
  } catch (...) {
    give_up(false);
    throw;
  }
  for (std::size_t k = 0; k < files.size(); ++k) {
    fs::rename(staging / files[k].first, targets[k], ec);
    if (ec) {
      const std::string why = ec.message();
      give_up(true);
      throw std::runtime_error(targets[k].string() + ": cannot replace (" + why +
                               "); removed this set's files from " + dir.string());
    }
  }
  fs::remove(staging, ec);
}

}  // namespace tofarm::common
