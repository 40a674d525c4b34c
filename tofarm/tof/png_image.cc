#include "tofarm/tof/png_image.h"

#include <png.h>

#include <algorithm>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "tofarm/common/quote.h"

namespace tofarm::tof {
namespace {

// libpng reports errors by longjmp. The functions that call libpng and may jump
// (ReadHeader, ReadRows, WriteAll) hold only trivially destructible locals, and every C++
// object lives in their callers, so no destructor is ever skipped.

struct IoState {
  const unsigned char* data = nullptr;
  std::size_t size = 0;
  std::size_t pos = 0;
  std::string* out = nullptr;
  char error[256] = {0};
};

void ErrorFn(png_structp png, png_const_charp msg) {
  auto* st = static_cast<IoState*>(png_get_error_ptr(png));
  std::snprintf(st->error, sizeof st->error, "%s", msg);
  png_longjmp(png, 1);
}

void WarningFn(png_structp, png_const_charp) {}

void ReadFn(png_structp png, png_bytep out, png_size_t n) {
  auto* st = static_cast<IoState*>(png_get_io_ptr(png));
  if (st->pos + n > st->size) png_error(png, "the data end early (truncated file)");
  std::memcpy(out, st->data + st->pos, n);
  st->pos += n;
}

void WriteFn(png_structp png, png_bytep data, png_size_t n) {
  auto* st = static_cast<IoState*>(png_get_io_ptr(png));
  st->out->append(reinterpret_cast<const char*>(data), n);
}

void FlushFn(png_structp) {}

struct Header {
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, colour_type = 0;
  int text_count = 0;
  png_textp text = nullptr;
};

bool ReadHeader(png_structp png, png_infop info, Header* h) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_user_limits(png, 1u << 14, 1u << 14);
  png_read_info(png, info);
  int interlace = 0, compression = 0, filter = 0;
  png_get_IHDR(png, info, &h->width, &h->height, &h->bit_depth, &h->colour_type, &interlace,
               &compression, &filter);
  png_get_text(png, info, &h->text, &h->text_count);
  return true;
}

bool ReadRows(png_structp png, png_infop info, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  png_read_image(png, rows);
  png_read_end(png, nullptr);
  return true;
}

std::string Describe(int bit_depth, int colour_type) {
  std::string kind;
  switch (colour_type) {
    case PNG_COLOR_TYPE_GRAY:
      kind = "greyscale";
      break;
    case PNG_COLOR_TYPE_GRAY_ALPHA:
      kind = "greyscale with alpha";
      break;
    case PNG_COLOR_TYPE_RGB:
      kind = "RGB";
      break;
    case PNG_COLOR_TYPE_RGB_ALPHA:
      kind = "RGBA";
      break;
    case PNG_COLOR_TYPE_PALETTE:
      kind = "palette (indexed colour)";
      break;
    default:
      kind = "colour type " + std::to_string(colour_type);
  }
  return std::to_string(bit_depth) + "-bit " + kind;
}

/// A libpng read session over bytes in memory. `Open` checks the signature and the header.
class PngReader {
 public:
  PngReader(std::string_view bytes, const std::string& name) : name_(name) {
    st_.data = reinterpret_cast<const unsigned char*>(bytes.data());
    st_.size = bytes.size();
    if (bytes.size() < 8 || png_sig_cmp(st_.data, 0, 8) != 0) {
      throw std::runtime_error(name + ": not a PNG file");
    }
    CheckChunkLengths();
    png_ = png_create_read_struct(PNG_LIBPNG_VER_STRING, &st_, ErrorFn, WarningFn);
    if (png_ == nullptr) throw std::runtime_error(name + ": cannot initialise libpng");
    info_ = png_create_info_struct(png_);
    if (info_ == nullptr) {
      png_destroy_read_struct(&png_, nullptr, nullptr);
      throw std::runtime_error(name + ": cannot initialise libpng");
    }
    png_set_read_fn(png_, &st_, ReadFn);
    if (!ReadHeader(png_, info_, &h_)) {
      // The destructor does not run for a constructor that throws: free libpng's state here
      // (a corrupt header leaked it; found by fuzz/png16).
      png_destroy_read_struct(&png_, &info_, nullptr);
      Fail();
    }
  }
  ~PngReader() { png_destroy_read_struct(&png_, &info_, nullptr); }
  PngReader(const PngReader&) = delete;
  PngReader& operator=(const PngReader&) = delete;

