// Runs the built `tofarm inspect` on real and synthetic inputs and checks its outputs.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tofarm/common/file_io.h"
#include "tofarm/common/units.h"
#include "tofarm/tof/png_image.h"
#include "tofarm/tof/raw_captures_file.h"

#include "apps/tofarm/test/run_tofarm.h"

namespace {

using tofarm::apps::testing::CommandRun;
using tofarm::apps::testing::Tofarm;

namespace fs = std::filesystem;
using tofarm::common::ReadFile;

fs::path SharedData() {
  const char* env = std::getenv("TOFARM_SHARED_DIR");
  return fs::path(env != nullptr ? env : "../shared") / "data" / "sr4000";
}

/// A minimal binary little-endian PLY reader for the layout tofarm writes.
struct PlyVertex {
  float x, y, z, amplitude;
  std::int32_t u, v;
};
std::vector<PlyVertex> ReadPly(const std::string& bytes) {
  const std::string end = "end_header\n";
  const std::size_t at = bytes.find(end);
  EXPECT_NE(at, std::string::npos);
  const std::string header = bytes.substr(0, at);
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("property float x\nproperty float y\nproperty float z\n"
                        "property float amplitude\nproperty int u\nproperty int v\n"),
            std::string::npos);
  const std::size_t ev = header.find("element vertex ");
  const long count = std::stol(header.substr(ev + 15));
  const std::size_t data = at + end.size();
  EXPECT_EQ(bytes.size() - data, static_cast<std::size_t>(count) * 24);
  std::vector<PlyVertex> out(static_cast<std::size_t>(count));
  for (long k = 0; k < count; ++k) {
    unsigned char b[24];
    std::memcpy(b, bytes.data() + data + k * 24, 24);
    std::uint32_t w[6];
    for (int j = 0; j < 6; ++j) {
      w[j] = b[4 * j] | (b[4 * j + 1] << 8) | (b[4 * j + 2] << 16) |
             (static_cast<std::uint32_t>(b[4 * j + 3]) << 24);
    }
    std::memcpy(&out[k], w, 24);
  }
  return out;
}

class InspectCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tofarm_inspect_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(InspectCommandTest, RealFrameCloudHoldsTheFilesXyzAfterTheAxisConversion) {
  const fs::path file = SharedData() / "Y2" / "frm_0003.dat";
  if (!fs::exists(file)) GTEST_SKIP() << file << " is absent";
  const fs::path out = dir_ / "out";
  const CommandRun run = Tofarm("inspect " + file.string() + " --json --out " + out.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;

  // The file's blocks, read independently: z rows 1..144, x 146..289, y 291..434, amplitude
  // 436..579.
  std::vector<std::vector<std::string>> lines;
  std::istringstream in(ReadFile(file));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> toks;
    std::istringstream ls(line);
    for (std::string t; std::getline(ls, t, '\t');) toks.push_back(t);
    lines.push_back(toks);
  }
  auto value = [&](int block, int v, int u) { return std::stof(lines[145 * block + 1 + v][u]); };
  int valid = 0;
  double max_range = 0;
  for (int v = 0; v < 144; ++v) {
    for (int u = 0; u < 176; ++u) {
      const float z = value(0, v, u), x = -value(1, v, u), y = -value(2, v, u);
      if (z > 0) {
        ++valid;
        max_range = std::max<double>(max_range, std::sqrt(x * x + y * y + z * z));
      }
    }
  }

  const std::vector<PlyVertex> cloud = ReadPly(ReadFile(out / "cloud.ply"));
  ASSERT_EQ(static_cast<int>(cloud.size()), valid);
  for (const PlyVertex& p : cloud) {
    ASSERT_EQ(p.x, -value(1, p.v, p.u)) << p.u << "," << p.v;
    ASSERT_EQ(p.y, -value(2, p.v, p.u)) << p.u << "," << p.v;
    ASSERT_EQ(p.z, value(0, p.v, p.u)) << p.u << "," << p.v;
    ASSERT_EQ(p.amplitude, value(3, p.v, p.u));
  }
  const YAML::Node j = YAML::Load(run.out);  // JSON is YAML
  EXPECT_EQ(j["width"].as<int>(), 176);
  EXPECT_EQ(j["height"].as<int>(), 144);
  EXPECT_EQ(j["pixels"].as<int>(), 25344);
  EXPECT_EQ(j["valid"].as<int>(), valid);
  EXPECT_EQ(j["nan"].as<int>(), 25344 - valid);
  EXPECT_EQ(j["saturated"].as<int>(), 0);
  EXPECT_EQ(j["source"].as<std::string>(), "dat");
  EXPECT_NEAR(j["range_m"]["max"].as<double>(), max_range, 1e-6);
  EXPECT_LE(j["range_m"]["min"].as<double>(), j["range_m"]["median"].as<double>());
  EXPECT_GT(j["amplitude"]["max"].as<double>(), j["amplitude"]["mean"].as<double>());
  EXPECT_DOUBLE_EQ(j["timestamp_s"].as<double>(), 0.062);
  for (const char* name : {"amplitude.png", "range.png", "cloud.pcd"}) {
    EXPECT_TRUE(fs::is_regular_file(out / name)) << name;
  }
  EXPECT_NE(ReadFile(out / "cloud.pcd").find("WIDTH 176\nHEIGHT 144\n"), std::string::npos);
}

