#pragma once
/// Branch-free atan2 and sincos for the inner loops (demodulation, inverse kinematics), within
/// about 1e-15 rad of the correctly rounded functions and several times cheaper. Every choice
/// is a select or arithmetic on a 0/1 value, so they vectorise in loops and random inputs
/// cost no mispredicted branches. Derivations and measured errors: docs/tof_model.md.

#include <cmath>
#include <limits>

namespace tofarm::common {

namespace fast_math_detail {

/// tan(π/8) = √2 − 1.
constexpr double kTanPi8 = 0.41421356237309504880;
constexpr double kQuarterPi = 0.78539816339744830962;
constexpr double kHalfPi = 1.57079632679489661923;
constexpr double kPi = 3.14159265358979323846;

/// atan(t) ≈ t·P(t²) on |t| ≤ tan(π/8): minimax coefficients of absolute error, fitted by
/// iteratively reweighted least squares in 113-bit arithmetic (docs/tof_model.md).
/// The fit's own error is 1.8e-16 rad; evaluated in double it is 2.3e-16 rad.
constexpr double kAtanCoeffs[10] = {
    9.99999999999990896e-01,  -3.33333333329384751e-01, 1.99999999495292458e-01,
    -1.42857113221043747e-01, 1.11110151529130272e-01,  -9.08903164099799238e-02,
    7.66908002339999895e-02,  -6.48230060728992585e-02, 4.95589975799980154e-02,
    -2.44731757944207547e-02,
};

/// π/2 as the sum of three doubles (Cody & Waite): the first two have 33 significant bits,
/// so k·kHalfPi1 and k·kHalfPi2 are exact for |k| < 2^20.
constexpr double kHalfPi1 = 1.5707963267341256;
constexpr double kHalfPi2 = 6.077100506303966e-11;
constexpr double kHalfPi3 = 2.0222662487959506e-21;
constexpr double kTwoOverPi = 0.6366197723675814;
/// Adding and subtracting 1.5·2^52 rounds a double of magnitude below 2^51 to an integer.
constexpr double kRoundMagic = 6755399441055744.0;
/// FastSinCos reduces arguments up to this magnitude itself (|k| < 2^17); beyond it, std.
constexpr double kSinCosLimit = 1e5;

/// The polynomial of AtanOfRatio by Estrin's scheme: a dependent chain of about 9 operations
/// instead of Horner's 20, for callers whose latency matters more than their throughput.
/// T is double or a GCC vector of doubles (the same operations lane by lane).
template <class T>
inline T AtanPolyEstrin(T u) {
  const T u2 = u * u;
  const T u4 = u2 * u2;
  const T u8 = u4 * u4;
  const T q0 = kAtanCoeffs[1] * u + kAtanCoeffs[0];
  const T q1 = kAtanCoeffs[3] * u + kAtanCoeffs[2];
  const T q2 = kAtanCoeffs[5] * u + kAtanCoeffs[4];
  const T q3 = kAtanCoeffs[7] * u + kAtanCoeffs[6];
  const T q4 = kAtanCoeffs[9] * u + kAtanCoeffs[8];
  return (q4 * u8 + (q3 * u2 + q2) * u4) + (q1 * u2 + q0);
}

/// atan(t) ≈ t·P(t²) on |t| ≤ tan(π/8) for single precision: near-minimax coefficients of
/// absolute error 3.5e-9 rad (Lawson's iteratively reweighted least squares in 50-digit
/// arithmetic, docs/tof_model.md), well below float's own rounding.
constexpr float kAtanCoeffsFloat[5] = {
    0.99999990561421395f, -0.33332204266512325f, 0.19961968730637508f,
    -0.13754832658756269f, 0.077346066337650794f,
};

/// atan(mn / mx) for T = double or float with that type's coefficients, P by Horner.
template <class T, int N>
inline T AtanOfRatioHorner(T mn, T mx, const T (&coeffs)[N]) {
  const bool big = mn > static_cast<T>(kTanPi8) * mx;
  const T num = big ? mn - mx : mn;
  const T den = big ? mn + mx : mx;
  const T t = num / den;
  const T u = t * t;
  T p = coeffs[N - 1];
  for (int i = N - 2; i >= 0; --i) p = p * u + coeffs[i];
  return (big ? static_cast<T>(kQuarterPi) : T(0)) + t * p;
}

}  // namespace fast_math_detail

/// atan(mn / mx) in [0, π/4] for 0 ≤ mn ≤ mx, mx > 0 (one division). The octant is split at
/// tan(π/8) by atan(mn/mx) = π/4 + atan((mn − mx)/(mn + mx)), so the polynomial sees
/// |t| ≤ tan(π/8). Error about 2.3e-16 rad.
inline double AtanOfRatio(double mn, double mx) {
  return fast_math_detail::AtanOfRatioHorner(mn, mx, fast_math_detail::kAtanCoeffs);
}

/// AtanOfRatio in single precision (3.5e-9 rad plus float rounding), for loops over many
/// values at float precision (16 lanes of AVX-512 instead of 8).
inline float AtanOfRatioFloat(float mn, float mx) {
  return fast_math_detail::AtanOfRatioHorner(mn, mx, fast_math_detail::kAtanCoeffsFloat);
}

namespace fast_math_detail {

// Lane helpers, so that one body (FastAtan2FiniteT) serves a double and, with GCC, a vector
// of two doubles: |v|, "v's sign bit is set", and a ≥ 0 given y's sign.
inline double Abs(double v) { return std::abs(v); }
inline bool SignBitSet(double v) { return std::signbit(v); }
inline double WithSignOf(double a, double y) { return std::copysign(a, y); }

#if defined(__GNUC__) && !defined(__clang__)
using Double2 = double __attribute__((vector_size(16)));
using Int2 = long long __attribute__((vector_size(16)));
constexpr Int2 kSignBits = {static_cast<long long>(0x8000000000000000ull),
                            static_cast<long long>(0x8000000000000000ull)};
inline Double2 Abs(Double2 v) { return (Double2)((Int2)v & ~kSignBits); }
inline Int2 SignBitSet(Double2 v) { return ((Int2)v & kSignBits) != 0; }
inline Double2 WithSignOf(Double2 a, Double2 y) { return (Double2)((Int2)a | ((Int2)y & kSignBits)); }
#endif

/// atan2 for finite (y, x) not both zero, lane by lane: the octant reduction, the polynomial
/// by Estrin's scheme (low latency, for one atan2 at a time), the octant undone by selects.
template <class T>
inline T FastAtan2FiniteT(T y, T x) {
  const T ax = Abs(x), ay = Abs(y);
  const auto x_bigger = ax > ay;
  const T mn = x_bigger ? ay : ax;
  const T mx = x_bigger ? ax : ay;
  const auto big = mn > kTanPi8 * mx;
  const T t = (big ? mn - mx : mn) / (big ? mn + mx : mx);
  const T zero = T{};
  T a = (big ? zero + kQuarterPi : zero) + t * AtanPolyEstrin(t * t);  // [0, π/4]
  a = ay > ax ? kHalfPi - a : a;                                       // first quadrant
  a = SignBitSet(x) ? kPi - a : a;                                     // upper half plane
  return WithSignOf(a, y);                                             // a ≥ 0 here
}

}  // namespace fast_math_detail

/// atan2(y, x) in [−π, π] for finite (y, x) not both zero: no special cases, no branches.
/// The polynomial is evaluated by Estrin's scheme (low latency, for one atan2 at a time).
inline double FastAtan2Finite(double y, double x) {
  return fast_math_detail::FastAtan2FiniteT(y, x);
}

/// atan2(y, x) in [−π, π] with std::atan2's results for zeros, infinities and NaN; absolute
/// error below 1e-15 rad elsewhere.
inline double FastAtan2(double y, double x) {
  constexpr double kMax = std::numeric_limits<double>::max();
  const double ax = std::abs(x), ay = std::abs(y);
  if (!(ax <= kMax && ay <= kMax) || (ax == 0 && ay == 0)) return std::atan2(y, x);
  return FastAtan2Finite(y, x);
}

/// Four atan2 at once: out[i] = FastAtan2Finite(y[i], x[i]), bit for bit, for finite
/// (y[i], x[i]) not both zero (a lane that breaks this gives an unspecified value and
/// disturbs no other lane). With GCC, two pairs in SSE2 registers (GCC's vector extensions).
inline void FastAtan2Finite4(const double (&y)[4], const double (&x)[4], double (&out)[4]) {
#if defined(__GNUC__) && !defined(__clang__)
  using fast_math_detail::Double2;
  const Double2 lo = fast_math_detail::FastAtan2FiniteT(Double2{y[0], y[1]}, Double2{x[0], x[1]});
  const Double2 hi = fast_math_detail::FastAtan2FiniteT(Double2{y[2], y[3]}, Double2{x[2], x[3]});
  out[0] = lo[0];
  out[1] = lo[1];
  out[2] = hi[0];
  out[3] = hi[1];
#else
  for (int i = 0; i < 4; ++i) out[i] = FastAtan2Finite(y[i], x[i]);
#endif
}

/// sin x and cos x together, absolute error below 5e-16 for |x| ≤ 1e5 (reduction by
/// k·π/2 in three parts, then the Taylor series on |r| ≤ π/4: sin to r^15, cos to r^16,
/// whose first omitted terms are below 5e-17, evaluated by Estrin's scheme); larger or
/// non-finite x go to std::sin/cos.
inline void FastSinCos(double x, double& s, double& c) {
  using namespace fast_math_detail;
  if (!(std::abs(x) <= kSinCosLimit)) {
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  const double k = (x * kTwoOverPi + kRoundMagic) - kRoundMagic;
  const double r = ((x - k * kHalfPi1) - k * kHalfPi2) - k * kHalfPi3;
  // The series in v = r², by Estrin's scheme (short dependent chains: sincos usually sits
  // on its caller's critical path).
  const double v = r * r;
  const double v2 = v * v;
  const double v4 = v2 * v2;
  const double v8 = v4 * v4;
  // sin r = r·Σ (−1)^i v^i/(2i+1)!, i = 0..7; cos r = Σ (−1)^i v^i/(2i)!, i = 0..8.
  const double s01 = -1.0 / 6 * v + 1.0;
  const double s23 = -1.0 / 5040 * v + 1.0 / 120;
  const double s45 = -1.0 / 39916800 * v + 1.0 / 362880;
  const double s67 = -1.0 / 1307674368000 * v + 1.0 / 6227020800;
  const double sr = r * ((s67 * v2 + s45) * v4 + (s23 * v2 + s01));
  const double c01 = -0.5 * v + 1.0;
  const double c23 = -1.0 / 720 * v + 1.0 / 24;
  const double c45 = -1.0 / 3628800 * v + 1.0 / 40320;
  const double c67 = -1.0 / 87178291200 * v + 1.0 / 479001600;
  const double c8 = 1.0 / 20922789888000;
  const double cr = (c8 * v8 + (c67 * v2 + c45) * v4) + (c23 * v2 + c01);
  // Quadrant q = k mod 4: (sin, cos) = (sr, cr), (cr, −sr), (−sr, −cr), (−cr, sr).
  const auto q = static_cast<unsigned>(static_cast<long long>(k)) & 3u;
  const bool odd = (q & 1u) != 0;
  const double sv = odd ? cr : sr;
  const double cv = odd ? sr : cr;
  s = (q & 2u) ? -sv : sv;
  c = ((q + 1u) & 2u) ? -cv : cv;
}

}  // namespace tofarm::common