  const Header& header() const { return h_; }
  /// Refuses a chunk that claims more bytes than the file has left: libpng allocates and clears
  /// a text chunk's claimed size before reading it (738 MB for a 83-byte file: a 10 s hang
  /// under the sanitizers, found by fuzz/png16).
  void CheckChunkLengths() const {
    std::size_t pos = 8;
    while (pos + 8 <= st_.size) {
      const unsigned char* p = st_.data + pos;
      const std::size_t length = (std::size_t{p[0]} << 24) | (std::size_t{p[1]} << 16) |
                                 (std::size_t{p[2]} << 8) | std::size_t{p[3]};
      const std::string type(reinterpret_cast<const char*>(p + 4), 4);
      if (length + 12 > st_.size - pos) {
        throw std::runtime_error(name_ + ": corrupt PNG (chunk " + common::Quote(type) +
                                 " at byte " + std::to_string(pos) + " claims " +
                                 std::to_string(length) + " bytes, past the end of the " +
                                 std::to_string(st_.size) + "-byte file: truncated)");
      }
      if (type == "IEND") return;
      pos += length + 12;
    }
  }
  [[noreturn]] void Fail() const {
    throw std::runtime_error(name_ + ": corrupt PNG (" + st_.error + ")");
  }
  void Expect(int bit_depth, int colour_type, const char* what) const {
    if (h_.bit_depth != bit_depth || h_.colour_type != colour_type) {
      throw std::runtime_error(name_ + ": PNG is " + Describe(h_.bit_depth, h_.colour_type) +
                               ", expected " + what);
    }
  }
  /// Reads all rows into `bytes` (row-major, `row_bytes` per row).
  void Read(std::vector<unsigned char>& bytes, std::size_t row_bytes) {
    // Deflate expands at most 1032-fold: an image larger than that (one filter byte a row)
    // cannot be in these bytes, so nothing is allocated for it.
    const double needed = static_cast<double>(row_bytes + 1) * h_.height;
    if (needed > 1032.0 * static_cast<double>(st_.size) + 1024) {
      throw std::runtime_error(name_ + ": corrupt PNG (a " + std::to_string(h_.width) + "x" +
                               std::to_string(h_.height) + " image cannot come from " +
                               std::to_string(st_.size) + " bytes)");
    }
    bytes.resize(row_bytes * h_.height);
    std::vector<png_bytep> rows(h_.height);
    for (png_uint_32 r = 0; r < h_.height; ++r) rows[r] = bytes.data() + r * row_bytes;
    if (!ReadRows(png_, info_, rows.data())) Fail();
  }

