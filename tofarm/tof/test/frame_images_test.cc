#include "tofarm/tof/frame_images.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tofarm/tof/colour_map.h"
#include "tofarm/tof/png_image.h"

namespace tofarm::tof {
namespace {

Frame TestFrame() {
  Frame f;
  f.Resize(4, 2);
  for (int i = 0; i < 8; ++i) {
    f.amplitude[i] = 100.0f * i;
    f.distance[i] = 1.0f + 0.5f * i;
    f.flags[i] = kPixelValid;
  }
  f.amplitude[5] = std::numeric_limits<float>::quiet_NaN();
  f.distance[3] = std::numeric_limits<float>::quiet_NaN();
  f.flags[3] = kPixelSaturated;
  return f;
}

std::string TextValue(const std::string& png, const std::string& key) {
  for (const auto& [k, v] : ReadPngText(png, "mem")) {
    if (k == key) return v;
  }
  return "";
}

TEST(FrameImagesTest, AmplitudeIsScaledToTheFramesMaximum) {
  const Frame f = TestFrame();
  const std::string png = EncodeAmplitudePng(f);
  const Gray16Image img = DecodeGray16Png(png, "mem");
  ASSERT_EQ(img.width, 4);
  ASSERT_EQ(img.height, 2);
  EXPECT_EQ(img.pixels[7], 65535);  // the maximum, 700
  EXPECT_EQ(img.pixels[0], 0);
  EXPECT_EQ(img.pixels[5], 0);  // NaN
  EXPECT_EQ(img.pixels[2], std::lround(65535.0 * 200 / 700));
  EXPECT_EQ(TextValue(png, "tofarm:amplitude_max"), "700");
}

TEST(FrameImagesTest, RangeUsesTheColourMapAndMagentaForInvalid) {
  const Frame f = TestFrame();
  const auto scale = AutoRangeScale(f);
  ASSERT_TRUE(scale.has_value());
  EXPECT_FLOAT_EQ(scale->min_m, 1.0f);
  EXPECT_FLOAT_EQ(scale->max_m, 4.5f);
  const std::string png = EncodeRangePng(f);
  const Rgb8Image img = DecodeRgb8Png(png, "mem");
  auto colour = [&](int i) {
    return Rgb8{img.pixels[3 * i], img.pixels[3 * i + 1], img.pixels[3 * i + 2]};
  };
  EXPECT_EQ(colour(0), RangeColour(0.0));
  EXPECT_EQ(colour(7), RangeColour(1.0));
  EXPECT_EQ(colour(4), RangeColour(2.0 / 3.5));
  EXPECT_EQ(colour(3), kNanColour);
  EXPECT_EQ(TextValue(png, "tofarm:range_max_m"), "4.5");
  // An explicit scale clamps.
  const Rgb8Image fixed = DecodeRgb8Png(EncodeRangePng(f, RangeScale{2.0, 3.0}), "mem");
  EXPECT_EQ((Rgb8{fixed.pixels[0], fixed.pixels[1], fixed.pixels[2]}), RangeColour(0.0));
  EXPECT_EQ((Rgb8{fixed.pixels[21], fixed.pixels[22], fixed.pixels[23]}), RangeColour(1.0));
}

TEST(FrameImagesTest, NoValidPixelGivesAllMagenta) {
  Frame f;
  f.Resize(2, 2);
  EXPECT_FALSE(AutoRangeScale(f).has_value());
  const Rgb8Image img = DecodeRgb8Png(EncodeRangePng(f), "mem");
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ((Rgb8{img.pixels[3 * i], img.pixels[3 * i + 1], img.pixels[3 * i + 2]}), kNanColour);
  }
  f.flags.pop_back();
  EXPECT_THROW(EncodeRangePng(f), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::tof
