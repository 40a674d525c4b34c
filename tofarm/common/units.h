#pragma once
/// Unit conversions. Inside the library lengths are metres and angles radians
/// unless a name carries a unit suffix (`_mm`, `_deg`, `_us`, `_hz`).

#include <numbers>

namespace tofarm::common {

/// Speed of light in vacuum, m/s.
inline constexpr double kSpeedOfLight = 299792458.0;
inline constexpr double kPi = std::numbers::pi;

constexpr double DegToRad(double angle_deg) { return angle_deg * kPi / 180.0; }
constexpr double RadToDeg(double angle) { return angle * 180.0 / kPi; }
constexpr double MmToM(double length_mm) { return length_mm * 1e-3; }
constexpr double MToMm(double length) { return length * 1e3; }

}  // namespace tofarm::common
