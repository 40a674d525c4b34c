#include "tofarm/objects/background_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

namespace tofarm::objects {
namespace {

tof::Frame RandomAveragedFrame(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.2f, 3.0f);
  tof::Frame f;
  f.Resize(w, h);
  f.distance_std.assign(static_cast<std::size_t>(w * h), 0);
  f.count.assign(static_cast<std::size_t>(w * h), 50);
  for (int i = 0; i < w * h; ++i) {
    const auto k = static_cast<std::size_t>(i);
    f.amplitude[k] = 100 * u(rng);
    if (i % 7 == 3) continue;  // invalid: NaN distance and x, y, z
    f.flags[k] = tof::kPixelValid;
    f.distance[k] = u(rng);
    f.distance_std[k] = 0.001f * u(rng);
    f.x[k] = u(rng) - 1.5f;
    f.y[k] = u(rng) - 1.5f;
    f.z[k] = u(rng);
  }
  return f;
}

bool SameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(BackgroundModel, SaveLoadRoundTripIsBitForBit) {
  const BackgroundModel m = BackgroundFromFrame(RandomAveragedFrame(17, 9, 3), 50);
  const auto path = std::filesystem::temp_directory_path() / "tofarm_background_roundtrip.bg";
  SaveBackground(m, path);
  const BackgroundModel r = LoadBackground(path);
  std::filesystem::remove(path);
  EXPECT_EQ(r.width, 17);
  EXPECT_EQ(r.height, 9);
  EXPECT_EQ(r.frames, 50);
  EXPECT_TRUE(SameBits(m.distance, r.distance));
  EXPECT_TRUE(SameBits(m.distance_std, r.distance_std));
  EXPECT_TRUE(SameBits(m.amplitude, r.amplitude));
  EXPECT_TRUE(SameBits(m.x, r.x));
  EXPECT_TRUE(SameBits(m.y, r.y));
  EXPECT_TRUE(SameBits(m.z, r.z));
  EXPECT_FALSE(r.valid(3));
  EXPECT_TRUE(r.valid(4));
}

TEST(BackgroundModel, RejectsOtherFilesAndTruncation) {
  const auto dir = std::filesystem::temp_directory_path();
  const auto other = dir / "tofarm_background_other.bg";
  std::ofstream(other) << "hello\n";
  EXPECT_THROW(LoadBackground(other), std::runtime_error);
  const auto truncated = dir / "tofarm_background_truncated.bg";
  SaveBackground(BackgroundFromFrame(RandomAveragedFrame(5, 4, 1), 10), truncated);
  std::filesystem::resize_file(truncated, std::filesystem::file_size(truncated) - 4);
  try {
    LoadBackground(truncated);
    ADD_FAILURE() << "a truncated file was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bytes of images"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadBackground(dir / "tofarm_no_such_background.bg"), std::runtime_error);
  std::filesystem::remove(other);
  std::filesystem::remove(truncated);
}

TEST(BackgroundModel, InvalidPixelsAreNan) {
  const BackgroundModel m = BackgroundFromFrame(RandomAveragedFrame(7, 7, 2), 5);
  EXPECT_TRUE(std::isnan(m.distance[3]));
  EXPECT_TRUE(std::isnan(m.x[3]));
  EXPECT_FALSE(std::isnan(m.amplitude[3]));
  EXPECT_THROW(BackgroundFromFrame(tof::Frame{}, 5), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::objects
