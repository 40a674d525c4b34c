#pragma once
/// Raw AMCW captures C0..C3 stored as four 16-bit greyscale PNG files (docs/formats.md):
/// one image per phase step, counts as stored, rows top to bottom.

#include <array>
#include <filesystem>
#include <vector>

#include "tofarm/common/file_io.h"
#include "tofarm/tof/frame.h"

namespace tofarm::tof {

/// Reads four 16-bit greyscale PNGs as C0, C1, C2, C3. Throws std::runtime_error naming the
/// file for a missing or unreadable file, a file that is not a PNG, a PNG that is not 16-bit
/// greyscale (saying what it is), or an image whose size differs from C0's.
RawCaptures ReadRawCaptures(const std::array<std::filesystem::path, 4>& paths);

/// The four captures encoded as the files c0.png … c3.png (16-bit greyscale), to write with
/// others as one set (common::WriteFileSet). Throws as WriteRawCaptures.
std::vector<common::NamedFile> EncodeRawCaptures(const RawCaptures& captures);

/// Writes `dir`/c0.png … c3.png (16-bit greyscale) as one set (common::WriteFileSet: the
/// folder holds the old four or the new four); creates `dir` if needed. All
/// four are encoded before the first is written. Throws std::invalid_argument for captures
/// whose images do not match their size, std::runtime_error when a file cannot be written.
void WriteRawCaptures(const RawCaptures& captures, const std::filesystem::path& dir);

}  // namespace tofarm::tof
