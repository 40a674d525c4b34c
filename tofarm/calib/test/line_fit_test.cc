#include "tofarm/calib/line_fit.h"

#include <gtest/gtest.h>

#include <random>

namespace tofarm::calib {
namespace {

TEST(LineFitTest, ExactLineHasUnitR2AndNoRejections) {
  std::vector<double> x, y;
  for (int i = 0; i < 9; ++i) {
    x.push_back(1100 + 100 * i);
    y.push_back(90.0 + 0.0873 * (x.back() - 1500));
  }
  const LineFit f = FitLineRobust(x, y);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.gain_deg_per_us, 0.0873, 1e-12);
  EXPECT_NEAR(f.offset_deg, 90.0, 1e-10);
  EXPECT_NEAR(f.r2, 1.0, 1e-12);
  EXPECT_TRUE(f.rejected.empty());
}

// The paper's Figure 6(b): the first point of the shoulder sweep 0.07 rad (4°) off the line.
TEST(LineFitTest, FirstPointDeviationIsRejectedAndReported) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.1);
  std::vector<double> x, y;
  for (int i = 0; i < 9; ++i) {
    x.push_back(1900 + 50 * i);
    y.push_back(100.0 + 0.09 * (x.back() - 1500) + noise(rng));
  }
  y[0] += 4.0;
  const LineFit f = FitLineRobust(x, y);
  ASSERT_TRUE(f.ok);
  ASSERT_EQ(f.rejected.size(), 1u);
  EXPECT_EQ(f.rejected[0].pulse_us, 1900);
  EXPECT_NEAR(f.rejected[0].residual_deg, 4.0, 0.5);
  EXPECT_NE(f.rejected[0].reason.find("exceeds"), std::string::npos);
  EXPECT_FALSE(f.kept[0]);
  EXPECT_NEAR(f.gain_deg_per_us, 0.09, 0.003);
  EXPECT_GT(f.r2, 0.999);
}

TEST(LineFitTest, CleanNoisySweepsKeepEveryPoint) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.1);
  int rejected = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> x, y;
    for (int i = 0; i < 9; ++i) {
      x.push_back(1100 + 100 * i);
      y.push_back(0.09 * (x.back() - 1500) + noise(rng));
    }
    rejected += static_cast<int>(FitLineRobust(x, y).rejected.size());
  }
  // The 0.5° floor is 5σ of this noise: essentially no false rejections.
  EXPECT_LE(rejected, 2);
}

TEST(LineFitTest, BadConfigAndInputThrow) {
  LineFitConfig c;
  c.k_sigma = 0;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  EXPECT_THROW(FitLineRobust({1, 2}, {1}), std::invalid_argument);
  EXPECT_FALSE(FitLineRobust({1500, 1500, 1500}, {1, 2, 3}).ok);
}

}  // namespace
}  // namespace tofarm::calib
