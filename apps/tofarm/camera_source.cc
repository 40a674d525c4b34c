#include "apps/tofarm/camera_source.h"

#include <arpa/inet.h>

#include <cctype>
#include <stdexcept>

namespace tofarm::apps {
namespace {

constexpr const char* kExpected =
    "expected sim, sr4000:eth:ADDRESS, sr4000:usb[:SERIAL] or replay:DIR";

std::invalid_argument Bad(const std::string& text, const std::string& why) {
  return std::invalid_argument("--camera '" + text + "': " + why);
}

std::uint32_t ParseSerial(const std::string& text, const std::string& serial) {
  std::string hex = serial;
  if (hex.size() > 2 && hex[0] == '0' && (hex[1] == 'x' || hex[1] == 'X')) hex = hex.substr(2);
  std::string digits;
  for (const char c : hex) {
    if (c == '-') continue;
    if (!std::isxdigit(static_cast<unsigned char>(c))) {
      throw Bad(text, "the serial '" + serial + "' is not hexadecimal (e.g. 4000002F or 00-00-40-00-00-2F)");
    }
    digits += c;
  }
  while (digits.size() > 1 && digits[0] == '0') digits.erase(0, 1);
  if (digits.empty() || digits.size() > 8) {
    throw Bad(text, "the serial '" + serial + "' must be at most 8 significant hex digits");
  }
  return static_cast<std::uint32_t>(std::stoul(digits, nullptr, 16));
}

}  // namespace

CameraSpec ParseCameraSpec(const std::string& text) {
  CameraSpec spec;
  spec.text = text;
  if (text == "sim") return spec;
  if (text.rfind("replay:", 0) == 0) {
    spec.kind = CameraSpec::Kind::kReplay;
    spec.directory = text.substr(7);
    if (spec.directory.empty()) throw Bad(text, "replay needs the session folder: replay:DIR");
    return spec;
  }
  if (text.rfind("sr4000:eth:", 0) == 0) {
    spec.kind = CameraSpec::Kind::kSr4000Ethernet;
    spec.address = text.substr(11);
    in_addr a{};
    if (::inet_pton(AF_INET, spec.address.c_str(), &a) != 1) {
      throw Bad(text, "'" + spec.address + "' is not a dotted IPv4 address (e.g. 192.168.1.42)");
    }
    return spec;
  }
  if (text == "sr4000:usb") {
    spec.kind = CameraSpec::Kind::kSr4000Usb;
    return spec;
  }
  if (text.rfind("sr4000:usb:", 0) == 0) {
    spec.kind = CameraSpec::Kind::kSr4000Usb;
    spec.serial = ParseSerial(text, text.substr(11));
    return spec;
  }
  if (text.rfind("sr4000", 0) == 0) throw Bad(text, "an SR4000 is sr4000:eth:ADDRESS or sr4000:usb[:SERIAL]");
  throw Bad(text, kExpected);
}

void RequireAvailable(const CameraSpec& spec, const std::string& command) {
  switch (spec.kind) {
    case CameraSpec::Kind::kSim:
      return;
    case CameraSpec::Kind::kSr4000Ethernet:
    case CameraSpec::Kind::kSr4000Usb:
      throw std::runtime_error(command + " --camera " + spec.text +
                               ": the live SR4000 (Mesa's libmesasr.so, loaded at run time) is not "
                               "available in this build yet");
    case CameraSpec::Kind::kReplay:
      throw std::runtime_error(command + " --camera " + spec.text +
                               ": replaying a recorded session is not available in this build yet");
  }
}

void AddCameraOption(CLI::App* sub, std::string& camera) {
  sub->add_option("--camera", camera,
                  "Camera: sim (the scene's simulated SR4000), sr4000:eth:ADDRESS, "
                  "sr4000:usb[:SERIAL] or replay:DIR (only sim is available in this build)")
      ->capture_default_str()
      ->check([](const std::string& value) {
        try {
          ParseCameraSpec(value);
          return std::string();
        } catch (const std::invalid_argument& e) {
          // CLI11 names the option itself.
          const std::string m = e.what();
          return m.rfind("--camera ", 0) == 0 ? m.substr(9) : m;
        }
      });
}

}  // namespace tofarm::apps
