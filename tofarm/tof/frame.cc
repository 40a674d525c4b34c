#include "tofarm/tof/frame.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace tofarm::tof {

void RawCaptures::Resize(int w, int h) {
  width = w;
  height = h;
  for (auto& img : c) img.assign(static_cast<std::size_t>(w) * h, 0);
}

void Frame::Resize(int w, int h) {
  width = w;
  height = h;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  amplitude.assign(n, 0.0f);
  offset.assign(n, 0.0f);
  distance.assign(n, nan);
  x.assign(n, nan);
  y.assign(n, nan);
  z.assign(n, nan);
  flags.assign(n, 0);
  confidence.clear();
  count.clear();
  distance_std.clear();
  x_std.clear();
  y_std.clear();
  z_std.clear();
  amplitude_std.clear();
}

Frame AverageFrames(const std::vector<Frame>& frames) {
  if (frames.empty()) throw std::invalid_argument("AverageFrames: no frames to average");
  const int w = frames[0].width, h = frames[0].height;
  for (std::size_t f = 1; f < frames.size(); ++f) {
    if (frames[f].width != w || frames[f].height != h) {
      throw std::invalid_argument("AverageFrames: frame " + std::to_string(f) + " is " +
                                  std::to_string(frames[f].width) + "x" +
                                  std::to_string(frames[f].height) + ", expected " +
                                  std::to_string(w) + "x" + std::to_string(h));
    }
  }
  const std::size_t n = static_cast<std::size_t>(w) * h;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const Frame& fr = frames[f];
    for (const auto* v : {&fr.amplitude, &fr.offset, &fr.distance, &fr.x, &fr.y, &fr.z}) {
      if (v->size() != n) {
        throw std::invalid_argument("AverageFrames: frame " + std::to_string(f) +
                                    " has an image of " + std::to_string(v->size()) +
                                    " pixels, expected " + std::to_string(n));
      }
    }
    if (fr.flags.size() != n) {
      throw std::invalid_argument("AverageFrames: frame " + std::to_string(f) +
                                  " has the wrong number of flags");
    }
  }
  Frame out;
  out.Resize(w, h);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  out.count.assign(n, 0);
  out.distance_std.assign(n, nan);
  out.x_std.assign(n, nan);
  out.y_std.assign(n, nan);
  out.z_std.assign(n, nan);
  out.amplitude_std.assign(n, nan);
  double t = 0;
  for (const auto& f : frames) t += f.timestamp_s;
  out.timestamp_s = t / static_cast<double>(frames.size());

  // Welford's running mean and variance, in double, per quantity.
  struct Acc {
    double mean = 0, m2 = 0;
    int n = 0;
    void Add(double v) {
      ++n;
      const double d = v - mean;
      mean += d / n;
      m2 += d * (v - mean);
    }
    float Mean() const { return n > 0 ? static_cast<float>(mean) : std::numeric_limits<float>::quiet_NaN(); }
    float Std() const {
      return n > 1 ? static_cast<float>(std::sqrt(m2 / (n - 1))) : std::numeric_limits<float>::quiet_NaN();
    }
  };
  bool all_confidence = true;
  for (const auto& f : frames) all_confidence = all_confidence && f.confidence.size() == n;
  if (all_confidence) out.confidence.assign(n, nan);
  for (std::size_t i = 0; i < n; ++i) {
    Acc amp, off, dist, px, py, pz, conf;
    std::uint8_t sat = 0;
    bool any_offset_nan = false;
    for (const auto& f : frames) {
      if (!std::isnan(f.amplitude[i])) amp.Add(f.amplitude[i]);
      if (all_confidence && !std::isnan(f.confidence[i])) conf.Add(f.confidence[i]);
      if (std::isnan(f.offset[i])) any_offset_nan = true; else off.Add(f.offset[i]);
      sat |= f.flags[i] & kPixelSaturated;
      if ((f.flags[i] & kPixelValid) && std::isfinite(f.distance[i]) && std::isfinite(f.x[i]) &&
          std::isfinite(f.y[i]) && std::isfinite(f.z[i])) {
        dist.Add(f.distance[i]);
        px.Add(f.x[i]);
        py.Add(f.y[i]);
        pz.Add(f.z[i]);
      }
    }
    if (all_confidence) out.confidence[i] = conf.Mean();
    out.amplitude[i] = amp.Mean();
    out.amplitude_std[i] = amp.Std();
    out.offset[i] = any_offset_nan && off.n == 0 ? nan : off.Mean();
    out.count[i] = static_cast<std::uint16_t>(std::min(dist.n, 65535));
    if (dist.n > 0) {
      out.flags[i] = static_cast<std::uint8_t>(kPixelValid | sat);
      out.distance[i] = dist.Mean();
      out.x[i] = px.Mean();
      out.y[i] = py.Mean();
      out.z[i] = pz.Mean();
      out.distance_std[i] = dist.Std();
      out.x_std[i] = px.Std();
      out.y_std[i] = py.Std();
      out.z_std[i] = pz.Std();
    } else {
      // No valid sample: keep the flags every sample agreed on (saturated, low amplitude).
      std::uint8_t all = 0xFF;
      for (const auto& f : frames) all &= f.flags[i];
      out.flags[i] = static_cast<std::uint8_t>((all & ~kPixelValid) | sat);
    }
  }
  return out;
}

}  // namespace tofarm::tof
