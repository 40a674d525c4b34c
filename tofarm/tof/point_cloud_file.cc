#include "tofarm/tof/point_cloud_file.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "tofarm/common/file_io.h"

namespace tofarm::tof {
namespace {

void CheckFrame(const Frame& f) {
  const std::size_t n = static_cast<std::size_t>(f.width) * f.height;
  for (const auto* v : {&f.amplitude, &f.x, &f.y, &f.z}) {
    if (f.width < 1 || f.height < 1 || v->size() != n || f.flags.size() != n) {
      throw std::invalid_argument("frame of " + std::to_string(f.width) + "x" +
                                  std::to_string(f.height) + " has images of the wrong size");
    }
  }
}

/// Appends the 4 bytes of `v` in little-endian order.
template <typename T>
void AppendLe(std::string& out, T v) {
  static_assert(sizeof(T) == 4);
  std::uint32_t bits;
  std::memcpy(&bits, &v, 4);
  const char b[4] = {static_cast<char>(bits & 0xFF), static_cast<char>((bits >> 8) & 0xFF),
                     static_cast<char>((bits >> 16) & 0xFF), static_cast<char>(bits >> 24)};
  out.append(b, 4);
}

bool IsPoint(const Frame& f, int i) {
  return f.valid(i) && std::isfinite(f.x[i]) && std::isfinite(f.y[i]) && std::isfinite(f.z[i]);
}

}  // namespace

std::string EncodePly(const Frame& frame) {
  CheckFrame(frame);
  int count = 0;
  for (int i = 0; i < frame.pixel_count(); ++i) count += IsPoint(frame, i);
  std::string out =
      "ply\nformat binary_little_endian 1.0\ncomment tofarm point cloud, frame C (x right, y "
      "down, z forward), metres\nelement vertex " +
      std::to_string(count) +
      "\nproperty float x\nproperty float y\nproperty float z\nproperty float amplitude\n"
      "property int u\nproperty int v\nend_header\n";
  out.reserve(out.size() + static_cast<std::size_t>(count) * 24);
  for (int i = 0; i < frame.pixel_count(); ++i) {
    if (!IsPoint(frame, i)) continue;
    AppendLe(out, frame.x[i]);
    AppendLe(out, frame.y[i]);
    AppendLe(out, frame.z[i]);
    AppendLe(out, frame.amplitude[i]);
    AppendLe(out, static_cast<std::int32_t>(i % frame.width));
    AppendLe(out, static_cast<std::int32_t>(i / frame.width));
  }
  return out;
}

std::string EncodePcd(const Frame& frame) {
  CheckFrame(frame);
  const int n = frame.pixel_count();
  std::string out =
      "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z intensity\n"
      "SIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH " +
      std::to_string(frame.width) + "\nHEIGHT " + std::to_string(frame.height) +
      "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) + "\nDATA binary\n";
  out.reserve(out.size() + static_cast<std::size_t>(n) * 16);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < n; ++i) {
    const bool p = IsPoint(frame, i);
    AppendLe(out, p ? frame.x[i] : nan);
    AppendLe(out, p ? frame.y[i] : nan);
    AppendLe(out, p ? frame.z[i] : nan);
    AppendLe(out, frame.amplitude[i]);
  }
  return out;
}

void WritePly(const Frame& frame, const std::filesystem::path& path) {
  common::WriteFileAtomically(path, EncodePly(frame));
}

void WritePcd(const Frame& frame, const std::filesystem::path& path) {
  common::WriteFileAtomically(path, EncodePcd(frame));
}

}  // namespace tofarm::tof
