#include "tofarm/targets/precision_bound.h"

#include <gtest/gtest.h>

#include <random>

#include "tofarm/targets/centroid.h"
#include "tofarm/targets/segmentation.h"
#include "tofarm/targets/test/synthetic_disc.h"

namespace tofarm::targets {
namespace {

using common::Vector3;

TEST(PrecisionBoundTest, CoverageIsOneInsideZeroOutsideAndSumsToTheDiscArea) {
  const tof::CameraModel camera(tof::Sr4000Config());
  const DiscModel disc{Vector3(0.01, -0.02, 0.9), Vector3(0, 0, -1), 0.014};
  const auto c = camera.Project(disc.center_C);
  ASSERT_TRUE(c.has_value());
  const int centre = int(std::lround(c->y())) * camera.width() + int(std::lround(c->x()));
  EXPECT_NEAR(DiscCoverage(camera, disc, centre), 1.0, 0.01);
  EXPECT_EQ(DiscCoverage(camera, disc, centre + 10), 0.0);
  // Σ f ≈ the disc's area in pixels, π r² fx fy / z².
  double sum = 0;
  for (int dv = -6; dv <= 6; ++dv) {
    for (int du = -6; du <= 6; ++du) sum += DiscCoverage(camera, disc, centre + dv * camera.width() + du);
  }
  const double area = common::kPi * 0.014 * 0.014 * camera.intrinsics().fx * camera.intrinsics().fy / (0.9 * 0.9);
  EXPECT_NEAR(sum, area, 0.01 * area);
}

// The plane-area estimator's scatter on seeded noisy synthetic frames cannot beat the bound
// (beyond Monte Carlo error). A coverage-weighted centroid is not efficient: with the same
// amplitude noise on every pixel its lateral variance is about twice the bound's (√2 in σ,
// docs/targets.md), so it must stay within 2× here.
TEST(PrecisionBoundTest, EstimatorScatterIsNearTheBound) {
  const tof::CameraModel camera(tof::Sr4000Config());
  testing::SyntheticScene scene;
  testing::SyntheticDisc d;
  d.center_C = Vector3(0.05, 0.03, 0.9);
  d.normal_C = testing::TiltedNormal(0.2, 0.5);
  scene.discs = {d};
  scene.background_point_C = d.center_C + Vector3(0, 0, 0.15);
  scene.range_sigma = 0.004;
  const tof::Frame clean = testing::RenderSyntheticFrame(camera, scene);
  // The noise NoisyFrame draws, per pixel.
  DiscBoundInputs in;
  in.sigma_range.assign(static_cast<std::size_t>(camera.pixel_count()), 0.0f);
  in.sigma_amplitude = in.sigma_range;
  const double range_per_radian = common::kSpeedOfLight / (4 * common::kPi * 30e6);
  for (int i = 0; i < camera.pixel_count(); ++i) {
    const double a = clean.amplitude[i];
    const double sd = scene.range_sigma * scene.reference_amplitude / a;
    in.sigma_range[i] = static_cast<float>(sd);
    in.sigma_amplitude[i] = static_cast<float>(a * sd / range_per_radian);
  }
  in.full_amplitude = d.amplitude_at_1m / d.center_C.squaredNorm();
  in.background_amplitude = scene.background_amplitude_at_1m / std::pow(1.05, 2);
  const DiscBound bound = DiscCentreBound(camera, {d.center_C, d.normal_C, d.radius}, in);
  EXPECT_GT(bound.range_pixels, 10);
  EXPECT_GT(bound.amplitude_pixels, bound.range_pixels);

  std::mt19937_64 rng(23);
  Segmenter seg;
  CentroidEstimator est(camera);
  const int trials = 150;
  std::vector<Vector3> p;
  for (int t = 0; t < trials; ++t) {
    const tof::Frame f = testing::NoisyFrame(clean, camera, scene, rng);
    const Segmentation s = seg.Segment(f);
    ASSERT_FALSE(s.components.empty());
    p.push_back(est.Estimate(f, s, s.components[0]).p_C);
  }
  Vector3 mean = Vector3::Zero();
  for (const auto& q : p) mean += q / trials;
  Vector3 var = Vector3::Zero();
  for (const auto& q : p) var += (q - mean).cwiseAbs2() / (trials - 1);
  for (int a = 0; a < 3; ++a) {
    const double ratio = std::sqrt(var(a)) / bound.sigma_C(a);
    EXPECT_GT(ratio, 0.8) << "axis " << a;
    EXPECT_LT(ratio, 2.0) << "axis " << a;
  }
}

TEST(PrecisionBoundTest, CommonModeOffsetAddsAlongTheRay) {
  const tof::CameraModel camera(tof::Sr4000Config());
  const DiscModel disc{Vector3(0.0, 0.0, 0.9), Vector3(0, 0, -1), 0.014};
  DiscBoundInputs in;
  in.full_amplitude = 2000;
  in.background_amplitude = 50;
  in.sigma_range.assign(static_cast<std::size_t>(camera.pixel_count()), 0.004f);
  in.sigma_amplitude.assign(static_cast<std::size_t>(camera.pixel_count()), 10.0f);
  const DiscBound a = DiscCentreBound(camera, disc, in);
  in.common_mode_range_sigma = 0.001;
  const DiscBound b = DiscCentreBound(camera, disc, in);
  EXPECT_NEAR(b.covariance_C(2, 2) - a.covariance_C(2, 2), 1e-6, 1e-12);
  EXPECT_NEAR(b.sigma_C.x(), a.sigma_C.x(), 1e-12);
  in.full_amplitude = 0;
  EXPECT_THROW(DiscCentreBound(camera, disc, in), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::targets
