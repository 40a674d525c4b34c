#include "tofarm/session/capture_file.h"

#include <algorithm>
#include <stdexcept>

#include "tofarm/common/file_io.h"
#include "tofarm/tof/npy_file.h"

namespace tofarm::session {
namespace {

// Every float image of a frame, by file name.
struct FloatImage {
  const char* name;
  std::vector<float> tof::Frame::*member;
};
constexpr FloatImage kFloatImages[] = {
    {"x", &tof::Frame::x},
    {"y", &tof::Frame::y},
    {"z", &tof::Frame::z},
    {"distance", &tof::Frame::distance},
    {"amplitude", &tof::Frame::amplitude},
    {"offset", &tof::Frame::offset},
    {"confidence", &tof::Frame::confidence},
    {"x_std", &tof::Frame::x_std},
    {"y_std", &tof::Frame::y_std},
    {"z_std", &tof::Frame::z_std},
    {"distance_std", &tof::Frame::distance_std},
    {"amplitude_std", &tof::Frame::amplitude_std},
};
constexpr const char* kRequired[] = {"x", "y", "z", "amplitude", "flags"};

std::filesystem::path FileOf(const std::filesystem::path& folder, const std::string& name) {
  return folder / (name + ".npy");
}

}  // namespace

std::vector<std::string> WriteCaptureImages(const std::filesystem::path& folder, const tof::Frame& frame) {
  std::vector<std::string> names;
  const std::size_t n = static_cast<std::size_t>(frame.pixel_count());
  auto write = [&](const std::string& name, const auto& values) {
    if (values.empty()) return;
    if (values.size() != n) {
      throw std::invalid_argument("capture: the frame's " + name + " image has " + std::to_string(values.size()) +
                                  " pixels, expected " + std::to_string(n));
    }
    common::WriteFileAtomically(FileOf(folder, name), tof::EncodeNpy(values, frame.height, frame.width));
    names.push_back(name);
  };
  for (const FloatImage& image : kFloatImages) write(image.name, frame.*image.member);
  write("flags", frame.flags);
  write("count", frame.count);
  return names;
}

tof::Frame ReadCaptureImages(const std::filesystem::path& folder, const std::vector<std::string>& images,
                             int width, int height) {
  for (const char* required : kRequired) {
    if (std::find(images.begin(), images.end(), required) == images.end()) {
      throw std::invalid_argument("capture " + folder.string() + ": the manifest lists no " + required +
                                  " image (x, y, z, amplitude and flags are needed)");
    }
  }
  tof::Frame frame;
  frame.width = width;
  frame.height = height;
  for (const std::string& name : images) {
    const std::filesystem::path path = FileOf(folder, name);
    if (!std::filesystem::exists(path)) {
      throw std::runtime_error("capture " + folder.string() + ": " + path.filename().string() +
                               " is missing (listed in the manifest)");
    }
    const std::string bytes = common::ReadFile(path);
    if (name == "flags") {
      tof::DecodeNpy(bytes, path.string(), height, width, frame.flags);
      continue;
    }
    if (name == "count") {
      tof::DecodeNpy(bytes, path.string(), height, width, frame.count);
      continue;
    }
    const auto it = std::find_if(std::begin(kFloatImages), std::end(kFloatImages),
                                 [&](const FloatImage& image) { return name == image.name; });
    if (it == std::end(kFloatImages)) {
      throw std::invalid_argument("capture " + folder.string() + ": the manifest lists an image '" + name +
                                  "' that tofarm does not know");
    }
    tof::DecodeNpy(bytes, path.string(), height, width, frame.*(it->member));
  }
  return frame;
}

}  // namespace tofarm::session
