#include "tofarm/tof/npy_file.h"

#include <bit>
#include <cstring>
#include <stdexcept>

namespace tofarm::tof {
namespace {

static_assert(std::endian::native == std::endian::little, "the .npy writer assumes a little-endian host");

constexpr std::string_view kMagic("\x93NUMPY", 6);

template <typename T>
constexpr const char* Descr();
template <>
constexpr const char* Descr<float>() { return "<f4"; }
template <>
constexpr const char* Descr<std::uint16_t>() { return "<u2"; }
template <>
constexpr const char* Descr<std::uint8_t>() { return "|u1"; }

std::string Header(const char* descr, int height, int width) {
  std::string dict = std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': (" +
                     std::to_string(height) + ", " + std::to_string(width) + "), }";
  // Magic (6) + version (2) + length (2) + dict + '\n', padded with spaces to a multiple of 64.
  const std::size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  std::string out(kMagic);
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(dict.size() & 0xff);
  out += static_cast<char>(dict.size() >> 8);
  return out + dict;
}

template <typename T>
std::string Encode(const std::vector<T>& values, int height, int width) {
  if (height < 0 || width < 0 || values.size() != static_cast<std::size_t>(height) * static_cast<std::size_t>(width)) {
    throw std::invalid_argument("EncodeNpy: " + std::to_string(values.size()) + " values for a " +
                                std::to_string(height) + " x " + std::to_string(width) + " image");
  }
  std::string out = Header(Descr<T>(), height, width);
  const std::size_t header = out.size();
  out.resize(header + values.size() * sizeof(T));
  if (!values.empty()) std::memcpy(out.data() + header, values.data(), values.size() * sizeof(T));
  return out;
}

// The value of `key` in the header dictionary, up to the next ',' outside parentheses.
std::string Field(std::string_view dict, const std::string& key, const std::string& name) {
  const std::string quoted = "'" + key + "':";
  const std::size_t at = dict.find(quoted);
  if (at == std::string_view::npos) throw std::invalid_argument(name + ": the .npy header has no '" + key + "'");
  std::size_t i = at + quoted.size();
  while (i < dict.size() && dict[i] == ' ') ++i;
  std::size_t end = i;
  int depth = 0;
  while (end < dict.size() && (depth > 0 || (dict[end] != ',' && dict[end] != '}'))) {
    if (dict[end] == '(') ++depth;
    if (dict[end] == ')') --depth;
    ++end;
  }
  return std::string(dict.substr(i, end - i));
}

template <typename T>
void Decode(std::string_view bytes, const std::string& name, int height, int width, std::vector<T>& out) {
  if (bytes.size() < 10 || bytes.substr(0, 6) != kMagic) {
    throw std::invalid_argument(name + ": not a .npy file (no \\x93NUMPY magic)");
  }
  const int major = static_cast<unsigned char>(bytes[6]);
  std::size_t header_size = 0, dict_start = 0;
  if (major == 1) {
    header_size = static_cast<unsigned char>(bytes[8]) | (static_cast<std::size_t>(static_cast<unsigned char>(bytes[9])) << 8);
    dict_start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw std::invalid_argument(name + ": truncated .npy header");
    for (int k = 0; k < 4; ++k) header_size |= static_cast<std::size_t>(static_cast<unsigned char>(bytes[8 + k])) << (8 * k);
    dict_start = 12;
  } else {
    throw std::invalid_argument(name + ": .npy version " + std::to_string(major) + " is not supported (1, 2 or 3)");
  }
  if (bytes.size() < dict_start + header_size) throw std::invalid_argument(name + ": truncated .npy header");
  const std::string_view dict = bytes.substr(dict_start, header_size);
  const std::string descr = Field(dict, "descr", name);
  const std::string want = std::string("'") + Descr<T>() + "'";
  // A one-byte type may be written '|u1' or '<u1'.
  const bool one_byte_alias = sizeof(T) == 1 && descr == "'<u1'";
  if (descr != want && !one_byte_alias) {
    throw std::invalid_argument(name + ": holds " + descr + " values, expected " + want);
  }
  if (Field(dict, "fortran_order", name) != "False") {
    throw std::invalid_argument(name + ": a Fortran-ordered array; expected C (row-major) order");
  }
  const std::string shape = Field(dict, "shape", name);
  const std::string want_shape = "(" + std::to_string(height) + ", " + std::to_string(width) + ")";
  if (shape != want_shape) {
    throw std::invalid_argument(name + ": shape " + shape + ", expected " + want_shape + " (height, width)");
  }
  const std::size_t count = static_cast<std::size_t>(height) * static_cast<std::size_t>(width);
  const std::size_t data = dict_start + header_size;
  if (bytes.size() != data + count * sizeof(T)) {
    throw std::invalid_argument(name + ": " + std::to_string(bytes.size() - data) + " bytes of data, expected " +
                                std::to_string(count * sizeof(T)));
  }
  out.resize(count);
  if (count > 0) std::memcpy(out.data(), bytes.data() + data, count * sizeof(T));
}

}  // namespace

std::string EncodeNpy(const std::vector<float>& v, int height, int width) { return Encode(v, height, width); }
std::string EncodeNpy(const std::vector<std::uint16_t>& v, int height, int width) { return Encode(v, height, width); }
std::string EncodeNpy(const std::vector<std::uint8_t>& v, int height, int width) { return Encode(v, height, width); }

void DecodeNpy(std::string_view bytes, const std::string& name, int height, int width, std::vector<float>& out) {
  Decode(bytes, name, height, width, out);
}
void DecodeNpy(std::string_view bytes, const std::string& name, int height, int width,
               std::vector<std::uint16_t>& out) {
  Decode(bytes, name, height, width, out);
}
void DecodeNpy(std::string_view bytes, const std::string& name, int height, int width,
               std::vector<std::uint8_t>& out) {
  Decode(bytes, name, height, width, out);
}

}  // namespace tofarm::tof
