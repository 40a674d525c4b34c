#include "tofarm/tof/amcw.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "tofarm/common/units.h"

namespace tofarm::tof {

Demodulated DemodulatePixel(double c0, double c1, double c2, double c3,
                            double modulation_frequency_hz) {
  const double s = c0 - c2;  // 2A·cos φ·... see docs/tof_model.md
  const double c = c1 - c3;
  Demodulated d;
  d.amplitude = 0.5 * std::sqrt(s * s + c * c);
  d.offset = 0.25 * (c0 + c1 + c2 + c3);
  double phi = std::atan2(s, c);
  if (phi < 0) phi += 2 * common::kPi;
  if (phi >= 2 * common::kPi) phi = 0;
  d.phase = phi;
  d.distance = phi * common::kSpeedOfLight / (4 * common::kPi * modulation_frequency_hz);
  return d;
}

Frame Demodulate(const RawCaptures& captures, const CameraModel& camera) {
  Frame out;
  Demodulate(captures, camera, out);
  return out;
}

void Demodulate(const RawCaptures& captures, const CameraModel& camera, Frame& out) {
  if (captures.width != camera.width() || captures.height != camera.height()) {
    throw std::invalid_argument("captures are " + std::to_string(captures.width) + "x" +
                                std::to_string(captures.height) + " but camera '" +
                                camera.config().name + "' is " + std::to_string(camera.width()) +
                                "x" + std::to_string(camera.height()));
  }
  if (out.width != captures.width || out.height != captures.height || !out.count.empty()) {
    out.Resize(captures.width, captures.height);
  }
  const auto& cfg = camera.config();
  const double sat = cfg.saturation_level_counts;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const int n = captures.pixel_count();
  for (int i = 0; i < n; ++i) {
    const double c0 = captures.c[0][i], c1 = captures.c[1][i], c2 = captures.c[2][i],
                 c3 = captures.c[3][i];
    const Demodulated d = DemodulatePixel(c0, c1, c2, c3, cfg.modulation_frequency_hz);
    std::uint8_t flags = 0;
    if (c0 >= sat || c1 >= sat || c2 >= sat || c3 >= sat) flags |= kPixelSaturated;
    if (d.amplitude < cfg.min_amplitude_counts) flags |= kPixelLowAmplitude;
    out.amplitude[i] = static_cast<float>(d.amplitude);
    out.offset[i] = static_cast<float>(d.offset);
    if (flags == 0) {
      flags = kPixelValid;
      const auto& r = camera.ray(i);
      out.distance[i] = static_cast<float>(d.distance);
      out.x[i] = static_cast<float>(r.x() * d.distance);
      out.y[i] = static_cast<float>(r.y() * d.distance);
      out.z[i] = static_cast<float>(r.z() * d.distance);
    } else {
      out.distance[i] = out.x[i] = out.y[i] = out.z[i] = nan;
    }
    out.flags[i] = flags;
  }
}

}  // namespace tofarm::tof
