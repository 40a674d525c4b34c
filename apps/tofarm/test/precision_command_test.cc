// The `tofarm precision` command end to end (issue #4): the Table 1 scatter against the
// Cramér–Rao bound and the estimator's own 1σ.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>

#include "apps/tofarm/test/run_tofarm.h"

namespace {

using tofarm::apps::testing::CommandRun;
using tofarm::apps::testing::Tofarm;

// Small run (30 captures of 10 frames, a second or so in Release): the ratios are pooled
// over the four discs as the RMS of std / bound (4 × 29 degrees of freedom, ±7 % sampling
// error), so the 1.5× bar is tested on every axis with room for the scatter. The bound must
// not be beaten either (the old bound was, in z, by discs whose full pixels it left out).
TEST(PrecisionCommandTest, ScatterIsWithinOneAndAHalfOfTheBoundAndMatchesTheReportedSigma) {
  const CommandRun run = Tofarm("precision --captures 30 --average 10 --json");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const YAML::Node out = YAML::Load(run.out);
  const YAML::Node points = out["points"];
  ASSERT_EQ(points.size(), 4u) << run.out;
  const char* axes = "xyz";
  for (int a = 0; a < 3; ++a) {
    double bound2 = 0, reported2 = 0;
    for (const auto& p : points) {
      EXPECT_EQ(p["captures_found"].as<int>(), 30);
      const double s = p["std_mm"][a].as<double>();
      const double b = p["crb_mm"][a].as<double>();
      const double r = p["reported_sigma_mm"][a].as<double>();
      ASSERT_TRUE(s > 0 && b > 0 && r > 0) << axes[a] << "\n" << run.out;
      bound2 += (s / b) * (s / b) / 4;
      reported2 += (s / r) * (s / r) / 4;
      EXPECT_LT(s / b, 2.0) << "axis " << axes[a] << ", " << p["diameter_mm"].as<double>() << " mm";
    }
    EXPECT_LT(std::sqrt(bound2), 1.5) << "axis " << axes[a] << "\n" << run.out;
    EXPECT_GT(std::sqrt(bound2), 0.8) << "axis " << axes[a] << "\n" << run.out;
    EXPECT_LT(std::sqrt(reported2), 1.3) << "axis " << axes[a] << "\n" << run.out;
    EXPECT_GT(std::sqrt(reported2), 0.75) << "axis " << axes[a] << "\n" << run.out;
  }
}

}  // namespace
