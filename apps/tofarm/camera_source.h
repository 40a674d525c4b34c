#pragma once
/// The camera a capturing command uses, chosen by `--camera`:
///   sim                      the simulated SR4000 of the scene (the default)
///   sr4000:eth:ADDRESS       a live SR4000 on Ethernet, ADDRESS a dotted IPv4 address
///                            (libmesasr's SR_OpenETH converts it with inet_addr)
///   sr4000:usb[:SERIAL]      a live SR4000 on USB; SERIAL the hex number on the camera's back
///                            ("4000002F", "0x4000002f" or "00-00-40-00-00-2F"); none: the first
///   replay:DIR               a session recorded with --record DIR (docs/formats.md), played
///                            back through the same camera interface

#include <CLI/CLI.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "tofarm/tof/mesasr_camera.h"

namespace tofarm::apps {

struct CameraSpec {
  enum class Kind { kSim, kSr4000Ethernet, kSr4000Usb, kReplay };
  Kind kind = Kind::kSim;
  std::string text = "sim";              ///< as given, for messages
  std::string address;                   ///< kSr4000Ethernet
  std::optional<std::uint32_t> serial;   ///< kSr4000Usb; nullopt: the first camera found
  std::string directory;                 ///< kReplay
  bool live() const { return kind == Kind::kSr4000Ethernet || kind == Kind::kSr4000Usb; }
};

/// Parses a --camera value. Throws std::invalid_argument naming the value and what was expected.
CameraSpec ParseCameraSpec(const std::string& text);

/// The live SR4000's settings on the command line, in the camera's units.
struct Sr4000Flags {
  std::string library;  ///< --mesasr-library; empty: the dynamic loader's search
  double integration_time_ms = 3.3;
  double modulation_frequency_mhz = 30;
  int amplitude_threshold_counts = 0;
};

/// The settings as a session's manifest records them (name → value, the unit in the name).
std::map<std::string, double> Sr4000Settings(const Sr4000Flags& flags);
/// The settings a session was recorded with (Sr4000Settings' keys; absent keys keep the
/// defaults); `library` stays the caller's.
Sr4000Flags Sr4000FlagsFromSettings(const std::map<std::string, double>& settings, std::string library);

/// Adds `--camera SPEC` (checked by ParseCameraSpec when parsed) and the SR4000's settings.
void AddCameraOptions(CLI::App* sub, std::string& camera, Sr4000Flags& sr4000);

/// Opens the live SR4000 `spec` names (spec.live()). Throws std::invalid_argument for a bad
/// setting and std::runtime_error when the library or the camera cannot be opened.
std::unique_ptr<tof::MesaSrCamera> OpenSr4000(const CameraSpec& spec, const Sr4000Flags& flags);

}  // namespace tofarm::apps
