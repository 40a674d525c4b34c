#pragma once
/// File helpers: reading whole files and writing files atomically, so that a
/// failure never leaves a partial output file behind.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tofarm::common {

/// The largest file ReadFile reads, bytes (256 MiB; an SR4000 .dat frame is 0.7 MB).
inline constexpr std::uint64_t kMaxInputFileBytes = std::uint64_t{256} << 20;

/// Reads a whole regular file (a symbolic link is followed). Throws std::runtime_error naming
/// the file when it is missing, is not a regular file (a directory, a device such as
/// /dev/zero, a FIFO that would block, a socket), is larger than kMaxInputFileBytes or
/// cannot be read.
std::string ReadFile(const std::filesystem::path& path);

/// Writes `contents` to `path` through a temporary file in the same folder and a
/// rename, so `path` holds either its old contents or the new ones, never a part.
/// Only a regular file (or nothing) is replaced; a symbolic link is followed. Throws
/// std::runtime_error naming the file when `path` is a directory, a device, a FIFO or a
/// socket (nothing is written then), and on any failure (the temporary is removed).
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

/// A file of an output set: its name in the set's folder (no '/') and its contents.
using NamedFile = std::pair<std::string, std::string>;

/// Writes a set of files into `dir` (created if missing) so that the folder holds either the
/// previous set or the whole new one, never a mixture: every name is checked first (a
/// directory, device or FIFO in the way refuses the set with nothing written), the files are
/// written in a temporary folder inside `dir`, then renamed into place. A failure while
/// writing leaves the folder as it was; a failure among the renames (rare: same file system)
/// removes every file of the set from `dir`. Throws std::runtime_error naming the file.
void WriteFileSet(const std::filesystem::path& dir, const std::vector<NamedFile>& files);

}  // namespace tofarm::common
