#include "tofarm/tof/png_image.h"

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <string>

namespace tofarm::tof {
namespace {

std::string ErrorOf(const std::string& bytes) {
  try {
    DecodeGray16Png(bytes, "img.png");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(PngImageTest, Gray16RoundTripIsExact) {
  std::mt19937 rng(2);
  Gray16Image img;
  img.width = 37;
  img.height = 11;
  for (int i = 0; i < img.width * img.height; ++i)
    img.pixels.push_back(static_cast<std::uint16_t>(rng()));
  img.pixels[0] = 0;
  img.pixels[1] = 65535;
  const std::string png = EncodeGray16Png(img, {{"tofarm:note", "hello"}});
  const Gray16Image back = DecodeGray16Png(png, "mem");
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.height, 11);
  EXPECT_EQ(back.pixels, img.pixels);
  const PngText text = ReadPngText(png, "mem");
  ASSERT_EQ(text.size(), 1u);
  EXPECT_EQ(text[0].first, "tofarm:note");
  EXPECT_EQ(text[0].second, "hello");
}

TEST(PngImageTest, Rgb8RoundTripIsExact) {
  Rgb8Image img;
  img.width = 5;
  img.height = 3;
  for (int i = 0; i < 45; ++i) img.pixels.push_back(static_cast<std::uint8_t>(i * 5));
  const Rgb8Image back = DecodeRgb8Png(EncodeRgb8Png(img), "mem");
  EXPECT_EQ(back.pixels, img.pixels);
  EXPECT_EQ(back.width, 5);
}

TEST(PngImageTest, ClearErrors) {
  EXPECT_EQ(ErrorOf("hello, not a png at all"), "img.png: not a PNG file");
  EXPECT_EQ(ErrorOf(""), "img.png: not a PNG file");
  Rgb8Image rgb;
  rgb.width = 2;
  rgb.height = 2;
  rgb.pixels.assign(12, 7);
  EXPECT_EQ(ErrorOf(EncodeRgb8Png(rgb)), "img.png: PNG is 8-bit RGB, expected 16-bit greyscale");
  Gray16Image g;
  g.width = 64;
  g.height = 64;
  for (int i = 0; i < 64 * 64; ++i) g.pixels.push_back(static_cast<std::uint16_t>(i * 977));
  const std::string png = EncodeGray16Png(g);
  const std::string msg = ErrorOf(png.substr(0, png.size() / 2));
  EXPECT_EQ(msg.rfind("img.png: corrupt PNG (", 0), 0u) << msg;
  std::string flipped = png;
  flipped[flipped.size() / 2] ^= 0x55;  // breaks the zlib stream's checksum or data
  EXPECT_EQ(ErrorOf(flipped).rfind("img.png: corrupt PNG (", 0), 0u);
  try {
    DecodeRgb8Png(png, "g.png");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "g.png: PNG is 16-bit greyscale, expected 8-bit RGB");
  }
  g.pixels.pop_back();
  EXPECT_THROW(EncodeGray16Png(g), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::tof
