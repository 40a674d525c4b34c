#include "tofarm/common/fast_math.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace tofarm::common {
namespace {

TEST(FastAtan2Test, AgreesWithStdAtan2OverAllDirections) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  std::uniform_real_distribution<double> log_radius(-20, 20);
  double worst = 0;
  for (int i = 0; i < 1000000; ++i) {
    const double a = angle(rng), r = std::exp(log_radius(rng));
    const double y = r * std::sin(a), x = r * std::cos(a);
    worst = std::max(worst, std::abs(FastAtan2(y, x) - std::atan2(y, x)));
  }
  EXPECT_LT(worst, 1e-15);
}

TEST(FastAtan2Test, TableBoundariesAndAxes) {
  // Ratios at and around the table's steps k/8 and their midpoints.
  double worst = 0;
  for (int k = 0; k <= 16; ++k) {
    for (double d : {-1e-12, 0.0, 1e-12}) {
      const double t = std::min(1.0, std::max(0.0, k / 16.0 + d));
      for (double sx : {1.0, -1.0}) {
        for (double sy : {1.0, -1.0}) {
          worst = std::max(worst, std::abs(FastAtan2(sy * t, sx) - std::atan2(sy * t, sx)));
          worst = std::max(worst, std::abs(FastAtan2(sy, sx * t) - std::atan2(sy, sx * t)));
        }
      }
    }
  }
  EXPECT_LT(worst, 1e-15);
  EXPECT_EQ(FastAtan2(0.0, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(FastAtan2(1.0, 0.0), M_PI / 2);
  EXPECT_DOUBLE_EQ(FastAtan2(-1.0, 0.0), -M_PI / 2);
  EXPECT_DOUBLE_EQ(FastAtan2(0.0, -1.0), M_PI);
  EXPECT_DOUBLE_EQ(FastAtan2(-0.0, -1.0), -M_PI);
  EXPECT_DOUBLE_EQ(FastAtan2(1.0, 1.0), M_PI / 4);
  EXPECT_DOUBLE_EQ(FastAtan2(0.0, 0.0), std::atan2(0.0, 0.0));
  EXPECT_DOUBLE_EQ(FastAtan2(0.0, -0.0), std::atan2(0.0, -0.0));
  EXPECT_DOUBLE_EQ(FastAtan2(1.0, -std::numeric_limits<double>::infinity()), M_PI);
  EXPECT_TRUE(std::isnan(FastAtan2(std::nan(""), 1.0)));
  // Tiny and huge magnitudes.
  EXPECT_NEAR(FastAtan2(1e-300, 1e-300), M_PI / 4, 1e-16);
  EXPECT_NEAR(FastAtan2(3e300, -3e300), 3 * M_PI / 4, 1e-15);
}

TEST(FastAtan2Test, FourAtOnceEqualsOneAtATimeBitForBit) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> v(-2, 2);
  for (int i = 0; i < 100000; ++i) {
    const double y[4] = {v(rng), v(rng), v(rng), i % 7 == 0 ? 0.0 : v(rng)};
    const double x[4] = {v(rng), i % 5 == 0 ? -0.0 : v(rng), v(rng), v(rng)};
    double out[4];
    FastAtan2Finite4(y, x, out);
    for (int k = 0; k < 4; ++k) {
      ASSERT_EQ(out[k], FastAtan2Finite(y[k], x[k])) << y[k] << " " << x[k];
      ASSERT_NEAR(out[k], std::atan2(y[k], x[k]), 1e-15);
    }
  }
}

TEST(FastSinCosTest, AgreesWithStdSinCos) {
  std::mt19937_64 rng(7);
  double worst = 0;
  auto check = [&](double x) {
    double s, c;
    FastSinCos(x, s, c);
    worst = std::max({worst, std::abs(s - std::sin(x)), std::abs(c - std::cos(x))});
  };
  std::uniform_real_distribution<double> small(-10, 10), large(-1e5, 1e5);
  for (int i = 0; i < 1000000; ++i) {
    check(small(rng));
    check(large(rng));
  }
  // Quadrant boundaries, where the reduced argument is ±π/4 or 0.
  for (int k = -40; k <= 40; ++k) {
    for (double d : {-1e-9, 0.0, 1e-9}) check(k * M_PI / 4 + d);
  }
  EXPECT_LT(worst, 5e-16);
}

TEST(FastSinCosTest, SpecialValues) {
  double s, c;
  FastSinCos(0.0, s, c);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(c, 1.0);
  FastSinCos(M_PI / 2, s, c);
  EXPECT_DOUBLE_EQ(s, 1.0);
  EXPECT_NEAR(c, 0.0, 1e-16);
  FastSinCos(1e7, s, c);  // beyond the reduction's range: std's values
  EXPECT_EQ(s, std::sin(1e7));
  EXPECT_EQ(c, std::cos(1e7));
  FastSinCos(std::numeric_limits<double>::infinity(), s, c);
  EXPECT_TRUE(std::isnan(s));
  EXPECT_TRUE(std::isnan(c));
  FastSinCos(std::nan(""), s, c);
  EXPECT_TRUE(std::isnan(s));
}

}  // namespace
}  // namespace tofarm::common
