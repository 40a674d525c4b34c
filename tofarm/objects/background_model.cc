#include "tofarm/objects/background_model.h"

#include <bit>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "tofarm/common/file_io.h"

namespace tofarm::objects {
namespace {

constexpr const char* kMagic = "tofarm-background";
constexpr int kVersion = 1;
constexpr const char* kChannels = "distance_m distance_std_m amplitude x_m y_m z_m";

template <typename Model>
auto Channels(Model& m) {
  return std::vector{m.distance.data(), m.distance_std.data(), m.amplitude.data(), m.x.data(), m.y.data(), m.z.data()};
}

void AppendLittleEndian(std::string& out, const float* v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t bits = std::bit_cast<std::uint32_t>(v[i]);
    char bytes[4];
    for (int b = 0; b < 4; ++b) bytes[b] = static_cast<char>((bits >> (8 * b)) & 0xFFu);
    out.append(bytes, 4);
  }
}

void ReadLittleEndian(const std::string& in, std::size_t offset, float* v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t bits = 0;
    for (int b = 0; b < 4; ++b) {
      bits |= static_cast<std::uint32_t>(static_cast<unsigned char>(in[offset + 4 * i + b])) << (8 * b);
    }
    v[i] = std::bit_cast<float>(bits);
  }
}

void Allocate(BackgroundModel& m) {
  const std::size_t n = static_cast<std::size_t>(m.pixel_count());
  m.distance.assign(n, 0);
  m.distance_std.assign(n, 0);
  m.amplitude.assign(n, 0);
  m.x.assign(n, 0);
  m.y.assign(n, 0);
  m.z.assign(n, 0);
}

}  // namespace

BackgroundModel BackgroundFromFrame(const tof::Frame& f, int frames) {
  if (f.pixel_count() <= 0) throw std::invalid_argument("background: the frame is empty");
  if (frames < 1) throw std::invalid_argument("background: frames must be at least 1, got " + std::to_string(frames));
  BackgroundModel m;
  m.width = f.width;
  m.height = f.height;
  m.frames = frames;
  Allocate(m);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < f.pixel_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    const bool ok = f.valid(i);
    m.distance[k] = ok ? f.distance[k] : nan;
    m.distance_std[k] = ok && !f.distance_std.empty() ? f.distance_std[k] : nan;
    m.amplitude[k] = f.amplitude[k];
    m.x[k] = ok ? f.x[k] : nan;
    m.y[k] = ok ? f.y[k] : nan;
    m.z[k] = ok ? f.z[k] : nan;
  }
  return m;
}

void SaveBackground(const BackgroundModel& model, const std::filesystem::path& path) {
  std::ostringstream header;
  header << kMagic << " " << kVersion << "\n"
         << "width " << model.width << "\n"
         << "height " << model.height << "\n"
         << "frames " << model.frames << "\n"
         << "channels " << kChannels << "\n"
         << "end\n";
  std::string out = header.str();
  for (const float* channel : Channels(model)) {
    AppendLittleEndian(out, channel, static_cast<std::size_t>(model.pixel_count()));
  }
  common::WriteFileAtomically(path, out);
}

BackgroundModel LoadBackground(const std::filesystem::path& path) {
  const std::string text = common::ReadFile(path);
  const std::string where = path.string() + ": ";
  const std::size_t end = text.find("\nend\n");
  if (text.rfind(kMagic, 0) != 0 || end == std::string::npos) {
    throw std::runtime_error(where + "not a range background file (tofarm background writes them; it starts \"" +
                             kMagic + "\")");
  }
  std::istringstream header(text.substr(0, end));
  std::string word, channels;
  int version = 0;
  BackgroundModel m;
  header >> word >> version;
  if (version != kVersion) {
    throw std::runtime_error(where + "background file version " + std::to_string(version) + ", expected " +
                             std::to_string(kVersion));
  }
  header >> word >> m.width;
  if (word != "width") throw std::runtime_error(where + "expected `width` on line 2");
  header >> word >> m.height;
  if (word != "height") throw std::runtime_error(where + "expected `height` on line 3");
  header >> word >> m.frames;
  if (word != "frames") throw std::runtime_error(where + "expected `frames` on line 4");
  header >> word;
  std::getline(header, channels);
  if (word != "channels" || channels != std::string(" ") + kChannels) {
    throw std::runtime_error(where + "expected `channels " + kChannels + "` on line 5");
  }
  if (m.width <= 0 || m.height <= 0 || m.width > 4096 || m.height > 4096 || m.frames < 1) {
    throw std::runtime_error(where + "width, height must be in [1, 4096] and frames at least 1");
  }
  Allocate(m);
  const std::size_t n = static_cast<std::size_t>(m.pixel_count());
  const std::size_t offset = end + 5;
  if (text.size() != offset + 6 * 4 * n) {
    throw std::runtime_error(where + "expected " + std::to_string(6 * 4 * n) + " bytes of images after the header, got " +
                             std::to_string(text.size() - offset));
  }
  std::size_t at = offset;
  for (float* channel : Channels(m)) {
    ReadLittleEndian(text, at, channel, n);
    at += 4 * n;
  }
  return m;
}

}  // namespace tofarm::objects
