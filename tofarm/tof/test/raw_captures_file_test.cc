#include "tofarm/tof/raw_captures_file.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <random>

#include "tofarm/common/file_io.h"
#include "tofarm/tof/png_image.h"

namespace tofarm::tof {
namespace {

namespace fs = std::filesystem;

class RawCapturesFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tofarm_raw_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::array<fs::path, 4> Paths() const {
    return {dir_ / "c0.png", dir_ / "c1.png", dir_ / "c2.png", dir_ / "c3.png"};
  }
  std::string ErrorOf(const std::array<fs::path, 4>& paths) {
    try {
      ReadRawCaptures(paths);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

RawCaptures Random(int w, int h) {
  std::mt19937 rng(8);
  RawCaptures raw;
  raw.Resize(w, h);
  for (auto& img : raw.c) {
    for (auto& v : img) v = static_cast<std::uint16_t>(rng());
  }
  return raw;
}

TEST_F(RawCapturesFileTest, WriteThenReadIsExact) {
  const RawCaptures raw = Random(176, 144);
  WriteRawCaptures(raw, dir_);
  const RawCaptures back = ReadRawCaptures(Paths());
  EXPECT_EQ(back.width, 176);
  EXPECT_EQ(back.height, 144);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(back.c[k], raw.c[k]) << k;
  // Nothing but the four files (no temporaries) is left.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.is_regular_file();
  EXPECT_EQ(files, 4);
}

TEST_F(RawCapturesFileTest, ErrorsNameTheFile) {
  WriteRawCaptures(Random(8, 6), dir_);
  auto p = Paths();
  p[2] = dir_ / "missing.png";
  EXPECT_EQ(ErrorOf(p), (dir_ / "missing.png").string() + ": no such file");
  // A capture of another size.
  Gray16Image small;
  small.width = 4;
  small.height = 6;
  small.pixels.assign(24, 100);
  common::WriteFileAtomically(dir_ / "small.png", EncodeGray16Png(small));
  p = Paths();
  p[3] = dir_ / "small.png";
  EXPECT_EQ(ErrorOf(p), (dir_ / "small.png").string() + ": is 4x6 but " +
                            (dir_ / "c0.png").string() + " is 8x6; the four captures must match");
  // An 8-bit colour PNG.
  Rgb8Image rgb;
  rgb.width = 8;
  rgb.height = 6;
  rgb.pixels.assign(8 * 6 * 3, 9);
  common::WriteFileAtomically(dir_ / "rgb.png", EncodeRgb8Png(rgb));
  p = Paths();
  p[1] = dir_ / "rgb.png";
  EXPECT_EQ(ErrorOf(p),
            (dir_ / "rgb.png").string() + ": PNG is 8-bit RGB, expected 16-bit greyscale");
  // Not a PNG.
  common::WriteFileAtomically(dir_ / "text.png", "just text");
  p = Paths();
  p[0] = dir_ / "text.png";
  EXPECT_EQ(ErrorOf(p), (dir_ / "text.png").string() + ": not a PNG file");
}

}  // namespace
}  // namespace tofarm::tof
