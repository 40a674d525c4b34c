#include "tofarm/tof/sr4000_file.h"

#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "tofarm/common/file_io.h"
#include "tofarm/common/quote.h"

namespace tofarm::tof {
namespace {

enum Block { kZ, kX, kY, kAmplitude, kConfidence, kTimestamp, kBlockCount };

constexpr std::array<std::string_view, kBlockCount> kHeaders = {
    "% Calibrated Distance", "% Calibrated xVector", "% Calibrated yVector",
    "% Amplitude",           "% Confidence map",     "% additional data / time stamp [ms]"};

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t'))
    s.remove_suffix(1);
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  return s;
}

/// The value of a number token that std::from_chars found outside float's range: a number too
/// large is ±infinity; one too small for a float (1e-50) is read as a double and rounded to the
/// nearest float, a subnormal or ±0, never infinity (issue #15, 7). `[p, end)` has the syntax
/// of a number.
float OutOfFloatRange(const char* p, const char* end) {
  const float sign = *p == '-' ? -1.0f : 1.0f;
  double d = 0;
  const auto res = std::from_chars(p, end, d);
  if (res.ec == std::errc()) {
    if (std::fabs(d) > std::numeric_limits<float>::max()) {
      return sign * std::numeric_limits<float>::infinity();
    }
    return static_cast<float>(d);
  }
  // Outside double's range too: the exponent's sign says which end.
  const std::string_view token(p, static_cast<std::size_t>(end - p));
  const std::size_t e = token.find_first_of("eE");
  const bool tiny = e != std::string_view::npos && e + 1 < token.size() && token[e + 1] == '-';
  return tiny ? sign * 0.0f : sign * std::numeric_limits<float>::infinity();
}

class Parser {
 public:
  Parser(std::string_view text, const std::string& name) : text_(text), name_(name) {}

  Frame Run() {
    std::array<std::vector<float>, kBlockCount> data;
    std::array<bool, kBlockCount> seen{};
    std::string_view line;
    bool have_line = NextLine(line);
    while (have_line) {
      line = Trim(line);
      if (line.empty()) {
        have_line = NextLine(line);
        continue;
      }
      if (line.front() != '%') {
        Fail("line " + std::to_string(line_no_) + ": expected a block header starting with '%'");
      }
      int block = -1;
      for (int b = 0; b < kBlockCount; ++b) {
        if (line == kHeaders[b]) block = b;
      }
      if (block < 0)
        Fail("line " + std::to_string(line_no_) + ": unknown block header " + common::Quote(line));
      if (seen[block]) Fail("block '" + std::string(kHeaders[block]) + "' appears twice");
      seen[block] = true;
      have_line = ReadBlock(static_cast<Block>(block), data[block], line);
    }
    for (int b = 0; b < kBlockCount; ++b) {
      if (!seen[b]) Fail("missing block '" + std::string(kHeaders[b]) + "'");
    }
    return MakeFrame(data);
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw std::runtime_error(name_ + ": " + what);
  }

  /// The next line (without '\n'); false at the end of the text.
  bool NextLine(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t end = text_.find('\n', pos_);
    const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
    line = text_.substr(pos_, stop - pos_);
    last_line_complete_ = end != std::string_view::npos;
    pos_ = end == std::string_view::npos ? text_.size() : end + 1;
    ++line_no_;
    return true;
  }