 private:
  std::string name_;
  IoState st_;
  png_structp png_ = nullptr;
  png_infop info_ = nullptr;
  Header h_;
};

bool WriteAll(png_structp png, png_infop info, png_uint_32 w, png_uint_32 h, int depth,
              int colour_type, png_textp text, int text_count, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_IHDR(png, info, w, h, depth, colour_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 3);
  if (text_count > 0) png_set_text(png, info, text, text_count);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  return true;
}

std::string Encode(int width, int height, int depth, int colour_type, int channels,
                   const unsigned char* bytes, const PngText& text) {
  const std::size_t row_bytes = static_cast<std::size_t>(width) * channels * (depth / 8);
  std::string out;
  IoState st;
  st.out = &out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &st, ErrorFn, WarningFn);
  if (png == nullptr) throw std::runtime_error("PNG: cannot initialise libpng");
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    throw std::runtime_error("PNG: cannot initialise libpng");
  }
  png_set_write_fn(png, &st, WriteFn, FlushFn);
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (int r = 0; r < height; ++r) {
    rows[static_cast<std::size_t>(r)] = const_cast<png_bytep>(bytes + r * row_bytes);
  }
  std::vector<png_text> chunks(text.size());
  for (std::size_t k = 0; k < text.size(); ++k) {
    chunks[k].compression = PNG_TEXT_COMPRESSION_NONE;
    chunks[k].key = const_cast<char*>(text[k].first.c_str());
    chunks[k].text = const_cast<char*>(text[k].second.c_str());
    chunks[k].text_length = text[k].second.size();
  }
  const bool ok =
      WriteAll(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), depth,
               colour_type, chunks.data(), static_cast<int>(chunks.size()), rows.data());
  png_destroy_write_struct(&png, &info);
  if (!ok) throw std::runtime_error(std::string("PNG: encoding failed (") + st.error + ")");
  return out;
}

void CheckSize(int width, int height, std::size_t values, int channels) {
  if (width < 1 || height < 1 ||
      values != static_cast<std::size_t>(width) * height * static_cast<std::size_t>(channels)) {
    throw std::invalid_argument("PNG: image of " + std::to_string(width) + "x" +
                                std::to_string(height) + " holds " + std::to_string(values) +
                                " values");
  }
}

}  // namespace

std::string EncodeGray16Png(const Gray16Image& image, const PngText& text) {
  CheckSize(image.width, image.height, image.pixels.size(), 1);
  std::vector<unsigned char> bytes(image.pixels.size() * 2);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {  // PNG stores 16 bits big-endian
    bytes[2 * i] = static_cast<unsigned char>(image.pixels[i] >> 8);
    bytes[2 * i + 1] = static_cast<unsigned char>(image.pixels[i] & 0xFF);
  }
  return Encode(image.width, image.height, 16, PNG_COLOR_TYPE_GRAY, 1, bytes.data(), text);
}

std::string EncodeRgb8Png(const Rgb8Image& image, const PngText& text) {
  CheckSize(image.width, image.height, image.pixels.size(), 3);
  return Encode(image.width, image.height, 8, PNG_COLOR_TYPE_RGB, 3, image.pixels.data(), text);
}

Gray16Image DecodeGray16Png(std::string_view bytes, const std::string& name) {
  PngReader reader(bytes, name);
  reader.Expect(16, PNG_COLOR_TYPE_GRAY, "16-bit greyscale");
  const Header& h = reader.header();
  std::vector<unsigned char> raw;
  reader.Read(raw, static_cast<std::size_t>(h.width) * 2);
  Gray16Image img;
  img.width = static_cast<int>(h.width);
  img.height = static_cast<int>(h.height);
  img.pixels.resize(static_cast<std::size_t>(h.width) * h.height);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) {
    img.pixels[i] = static_cast<std::uint16_t>((raw[2 * i] << 8) | raw[2 * i + 1]);
  }
  return img;
}

Rgb8Image DecodeRgb8Png(std::string_view bytes, const std::string& name) {
  PngReader reader(bytes, name);
  reader.Expect(8, PNG_COLOR_TYPE_RGB, "8-bit RGB");
  const Header& h = reader.header();
  std::vector<unsigned char> raw;
  reader.Read(raw, static_cast<std::size_t>(h.width) * 3);
  Rgb8Image img;
  img.width = static_cast<int>(h.width);
  img.height = static_cast<int>(h.height);
  img.pixels.assign(raw.begin(), raw.end());
  return img;
}

PngText ReadPngText(std::string_view bytes, const std::string& name) {
  PngReader reader(bytes, name);
  PngText out;
  const Header& h = reader.header();
  for (int k = 0; k < h.text_count; ++k) out.emplace_back(h.text[k].key, h.text[k].text);
  return out;
}

}  // namespace tofarm::tof
