#include "tofarm/common/quote.h"

#include <algorithm>
#include <cstdio>

namespace tofarm::common {
namespace {

bool IsContinuation(char c) { return (static_cast<unsigned char>(c) & 0xC0) == 0x80; }

}  // namespace

std::string EscapeForMessage(std::string_view text, std::size_t max_bytes) {
  // Cut where a UTF-8 sequence starts, so the kept text stays valid UTF-8.
  std::size_t cut = std::min(max_bytes, text.size());
  while (cut > 0 && cut < text.size() && IsContinuation(text[cut])) --cut;
  std::string out;
  for (std::size_t i = 0; i < cut; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    const auto next = i + 1 < cut ? static_cast<unsigned char>(text[i + 1]) : 0;
    char buf[16];
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\\') {
      out += "\\\\";
    } else if (c < 0x20 || c == 0x7F) {
      std::snprintf(buf, sizeof buf, "\\x%02X", c);
      out += buf;
    } else if (c == 0xC2 && next >= 0x80 && next <= 0x9F) {  // a C1 control, U+0080–U+009F
      std::snprintf(buf, sizeof buf, "\\xC2\\x%02X", next);
      out += buf;
      ++i;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (cut < text.size()) {
    const std::size_t left = text.size() - cut;
    out += "… (" + std::to_string(left) + (left == 1 ? " more byte)" : " more bytes)");
  }
  return out;
}

std::string Quote(std::string_view text, std::size_t max_bytes) {
  return "'" + EscapeForMessage(text, max_bytes) + "'";
}

}  // namespace tofarm::common