TEST_F(InspectCommandTest, SeveralFramesGiveAnArrayOrAnAverage) {
  if (!fs::exists(SharedData())) GTEST_SKIP() << SharedData() << " is absent";
  const std::string files = (SharedData() / "Y3" / "frm_0001.dat").string() + " " +
                            (SharedData() / "Y3" / "frm_0002.dat").string();
  const CommandRun each = Tofarm("inspect " + files + " --json");
  ASSERT_EQ(each.exit_code, 0) << each.out;
  const YAML::Node arr = YAML::Load(each.out);
  ASSERT_TRUE(arr.IsSequence());
  EXPECT_EQ(arr.size(), 2u);
  const CommandRun avg =
      Tofarm("inspect " + files + " --average --json --out " + (dir_ / "avg").string());
  ASSERT_EQ(avg.exit_code, 0) << avg.out;
  const YAML::Node j = YAML::Load(avg.out);
  EXPECT_EQ(j["frames"].as<int>(), 2);
  EXPECT_GT(j["distance_std_median_m"].as<double>(), 0.0);
  EXPECT_TRUE(fs::is_regular_file(dir_ / "avg" / "cloud.ply"));
  // --out with several frames but no --average is a usage error.
  const CommandRun bad = Tofarm("inspect " + files + " --out " + (dir_ / "x").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.out;
  EXPECT_FALSE(fs::exists(dir_ / "x"));
}

TEST_F(InspectCommandTest, RawCapturesAreDemodulated) {
  // Known A, B, φ per pixel: φ grows along the row; pixel 0 is saturated.
  tofarm::tof::RawCaptures raw;
  raw.Resize(176, 144);
  const double a = 8000, b = 20000;
  for (int i = 0; i < raw.pixel_count(); ++i) {
    const double phi = 0.2 + 4.0 * (i % 176) / 176.0;
    for (int k = 0; k < 4; ++k) {
      raw.c[k][i] = static_cast<std::uint16_t>(std::lround(b + a * std::sin(phi + k * M_PI / 2)));
    }
  }
  raw.c[2][0] = 65535;
  tofarm::tof::WriteRawCaptures(raw, dir_ / "raw");
  const fs::path r = dir_ / "raw";
  const std::string caps = (r / "c0.png").string() + " " + (r / "c1.png").string() + " " +
                           (r / "c2.png").string() + " " + (r / "c3.png").string();
  const CommandRun run =
      Tofarm("inspect --raw " + caps + " --modulation-frequency-hz 15e6 --json --out " +
             (dir_ / "out").string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const YAML::Node j = YAML::Load(run.out);
  EXPECT_EQ(j["source"].as<std::string>(), "raw");
  EXPECT_EQ(j["saturated"].as<int>(), 1);
  EXPECT_EQ(j["valid"].as<int>(), 25343);
  EXPECT_EQ(j["nan"].as<int>(), 1);
  const double metres_per_rad = tofarm::common::kSpeedOfLight / (4 * M_PI * 15e6);
  EXPECT_NEAR(j["range_m"]["min"].as<double>(), 0.2 * metres_per_rad, 1e-3);
  EXPECT_NEAR(j["amplitude"]["median"].as<double>(), a, 1.0);
  const auto cloud = ReadPly(ReadFile(dir_ / "out" / "cloud.ply"));
  ASSERT_EQ(cloud.size(), 25343u);
  for (const auto& p : cloud) {
    const double d = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
    ASSERT_NEAR(d, (0.2 + 4.0 * p.u / 176.0) * metres_per_rad, 1e-3) << p.u << "," << p.v;
  }
}

/// A well-formed synthetic SR4000 text frame.
std::string SyntheticDat() {
  std::string s;
  const char* headers[5] = {"% Calibrated Distance", "% Calibrated xVector", "% Calibrated yVector",
                            "% Amplitude", "% Confidence map"};
  for (int b = 0; b < 5; ++b) {
    s += std::string(headers[b]) + "\n";
    for (int v = 0; v < 144; ++v) {
      for (int u = 0; u < 176; ++u) s += (u ? "\t" : "") + std::string(b == 0 ? "2.5" : "0.1");
      s += "\n";
    }
  }
  s += "% additional data / time stamp [ms]\n7\tnan\n";
  return s;
}

TEST_F(InspectCommandTest, BadInputsFailWithOneLineAndWriteNothing) {
  const std::string good = SyntheticDat();
  auto write = [&](const std::string& name, const std::string& bytes) {
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
    return (dir_ / name).string();
  };
  const std::string ok = write("ok.dat", good);
  ASSERT_EQ(Tofarm("inspect " + ok).exit_code, 0);

  std::string short_block = good;  // drop the last row of the amplitude block
  const std::size_t conf = short_block.find("% Confidence map");
  short_block.erase(short_block.rfind('\n', conf - 2) + 1,
                    conf - short_block.rfind('\n', conf - 2) - 1);
  std::string token = good;
  token.replace(token.find("0.1", token.find("% Calibrated yVector")), 3, "abc");
  std::string no_block = good.substr(0, good.find("% Confidence map"));
  no_block += good.substr(good.find("% additional"));

  tofarm::tof::Gray16Image g16{176, 144, std::vector<std::uint16_t>(176 * 144, 1000)};
  tofarm::tof::Gray16Image small{100, 80, std::vector<std::uint16_t>(100 * 80, 1000)};
  tofarm::tof::Rgb8Image rgb{176, 144, std::vector<std::uint8_t>(176 * 144 * 3, 9)};
  const std::string c = write("c.png", tofarm::tof::EncodeGray16Png(g16));
  const std::string s = write("small.png", tofarm::tof::EncodeGray16Png(small));
  const std::string colour = write("rgb.png", tofarm::tof::EncodeRgb8Png(rgb));
  const std::string text = write("text.png", "not a png");

  struct Case {
    std::string args, expected;
  };
  const std::vector<Case> cases = {
      {"inspect " + (dir_ / "missing.dat").string(), "missing.dat: no such file"},
      {"inspect " + write("trunc.dat", good.substr(0, good.size() / 3)), "trunc.dat: truncated"},
      {"inspect " + write("rows.dat", short_block),
       "rows.dat: block '% Amplitude' has 143 rows, expected 144"},
      {"inspect " + write("token.dat", token),
       "token.dat: block '% Calibrated yVector' row 1 column 1: not a number: 'abc'"},
      {"inspect " + write("noblock.dat", no_block),
       "noblock.dat: missing block '% Confidence map'"},
      {"inspect " + ok + " " + write("trunc2.dat", good.substr(0, 1000)) + " --average",
       "trunc2.dat: truncated"},
      {"inspect --raw " + c + " " + c + " " + text + " " + c, "text.png: not a PNG file"},
      {"inspect --raw " + c + " " + colour + " " + c + " " + c,
       "rgb.png: PNG is 8-bit RGB, expected 16-bit greyscale"},
      {"inspect --raw " + c + " " + c + " " + c + " " + s,
       "small.png: is 100x80 but " + c + " is 176x144"},
      {"inspect --raw " + s + " " + s + " " + s + " " + s, "captures are 100x80 but camera"},
      {"inspect --raw " + c + " " + c + " " + c + " " + c + " --camera " +
           write("cam.yaml", "fx_mm: 3\n"),
       "cam.yaml: fx_mm: unknown key"},
      {"inspect --raw " + c + " " + c + " " + c + " " + c + " --modulation-frequency-hz -5",
       "modulation_frequency_hz"},
  };
  for (const Case& k : cases) {
    const fs::path out = dir_ / "out";
    const CommandRun run = Tofarm(k.args + " --out " + out.string());
    EXPECT_NE(run.exit_code, 0) << k.args;
    EXPECT_NE(run.out.find(k.expected), std::string::npos) << k.args << "\n" << run.out;
    EXPECT_EQ(std::count(run.out.begin(), run.out.end(), '\n'), 1) << run.out;
    EXPECT_EQ(run.out.find("tofarm: error: "), 0u) << run.out;
    EXPECT_FALSE(fs::exists(out)) << k.args;
  }
}

}  // namespace
