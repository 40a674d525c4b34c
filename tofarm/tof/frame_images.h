#pragma once
/// Images of a processed frame for people to look at (docs/formats.md):
/// amplitude as a 16-bit greyscale PNG and range as an 8-bit RGB PNG in a perceptual colour
/// map (colour_map.h).

#include <optional>
#include <string>

#include "tofarm/tof/frame.h"

namespace tofarm::tof {

/// The amplitude image as a 16-bit greyscale PNG: value = round(65535 · A / A_max), with A_max
/// the largest finite amplitude of the frame (all zero when A_max <= 0); NaN or negative
/// amplitudes give 0. A_max is stored in the tEXt chunk "tofarm:amplitude_max", so
/// A = value · A_max / 65535. Throws std::invalid_argument for an inconsistent frame.
std::string EncodeAmplitudePng(const Frame& frame);

/// The range scale of a range image, metres.
struct RangeScale {
  double min_m = 0;
  double max_m = 0;
};

/// The scale EncodeRangePng uses by default: the smallest and largest finite distance of the
/// valid pixels (nullopt when there is none).
std::optional<RangeScale> AutoRangeScale(const Frame& frame);

/// The radial distance as an 8-bit RGB PNG: RangeColour((d − min_m) / (max_m − min_m)) for
/// valid pixels (clamped to the map's ends), magenta (kNanColour) for invalid ones. `scale`
/// defaults to AutoRangeScale (all magenta when no pixel is valid); a scale with max_m <=
/// min_m maps everything to the map's low end. The scale is stored in tEXt chunks
/// "tofarm:range_min_m" and "tofarm:range_max_m".
std::string EncodeRangePng(const Frame& frame, std::optional<RangeScale> scale = std::nullopt);

}  // namespace tofarm::tof
