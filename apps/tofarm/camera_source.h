#pragma once
/// The camera a capturing command uses, chosen by `--camera`:
///   sim                      the simulated SR4000 of the scene (the default)
///   sr4000:eth:ADDRESS       a live SR4000 on Ethernet, ADDRESS a dotted IPv4 address
///                            (libmesasr's SR_OpenETH converts it with inet_addr)
///   sr4000:usb[:SERIAL]      a live SR4000 on USB; SERIAL the hex number on the camera's back
///                            ("4000002F", "0x4000002f" or "00-00-40-00-00-2F"); none: the first
///   replay:DIR               a recorded session
/// Only `sim` can be opened in this build: the live SR4000 (libmesasr through dlopen) and
/// replay are parsed and checked, then refused with a message saying so.

#include <CLI/CLI.hpp>

#include <cstdint>
#include <optional>
#include <string>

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

/// Throws std::runtime_error unless the camera can be opened in this build (only `sim`),
/// saying what is missing.
void RequireAvailable(const CameraSpec& spec, const std::string& command);

/// Adds `--camera SPEC` (checked by ParseCameraSpec when parsed).
void AddCameraOption(CLI::App* sub, std::string& camera);

}  // namespace tofarm::apps
