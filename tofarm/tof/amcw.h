#pragma once
/// AMCW demodulation: the paper's Eq. 1–4, from four phase-stepped captures to
/// amplitude, offset, phase and radial distance, and on to calibrated x, y, z.
///
/// Capture convention (docs/tof_model.md): C_k = B + A·sin(φ + k·π/2), k = 0..3, so
///   A = ½·√((C0 − C2)² + (C1 − C3)²)            (Eq. 1)
///   B = (C0 + C1 + C2 + C3) / 4                  (Eq. 2)
///   φ = atan2(C0 − C2, C1 − C3) ∈ [0, 2π)        (Eq. 3)
///   d = φ·c / (4π·f_mod)                         (Eq. 4)

#include "tofarm/tof/camera_model.h"
#include "tofarm/tof/frame.h"

namespace tofarm::tof {

/// One pixel's demodulated values.
struct Demodulated {
  double amplitude;  ///< A, counts
  double offset;     ///< B, counts
  double phase;      ///< φ, rad, in [0, 2π)
  double distance;   ///< d, m, in [0, c / (2 f_mod))
};

/// Demodulates one pixel exactly (double precision, std::atan2).
Demodulated DemodulatePixel(double c0, double c1, double c2, double c3,
                            double modulation_frequency_hz);

/// φ = atan2(s, c) mapped to [0, 2π) (Eq. 3 with s = C0 − C2, c = C1 − C3), computed
/// branch-free: octant reduction to |t| ≤ tan(π/8) and a degree-19 odd minimax polynomial.
/// Largest error against a 113-bit atan2, measured over 2·10⁷ random angles and all integer
/// (s, c) with |s|, |c| ≤ 2000: 1.01e-15 rad (docs/tof_model.md). s = c = 0 gives 0. The
/// frame path (Demodulate) uses the same reduction in single precision, since its output,
/// the distance, is float.
double FastPhase(double s, double c);

/// Demodulates a whole frame and converts each valid pixel's radial distance to x, y, z
/// along the camera model's rays. Flags: saturated when any capture is at or above the
/// camera's saturation level, low amplitude when A is below its threshold; such pixels
/// are invalid (NaN distance and x, y, z) and keep A and B. Throws std::invalid_argument
/// when the captures' size differs from the camera model's.
Frame Demodulate(const RawCaptures& captures, const CameraModel& camera);

/// The same into an existing frame, reusing its buffers (no allocation after the first call).
/// Vectorised (the phase in single precision, float rays from CameraModel::ray_x() …): the
/// distance within 2 float ulps of DemodulateExact's (or 5 nm near 0), x, y, z within 4;
/// docs/tof_model.md gives the measured speed.
void Demodulate(const RawCaptures& captures, const CameraModel& camera, Frame& out);

/// What Demodulate writes: everything, or everything but x, y, z (left as they were), for
/// callers that need only the range, e.g. an average whose x, y, z follow from the mean range
/// along each pixel's ray.
enum class DemodulateOutput { kAll, kNoCartesian };
void Demodulate(const RawCaptures& captures, const CameraModel& camera, Frame& out,
                DemodulateOutput what);

/// The reference frame path: DemodulatePixel (std::atan2) on every pixel and the double
/// rays of CameraModel::rays(), with the same flags and NaN rules as Demodulate. Slower;
/// used by tests and the benchmark to check and measure the fast path.
void DemodulateExact(const RawCaptures& captures, const CameraModel& camera, Frame& out);

}  // namespace tofarm::tof
