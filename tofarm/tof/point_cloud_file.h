#pragma once
/// Point clouds of a processed frame in frame C (metres), in two standard formats
/// (docs/formats.md):
/// - PLY, binary little-endian, valid pixels only; vertex properties float x, y, z,
///   float amplitude, int u (column), int v (row);
/// - PCD v0.7, organised (WIDTH × HEIGHT = the image), binary; fields x y z intensity,
///   all float; invalid pixels have NaN x, y, z (PCL's and Open3D's convention).

#include <filesystem>
#include <string>

#include "tofarm/tof/frame.h"

namespace tofarm::tof {

/// The PLY file's bytes. A point is written where the pixel is valid and x, y, z are finite.
/// Throws std::invalid_argument for an inconsistent frame.
std::string EncodePly(const Frame& frame);

/// The PCD file's bytes; intensity is the amplitude. Throws as EncodePly.
std::string EncodePcd(const Frame& frame);

/// Write the encodings through common::WriteFileAtomically. Throw std::runtime_error naming
/// the file when it cannot be written.
void WritePly(const Frame& frame, const std::filesystem::path& path);
void WritePcd(const Frame& frame, const std::filesystem::path& path);

}  // namespace tofarm::tof
