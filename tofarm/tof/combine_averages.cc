#include "tofarm/tof/combine_averages.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

namespace tofarm::tof {

Frame CombineAverages(const Frame& a, int frames_a, const Frame& b, int frames_b) {
  if (frames_a < 1 || frames_b < 1) throw std::invalid_argument("CombineAverages: frame counts must be >= 1");
  if (!a.averaged() || !b.averaged()) throw std::invalid_argument("CombineAverages: both frames must be averages");
  if (a.width != b.width || a.height != b.height) {
    throw std::invalid_argument("CombineAverages: a " + std::to_string(a.width) + "x" + std::to_string(a.height) +
                                " frame and a " + std::to_string(b.width) + "x" + std::to_string(b.height) + " one");
  }
  const std::size_t n = static_cast<std::size_t>(a.width) * a.height;
  for (const Frame* f : {&a, &b}) {
    for (const auto* v : {&f->amplitude, &f->offset, &f->distance, &f->x, &f->y, &f->z, &f->distance_std,
                          &f->x_std, &f->y_std, &f->z_std, &f->amplitude_std}) {
      if (v->size() != n) throw std::invalid_argument("CombineAverages: an image of the wrong size");
    }
    if (f->flags.size() != n || f->count.size() != n) {
      throw std::invalid_argument("CombineAverages: flags or counts of the wrong size");
    }
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double wa = frames_a, wb = frames_b;
  Frame out = a;
  out.timestamp_s = (wa * a.timestamp_s + wb * b.timestamp_s) / (wa + wb);
  const bool confidence = a.confidence.size() == n && b.confidence.size() == n;
  if (!confidence) out.confidence.clear();
  // Pools (mean, std) over na and nb samples; a side without samples gives the other's.
  auto pool = [nan](double na, double ma, double sa, double nb, double mb, double sb, float& mean, float& std) {
    if (na <= 0 && nb <= 0) {
      mean = std = nan;
      return;
    }
    if (nb <= 0 || na <= 0) {
      mean = static_cast<float>(na > 0 ? ma : mb);
      std = static_cast<float>(na > 0 ? sa : sb);
      return;
    }
    const double nt = na + nb;
    const double m2a = na > 1 && std::isfinite(sa) ? sa * sa * (na - 1) : 0.0;
    const double m2b = nb > 1 && std::isfinite(sb) ? sb * sb * (nb - 1) : 0.0;
    const double d = mb - ma;
    mean = static_cast<float>(ma + d * nb / nt);
    std = static_cast<float>(std::sqrt((m2a + m2b + d * d * na * nb / nt) / (nt - 1)));
  };
  // Weighted mean of two values of which either may be NaN.
  auto weighted = [nan](double va, double wa_, double vb, double wb_) {
    if (std::isnan(va)) return std::isnan(vb) ? nan : static_cast<float>(vb);
    if (std::isnan(vb)) return static_cast<float>(va);
    return static_cast<float>((wa_ * va + wb_ * vb) / (wa_ + wb_));
  };
  for (std::size_t i = 0; i < n; ++i) {
    const double na = a.count[i], nb = b.count[i];
    pool(wa, a.amplitude[i], a.amplitude_std[i], wb, b.amplitude[i], b.amplitude_std[i], out.amplitude[i],
         out.amplitude_std[i]);
    if (std::isnan(a.amplitude[i]) || std::isnan(b.amplitude[i])) {
      out.amplitude[i] = weighted(a.amplitude[i], wa, b.amplitude[i], wb);
    }
    out.offset[i] = weighted(a.offset[i], wa, b.offset[i], wb);
    if (confidence) out.confidence[i] = weighted(a.confidence[i], wa, b.confidence[i], wb);
    const std::uint8_t sat = (a.flags[i] | b.flags[i]) & kPixelSaturated;
    out.count[i] = static_cast<std::uint16_t>(std::min(na + nb, 65535.0));
    if (na + nb > 0) {
      out.flags[i] = static_cast<std::uint8_t>(kPixelValid | sat);
      pool(na, a.distance[i], a.distance_std[i], nb, b.distance[i], b.distance_std[i], out.distance[i],
           out.distance_std[i]);
      pool(na, a.x[i], a.x_std[i], nb, b.x[i], b.x_std[i], out.x[i], out.x_std[i]);
      pool(na, a.y[i], a.y_std[i], nb, b.y[i], b.y_std[i], out.y[i], out.y_std[i]);
      pool(na, a.z[i], a.z_std[i], nb, b.z[i], b.z_std[i], out.z[i], out.z_std[i]);
    } else {
      out.flags[i] = static_cast<std::uint8_t>((a.flags[i] & b.flags[i] & ~kPixelValid) | sat);
      out.distance[i] = out.x[i] = out.y[i] = out.z[i] = nan;
      out.distance_std[i] = out.x_std[i] = out.y_std[i] = out.z_std[i] = nan;
    }
  }
  return out;
}

}  // namespace tofarm::tof
