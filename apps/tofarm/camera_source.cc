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

std::map<std::string, double> Sr4000Settings(const Sr4000Flags& flags) {
  return {{"integration_time_ms", flags.integration_time_ms},
          {"modulation_frequency_mhz", flags.modulation_frequency_mhz},
          {"amplitude_threshold_counts", static_cast<double>(flags.amplitude_threshold_counts)}};
}

Sr4000Flags Sr4000FlagsFromSettings(const std::map<std::string, double>& settings, std::string library) {
  Sr4000Flags flags;
  flags.library = std::move(library);
  auto get = [&](const char* key, double fallback) {
    const auto it = settings.find(key);
    return it == settings.end() ? fallback : it->second;
  };
  flags.integration_time_ms = get("integration_time_ms", flags.integration_time_ms);
  flags.modulation_frequency_mhz = get("modulation_frequency_mhz", flags.modulation_frequency_mhz);
  flags.amplitude_threshold_counts =
      static_cast<int>(get("amplitude_threshold_counts", flags.amplitude_threshold_counts));
  return flags;
}

void AddCameraOptions(CLI::App* sub, std::string& camera, Sr4000Flags& sr4000) {
  sub->add_option("--camera", camera,
                  "Camera: sim (the scene's simulated SR4000), sr4000:eth:ADDRESS, "
                  "sr4000:usb[:SERIAL] (a live SR4000 through Mesa's libmesasr) or replay:DIR "
                  "(a session recorded with --record DIR)")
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
  sub->add_option("--mesasr-library", sr4000.library,
                  "Path of Mesa's libmesasr.so; default: libmesasr.so, then libmesasr.so.1.0.14, "
                  "through the dynamic loader's search");
  sub->add_option("--integration-time-ms", sr4000.integration_time_ms,
                  "SR4000 integration time, 0.3-25.8 ms in 0.1 ms steps")
      ->capture_default_str();
  sub->add_option("--modulation-frequency-mhz", sr4000.modulation_frequency_mhz,
                  "SR4000 modulation frequency: 29, 30, 31, 14.5, 15 or 15.5 MHz (the camera's calibrated one)")
      ->capture_default_str();
  sub->add_option("--amplitude-threshold-counts", sr4000.amplitude_threshold_counts,
                  "SR4000 amplitude threshold: pixels below it are invalid (counts, 0-65535)")
      ->capture_default_str();
}

std::unique_ptr<tof::MesaSrCamera> OpenSr4000(const CameraSpec& spec, const Sr4000Flags& flags) {
  tof::MesaSrOptions o;
  o.link = spec.kind == CameraSpec::Kind::kSr4000Ethernet ? tof::MesaSrOptions::Link::kEthernet
                                                          : tof::MesaSrOptions::Link::kUsb;
  o.address = spec.address;
  o.usb_serial = spec.serial.value_or(0);
  o.library = flags.library;
  o.integration_time_ms = flags.integration_time_ms;
  o.modulation_frequency_hz = flags.modulation_frequency_mhz * 1e6;
  o.amplitude_threshold_counts = flags.amplitude_threshold_counts;
  return std::make_unique<tof::MesaSrCamera>(o);
}

}  // namespace tofarm::apps
