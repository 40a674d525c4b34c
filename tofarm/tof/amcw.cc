#include "tofarm/tof/amcw.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "tofarm/common/fast_math.h"
#include "tofarm/common/target_clones.h"
#include "tofarm/common/units.h"

namespace tofarm::tof {
namespace {

constexpr double kPi = common::kPi;
constexpr double kTwoPi = 2 * common::kPi;
constexpr double kHalfPi = common::kPi / 2;
/// Branch-free φ = atan2(s, c) in [0, 2π); every choice is a select so loops vectorise. In
/// double (FastPhase) or in single precision (the frame path, whose output, the distance, is
/// float: φ within a few float ulps of the exact phase).
template <class T>
inline T PhaseKernel(T s, T c) {
  const T ax = std::fabs(c);
  const T ay = std::fabs(s);
  const T mx = ax > ay ? ax : ay;
  const T mn = ax > ay ? ay : ax;
  // s = c = 0: mn = mx = 0, t = 0, φ = 0. r = atan(mn/mx) ∈ [0, π/4].
  T r;
  if constexpr (std::is_same_v<T, float>) {
    r = common::AtanOfRatioFloat(mn, mx > 0 ? mx : T(1));
  } else {
    r = common::AtanOfRatio(mn, mx > 0 ? mx : T(1));
  }
  r = ay > ax ? static_cast<T>(kHalfPi) - r : r;  // first quadrant, [0, π/2]
  r = c < 0 ? static_cast<T>(kPi) - r : r;        // upper half plane, [0, π]
  r = s < 0 ? static_cast<T>(kTwoPi) - r : r;     // whole circle, (0, 2π]
  return r >= static_cast<T>(kTwoPi) ? T(0) : r;
}

void CheckSize(const RawCaptures& captures, const CameraModel& camera) {
  if (captures.width != camera.width() || captures.height != camera.height()) {
    throw std::invalid_argument("captures are " + std::to_string(captures.width) + "x" +
                                std::to_string(captures.height) + " but camera '" +
                                camera.config().name + "' is " + std::to_string(camera.width()) +
                                "x" + std::to_string(camera.height()));
  }
  for (const auto& img : captures.c) {
    if (img.size() != static_cast<std::size_t>(captures.pixel_count())) {
      throw std::invalid_argument("captures: an image holds " + std::to_string(img.size()) +
                                  " values, expected " + std::to_string(captures.pixel_count()));
    }
  }
}

void PrepareOutput(const RawCaptures& captures, Frame& out) {
  if (out.width != captures.width || out.height != captures.height || out.averaged() ||
      out.amplitude.size() != static_cast<std::size_t>(captures.pixel_count()) ||
      out.flags.size() != static_cast<std::size_t>(captures.pixel_count())) {
    out.Resize(captures.width, captures.height);
  }
  out.confidence.clear();
}

/// The smallest integer count that is saturated (65536 when no uint16 capture can be).
std::int32_t SaturationThreshold(double saturation_level_counts) {
  if (!(saturation_level_counts > 0)) return 0;
  if (saturation_level_counts > 65535) return 65536;
  return static_cast<std::int32_t>(std::ceil(saturation_level_counts));
}

/// Pixels per block: the block buffers below stay in L1 between the three passes.
constexpr int kBlock = 512;

/// One block of the frame loop, in three passes so that each pass has few element types
/// (a loop mixing uint8, uint16, float and double vectorises badly): integer differences
/// and saturation; the phase and everything that depends on it; flags.
/// Every pointer is a separate array (restrict: no aliasing).
template <bool kCartesian>
[[gnu::always_inline]] inline void FrameBlockImpl(const std::uint16_t* __restrict c0p, const std::uint16_t* __restrict c1p,
                const std::uint16_t* __restrict c2p, const std::uint16_t* __restrict c3p,
                const float* __restrict rx, const float* __restrict ry, const float* __restrict rz,
                float* __restrict amplitude, float* __restrict offset, float* __restrict distance,
                float* __restrict x, float* __restrict y, float* __restrict z,
                std::uint8_t* __restrict flags, int n, std::int32_t sat, double min_amp, double k) {
  alignas(64) std::int32_t sbuf[kBlock], cbuf[kBlock], fbuf[kBlock];
  for (int i = 0; i < n; ++i) {
    const std::int32_t i0 = c0p[i], i1 = c1p[i], i2 = c2p[i], i3 = c3p[i];
    sbuf[i] = i0 - i2;  // 2A·sin φ
    cbuf[i] = i1 - i3;  // 2A·cos φ
    // The sum of four captures is below 2^18, so B is exact in float.
    offset[i] = 0.25f * static_cast<float>((i0 + i1) + (i2 + i3));  // Eq. 2
    const std::int32_t m01 = i0 > i1 ? i0 : i1;
    const std::int32_t m23 = i2 > i3 ? i2 : i3;
    fbuf[i] = (m01 > m23 ? m01 : m23) >= sat ? kPixelSaturated : 0;
  }
  // (2A)² = s² + c² is an integer below 2^34, exact in double: the low-amplitude test
  // A < min_amp is done on it, and the square root in float (the output's precision). The
  // phase is computed in single precision (s and c are exact in float), as is the distance
  // it gives; the distance is kept below the unambiguous range (largest float below it).
  const double min_q = 4 * min_amp * min_amp;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float kf = static_cast<float>(k);
  const float d_max = std::nextafter(static_cast<float>(k * kTwoPi), 0.0f);
  for (int i = 0; i < n; ++i) {
    const double s = sbuf[i];
    const double c = cbuf[i];
    const double q = s * s + c * c;
    amplitude[i] = 0.5f * std::sqrt(static_cast<float>(q));  // Eq. 1
    float df = PhaseKernel(static_cast<float>(sbuf[i]), static_cast<float>(cbuf[i])) * kf;
    df = df < d_max ? df : d_max;  // Eq. 3, 4
    const std::int32_t f = fbuf[i] | (q < min_q ? kPixelLowAmplitude : 0);
    const bool valid = f == 0;
    distance[i] = valid ? df : nan;
    if constexpr (kCartesian) {
      x[i] = valid ? rx[i] * df : nan;
      y[i] = valid ? ry[i] * df : nan;
      z[i] = valid ? rz[i] * df : nan;
    }
    fbuf[i] = valid ? kPixelValid : f;
  }
  for (int i = 0; i < n; ++i) flags[i] = static_cast<std::uint8_t>(fbuf[i]);
}

// The frame loop with and without x, y, z, each compiled for several instruction sets.
TOFARM_TARGET_CLONES
void FrameBlock(const std::uint16_t* __restrict c0p, const std::uint16_t* __restrict c1p,
                const std::uint16_t* __restrict c2p, const std::uint16_t* __restrict c3p,
                const float* __restrict rx, const float* __restrict ry, const float* __restrict rz,
                float* __restrict amplitude, float* __restrict offset, float* __restrict distance,
                float* __restrict x, float* __restrict y, float* __restrict z,
                std::uint8_t* __restrict flags, int n, std::int32_t sat, double min_amp, double k) {
  FrameBlockImpl<true>(c0p, c1p, c2p, c3p, rx, ry, rz, amplitude, offset, distance, x, y, z, flags,
                       n, sat, min_amp, k);
}

TOFARM_TARGET_CLONES
void FrameBlockRange(const std::uint16_t* __restrict c0p, const std::uint16_t* __restrict c1p,
                     const std::uint16_t* __restrict c2p, const std::uint16_t* __restrict c3p,
                     float* __restrict amplitude, float* __restrict offset,
                     float* __restrict distance, std::uint8_t* __restrict flags, int n,
                     std::int32_t sat, double min_amp, double k) {
  FrameBlockImpl<false>(c0p, c1p, c2p, c3p, nullptr, nullptr, nullptr, amplitude, offset, distance,
                        nullptr, nullptr, nullptr, flags, n, sat, min_amp, k);
}

}  // namespace

Demodulated DemodulatePixel(double c0, double c1, double c2, double c3,
                            double modulation_frequency_hz) {
  const double s = c0 - c2;  // 2A·sin φ for C_k = B + A·sin(φ + k·π/2)
  const double c = c1 - c3;  // 2A·cos φ
  Demodulated d;
  d.amplitude = 0.5 * std::sqrt(s * s + c * c);
  d.offset = 0.25 * (c0 + c1 + c2 + c3);
  double phi = std::atan2(s, c);
  if (phi < 0) phi += kTwoPi;
  if (phi >= kTwoPi) phi = 0;
  d.phase = phi;
  d.distance = phi * common::kSpeedOfLight / (4 * kPi * modulation_frequency_hz);
  return d;
}

double FastPhase(double s, double c) { return PhaseKernel(s, c); }

Frame Demodulate(const RawCaptures& captures, const CameraModel& camera) {
  Frame out;
  Demodulate(captures, camera, out);
  return out;
}

void Demodulate(const RawCaptures& captures, const CameraModel& camera, Frame& out) {
  Demodulate(captures, camera, out, DemodulateOutput::kAll);
}

void Demodulate(const RawCaptures& captures, const CameraModel& camera, Frame& out,
                DemodulateOutput what) {
  CheckSize(captures, camera);
  PrepareOutput(captures, out);
  const auto& cfg = camera.config();
  const std::int32_t sat = SaturationThreshold(cfg.saturation_level_counts);
  const double k = common::kSpeedOfLight / (4 * kPi * cfg.modulation_frequency_hz);
  const int n = captures.pixel_count();
  for (int b = 0; b < n; b += kBlock) {
    const int m = std::min(kBlock, n - b);
    if (what == DemodulateOutput::kAll) {
      FrameBlock(captures.c[0].data() + b, captures.c[1].data() + b, captures.c[2].data() + b,
                 captures.c[3].data() + b, camera.ray_x().data() + b, camera.ray_y().data() + b,
                 camera.ray_z().data() + b, out.amplitude.data() + b, out.offset.data() + b,
                 out.distance.data() + b, out.x.data() + b, out.y.data() + b, out.z.data() + b,
                 out.flags.data() + b, m, sat, cfg.min_amplitude_counts, k);
    } else {
      FrameBlockRange(captures.c[0].data() + b, captures.c[1].data() + b,
                      captures.c[2].data() + b, captures.c[3].data() + b,
                      out.amplitude.data() + b, out.offset.data() + b, out.distance.data() + b,
                      out.flags.data() + b, m, sat, cfg.min_amplitude_counts, k);
    }
  }
}

void DemodulateExact(const RawCaptures& captures, const CameraModel& camera, Frame& out) {
  CheckSize(captures, camera);
  PrepareOutput(captures, out);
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
