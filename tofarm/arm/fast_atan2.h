#pragma once
/// atan2 for the inverse kinematics' inner loop, about four times cheaper than glibc's
/// correctly rounded one and within 1e-15 rad of it (tested in fast_atan2_test.cc).
///
/// Method: reduce to t = min(|x|, |y|) / max(|x|, |y|) in [0, 1]; split off the nearest
/// c = k/8 by atan t = atan c + atan u with u = (t − c) / (1 + t·c), |u| ≤ tan(1/16) ≈ 0.063;
/// sum the Taylor series of atan u up to u^11 (the next term is below 2e-17); then undo the
/// octant reduction. Zeros, infinities and NaN go to std::atan2.

#include <cmath>
#include <limits>

namespace tofarm::arm {

/// atan2(y, x) in [−π, π] (signed zeros as std::atan2), absolute error below 1e-15 rad.
inline double FastAtan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  constexpr double kMax = std::numeric_limits<double>::max();
  if (!(ax <= kMax && ay <= kMax) || (ax == 0 && ay == 0)) return std::atan2(y, x);
  // atan(k / 8), k = 0..8, to the nearest double.
  static constexpr double kAtanEighths[9] = {
      0.0,
      0.12435499454676144,
      0.24497866312686414,
      0.35877067027057225,
      0.4636476090008061,
      0.5585993153435624,
      0.6435011087932844,
      0.7188299996216245,
      0.7853981633974483,
  };
  constexpr double kHalfPi = 1.5707963267948966;
  constexpr double kPi = 3.141592653589793;
  const bool swap = ay > ax;
  const double t = swap ? ax / ay : ay / ax;  // in [0, 1]
  const int k = static_cast<int>(t * 8 + 0.5);
  const double c = k * 0.125;
  const double u = (t - c) / (1 + t * c);
  const double u2 = u * u;
  // u − u³/3 + u⁵/5 − u⁷/7 + u⁹/9 − u¹¹/11, by Horner in u².
  const double series =
      u *
      (1 + u2 * (-1.0 / 3 + u2 * (1.0 / 5 + u2 * (-1.0 / 7 + u2 * (1.0 / 9 + u2 * (-1.0 / 11))))));
  double a = kAtanEighths[k] + series;
  if (swap) a = kHalfPi - a;
  if (std::signbit(x)) a = kPi - a;
  return std::signbit(y) ? -a : a;
}

}  // namespace tofarm::arm
