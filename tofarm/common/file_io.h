#pragma once
/// File helpers: reading whole files and writing files atomically, so that a
/// failure never leaves a partial output file behind.

#include <filesystem>
#include <string>
#include <string_view>

namespace tofarm::common {

/// Reads a whole file. Throws std::runtime_error naming the file when it cannot be read.
std::string ReadFile(const std::filesystem::path& path);

/// Writes `contents` to `path` through a temporary file in the same folder and a
/// rename, so `path` holds either its old contents or the new ones, never a part.
/// Only a regular file (or nothing) is replaced; a symbolic link is followed. Throws
/// std::runtime_error naming the file when `path` is a directory, a device, a FIFO or a
/// socket (nothing is written then), and on any failure (the temporary is removed).
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

}  // namespace tofarm::common
