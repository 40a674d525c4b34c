#include "tofarm/common/number_format.h"

#include <charconv>
#include <exception>

namespace tofarm::common {

std::string FormatFixed(double v, int decimals) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  if (r.ec != std::errc()) r = std::to_chars(buf, buf + sizeof buf, v);  // at most 24 chars
  return std::string(buf, r.ptr);
}

std::string FormatFixed(double v, int decimals, int width) {
  std::string s = FormatFixed(v, decimals);
  if (static_cast<int>(s.size()) < width) s.insert(0, static_cast<std::size_t>(width) - s.size(), ' ');
  return s;
}

std::optional<double> ParseWholeNumber(const std::string& text) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used != text.size()) return std::nullopt;
  return v;
}

}  // namespace tofarm::common
