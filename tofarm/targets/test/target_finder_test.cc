// TargetFinder's doubts: a whole disc is trusted, its area on the plane a whole disc's; a disc
// partly hidden by something in front of it is named but not trusted; a bright patch far
// larger than a disc takes no part in the naming; a disc with a saturated core is not trusted;
// the area limit allows for the area's own 1σ on small oblique discs.
#include "tofarm/targets/target_finder.h"

#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <optional>
#include <string>
#include <vector>

#include "tofarm/targets/test/synthetic_disc.h"
#include "tofarm/tof/camera_model.h"

namespace tofarm::targets {
namespace {

using common::Vector3;
using testing::SyntheticDisc;
using testing::SyntheticScene;

const tof::CameraModel& Camera() {
  static const tof::CameraModel camera(tof::Sr4000Config());
  return camera;
}

// The four AL5D discs (28 mm) along a line at their chain separations, 0.9 m away, tilted
// `tilt` rad; disc `hide` covered over `hidden_fraction` of its diameter by a dark disc 20 mm
// in front.
SyntheticScene FourDiscs(double tilt, int hide = -1, double hidden_fraction = 0) {
  SyntheticScene scene;
  const double gaps[] = {0, 0.1465, 0.1865, 0.060};
  double x = -0.19;
  for (int k = 0; k < 4; ++k) {
    x += gaps[k];
    SyntheticDisc d;
    d.center_C = Vector3(x, 0.02 * k, 0.9);
    d.normal_C = testing::TiltedNormal(tilt, 0.3);
    scene.discs.push_back(d);
  }
  if (hide >= 0) {
    SyntheticDisc cover;
    const SyntheticDisc& d = scene.discs[static_cast<std::size_t>(hide)];
    // A dark disc 20 mm nearer, below, whose edge crosses the disc at hidden_fraction of its
    // diameter from the bottom.
    cover.radius = 0.030;
    const double edge = d.radius - 2 * d.radius * hidden_fraction;
    cover.center_C = (d.center_C + Vector3(0, edge + cover.radius, 0)) * (0.88 / 0.9);
    cover.normal_C = Vector3(0, 0, -1);
    cover.amplitude_at_1m = 40;
    scene.discs.push_back(cover);
  }
  return scene;
}

TargetFinderConfig Config() {
  TargetFinderConfig c;
  c.disc_diameter = 0.028;
  return c;
}

TEST(TargetFinderTest, WholeDiscsAreTrustedWithTheAreaOfADisc) {
  for (double tilt : {0.0, 0.4, 0.7}) {
    const tof::Frame f = testing::RenderSyntheticFrame(Camera(), FourDiscs(tilt));
    TargetFinder finder(Camera(), Config());
    const FoundTargets& found = finder.Find(f);
    ASSERT_TRUE(found.identification.identified()) << found.identification.reason;
    ASSERT_EQ(found.targets.size(), 4u);
    for (const FoundTarget& t : found.targets) {
      EXPECT_TRUE(t.trusted()) << t.doubt;
      EXPECT_NEAR(t.area_ratio, 1.0, 0.06) << "tilt " << tilt;
      EXPECT_NEAR(t.moment_ratio, 1.0, 0.06) << "tilt " << tilt;
    }
  }
}

// The targets not trusted, each expected to be the tool disc with `doubt` in its doubt.
std::vector<const FoundTarget*> OnlyTheToolUntrusted(const FoundTargets& found, const std::string& doubt) {
  std::vector<const FoundTarget*> untrusted;
  for (const FoundTarget& t : found.targets) {
    if (t.trusted()) continue;
    untrusted.push_back(&t);
    EXPECT_EQ(t.name, Target::kTool);
    EXPECT_NE(t.doubt.find(doubt), std::string::npos) << t.doubt;
  }
  return untrusted;
}

TEST(TargetFinderTest, APartlyHiddenDiscIsNamedButNotTrusted) {
  for (double hidden : {0.3, 0.4, 0.5}) {
    const tof::Frame f = testing::RenderSyntheticFrame(Camera(), FourDiscs(0.3, 3, hidden));
    TargetFinder finder(Camera(), Config());
    const FoundTargets& found = finder.Find(f);
    ASSERT_TRUE(found.identification.identified()) << found.identification.reason;
    const std::vector<const FoundTarget*> untrusted = OnlyTheToolUntrusted(found, "partly hidden");
    ASSERT_EQ(untrusted.size(), 1u) << "hidden " << hidden;
    EXPECT_LT(untrusted[0]->area_ratio, 0.9);
  }
  // Without the diameter there is nothing to compare with: trusted as before.
  TargetFinderConfig no_diameter = Config();
  no_diameter.disc_diameter.reset();
  TargetFinder finder(Camera(), no_diameter);
  const FoundTargets& found = finder.Find(testing::RenderSyntheticFrame(Camera(), FourDiscs(0.3, 3, 0.5)));
  for (const FoundTarget& t : found.targets) EXPECT_TRUE(t.trusted());
}

// The shape test alone (the area test set far below): a tool disc 91 % visible (the lower
// 15 % of its diameter hidden) is flagged by its smaller second moment, the others pass;
// with min_moment_ratio 0 it is trusted again.
TEST(TargetFinderTest, TheShapeTestFlagsADiscCutByAnEdge) {
  TargetFinderConfig c = Config();
  c.min_area_ratio = 0.5;
  for (double tilt : {0.0, 0.3}) {
    TargetFinder finder(Camera(), c);
    const FoundTargets& found = finder.Find(testing::RenderSyntheticFrame(Camera(), FourDiscs(tilt, 3, 0.15)));
    ASSERT_TRUE(found.identification.identified()) << found.identification.reason;
    for (const FoundTarget& t : found.targets) {
      if (t.name == Target::kTool) {
        EXPECT_FALSE(t.trusted()) << "tilt " << tilt;
        EXPECT_NE(t.doubt.find("its shape"), std::string::npos) << t.doubt;
        EXPECT_LT(t.moment_ratio, c.min_moment_ratio);
        EXPECT_GT(t.area_ratio, c.min_area_ratio);
      } else {
        EXPECT_TRUE(t.trusted()) << t.doubt;
      }
    }
  }
  c.min_moment_ratio = 0;
  TargetFinder finder(Camera(), c);
  const FoundTargets& found = finder.Find(testing::RenderSyntheticFrame(Camera(), FourDiscs(0.3, 3, 0.15)));
  for (const FoundTarget& t : found.targets) EXPECT_TRUE(t.trusted()) << t.doubt;
}

TEST(TargetFinderTest, ABrightPatchLargerThanADiscIsNotNamed) {
  SyntheticScene scene = FourDiscs(0.2);
  SyntheticDisc patch;  // a bright surface 90 mm across, as bright as the discs
  patch.radius = 0.045;
  patch.center_C = Vector3(0.05, 0.15, 0.8);
  scene.discs.push_back(patch);
  TargetFinder finder(Camera(), Config());
  const FoundTargets& found = finder.Find(testing::RenderSyntheticFrame(Camera(), scene));
  ASSERT_TRUE(found.identification.identified()) << found.identification.reason;
  int not_one = 0;
  for (const FoundTarget& t : found.targets) {
    if (t.doubt.find("not one disc") == std::string::npos) continue;
    ++not_one;
    EXPECT_FALSE(t.name.has_value());
    EXPECT_GT(t.area_ratio, 5);
  }
  EXPECT_EQ(not_one, 1);
}

TEST(TargetFinderTest, ADiscWithASaturatedCoreIsNotTrusted) {
  tof::Frame f = testing::RenderSyntheticFrame(Camera(), FourDiscs(0.0));
  // Saturate the wrist disc's centre pixels (4 x 4 of its 48).
  const auto c = Camera().Project(Vector3(-0.19 + 0.1465 + 0.1865, 0.04, 0.9));
  ASSERT_TRUE(c.has_value());
  for (int dv = -2; dv <= 1; ++dv) {
    for (int du = -2; du <= 1; ++du) {
      testing::Saturate(f, static_cast<int>(std::lround(c->x())) + du, static_cast<int>(std::lround(c->y())) + dv,
                        0.0f);
    }
  }
  TargetFinder finder(Camera(), Config());
  const FoundTargets& found = finder.Find(f);
  ASSERT_TRUE(found.identification.identified()) << found.identification.reason;
  for (const FoundTarget& t : found.targets) {
    if (t.name == Target::kWrist) {
      EXPECT_FALSE(t.trusted()) << t.observation.nan_pixels << " of " << t.observation.pixels;
      EXPECT_NE(t.doubt.find("saturated"), std::string::npos) << t.doubt;
    } else {
      EXPECT_TRUE(t.trusted()) << t.doubt;
    }
  }
}

// The pose estimate's test: whole discs (nothing in their pixels says hidden), the tool disc
// predicted 94 % visible, is flagged with the prediction in its doubt; the others, predicted
// whole (or not known: NaN), stay trusted; with min_predicted_visible 0 it is trusted again.
TEST(TargetFinderTest, ADiscPredictedPartlyHiddenIsNotTrusted) {
  const tof::Frame f = testing::RenderSyntheticFrame(Camera(), FourDiscs(0.3));
  const std::vector<double> visible = {1.0, std::numeric_limits<double>::quiet_NaN(), 0.995, 0.94};
  TargetFinder finder(Camera(), Config());
  const FoundTargets& found = finder.Find(f, std::nullopt, visible);
  ASSERT_TRUE(found.identification.identified()) << found.identification.reason;
  const std::vector<const FoundTarget*> untrusted =
      OnlyTheToolUntrusted(found, "partly hidden: the arm's model predicts 94 %");
  ASSERT_EQ(untrusted.size(), 1u);
  EXPECT_NEAR(untrusted[0]->area_ratio, 1.0, 0.06);  // its pixels alone pass
  // The same frame without a prediction: every disc trusted.
  for (const FoundTarget& t : finder.Find(f).targets) EXPECT_TRUE(t.trusted()) << t.doubt;
  TargetFinderConfig off = Config();
  off.min_predicted_visible = 0;
  TargetFinder finder_off(Camera(), off);
  for (const FoundTarget& t : finder_off.Find(f, std::nullopt, visible).targets) EXPECT_TRUE(t.trusted()) << t.doubt;
}

// One disc 28 mm across at `distance` m, tilted `tilt` rad, its lower `hidden_fraction` of its
// diameter behind a dark disc 20 mm nearer (0: whole), in front of a wall at 1.6 m.
SyntheticScene OneDisc(double distance, double tilt, double hidden_fraction) {
  SyntheticScene scene;
  SyntheticDisc d;
  d.center_C = Vector3(0.05, 0.03, distance);
  d.normal_C = testing::TiltedNormal(tilt, 0.3);
  scene.discs.push_back(d);
  if (hidden_fraction > 0) {
    SyntheticDisc cover;
    cover.radius = 0.030;
    const double edge = d.radius - 2 * d.radius * hidden_fraction;
    cover.center_C = (d.center_C + Vector3(0, edge + cover.radius, 0)) * ((distance - 0.02) / distance);
    cover.normal_C = Vector3(0, 0, -1);
    cover.amplitude_at_1m = 40;
    scene.discs.push_back(cover);
  }
  scene.background_point_C = Vector3(0, 0, 1.6);
  scene.range_sigma = 0.0035;
  return scene;
}

// The area test against the area's own 1σ: a small disc seen obliquely (57°, 14–18 pixels,
// 50-frame averages) has a plane fitted to a handful of core pixels whose tilt is off by
// degrees from capture to capture, and its area by several % with it. Whole, it is never
// flagged by its area although its ratio falls below min_area_ratio on some captures (the
// fixed limit alone flags those); a quarter of it hidden (the lower 30 % of its diameter), it
// is flagged on every capture.
TEST(TargetFinderTest, TheAreaLimitAllowsForTheAreasOwnSigma) {
  const SyntheticScene whole = OneDisc(1.2, 1.0, 0), hidden = OneDisc(1.1, 1.0, 0.3);
  const tof::Frame clean_whole = testing::RenderSyntheticFrame(Camera(), whole);
  const tof::Frame clean_hidden = testing::RenderSyntheticFrame(Camera(), hidden);
  TargetFinder finder(Camera(), Config());
  TargetFinderConfig fixed_config = Config();
  fixed_config.area_sigmas = 0;
  TargetFinder fixed(Camera(), fixed_config);
  auto by_area = [](const FoundTarget& t) { return t.doubt.find("of a whole disc's area") != std::string::npos; };
  std::mt19937_64 rng(7);
  int below_limit = 0, fixed_flags = 0;
  for (int k = 0; k < 40; ++k) {
    const tof::Frame f = testing::NoisyFrame(clean_whole, Camera(), whole, rng, 50);
    const FoundTargets& found = finder.Find(f);
    ASSERT_FALSE(found.targets.empty());
    const FoundTarget& t = found.targets[0];
    ASSERT_TRUE(t.observation.plane.fitted);
    EXPECT_GT(t.area_ratio_sigma, 0.01);
    EXPECT_LT(t.area_ratio_sigma, 0.1);
    EXPECT_FALSE(by_area(t)) << "capture " << k << ": " << t.doubt;
    below_limit += t.area_ratio < Config().min_area_ratio;
    fixed_flags += by_area(fixed.Find(f).targets.at(0));
  }
  EXPECT_GE(below_limit, 1);
  EXPECT_EQ(fixed_flags, below_limit);
  for (int k = 0; k < 40; ++k) {
    const FoundTargets& found = finder.Find(testing::NoisyFrame(clean_hidden, Camera(), hidden, rng, 50));
    ASSERT_FALSE(found.targets.empty());
    const FoundTarget& t = found.targets[0];
    EXPECT_TRUE(by_area(t) && t.doubt.rfind("partly hidden", 0) == 0) << "capture " << k << ": " << t.doubt;
    EXPECT_LT(t.area_ratio, 0.9);
  }
}

TEST(TargetFinderTest, RejectsBadConfig) {
  TargetFinderConfig c = Config();
  c.disc_diameter = -0.01;
  EXPECT_THROW(TargetFinder(Camera(), c), std::invalid_argument);
  c = Config();
  c.min_area_ratio = 1.2;
  EXPECT_THROW(TargetFinder(Camera(), c), std::invalid_argument);
  c = Config();
  c.max_saturated_fraction = 2;
  EXPECT_THROW(TargetFinder(Camera(), c), std::invalid_argument);
  c = Config();
  c.min_moment_ratio = 1;
  EXPECT_THROW(TargetFinder(Camera(), c), std::invalid_argument);
  c = Config();
  c.min_moment_pixels = 0;
  EXPECT_THROW(TargetFinder(Camera(), c), std::invalid_argument);
  c = Config();
  c.min_predicted_visible = 1.01;
  EXPECT_THROW(TargetFinder(Camera(), c), std::invalid_argument);
  c = Config();
  c.area_sigmas = -1;
  EXPECT_THROW(TargetFinder(Camera(), c), std::invalid_argument);
  c = Config();
  c.lowest_area_ratio = 0;
  EXPECT_THROW(TargetFinder(Camera(), c), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::targets