  /// Reads the rows of one block into `out`; leaves the following line in `line` and returns
  /// whether there is one.
  bool ReadBlock(Block block, std::vector<float>& out, std::string_view& line) {
    const std::string bname = "block '" + std::string(kHeaders[block]) + "'";
    const int rows = block == kTimestamp ? 1 : kSr4000Height;
    const int cols = kSr4000Width;
    out.assign(static_cast<std::size_t>(rows) * cols, std::numeric_limits<float>::quiet_NaN());
    for (int r = 0; r < rows; ++r) {
      if (!NextLine(line)) {
        Fail("truncated: " + bname + " ends after " + std::to_string(r) + " of " +
             std::to_string(rows) + " rows");
      }
      line = Trim(line);
      if (!line.empty() && line.front() == '%') {
        Fail(bname + " has " + std::to_string(r) + " rows, expected " + std::to_string(rows));
      }
      const bool at_end = pos_ >= text_.size();
      ParseRow(block, bname, r, line, &out[static_cast<std::size_t>(r) * cols],
               !last_line_complete_ && at_end);
    }
    // Anything but a header or blank lines after the rows means too many rows.
    while (NextLine(line)) {
      const std::string_view t = Trim(line);
      if (t.empty()) continue;
      if (t.front() != '%') {
        Fail(bname + " has more than " + std::to_string(rows) + " rows (line " +
             std::to_string(line_no_) + ")");
      }
      return true;
    }
    return false;
  }

  void ParseRow(Block block, const std::string& bname, int r, std::string_view line, float* out,
                bool last_and_unterminated) {
    const int cols = kSr4000Width;
    const char* p = line.data();
    const char* end = line.data() + line.size();
    int c = 0;
    while (p < end) {
      while (p < end && (*p == '\t' || *p == ' ')) ++p;
      if (p >= end) break;
      const char* tok_end = p;
      while (tok_end < end && *tok_end != '\t' && *tok_end != ' ') ++tok_end;
      if (c >= cols) {
        Fail(bname + " row " + std::to_string(r + 1) + ": more than " + std::to_string(cols) +
             " values");
      }
      float v = 0;
      const auto res = std::from_chars(p, tok_end, v);
      if (res.ec == std::errc::result_out_of_range) {
        v = OutOfFloatRange(p, tok_end);
      } else if (res.ec != std::errc() || res.ptr != tok_end) {
        Fail(bname + " row " + std::to_string(r + 1) + " column " + std::to_string(c + 1) +
             ": not a number: " + common::Quote(std::string_view(p, tok_end - p)));
      }
      out[c++] = v;
      p = tok_end;
    }
    if (block == kTimestamp ? c < 1 : c != cols) {
      if (last_and_unterminated) {
        Fail("truncated: " + bname + " row " + std::to_string(r + 1) + " ends after " +
             std::to_string(c) + " values");
      }
      Fail(bname + " row " + std::to_string(r + 1) + ": " + std::to_string(c) +
           " values, expected " + std::to_string(cols));
    }
  }

  Frame MakeFrame(const std::array<std::vector<float>, kBlockCount>& data) const {
    Frame f;
    f.Resize(kSr4000Width, kSr4000Height);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const int n = f.pixel_count();
    f.confidence.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const float x = -data[kX][i], y = -data[kY][i], z = data[kZ][i];
      f.amplitude[i] = data[kAmplitude][i];
      f.confidence[i] = data[kConfidence][i];
      f.offset[i] = nan;
      if (std::isfinite(x) && std::isfinite(y) && std::isfinite(z) && z > 0) {
        f.x[i] = x;
        f.y[i] = y;
        f.z[i] = z;
        f.distance[i] = std::sqrt(x * x + y * y + z * z);
        f.flags[i] = kPixelValid;
      } else {
        f.x[i] = f.y[i] = f.z[i] = f.distance[i] = nan;
        f.flags[i] = 0;
      }
    }
    const float ts_ms = data[kTimestamp][0];
    f.timestamp_s = std::isfinite(ts_ms) ? ts_ms * 1e-3 : 0.0;
    return f;
  }

  std::string_view text_;
  const std::string& name_;
  std::size_t pos_ = 0;
  int line_no_ = 0;
  bool last_line_complete_ = true;
};

}  // namespace

Frame ParseSr4000Text(std::string_view text, const std::string& name) {
  if (text.empty()) throw std::runtime_error(name + ": empty file, expected an SR4000 frame");
  return Parser(text, name).Run();
}

Frame ReadSr4000File(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw std::runtime_error(path.string() + ": no such file");
  }
  return ParseSr4000Text(common::ReadFile(path), path.string());
}

}  // namespace tofarm::tof
