#pragma once
/// The Lynxmotion SSC-32 / SSC-32U serial protocol (User Guide, pp. 24–38; facts in
/// ../shared/research/hardware_anchors.md): ASCII commands ended by CR (13), spaces, tabs
/// and LF ignored, case-insensitive.
///   group move  "#<ch>P<pw>[S<speed>] ... [T<time_ms>]\r"   pw in µs, S in µs/s, T in ms
///   query move  "Q\r"      → '.' when the last move is complete, '+' while it runs
///   query pulse "QP<ch>\r" → one binary byte, pw / 10
///   version     "VER\r"    → an opaque string ended by CR (undocumented in the guide)

#include <optional>
#include <string>
#include <vector>

#include "tofarm/control/servo_controller.h"

namespace tofarm::control::ssc32 {

inline constexpr int kMaxChannel = 31;
inline constexpr int kMinPulseUs = 500;
inline constexpr int kMaxPulseUs = 2500;
inline constexpr int kMaxMoveTimeMs = 65535;

/// "#0P1500#1P1620T1000\r". Pulses are rounded to whole µs. `move_time_ms` nullopt omits T
/// (the servos move at full speed). Throws std::invalid_argument naming the channel for a
/// channel outside 0–31, a pulse outside 500–2500 µs or a time outside 0–65535 ms.
std::string FormatGroupMove(const std::vector<ChannelPulse>& pulses,
                            std::optional<int> move_time_ms);
inline std::string FormatQueryMovement() { return "Q\r"; }
/// "QP<ch>\r"; throws std::invalid_argument for a channel outside 0–31.
std::string FormatQueryPulse(int channel);
inline std::string FormatVersion() { return "VER\r"; }
/// "STOP <ch>\r": the servo stops where it is (User Guide p. 38). Throws std::invalid_argument
/// for a channel outside 0–31.
std::string FormatStop(int channel);

/// Decodes the reply byte of QP: pulse width in µs (byte × 10).
inline int DecodeQueryPulse(unsigned char reply) { return 10 * static_cast<int>(reply); }

}  // namespace tofarm::control::ssc32
