#pragma once
/// A perceptually uniform colour map for range images, derived in the Oklab colour space:
/// lightness rises linearly from dark blue through teal and green to light yellow, the hue
/// turns from 265° to 100°, chroma is kept inside the sRGB gamut, and the curve is
/// re-parametrised by its Oklab arc length so equal steps of the input give equal
/// perceived colour differences (docs/formats.md). Not-a-number gets magenta, which the map
/// never comes near.

#include <array>
#include <cstdint>

namespace tofarm::tof {

using Rgb8 = std::array<std::uint8_t, 3>;

/// The colour of invalid (NaN) pixels: magenta.
inline constexpr Rgb8 kNanColour = {255, 0, 255};

/// The map's colour at t ∈ [0, 1] (clamped); NaN gives kNanColour. 256 entries, t rounded to
/// the nearest.
Rgb8 RangeColour(double t);

/// The map's Oklab coordinates (L, a, b) at entry k ∈ [0, 255], for tests and docs.
std::array<double, 3> RangeColourOklab(int k);

}  // namespace tofarm::tof
