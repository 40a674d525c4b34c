#include "tofarm/calib/circle_fit.h"

#include <gtest/gtest.h>

#include <random>

namespace tofarm::calib {
namespace {

using common::Vector3;

struct RandomCircle {
  Vector3 center, normal, e1, e2;
  double radius;
  Vector3 At(double angle) const { return center + radius * (std::cos(angle) * e1 + std::sin(angle) * e2); }
};

RandomCircle MakeCircle(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  RandomCircle c;
  c.center = Vector3(u(rng), u(rng), 1 + u(rng));
  c.normal = Vector3(u(rng), u(rng), u(rng)).normalized();
  c.e1 = common::AnyOrthogonal(c.normal);
  c.e2 = c.normal.cross(c.e1);
  c.radius = 0.02 + 0.3 * (1 + u(rng));
  return c;
}

TEST(CircleFitTest, ThroughThreePointsIsExact) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-3.1, 3.1);
  for (int trial = 0; trial < 200; ++trial) {
    const RandomCircle c = MakeCircle(rng);
    const double a0 = angle(rng);
    // Arcs as short as 10° apart, as a base rotated by small steps gives.
    const auto fit = FitCircle({c.At(a0), c.At(a0 + 0.2), c.At(a0 + 0.4 + 0.5 * (1 + angle(rng)))});
    ASSERT_TRUE(fit.has_value());
    EXPECT_LT((fit->center - c.center).norm(), 1e-11);
    EXPECT_NEAR(fit->radius, c.radius, 1e-11);
    EXPECT_NEAR(std::abs(fit->normal.dot(c.normal)), 1.0, 1e-12);
    EXPECT_EQ(fit->rms_residual, 0.0);
  }
}

TEST(CircleFitTest, LeastSquaresRecoversNoiseFreeCircleAndAveragesNoise) {
  std::mt19937 rng(12);
  std::normal_distribution<double> noise(0, 0.5e-3);
  for (int trial = 0; trial < 50; ++trial) {
    const RandomCircle c = MakeCircle(rng);
    std::vector<Vector3> exact, noisy;
    for (int i = 0; i < 7; ++i) {
      exact.push_back(c.At(-0.6 + 0.2 * i));
      noisy.push_back(exact.back() + Vector3(noise(rng), noise(rng), noise(rng)));
    }
    const auto fit = FitCircle(exact);
    ASSERT_TRUE(fit.has_value());
    EXPECT_LT((fit->center - c.center).norm(), 1e-9);
    EXPECT_NEAR(fit->radius, c.radius, 1e-9);
    const auto fit_noisy = FitCircle(noisy);
    ASSERT_TRUE(fit_noisy.has_value());
    EXPECT_LT(fit_noisy->rms_residual, 2e-3);
    EXPECT_GT(fit_noisy->rms_residual, 0.0);
  }
}

TEST(CircleFitTest, CollinearOrTooFewPointsGiveNoCircle) {
  EXPECT_FALSE(FitCircle({Vector3(0, 0, 0), Vector3(1, 0, 0)}).has_value());
  EXPECT_FALSE(FitCircle({Vector3(0, 0, 0), Vector3(1, 0, 0), Vector3(2, 0, 0)}).has_value());
  EXPECT_FALSE(FitCircle({Vector3(0, 0, 0), Vector3(1, 1, 1), Vector3(2, 2, 2), Vector3(3, 3, 3)}).has_value());
}

TEST(CircleFitTest, CommonAxisOfSeveralTargetsIsTheRotationAxis) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1, 1);
  const Vector3 axis = Vector3(0.1, -0.9, 0.3).normalized();
  const Vector3 point(0.05, 0.1, 0.9);
  const Vector3 e1 = common::AnyOrthogonal(axis), e2 = axis.cross(e1);
  std::vector<std::vector<Vector3>> sets;
  for (double r : {0.044, 0.15, 0.2, 0.26}) {
    const double h = u(rng) * 0.2;
    std::vector<Vector3> set;
    for (int i = 0; i < 5; ++i) {
      const double a = -0.5 + 0.25 * i;
      set.push_back(point + h * axis + r * (std::cos(a) * e1 + std::sin(a) * e2));
    }
    sets.push_back(set);
  }
  sets.push_back({point});  // too few points: skipped
  const auto fit = FitCommonAxis(sets);
  ASSERT_TRUE(fit.has_value());
  EXPECT_EQ(fit->circles.size(), 4u);
  EXPECT_NEAR(std::abs(fit->direction.dot(axis)), 1.0, 1e-12);
  const Vector3 d = fit->point - point;
  EXPECT_LT((d - d.dot(axis) * axis).norm(), 1e-10);
  EXPECT_LT(fit->center_rms, 1e-10);
}

}  // namespace
}  // namespace tofarm::calib
