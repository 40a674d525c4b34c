#include "tofarm/arm/fast_atan2.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace tofarm::arm {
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

}  // namespace
}  // namespace tofarm::arm
