#include "tofarm/targets/exposure.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace tofarm::targets {
namespace {

constexpr double kEps = 1e-9;

struct DiscPixels {
  int discs = 0;
  int saturated = 0;
  double peak_tap = 0;  // max over unsaturated disc pixels of B + A (A alone when B is unknown)
  bool named = false;   // the finder named the targets
  int frame_saturated = 0;  // saturated pixels anywhere in the frame
};

// The discs of the last Find: the named targets when it named them, else every target kept
// (a long integration time can hide which is which; any of them saturated is too long).
DiscPixels MeasureDiscs(const tof::Frame& frame, const FoundTargets& found, const Segmentation& segmentation) {
  DiscPixels d;
  const bool named = found.identification.identified();
  d.named = named;
  for (const std::uint8_t f : frame.flags) d.frame_saturated += (f & tof::kPixelSaturated) != 0;
  for (std::size_t k = 0; k < found.targets.size(); ++k) {
    if (named && !found.targets[k].name) continue;
    const Component& c = segmentation.components[k];
    ++d.discs;
    for (int j = 0; j < c.area; ++j) {
      const auto i = static_cast<std::size_t>(segmentation.pixels[static_cast<std::size_t>(c.first_pixel + j)]);
      if (frame.flags[i] & tof::kPixelSaturated) {
        ++d.saturated;
        continue;
      }
      const double b = std::isfinite(frame.offset[i]) ? frame.offset[i] : 0.0;
      d.peak_tap = std::max(d.peak_tap, b + static_cast<double>(frame.amplitude[i]));
    }
  }
  return d;
}

// "1.2 ms": the integration times are whole 0.1 ms steps.
std::string Ms(double t) {
  const long tenths = std::lround(t * 10);
  return std::to_string(tenths / 10) + "." + std::to_string(tenths % 10) + " ms";
}

}  // namespace

void ExposureConfig::Validate() const {
  if (!(headroom > 0 && headroom <= 1)) {
    throw std::invalid_argument("exposure: headroom " + std::to_string(headroom) + " must be in (0, 1]");
  }
  if (!(min_ms > 0 && max_ms >= min_ms)) {
    throw std::invalid_argument("exposure: the range " + std::to_string(min_ms) + "-" + std::to_string(max_ms) +
                                " ms must satisfy 0 < min_ms <= max_ms");
  }
  if (max_frames < 2 || max_frames > 100) {
    throw std::invalid_argument("exposure: max_frames " + std::to_string(max_frames) + " must be in [2, 100]");
  }
}

ExposureResult ChooseIntegrationTime(tof::Camera& camera, TargetFinder& finder, const ExposureConfig& config) {
  config.Validate();
  ExposureResult r;
  const std::optional<double> current = camera.integration_time_ms();
  if (!current) {
    r.integration_time_ms = std::numeric_limits<double>::quiet_NaN();
    r.peak_fraction = std::numeric_limits<double>::quiet_NaN();
    r.log = "the camera has no integration-time setting";
    return r;
  }
  r.adjusted = true;
  const double saturation = camera.model().config().saturation_level_counts;
  const double step = tof::kSr4000IntegrationTimeStepMs;
  auto set = [&](double t) { return camera.SetIntegrationTime(t); };
  // The SR4000's step at or below t (the camera itself rounds to the nearest).
  auto floor_step = [&](double t) {
    return config.min_ms + step * std::floor((t - config.min_ms) / step + 1e-6);
  };
  double t = *current;
  if (t < config.min_ms - kEps || t > config.max_ms + kEps) t = set(std::clamp(t, config.min_ms, config.max_ms));
  double good = std::numeric_limits<double>::quiet_NaN();  // longest time seen without saturation
  double good_peak = 0;
  auto add_log = [&](const std::string& s) { r.log += (r.log.empty() ? "" : "; ") + s; };
  r.peak_fraction = std::numeric_limits<double>::quiet_NaN();
  while (r.frames < config.max_frames) {
    const tof::Frame frame = camera.Capture();
    ++r.frames;
    const FoundTargets& found = finder.Find(frame);
    const DiscPixels d = MeasureDiscs(frame, found, finder.segmentation());
    if (d.discs == 0) {
      add_log(Ms(t) + ": no disc");
      if (t > config.min_ms + kEps) {
        t = set(config.min_ms);
        continue;
      }
      r.problem = "no disc seen at " + Ms(t);
      break;
    }
    // Not named while pixels saturate: the discs may be among them. A saturated disc caps the
    // frame's unsaturated peak, so the threshold loses its contrast and the disc can merge into
    // the background, leaving only dimmer blobs (a near table) as the "discs" (issue #18: from
    // 2 ms on a dark table, the blobs asked for 8 ms and kept it). Treated as saturated discs,
    // unless already at the shortest time, where the components are all there is to judge by.
    const bool unnamed_saturated = !d.named && d.frame_saturated > 0 && t > config.min_ms + kEps;
    if (d.saturated > 0 || unnamed_saturated) {
      add_log(Ms(t) + ": " +
              (d.saturated > 0 ? std::to_string(d.saturated) + " disc pixels saturated"
                               : std::to_string(d.frame_saturated) + " pixels saturated, targets not named"));
      if (std::isfinite(good)) {  // the prediction overshot: back to the last good time
        t = set(good);
        r.peak_fraction = good_peak;
        break;
      }
      if (t <= config.min_ms + kEps) {
        r.problem = "discs saturate even at " + Ms(t);
        r.peak_fraction = 1;
        break;
      }
      t = set(config.min_ms);  // by how much too long is unknown: measure at the shortest
      continue;
    }
    const double fraction = d.peak_tap / saturation;
    char buf[64];
    std::snprintf(buf, sizeof buf, ": peak %.0f %% of saturation", 100 * fraction);
    add_log(Ms(t) + buf);
    good = t;
    good_peak = fraction;
    r.peak_fraction = fraction;
    const double wanted = std::min(config.max_ms, t * config.headroom / std::max(fraction, 1e-12));
    const double next = std::max(config.min_ms, floor_step(wanted));
    if (next <= t + kEps) {
      if (next < t - kEps) {
        t = set(next);
        r.peak_fraction = fraction * t / good;
        add_log("lowered to " + Ms(t));
      }
      break;
    }
    t = set(next);  // longer: verified by the next frame
  }
  r.integration_time_ms = t;
  return r;
}

}  // namespace tofarm::targets
