#include "tofarm/tof/point_cloud_file.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tofarm/common/file_io.h"

namespace tofarm::tof {
namespace {

/// Splits off an ASCII header that ends with the line `last` (e.g. "end_header").
std::vector<std::string> HeaderLines(const std::string& bytes, const std::string& last,
                                     std::size_t* data_start) {
  std::vector<std::string> lines;
  std::size_t pos = 0;
  while (true) {
    const std::size_t nl = bytes.find('\n', pos);
    if (nl == std::string::npos) ADD_FAILURE() << "header never ends";
    lines.push_back(bytes.substr(pos, nl - pos));
    pos = nl + 1;
    if (lines.back().rfind(last, 0) == 0) break;
  }
  *data_start = pos;
  return lines;
}

template <typename T>
T ReadLe(const std::string& bytes, std::size_t at) {
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data() + at);
  const std::uint32_t bits =
      p[0] | (p[1] << 8) | (p[2] << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
  T v;
  std::memcpy(&v, &bits, 4);
  return v;
}

Frame RandomFrame() {
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> coord(-2, 2), amp(0, 3000);
  Frame f;
  f.Resize(7, 5);
  for (int i = 0; i < f.pixel_count(); ++i) {
    f.amplitude[i] = amp(rng);
    if (i % 4 == 1) continue;  // invalid, NaN
    f.x[i] = coord(rng);
    f.y[i] = coord(rng);
    f.z[i] = 1 + std::fabs(coord(rng));
    f.distance[i] = std::sqrt(f.x[i] * f.x[i] + f.y[i] * f.y[i] + f.z[i] * f.z[i]);
    f.flags[i] = kPixelValid;
  }
  return f;
}

TEST(PointCloudFileTest, PlyHoldsExactlyTheValidPoints) {
  const Frame f = RandomFrame();
  const std::string ply = EncodePly(f);
  std::size_t at = 0;
  const auto header = HeaderLines(ply, "end_header", &at);
  int valid = 0;
  for (int i = 0; i < f.pixel_count(); ++i) valid += f.valid(i);
  const std::vector<std::string> expected = {"ply",
                                             "format binary_little_endian 1.0",
                                             "element vertex " + std::to_string(valid),
                                             "property float x",
                                             "property float y",
                                             "property float z",
                                             "property float amplitude",
                                             "property int u",
                                             "property int v",
                                             "end_header"};
  std::vector<std::string> no_comments;
  for (const auto& l : header) {
    if (l.rfind("comment", 0) != 0) no_comments.push_back(l);
  }
  EXPECT_EQ(no_comments, expected);
  ASSERT_EQ(ply.size() - at, static_cast<std::size_t>(valid) * 24);
  int k = 0;
  for (int i = 0; i < f.pixel_count(); ++i) {
    if (!f.valid(i)) continue;
    const std::size_t p = at + static_cast<std::size_t>(k++) * 24;
    EXPECT_EQ(ReadLe<float>(ply, p), f.x[i]);
    EXPECT_EQ(ReadLe<float>(ply, p + 4), f.y[i]);
    EXPECT_EQ(ReadLe<float>(ply, p + 8), f.z[i]);
    EXPECT_EQ(ReadLe<float>(ply, p + 12), f.amplitude[i]);
    EXPECT_EQ(ReadLe<std::int32_t>(ply, p + 16), i % 7);
    EXPECT_EQ(ReadLe<std::int32_t>(ply, p + 20), i / 7);
  }
}

TEST(PointCloudFileTest, PcdIsOrganisedWithNanForInvalid) {
  const Frame f = RandomFrame();
  const std::string pcd = EncodePcd(f);
  std::size_t at = 0;
  const auto header = HeaderLines(pcd, "DATA", &at);
  const std::vector<std::string> expected = {"# .PCD v0.7 - Point Cloud Data file format",
                                             "VERSION 0.7",
                                             "FIELDS x y z intensity",
                                             "SIZE 4 4 4 4",
                                             "TYPE F F F F",
                                             "COUNT 1 1 1 1",
                                             "WIDTH 7",
                                             "HEIGHT 5",
                                             "VIEWPOINT 0 0 0 1 0 0 0",
                                             "POINTS 35",
                                             "DATA binary"};
  EXPECT_EQ(header, expected);
  ASSERT_EQ(pcd.size() - at, 35u * 16);
  for (int i = 0; i < 35; ++i) {
    const std::size_t p = at + static_cast<std::size_t>(i) * 16;
    const float x = ReadLe<float>(pcd, p), y = ReadLe<float>(pcd, p + 4),
                z = ReadLe<float>(pcd, p + 8);
    if (f.valid(i)) {
      EXPECT_EQ(x, f.x[i]);
      EXPECT_EQ(y, f.y[i]);
      EXPECT_EQ(z, f.z[i]);
    } else {
      EXPECT_TRUE(std::isnan(x) && std::isnan(y) && std::isnan(z)) << i;
    }
    EXPECT_EQ(ReadLe<float>(pcd, p + 12), f.amplitude[i]);
  }
}

TEST(PointCloudFileTest, WritesGoThroughAtomicFiles) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("tofarm_cloud_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const Frame f = RandomFrame();
  WritePly(f, dir / "c.ply");
  WritePcd(f, dir / "c.pcd");
  EXPECT_EQ(common::ReadFile(dir / "c.ply"), EncodePly(f));
  EXPECT_EQ(common::ReadFile(dir / "c.pcd"), EncodePcd(f));
  EXPECT_THROW(WritePly(f, dir / "no" / "such" / "dir.ply"), std::runtime_error);
  std::filesystem::remove_all(dir);
  Frame broken = f;
  broken.z.pop_back();
  EXPECT_THROW(EncodePly(broken), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::tof
