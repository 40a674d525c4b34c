#pragma once
/// Reading SR4000 frames saved by Mesa Imaging's SwissRangerViewer as text (`.dat`).
///
/// Six blocks, each introduced by a header line starting with `%` (docs/formats.md):
/// "% Calibrated Distance" (z, m), "% Calibrated xVector" (x, m), "% Calibrated yVector"
/// (y, m), "% Amplitude", "% Confidence map" — each 144 rows × 176 tab-separated values —
/// and "% additional data / time stamp [ms]", one row whose first value is the time stamp.
/// The file's axes are x left and y up; frame C has x right, y down, z forward, so
/// x_C = −x_file, y_C = −y_file, z_C = z_file.

#include <filesystem>
#include <string>
#include <string_view>

#include "tofarm/tof/frame.h"

namespace tofarm::tof {

inline constexpr int kSr4000Width = 176;
inline constexpr int kSr4000Height = 144;

/// Parses the text of a SwissRangerViewer frame; `name` (usually the file path) starts every
/// error message. Returns a 176 × 144 frame in C: x, y, z converted as above, distance =
/// √(x² + y² + z²), amplitude and confidence as in the file, offset NaN, timestamp_s from the
/// time stamp. A pixel is valid (kPixelValid) where x, y, z are finite and z > 0; otherwise
/// distance and x, y, z are NaN and its flags are 0. Throws std::runtime_error, one line
/// naming `name`, for a truncated text, a block with the wrong number of rows or of values in
/// a row (naming the block and row), a token that is not a number (naming block, row, column
/// and token), an unknown or repeated block header, or a missing block.
Frame ParseSr4000Text(std::string_view text, const std::string& name);

/// Reads and parses a `.dat` file (ParseSr4000Text with the path as name). Throws
/// std::runtime_error naming the file when it is missing or unreadable, or as above.
Frame ReadSr4000File(const std::filesystem::path& path);

}  // namespace tofarm::tof
