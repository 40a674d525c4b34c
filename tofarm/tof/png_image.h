#pragma once
/// PNG encoding and decoding for the two kinds of image tofarm reads and writes:
/// 16-bit greyscale (raw captures, amplitude) and 8-bit RGB (range in colour). Rows are
/// stored top to bottom, index = v * width + u, as in tofarm::tof::Frame.

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tofarm::tof {

/// A 16-bit single-channel image.
struct Gray16Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> pixels;
};

/// An 8-bit RGB image, three bytes (r, g, b) per pixel.
struct Rgb8Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;
};

/// Text chunks (tEXt) to store in a PNG: keyword (1–79 Latin-1 characters) and value.
using PngText = std::vector<std::pair<std::string, std::string>>;

/// Encodes a 16-bit greyscale PNG. Throws std::invalid_argument when the size and the pixel
/// count disagree, std::runtime_error if libpng fails.
std::string EncodeGray16Png(const Gray16Image& image, const PngText& text = {});
/// Encodes an 8-bit RGB PNG. Throws as EncodeGray16Png.
std::string EncodeRgb8Png(const Rgb8Image& image, const PngText& text = {});

/// Decodes a PNG that must be 16-bit greyscale (interlaced or not). `name` starts every error
/// message. Throws std::runtime_error naming it when the bytes are not a PNG, when the PNG is
/// anything else (saying what it is, e.g. "8-bit RGB"), or when the data are corrupt.
Gray16Image DecodeGray16Png(std::string_view bytes, const std::string& name);

/// Decodes an 8-bit RGB PNG (for tests and tools). Throws as DecodeGray16Png.
Rgb8Image DecodeRgb8Png(std::string_view bytes, const std::string& name);

/// Reads the tEXt chunks of a PNG. Throws std::runtime_error as DecodeGray16Png.
PngText ReadPngText(std::string_view bytes, const std::string& name);

}  // namespace tofarm::tof
